"""Result of a point-to-point search, and the re-solve of its best path on a fine grid."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..cp import CPResult, DPOptions, solve
from ..keywords import checked_keywords
from ..result import Timing
from ..status import Status

if TYPE_CHECKING:
    from ..paths import Path
    from ..robots.base import Robot
    from ..scene import Clearance
    from ..trajectory import Trajectory
    from .problem import Evaluation, PtPProblem

#: The grid a PtP motion is re-solved on after the search (the search itself runs on a
#: coarser one): the DP duration converges like 1/N, so N = 1000 is within ~0.2 % of
#: the limit on the seed arm while N = 300 is ~0.5 % above it (docs/ptp.md).
FINAL_GRID = 1000
#: The DP grid of the search where ``DPOptions.grid`` is None: coarse enough for a
#: few hundred DP solves, fine enough to rank paths (docs/ptp.md).
SEARCH_GRID = 300


@checked_keywords
@dataclass(frozen=True, eq=False)
class PtPResult:
    """Result of :func:`cpptp.ptp.solve`.

    The search compares paths on the DP grid ``grid`` (default 300 intervals);
    the motion handed out is the best path re-solved on ``final_grid`` (default
    1000), and both figures are reported.

    Attributes
    ----------
    status : cpptp.Status
        ``OK``: NLopt stopped on its tolerances; ``MAX_EVALUATIONS``: at its evaluation
        budget, with the best path so far (ok too: every evaluated path is a feasible
        motion); ``INFEASIBLE_INITIAL``: the initial path has no feasible profile (no
        search); ``CONSTRAINT_VIOLATED``: no evaluated path kept the safety distance;
        ``FAILED``: NLopt failed or raised.
    solver_status : str
        The name of NLopt's return code (``"XTOL_REACHED"``, ``"MAXEVAL_REACHED"``,
        ``"ROUNDOFF_LIMITED"``, ...; :data:`cpptp.ptp.nlopt_search.NLOPT_RESULTS`);
        ``""`` where NLopt did not run.
    message : str
        NLopt's return code and what it means here.
    theta : ndarray, shape (size,)
        Best decision vector found (feasible, within bounds).
    points : ndarray
        Interpolation points of the best path.
    path : Path
    cp : CPResult
        DP result of the best path on ``final_grid`` (its ``trajectory`` is the
        motion); the search-grid result if ``final_grid`` is None or the
        re-solve failed (``message`` then says so).
    search_cp : CPResult
        DP result of the best path on the search grid.
    initial_cp : CPResult
        DP result of the initial path on the search grid.
    duration : float
        ``t_e`` of ``cp`` (the motion handed out), s.
    search_duration, initial_duration : float
        ``t_e`` of the best and of the initial path on the search grid, s.
    cost, search_cost, initial_cost : float
        DP objective (eq. 6) of the same three, s.
    min_clearance : float
        Smallest clearance ``dist − d_safe`` along the path handed out, m: the
        tool point's from the sphere obstacles, and in a scene every link's
        (``clearance.distance − d_safe``); ``inf`` without either.
    evaluations : int
        Objective evaluations on the search grid (DP solves, the initial path included).
    timing : cpptp.Timing
        ``setup``: the initial path's DP; ``solve``: the search and the
        re-solve; ``total``: the whole call, s (``build`` is 0).
    final_solve_time : float
        Wall time of the re-solve on ``final_grid`` (part of ``timing.solve``), s;
        0 where there is none.  Not the motion's end time, which is ``duration``.
    final_grid : int or None
    history : ndarray, shape (evaluations − 1,)
        Objective value of each evaluation after the initial path (penalties included).
    options : cpptp.cp.DPOptions
        The DP options of the search.
    clearance : cpptp.scene.Clearance or None
        In a scene: the exact check of ``path`` (:meth:`cpptp.scene.Scene.check_path`
        at its default 1 mm tolerance against ``safety_distance``, proved
        between samples), with the closest pair and ``s``; None without a scene.
    """

    status: Status
    solver_status: str
    message: str
    theta: NDArray[np.float64]
    points: NDArray[np.float64]
    path: Path = field(repr=False)
    cp: CPResult = field(repr=False)
    search_cp: CPResult = field(repr=False)
    initial_cp: CPResult = field(repr=False)
    duration: float
    search_duration: float
    initial_duration: float
    cost: float
    search_cost: float
    initial_cost: float
    min_clearance: float
    evaluations: int
    timing: Timing
    final_solve_time: float
    final_grid: int | None
    history: NDArray[np.float64] = field(repr=False)
    options: DPOptions | None = None
    clearance: Clearance | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        """Whether the outcome is a success."""
        return self.status.ok

    @property
    def trajectory(self) -> Trajectory | None:
        """The motion handed out: ``cp.trajectory``."""
        return self.cp.trajectory


def finish(robot: Robot, problem: PtPProblem, *, status: Status, solver_status: str, message: str,
           theta: ArrayLike, chosen: Evaluation, final_grid: int | None, evaluations: int,
           history: Sequence[float] | NDArray[np.float64], started: float, setup: float = 0.0) -> PtPResult:
    """The :class:`PtPResult` of the path ``chosen`` (an ``Evaluation`` of ``problem``).

    Re-solves it on ``final_grid`` (None: not) with the search's DP options.
    ``started`` is the ``time.perf_counter()`` the search began at, ``setup``
    the seconds spent on the initial path.
    """
    first = problem.initial
    search_cp = chosen.cp
    final_cp, final_solve_time = search_cp, 0.0
    if final_grid is not None and search_cp is not None and search_cp.ok and chosen.path is not None:
        t0 = time.perf_counter()
        fine = solve(robot, chosen.path, problem.options.replace(grid=final_grid), tool_limits=problem.tool_limits)
        final_solve_time = time.perf_counter() - t0
        if fine.ok:
            final_cp = fine
        else:
            message = f"{message}; re-solve on the final grid of {final_grid} failed ({fine.message}): " \
                      f"the search-grid motion is returned"
    min_clearance, links = float(chosen.clearance), None
    if problem.scene is not None and chosen.path is not None:
        # the exact check of the path handed out (the search's was coarse, a lower bound too)
        links = problem.scene.check_path(robot, chosen.path, safety_distance=problem.safety_distance)
        min_clearance = min(problem.clearance(chosen.path), links.distance - problem.safety_distance)
        if status.ok and not links.ok:
            status, message = Status.CONSTRAINT_VIOLATED, f"{message}; the final check: {links.message}"

    def number(cp: CPResult | None, attr: str) -> float:
        """``cp.attr`` as a float, nan where ``cp`` is missing or not ok."""
        return float(getattr(cp, attr)) if cp is not None and cp.ok else float("nan")

    # ``chosen`` and the initial path are built paths with a DP result (the initial path, the
    # search's best, or the path of a run's theta): their ``path`` and ``cp`` are never None
    return PtPResult(
        status=status, solver_status=solver_status, message=message, theta=np.asarray(theta, dtype=float),
        points=problem.variables.points(theta), path=cast("Path", chosen.path), cp=cast("CPResult", final_cp),
        search_cp=cast("CPResult", search_cp), initial_cp=cast("CPResult", first.cp),
        duration=number(final_cp, "duration"),
        search_duration=number(search_cp, "duration"), initial_duration=number(first.cp, "duration"),
        cost=number(final_cp, "cost"), search_cost=number(search_cp, "cost"),
        initial_cost=number(first.cp, "cost"), min_clearance=min_clearance,
        evaluations=int(evaluations), timing=_timing(started, setup),
        final_solve_time=final_solve_time,
        final_grid=final_grid, history=np.asarray(history, dtype=float),
        options=problem.options, clearance=links)


def infeasible_initial(robot: Robot, problem: PtPProblem, started: float, setup: float) -> PtPResult:
    """The ``INFEASIBLE_INITIAL`` result of ``problem``, whose initial path has no feasible profile."""
    return finish(robot, problem, status=Status.INFEASIBLE_INITIAL, solver_status="",
                  message=f"initial path: {problem.initial.reason}", theta=problem.variables.initial,
                  chosen=problem.initial, final_grid=None, evaluations=1, history=[], started=started, setup=setup)


def blocked_end(robot: Robot, problem: PtPProblem, message: str, started: float, setup: float) -> PtPResult:
    """The ``CONSTRAINT_VIOLATED`` result where the start or the goal collides in the scene (no search)."""
    return finish(robot, problem, status=Status.CONSTRAINT_VIOLATED, solver_status="", message=message,
                  theta=problem.variables.initial, chosen=problem.initial, final_grid=None, evaluations=1,
                  history=[], started=started, setup=setup)


def _timing(started: float, setup: float) -> Timing:
    """The search's :class:`Timing` from its start ``started`` (``perf_counter``) to now, ``setup`` s of it set-up."""
    total = time.perf_counter() - started
    return Timing(build=0.0, setup=setup, solve=max(total - setup, 0.0), total=total)
