"""Point-to-point motions by moving intermediate points (seed 002, section 3).

The objective of a decision vector ``theta`` is the DP cost (time-optimal or
time–energy, :func:`cpptp.cp.solve`) of the path through the moved points.
NLopt's BOBYQA minimises it within bounds; obstacles add the nonlinear
constraint ``dist(tool(s), obstacle) >= d_safe``, and a scene the constraint
that every link keeps ``d_safe`` from its obstacles (and the other links),
handled by NLopt's augmented Lagrangian around BOBYQA, or by COBYLA.
"""

from __future__ import annotations

import time

from numpy.typing import ArrayLike

from .. import validation as check
from ..cp import DPOptions, ToolLimits
from ..keywords import checked_keywords
from ..robots.base import Robot, check_robot
from ..scene import Scene
from .nlopt_search import (Algorithm, Search, checked_settings, final_grid_guard, initial_step_of, run_nlopt,
                           verdict_of)
from .problem import Obstacles, PtPProblem, obstacle_tuple, search_options
from .result import FINAL_GRID, PtPResult, blocked_end, finish, infeasible_initial
from .variables import PathVariables


@checked_keywords
def solve(robot: Robot, variables: PathVariables, options: DPOptions | None = None, *,
          algorithm: Algorithm = Algorithm.BOBYQA, max_evaluations: int = 200,
          relative_tolerance: float = 1e-4, initial_step: float | None = None, obstacles: Obstacles = (),
          safety_distance: float = 0.0, clearance_samples: int = 200, penalty_factor: float = 10.0,
          start: ArrayLike | None = None, final_grid: int | None = FINAL_GRID, progress: bool = False,
          tool_limits: ToolLimits | None = None, scene: Scene | None = None) -> PtPResult:
    """Move the intermediate points to minimise the DP cost of the path.

    Parameters
    ----------
    robot : Robot
    variables : PathVariables
        :class:`JointSpaceVariables` or :class:`TaskSpaceVariables`.
    options : cpptp.cp.DPOptions, optional
        Passed unchanged to :func:`cpptp.cp.solve` for every evaluation
        (default ``DPOptions(grid=300)``; a ``grid`` of None means 300, the
        search grid :data:`SEARCH_GRID`).  The final re-solve uses the same
        options on ``final_grid``.
    algorithm : Algorithm
        ``BOBYQA`` (bounds only), ``AUGLAG_BOBYQA`` or ``COBYLA`` (bounds and
        obstacles).  With obstacles or a scene and ``BOBYQA``, ``AUGLAG_BOBYQA`` is used.
    max_evaluations : int
        Budget of DP solves.
    relative_tolerance : float
        NLopt's ``ftol_rel`` and ``xtol_rel``.
    initial_step : float, optional
        NLopt's initial step; default a quarter of the smallest bound width.
    obstacles : SphereObstacle or sequence of SphereObstacle
        One obstacle, several, or none (``()`` or None).
    safety_distance : float
        ``d_safe``, m (>= 0): the tool keeps ``dist >= d_safe`` from every
        sphere obstacle, checked at ``clearance_samples`` points of ``s``;
        with a ``scene``, every link keeps it from every obstacle of the
        scene (and the self-collision pairs), proved between samples.
    penalty_factor : float
        Infeasible paths cost ``penalty_factor × initial_cost × (1 + grade)``,
        finite, above any feasible cost and graded (see :class:`PtPProblem`).
    start : array, shape (size,), optional
        ``theta`` BOBYQA starts from (default ``variables.initial``, the
        initial path); the initial path stays the reference of the penalties
        and of ``initial_duration``.
    final_grid : int >= 2 or None
        The best path is re-solved on this many intervals (default 1000) and
        that motion is returned; ``search_duration`` keeps the figure on
        ``options.grid``.  None: no re-solve.
    progress : bool
        Show a tqdm bar of the DP solves (on stderr), with the best cost so far.
    tool_limits : cpptp.cp.ToolLimits, optional
        Passed to every :func:`cpptp.cp.solve` of the search and to the final
        re-solve: the search sees the tool limits (a path whose tool must move
        slowly costs more) and the motion returned holds them.
    scene : cpptp.scene.Scene, optional
        A work cell (a URDF robot only): every evaluated path's links are
        checked against it, coarsely but proved (a lower bound,
        :meth:`PtPProblem.scene_clearance`), as the constraint ``clearance >=
        safety_distance``; the path handed out is checked again at 1 mm
        (``PtPResult.clearance``).  With ``obstacles`` too, both hold: one
        constraint, the smaller margin.  The straight initial path may
        collide; a start or goal that is itself too close is
        ``CONSTRAINT_VIOLATED`` at once (no search).

    Returns
    -------
    PtPResult
        ``status`` (a :class:`cpptp.Status`): ``OK`` where NLopt stopped on its
        tolerances, ``MAX_EVALUATIONS`` at its budget (both ok), ``INFEASIBLE_INITIAL``
        if the initial path has no feasible profile (no search), ``CONSTRAINT_VIOLATED``
        or ``FAILED``; ``solver_status``: NLopt's return code by name.  A
        ``CONSTRAINT_VIOLATED`` result in a scene names the closest pair and
        its depth in ``message``.
    """
    t0 = time.perf_counter()
    options = search_options(options)
    check_robot("robot", robot)
    check.instance("variables", variables, PathVariables,
                   "a cpptp.ptp PathVariables (JointSpaceVariables or TaskSpaceVariables)")
    settings = checked_settings(algorithm, max_evaluations, relative_tolerance, initial_step, final_grid, progress)
    final_grid_guard(settings.final_grid, robot.n_dof, options.resolved_levels)
    theta0 = variables.initial if start is None else variables.check(start, "start")
    problem = PtPProblem(robot, variables, options, obstacle_tuple(obstacles), safety_distance,
                         clearance_samples, penalty_factor, tool_limits, scene)
    setup = time.perf_counter() - t0
    blocked = problem.end_collision()
    if blocked is not None:
        return blocked_end(robot, problem, blocked, t0, setup)
    if not problem.initial.feasible:
        return infeasible_initial(robot, problem, t0, setup)
    step = initial_step_of(variables, settings.initial_step)
    search = Search(problem)
    outcome = run_nlopt(problem, settings, theta0, step, search)
    verdict = verdict_of(outcome, search)
    return finish(robot, problem, status=verdict.status, solver_status=verdict.solver_status,
                  message=verdict.message, theta=verdict.theta, chosen=verdict.chosen,
                  final_grid=settings.final_grid, evaluations=len(problem.history) + 1, history=problem.history,
                  started=t0, setup=setup)
