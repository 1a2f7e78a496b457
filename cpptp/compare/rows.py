"""The rows of a comparison: what every method of a task shares (:class:`_Setup`) and how a
method's result becomes a :class:`~cpptp.compare.ComparisonRow`, its motion measured."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..result import Timing
from ..status import Status
from ..tasks import ComparisonMethod, Task
from .measure import measure
from .path_record import PathRecord, search_path_record
from .table import ComparisonRow

if TYPE_CHECKING:
    from ..cp import DPOptions, ToolLimits
    from ..ocp import OCPResult
    from ..paths import Path
    from ..ptp import JointSpaceVariables, PtPResult, TaskSpaceVariables
    from ..robots import Robot
    from ..scene import Scene
    from .table import MethodResult

#: DP solves of a single PtP search beyond its evaluations: the re-solve on the final grid.
_PTP_EXTRA_SOLVES = 1

@dataclass(frozen=True, eq=False)
class _Setup:
    """What every method of one comparison shares: the task, its robot, the initial path and the settings."""

    task: Task
    robot: Robot
    #: Building the task's robot model, s (0 where the caller gave the robot).
    robot_time: float
    #: The PtP search's variables (None for a waypoint task: nothing moves its waypoints).
    variables: JointSpaceVariables | TaskSpaceVariables | None
    #: The path of ``variables.initial`` (or the WaypointPath), built once (a task-space path is an IK continuation).
    initial_path: Path
    q_start: NDArray[np.float64]
    #: Where the straight path ends: the OCP rows' goal (for a task-space path, on the start's IK branch).
    q_end: NDArray[np.float64]
    dp: DPOptions
    #: Keyword arguments of ``ptp.solve`` and ``ptp.multistart`` (options, grids, budget, progress).
    ptp_options: dict[str, Any]
    #: Largest RK4 step of the open-loop replay, s (None: no replay).
    replay_dt: float | None
    #: The task's ``[limits.tool]``: held by the DP and PtP rows and checked by every row's audit.
    tool_limits: ToolLimits | None = None
    #: The task's work cell (None without ``[[obstacles]]``): every row avoids it and is audited against it.
    scene: Scene | None = None
    #: How far every link keeps from every obstacle, m.
    safety_distance: float = 0.0


@dataclass(frozen=True, eq=False)
class _TimedPtP:
    """A PtP result (a multi-start's best) with the ``timing.total`` of the call that made it, s."""

    result: PtPResult
    total_time: float


@dataclass(frozen=True)
class _Outcome:
    """What a method's result says, in the row's terms, before compare measures its motion."""

    status: Status
    ok: bool
    message: str
    duration: float
    cost: float
    timing: Timing
    search_duration: float = float("nan")
    solver_status: str | None = None
    solves: int = 0
    iterations: int = 0
    #: Measure the motion (None: where ``ok``).
    measured: bool | None = None
    path: PathRecord | None = None
    #: The row's clearance where no motion is measured, m (a refused path's); None: the motion's audit.
    clearance: float | None = None


def _row(setup: _Setup, method: ComparisonMethod, result: MethodResult, outcome: _Outcome,
         guess: float = 0.0, period: float | None = None) -> ComparisonRow:
    """The :class:`ComparisonRow` of ``result``, its motion measured where ``outcome`` says so.

    The row's ``timing`` is the method's own :class:`cpptp.Timing`, and its
    end-to-end time ``robot_time + timing.total + guess`` (``guess``: the
    total of the method whose motion started this one).  ``period``: the
    controller period at which the method's status checks the jerk and
    torque rate, s, which the row's audit takes too (None: the DP's, ``setup.dp.period``).
    """
    # measured: ok motions, and converged ones whose own check failed (LIMITS_EXCEEDED,
    # INACCURATE), so that the row shows by how much; not the iterate of a failed solve
    measured = outcome.ok if outcome.measured is None else outcome.measured
    m = measure(setup.robot, result.trajectory if measured else None, setup.replay_dt, setup.tool_limits,
                scene=setup.scene, safety_distance=setup.safety_distance,
                period=setup.dp.period if period is None else period)
    message = outcome.message
    if m.note:
        message = f"{message} ({m.note})" if message else m.note
    robot = setup.robot_time
    return ComparisonRow(task=setup.task.name, method=method, status=outcome.status, ok=bool(outcome.ok),
                         solver_status=outcome.solver_status, duration=float(outcome.duration),
                         search_duration=float(outcome.search_duration), cost=float(outcome.cost),
                         energy=m.energy, control_energy=m.control_energy, robot_time=float(robot),
                         timing=outcome.timing, guess_time=float(guess),
                         end_to_end_time=float(robot + outcome.timing.total + guess), solves=int(outcome.solves),
                         iterations=int(outcome.iterations), audit_worst=m.audit_worst,
                         replay_error=m.replay_error,
                         clearance=m.clearance if outcome.clearance is None else outcome.clearance,
                         message=message, path=outcome.path, result=result)


def _failed_row(setup: _Setup, method: ComparisonMethod, exc: Exception) -> ComparisonRow:
    """The row of a method that raised ``exc``: ``Status.FAILED``, the exception as message, nan figures, no timing."""
    nan = float("nan")
    return ComparisonRow(task=setup.task.name, method=method, status=Status.FAILED, ok=False, solver_status=None,
                         duration=nan, search_duration=nan, cost=nan, energy=nan, control_energy=nan,
                         robot_time=float(setup.robot_time), timing=None, guess_time=nan, end_to_end_time=nan,
                         solves=0, iterations=0, audit_worst=nan, replay_error=nan,
                         message=f"{type(exc).__name__}: {exc}")


def _ptp_solves(res: PtPResult) -> int:
    """DP solves of a PtP search: its evaluations and, where it ran, the re-solve on the final grid."""
    return res.evaluations + (_PTP_EXTRA_SOLVES if res.final_solve_time > 0 else 0)


def _ptp_outcome(setup: _Setup, res: PtPResult, solves: int) -> _Outcome:
    """The outcome of a PtP result ``res`` found with ``solves`` DP solves."""
    assert setup.variables is not None       # a PtP row runs on a task with PtP variables
    return _Outcome(status=res.status, ok=res.ok and res.cp.ok, message=res.message,
                    solver_status=res.solver_status, duration=res.duration, search_duration=res.search_duration,
                    cost=res.cost, timing=res.timing, solves=solves,
                    path=search_path_record(setup.task.space, setup.variables, res))


def _ocp_row(setup: _Setup, method: ComparisonMethod, res: OCPResult, guess_time: float,
             period: float) -> ComparisonRow:
    """The row of an OCP result ``res`` started from a guess whose own call took ``guess_time`` s,
    its motion audited at the ``period`` its status checks the jerk and torque rate at, s."""
    outcome = _Outcome(status=res.status, ok=res.ok and res.trajectory is not None,
                       message=res.message, duration=res.duration, cost=res.cost, timing=res.timing,
                       solver_status=res.solver_status, iterations=res.iterations,
                       measured=res.trajectory is not None and res.converged)
    return _row(setup, method, res, outcome, guess=guess_time, period=period)
