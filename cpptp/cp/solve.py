"""Time-optimal and time–energy continuous-path profiles (seed 002, section 2).

``solve(robot, path)`` projects the dynamics onto the path, runs the Numba
dynamic programme of :mod:`cpptp.cp.kernels` (one run:
:func:`cpptp.cp.dp_run.run_dp`; more, with margins, where the limits must
hold between grid points) and returns a :class:`CPResult` whose
:class:`~cpptp.Trajectory` is sampled with the exact piecewise-constant
``s̈`` kinematics of docs/theory.md section 5.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from .. import validation as check
from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..memory import GRID_BYTES_PER_JOINT, memory_guard
from ..paths.base import Path
from ..rate_audit import rate_refusal
from ..robots.base import Robot
from ..result import Timing
from ..status import Status
from ..trajectory import Trajectory
from .dp_run import run_dp
from .checked_options import DEFAULT_GRID, Settings, check_dynamics, checked_settings
from .fir import filtered, surely_fails
from .jerk import DEFAULT_STEPS, jerk_limited
from .intervals import (DENSE_SUBINTERVALS, MAX_MARGIN_REFINEMENTS, MAX_ROUNDS, IntervalCheck, LimitEnforcement,
                        midpoints, near_short_pieces, resolved_grid)
from .options import DPOptions
from .positions import position_violation
from .result import CPResult, CPStatistics, _Profile
from .profile import assemble, interval_accelerations
from .projection import PathDynamics, make_grid, project_at, project_at_pair
from .tool_limits import ToolLimits, check_tool_limits, with_tool_limits

if TYPE_CHECKING:
    from collections.abc import Callable

    from ..scene import Scene

def _collision(robot: Robot, path: Path, scene: Scene | None, safety_distance: float) -> tuple[str, float] | None:
    """Where ``path`` comes closer than ``safety_distance`` to an obstacle of ``scene``: (message, s), else None."""
    if scene is None:
        return None
    from ..scene import Scene

    if not isinstance(scene, Scene):
        raise CpptpValueError(f"scene = {check.describe(scene)} must be a cpptp.scene.Scene")
    clearance = scene.check_path(robot, path, safety_distance=safety_distance)
    return None if clearance.ok else (clearance.message, float(clearance.s))

@checked_keywords
def solve(robot: Robot, path: Path, options: DPOptions | None = None, *, start_speed: float = 0.0,
          end_speed: float = 0.0, dynamics: PathDynamics | None = None,
          tool_limits: ToolLimits | None = None, scene: Scene | None = None,
          safety_distance: float = 0.0) -> CPResult:
    """Time-optimal (``energy_weight = 0``) or time–energy profile along ``path``.

    Parameters
    ----------
    robot : cpptp.robots.Robot
        Supplies dynamics, friction and limits (and the torques of the trajectory).
    path : cpptp.paths.Path
        Geometric path ``q(s)``, ``s ∈ [0, 1]``.
    options : DPOptions, optional
        Grid, value-function levels, energy weight, limit enforcement and
        search tolerance (default ``DPOptions()``: 1000 intervals,
        time-optimal, limits held throughout).
    start_speed, end_speed : float
        Path speed ``ṡ`` at ``s = 0`` and ``s = 1``, 1/s (0: rest).
    dynamics : PathDynamics, optional
        Re-use a projection already computed for this robot, path and grid
        (its limits, friction and grid are checked against the arguments).
    tool_limits : ToolLimits, optional
        Limits on the tool frame's speed, acceleration and angular speed,
        held like the joint limits (between grid points too, with
        ``LimitEnforcement.THROUGHOUT``); see :mod:`cpptp.cp.tool_limits`.
    scene : cpptp.scene.Scene, optional
        Obstacles: a path on which a link comes closer than
        ``safety_distance`` (m) to one (or to another link) is refused with
        status ``CONSTRAINT_VIOLATED`` naming the pair, ``s`` and the depth,
        before any DP work (:meth:`cpptp.scene.Scene.check_path`: the
        clearance proved between its samples).

    Returns
    -------
    CPResult
        Infeasible problems give a status and message, never an exception.
    """
    t_start = time.perf_counter()
    if options is None:
        options = DPOptions()
    elif not isinstance(options, DPOptions):
        raise CpptpValueError(f"options = {check.describe(options)} must be a cpptp.cp.DPOptions")
    grid, enforcement = options.grid, options.enforcement
    settings = checked_settings(robot, path, grid, options.resolved_levels, options.energy_weight,
                                start_speed, end_speed, options.relative_tolerance, enforcement)
    tool_limits = check_tool_limits("tool_limits", tool_limits)
    t_setup = time.perf_counter()
    collision = _collision(robot, path, scene, safety_distance)
    joint_middle = None     # the projection at the grid's midpoints, for the check between grid points
    if dynamics is None:
        # project_at, not project: checked_settings has checked the robot, the path and the grid's size
        grid_s = make_grid(DEFAULT_GRID if grid is None else grid)
        if enforcement is LimitEnforcement.THROUGHOUT:
            joint_pd, joint_middle = project_at_pair(robot, path, grid_s, midpoints(grid_s))
        else:
            joint_pd = project_at(robot, path, grid_s)
    else:
        joint_pd = check_dynamics(dynamics, robot, grid, path)
    pd = with_tool_limits(joint_pd, robot, tool_limits)
    s = pd.s
    # a path the robot cannot follow (its joint range) or that collides is a status, before any DP work
    refusal, refused = position_violation(pd, path, robot), Status.INFEASIBLE_POSITION
    if refusal is None and collision is not None:
        refusal, refused = collision, Status.CONSTRAINT_VIOLATED
    interval_check = None
    if enforcement is LimitEnforcement.THROUGHOUT and refusal is None:
        middle = None if joint_middle is None else with_tool_limits(joint_middle, robot, tool_limits)
        pd, interval_check = _interval_check(_Projector(robot, path, tool_limits), path, pd, middle=middle)
        s = pd.s
    t_proj = time.perf_counter()
    if refusal is not None:
        nan = np.full(s.size, np.nan)
        rounds = _Rounds(_Profile(refused, refusal[0], refusal[1], nan, nan,
                                  np.full(s.size, -1.0), np.full(s.size, -1.0), 0), 0, 0)
    elif interval_check is None:
        rounds = _grid_points_only(pd, settings)
    else:
        rounds = _with_interval_check(_Projector(robot, path, tool_limits), path, pd, interval_check, settings)
        if rounds.dynamics is not None:     # a grid refined where the margins made it infeasible
            pd, s = rounds.dynamics, rounds.dynamics.s
    result = assemble(robot, path, pd, rounds.profile, settings.energy_weight)
    if result["trajectory"] is not None:
        result.update(_rate_limited(robot, path, pd, result, options, settings, start_speed, end_speed,
                                    _Resolver(robot, path, joint_pd, interval_check is not None, settings, tool_limits)))
    t_end = time.perf_counter()
    timing = Timing(build=0.0, setup=t_proj - t_setup, solve=t_end - t_proj, total=t_end - t_start)
    stats = CPStatistics(levels=settings.levels, evaluations=int(rounds.evaluations), grid_points=int(s.size),
                         rounds=rounds.rounds, interior_ratio=rounds.interior_ratio)
    return CPResult(solver_status="", stats=stats, timing=timing, options=options.replace(levels=settings.levels),
                    **result)


@dataclass(frozen=True)
class _Rounds:
    """The profile :func:`solve` returns and what it took: DP rounds and value-function evaluations."""

    profile: _Profile
    evaluations: int
    rounds: int
    interior_ratio: float = float("nan")
    #: the projection of the profile where its grid is not the one it was given (None: it is)
    dynamics: PathDynamics | None = None


def _grid_points_only(pd: PathDynamics, settings: Settings) -> _Rounds:
    """One DP on the limits as they are, met at the grid points (``LimitEnforcement.GRID_POINTS``)."""
    _, _, _, _, lo, hi = pd.constraint_rows()
    n_grid = pd.s.size
    profile = run_dp(pd, np.ascontiguousarray(np.broadcast_to(lo, (n_grid, lo.size))),
                     np.ascontiguousarray(np.broadcast_to(hi, (n_grid, hi.size))),
                     pd.speed_bound(), *settings.dp_args)
    return _Rounds(profile, profile.evaluations, 1)


class _Projector:
    """The path dynamics at any ``s`` with the tool's rows, the joints' limits optionally tightened first."""

    def __init__(self, robot: Robot, path: Path, tool_limits: ToolLimits | None,
                 tighten: Callable[[PathDynamics], PathDynamics] | None = None) -> None:
        self.robot, self.path, self.tool_limits, self.tighten = robot, path, tool_limits, tighten

    def __call__(self, s: NDArray[np.float64]) -> PathDynamics:
        joints = project_at(self.robot, self.path, s)
        return with_tool_limits(joints if self.tighten is None else self.tighten(joints), self.robot,
                                self.tool_limits)


def _interval_check(project_s: _Projector, path: Path, pd: PathDynamics,
                    dense_spans: NDArray[np.float64] | None = None,
                    middle: PathDynamics | None = None) -> tuple[PathDynamics, IntervalCheck]:
    """The check between grid points, on ``pd``'s grid or, where the path varies faster than that
    grid resolves (:func:`~cpptp.cp.intervals.resolved_grid`), on a grid refined there.

    The intervals that overlap a short piece of the path
    (:func:`~cpptp.cp.intervals.near_short_pieces`), those with a new end
    point and those inside ``dense_spans`` (m, 2: spans of ``s`` that an
    earlier grid checked densely) get the dense check.  ``middle``:
    ``project_s`` at ``pd``'s midpoints, where the caller has it.
    """
    if middle is None:
        middle = project_s(midpoints(pd.s))
    near = near_short_pieces(path, pd.s)
    refined = resolved_grid(path, pd, middle, near)
    if refined is None:
        refined = pd.s
    if refined is pd.s:
        dense_mask = np.zeros(refined.size - 1, dtype=bool)
    else:       # the short pieces on the new grid
        given = np.isin(refined, pd.s)
        dense_mask = ~(given[:-1] & given[1:])
        near = near_short_pieces(path, refined)
    dense_mask[near] = True
    if dense_spans is not None:
        centre = midpoints(refined)
        dense_mask |= np.any((centre[:, None] > dense_spans[None, :, 0]) & (centre[:, None] < dense_spans[None, :, 1]),
                             axis=1)
    dense = np.flatnonzero(dense_mask)
    # the refined grid and the dense check's points are allocated here, after the grid's own guard
    memory_guard("grid", f"<{pd.s.size} points>", refined.size + (2 * DENSE_SUBINTERVALS + 1) * dense.size,
                 GRID_BYTES_PER_JOINT * pd.n_dof, "points (the grid, refined where the path's pieces are short, "
                 "and the points of the check between grid points there)")
    if refined is not pd.s:       # new points: the grid and its midpoints projected again
        pd, middle = project_s(refined), project_s(midpoints(refined))
    if dense.size == 0:
        return pd, IntervalCheck(pd, middle)
    theta = np.linspace(0.0, 1.0, 2 * DENSE_SUBINTERVALS + 1)
    sub_s = (refined[dense, None] + theta[None, :] * np.diff(refined)[dense, None]).ravel()
    return pd, IntervalCheck(pd, middle, (dense, project_s(sub_s)))


def _with_interval_check(project_s: _Projector, path: Path, pd: PathDynamics, check: IntervalCheck,
                         settings: Settings) -> _Rounds:
    """DP rounds with margins until the limits also hold between grid points, on grids refined where needed.

    Where the margins make the problem infeasible (a failure from round 2 on:
    round 1 has none), the intervals with a margin are halved
    (:meth:`~cpptp.cp.intervals.IntervalCheck.halved_where_tightened`), since
    a margin shrinks as ``Δs²``, and the rounds start again on the finer grid,
    at most :data:`~cpptp.cp.intervals.MAX_MARGIN_REFINEMENTS` times.
    """
    evaluations = 0
    for attempt in range(MAX_MARGIN_REFINEMENTS + 1):
        rounds = _margin_rounds(pd, check, settings)
        evaluations += rounds.evaluations
        profile = rounds.profile
        if profile.status.ok or rounds.rounds == 1 or attempt == MAX_MARGIN_REFINEMENTS:
            break
        grid = check.halved_where_tightened(profile.fail_s if profile.status is Status.INFEASIBLE_END else None)
        if grid is None:
            break
        pd, check = _interval_check(project_s, path, project_s(grid), check.dense_spans())
    return _Rounds(rounds.profile, evaluations, rounds.rounds, rounds.interior_ratio, pd)


def _margin_rounds(pd: PathDynamics, check: IntervalCheck, settings: Settings) -> _Rounds:
    """DP rounds with margins on the limits until they also hold between grid points (at most MAX_ROUNDS)."""
    s = pd.s
    profile: _Profile | None = None
    evaluations, interior_ratio = 0, float("nan")
    stacked = pd.dp_rows()       # the rows stay; the rounds tighten their bounds
    for rounds in range(1, MAX_ROUNDS + 1):
        bounds, xcap = check.bounds()
        profile = run_dp(pd, bounds[0], bounds[1], xcap, *settings.dp_args, earlier=profile, stacked=stacked,
                         stacked_bounds=bounds)
        evaluations += profile.evaluations
        if not profile.status.ok:
            if rounds > 1:
                profile = _Profile(profile.status, profile.message + _TIGHTENED_NOTE, profile.fail_s,
                                   profile.x, profile.mvc, profile.k_lo, profile.k_hi, 0)
            return _Rounds(profile, evaluations, rounds, interior_ratio)
        outcome = check.check(profile.x, interval_accelerations(s, profile.x))
        interior_ratio = outcome.worst_ratio
        if outcome.failed == 0:
            return _Rounds(profile, evaluations, rounds, interior_ratio)
    assert profile is not None      # MAX_ROUNDS >= 1 rounds ran
    profile = _Profile(Status.NUMERICAL_FAILURE,
                       f"the limits still fail between grid points after {MAX_ROUNDS} rounds of "
                       f"margins (estimated worst ratio {interior_ratio:.6g}); refine the grid",
                       None, np.full(s.size, np.nan), profile.mvc, profile.k_lo, profile.k_hi, 0)
    return _Rounds(profile, evaluations, MAX_ROUNDS, interior_ratio)


_TIGHTENED_NOTE = (" (with margins on the limits so that they hold between grid points as well: a "
                   "finer grid needs smaller margins, and LimitEnforcement.GRID_POINTS meets the "
                   "limits at the grid points only)")


def _rate_limited(robot: Robot, path: Path, pd: PathDynamics, result: dict[str, Any], options: DPOptions,
                  settings: Settings, start_speed: float, end_speed: float, resolve: _Resolver) -> dict[str, Any]:
    """The fields of ``result`` (the DP's) that a robot's jerk and torque-rate limits change (docs/cp.md).

    None set, or the DP's motion keeps them at ``options.period``: none.  Else
    the moving average of :mod:`cpptp.cp.fir` (rest to rest, ``jerk_steps``
    None), or the NLP of :mod:`cpptp.cp.jerk` (``jerk_steps``, or boundary
    speeds); a time–energy profile with boundary speeds keeps the DP's motion,
    ``LIMITS_EXCEEDED``.
    """
    lim = robot.limits
    if lim.max_joint_jerk is None and lim.max_torque_rate is None:
        return {}
    dp = result["trajectory"]
    if not surely_fails(dp, robot, options.period):
        rates = rate_refusal(dp, robot, options.period, "cp.solve's DP")
        if rates is None:
            return {}
    rest = start_speed == 0.0 and end_speed == 0.0
    if options.jerk_steps is None and rest:
        return filtered(robot, path, pd, dp, options.period, resolve, settings.energy_weight, resolve.tool_limits)
    if settings.energy_weight == 0.0:
        steps = DEFAULT_STEPS if options.jerk_steps is None else options.jerk_steps
        return jerk_limited(robot, path, pd, dp, result["duration"], options.period, steps)
    rates = rate_refusal(dp, robot, options.period, "cp.solve's DP")
    return dict(status=Status.LIMITS_EXCEEDED, message=f"{rates}; a time–energy profile is smoothed from rest "
                f"to rest only (start_speed = end_speed = 0)")


class _Resolver:
    """The DP of :func:`solve` again with its limits tightened, for :mod:`cpptp.cp.fir` (its ``Resolve``).

    ``pd`` is the joints' dynamics on the grid asked for (no tool rows);
    ``between`` whether the limits are held between grid points, which then
    refines the grid where the path needs it, as the first solve did.
    """

    def __init__(self, robot: Robot, path: Path, pd: PathDynamics, between: bool,
                 settings: Settings, tool_limits: ToolLimits | None) -> None:
        self.robot, self.path, self.pd, self.between = robot, path, pd, between
        self.settings, self.tool_limits = settings, tool_limits

    @staticmethod
    def _joints(pd: PathDynamics, scale: dict[str, NDArray[np.float64]]) -> PathDynamics:
        acceleration = pd.max_joint_acceleration
        return dataclasses.replace(pd, max_torque=pd.max_torque * scale["torque"],
                                   max_joint_speed=pd.max_joint_speed * scale["speed"],
                                   max_joint_acceleration=None if acceleration is None
                                   else acceleration * scale["acceleration"])

    def _tool(self, scale: dict[str, NDArray[np.float64]]) -> ToolLimits | None:
        tool = self.tool_limits
        if tool is None:
            return None
        return dataclasses.replace(tool, **{
            key: None if getattr(tool, key) is None else getattr(tool, key) * float(scale[name][0])
            for key, name in (("max_speed", "tool speed"), ("max_acceleration", "tool acceleration"),
                              ("max_angular_speed", "tool angular speed"))})

    def __call__(self, scale: dict[str, NDArray[np.float64]]) -> Trajectory | tuple[Status, str]:
        tool = self._tool(scale)
        pd = with_tool_limits(self._joints(self.pd, scale), self.robot, tool)
        if not self.between:
            rounds = _grid_points_only(pd, self.settings)
        else:
            project_s = _Projector(self.robot, self.path, tool, lambda joints: self._joints(joints, scale))
            pd, check = _interval_check(project_s, self.path, pd)
            rounds = _with_interval_check(project_s, self.path, pd, check, self.settings)
            if rounds.dynamics is not None:
                pd = rounds.dynamics
        again = assemble(self.robot, self.path, pd, rounds.profile, self.settings.energy_weight)
        if again["trajectory"] is None:
            return again["status"], again["message"]
        return cast(Trajectory, again["trajectory"])
