"""A path through stops, timed section by section, rest to rest: one motion (issue 20).

A :class:`~cpptp.paths.WaypointPath` stops where ``max_deviation = 0`` and at
its pinned waypoints; there its ``q'`` jumps, so the DP cannot time it whole.
:func:`solve_sections` times each of its ``sections`` (smooth between two
stops) with :func:`cpptp.cp.solve`, rest to rest, and joins the motions into
one :class:`~cpptp.Trajectory`: at each joint the robot is at rest at the
stop, so positions and speeds are continuous and only the acceleration (and
the torque) jumps, which the joined sampler reports as a breakpoint for the
audit.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..paths.base import Path, check_path
from ..paths.waypoints import WaypointPath
from ..rate_audit import rate_refusal
from ..result import Timing
from ..robots.base import Robot
from ..samplers import Sampler, Samples
from ..status import Status
from ..trajectory import Trajectory
from .checked_options import DEFAULT_GRID
from .options import DPOptions
from .result import CPResult
from .solve import solve
from .tool_limits import ToolLimits

if TYPE_CHECKING:
    from ..scene import Scene

#: Largest gap between one section's end and the next one's start, rad.
JOIN_TOLERANCE = 1e-9


@checked_keywords
@dataclass(frozen=True, eq=False)
class SectionsResult:
    """Result of :func:`solve_sections`: the sections' DP results and the joined motion.

    Attributes
    ----------
    status : cpptp.Status
        ``OK`` where every section is and the joined motion keeps the robot's
        jerk and torque-rate limits; ``LIMITS_EXCEEDED`` where it does not (at
        a join the acceleration jumps from one section's end to the next one's
        start: ``trajectory`` and ``duration`` are kept, ``message`` says
        where); else the first failing section's status.
    message : str
        What happened; a failure names the section (its index and its ``s``).
    solver_status : str
        ``""`` (cpptp's own DP).
    duration : float
        ``t_e``, the sum of the sections' durations, s (``nan`` where a section failed).
    cost : float
        The sum of the sections' costs, s (``nan`` unless ok).
    trajectory : Trajectory or None
        The sections' motions one after the other (None unless ok).
    timing : cpptp.Timing
        The sections' timings added up.
    sections : tuple of CPResult
        Each section's result, in order (up to the first that failed).
    """

    status: Status
    message: str
    solver_status: str
    duration: float
    cost: float
    trajectory: Trajectory | None
    timing: Timing
    sections: tuple[CPResult, ...]

    @property
    def ok(self) -> bool:
        return self.status.ok


@checked_keywords
class SectionsSampler:
    """The exact samplers of consecutive motions, each shifted to start where the one before ends.

    Parameters
    ----------
    samplers : sequence of Sampler
        One per section, in order.
    starts : array, shape (J,)
        Start time of each section, s (``starts[0] = 0``).
    """

    def __init__(self, samplers: Sequence[Sampler], starts: NDArray[np.float64]) -> None:
        self.samplers = tuple(samplers)
        self.starts = np.asarray(starts, dtype=float)
        self.duration = float(self.starts[-1] + self.samplers[-1].duration)
        #: Where an input jumps, s: every section's breakpoints and the joins.
        self.breakpoints = np.unique(np.concatenate(
            [start + np.asarray(getattr(smp, "breakpoints", [0.0, smp.duration]), dtype=float)
             for smp, start in zip(self.samplers, self.starts)]))
        self.robot = getattr(self.samplers[0], "robot", None)

    def sample(self, times: ArrayLike) -> Samples:
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        # a time on a join belongs to the section that starts there, the end to the last
        k = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.samplers) - 1)
        parts: list[NDArray[np.float64]] | None = None
        for j in np.unique(k):
            mine = k == j
            got = self.samplers[j].sample(t[mine] - self.starts[j])
            if parts is None:
                parts = [np.empty((t.size, got[0].shape[1])) for _ in range(4)]
            for part, values in zip(parts, got):
                part[mine] = values
        assert parts is not None        # t has at least one time
        q, qd, qdd, tau = parts
        return q, qd, qdd, tau


def _sections(path: object) -> tuple[Path, ...]:
    """The paths to time one after the other: a WaypointPath's sections, one path, or a sequence of them."""
    if isinstance(path, WaypointPath):
        return path.sections
    if isinstance(path, Path):
        return (path,)
    if not isinstance(path, (list, tuple)) or not path:
        raise CpptpValueError(f"path must be a cpptp Path or a non-empty list of them, got a {type(path).__name__}")
    paths = tuple(check_path(f"path[{k}]", p) for k, p in enumerate(path))
    for k, (a, b) in enumerate(zip(paths[:-1], paths[1:])):
        gap = float(np.linalg.norm(a.q(1.0) - b.q(0.0))) if a.n_dof == b.n_dof else np.inf
        if not gap <= JOIN_TOLERANCE:
            raise CpptpValueError(f"path[{k + 1}] starts {gap:.3g} rad from where path[{k}] ends "
                                  f"(at most {JOIN_TOLERANCE:g} rad): consecutive sections must meet")
    return paths


def _joined(results: Sequence[CPResult]) -> Trajectory:
    trajectories = [r.trajectory for r in results]
    assert all(tr is not None for tr in trajectories)       # every result is ok
    parts = [tr for tr in trajectories if tr is not None]
    starts = np.concatenate([[0.0], np.cumsum([tr.duration for tr in parts[:-1]])])
    # each later section's first sample is the earlier one's last (both at rest at the stop): kept once
    keep = [slice(None)] + [slice(1, None)] * (len(parts) - 1)
    def joined(name: str) -> NDArray[np.float64]:
        return np.concatenate([getattr(tr, name)[cut] for tr, cut in zip(parts, keep)], axis=0)

    t = np.concatenate([tr.t[cut] + start for tr, cut, start in zip(parts, keep, starts)])
    sampler = SectionsSampler([tr.sampler for tr in parts if tr.sampler is not None], starts)
    first = parts[0]
    return Trajectory(t, joined("q"), joined("qd"), joined("qdd"), joined("tau"), source=first.source,
                      sampler=sampler, joint_names=first.joint_names, robot_name=first.robot_name)


def _section_options(section: Path, options: DPOptions) -> DPOptions:
    """``options`` with a WaypointPath's grid refined in its blends, where the grid is a count (or None)."""
    if not isinstance(section, WaypointPath) or (options.grid is not None and np.ndim(options.grid) != 0):
        return options
    intervals = DEFAULT_GRID if options.grid is None else check.integer("options.grid", options.grid, lower=2,
                                                                        integral_float=True)
    return options.replace(grid=section.grid(intervals))


@checked_keywords
def solve_sections(robot: Robot, path: Path | Sequence[Path], options: DPOptions | None = None, *,
                   tool_limits: ToolLimits | None = None, scene: Scene | None = None,
                   safety_distance: float = 0.0) -> SectionsResult:
    """Time a path through its stops: each section rest to rest with :func:`solve`, one after the other.

    Parameters
    ----------
    robot : cpptp.robots.Robot
    path : Path or sequence of Path
        A :class:`~cpptp.paths.WaypointPath` (its ``sections``: smooth
        between the stops, ``max_deviation = 0`` stopping at every
        waypoint), any other path (one section), or paths each starting
        where the one before ends (within :data:`JOIN_TOLERANCE`).
    options : DPOptions, optional
        For every section.  Where ``options.grid`` is a count ``N`` (or
        None: 1000), a WaypointPath section is solved on
        :meth:`~cpptp.paths.WaypointPath.grid` ``(N)``: ``N`` uniform
        intervals and 40 more across each blend, which a uniform grid would
        step over in a small tube; an explicit grid is used as given.
    tool_limits, scene, safety_distance
        As for :func:`solve`, for every section.

    Returns
    -------
    SectionsResult
        Infeasible sections give a status and message, never an exception.

    Raises
    ------
    cpptp.errors.CpptpValueError
        Bad arguments (as :func:`solve`), or sections that do not meet.
    """
    t_start = time.perf_counter()
    paths = _sections(path)
    if options is None:
        options = DPOptions()
    elif not isinstance(options, DPOptions):
        raise CpptpValueError(f"options = {check.describe(options)} must be a cpptp.cp.DPOptions")
    results: list[CPResult] = []
    for k, section in enumerate(paths):
        res = solve(robot, section, _section_options(section, options), tool_limits=tool_limits, scene=scene,
                    safety_distance=safety_distance)
        results.append(res)
        if not res.ok:
            setup = sum(r.timing.setup for r in results)
            timing = Timing(build=0.0, setup=setup, solve=time.perf_counter() - t_start - setup,
                            total=time.perf_counter() - t_start)
            return SectionsResult(status=res.status, solver_status="", duration=float("nan"), cost=float("nan"),
                                  message=f"section {k} of {len(paths)}: {res.message}", trajectory=None,
                                  timing=timing, sections=tuple(results))
    trajectory = _joined(results)
    status, message = Status.OK, f"{len(paths)} section{'s' if len(paths) != 1 else ''} timed rest to rest"
    # each section's rates were checked against rest at its ends; at a join the acceleration jumps
    # from one section's last value to the next one's first, which only the joined motion shows
    rates = rate_refusal(trajectory, robot, options.period, "cp.solve_sections' DP")
    if rates is not None:
        status, message = Status.LIMITS_EXCEEDED, (f"{message}, but {rates}: at a join "
                                              f"the acceleration steps from one section's end to the next one's start "
                                              f"(each section keeps the limits against rest)")
    setup = sum(r.timing.setup for r in results)
    total = time.perf_counter() - t_start
    timing = Timing(build=0.0, setup=setup, solve=total - setup, total=total)
    return SectionsResult(status=status, solver_status="", duration=float(sum(r.duration for r in results)),
                          cost=float(sum(r.cost for r in results)), trajectory=trajectory, timing=timing,
                          message=message, sections=tuple(results))
