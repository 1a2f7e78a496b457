"""Point-to-point against optimal control, measured the same way (seed 002, Table II).

:func:`compare` runs a :class:`cpptp.tasks.Task` through the methods it names
(straight-path DP, PtP single and multi-start, OCP minimum time from its
default guess and from the PtP motion, and the time–energy variants) and
returns one :class:`ComparisonRow` per method.  Every figure of a row is
measured on the method's :class:`cpptp.Trajectory` by the same code: energy
(docs/theory.md eq. 8) and control energy at 1 ms, the limit audit at 1 ms, and the
open-loop replay of its torques through the robot (:func:`cpptp.simulate`).
A method that fails is a row with its status and message, never an exception.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from . import _validation as check
from ._comparison_table import COLUMNS, Comparison, ComparisonRow
from .errors import CpptpError, CpptpValueError
from .result import Timing
from .tasks import (ComparisonMethod, Task, build_robot, ocp_solver_options, ocp_transcription, path_variables,
                    start_q)

__all__ = ["AUDIT_DT", "REPLAY_DT", "COLUMNS", "ComparisonRow", "Comparison", "compare"]

#: Sampling period of the audit and the energy integrals, s.
AUDIT_DT = 1e-3
#: Largest RK4 step of the replay, s.  1 ms: on the seed arm the end error is 3.1e-13 rad
#: at 1 ms and 3.2e-13 rad at 0.1 ms (0.8 s against 6.7 s of replay); the task files' UR5
#: carries rotor inertia, so its fastest joint's time constant is ~0.2 s, not 0.3 ms.
REPLAY_DT = 1e-3
#: Smallest step a diverged replay is retried at, s (a stiffer robot is reported as diverged).
REPLAY_DT_FLOOR = 1e-5
#: Grid of the warm-up solve: coarse, since it only has to load the DP kernels.
_WARM_UP_GRID = 20
#: DP solves of a single PtP search beyond its evaluations: the re-solve on the final grid.
_PTP_EXTRA_SOLVES = 1
#: DP solves of a multi-start beyond its runs' evaluations: its own initial path, the best
#: path rebuilt, and the re-solve on the final grid.
_MULTISTART_EXTRA_SOLVES = 3


# -- measuring one motion ---------------------------------------------------------------

def _replay(robot, trajectory, replay_dt):
    """The open-loop replay at ``replay_dt``, or at the smaller step a diverged replay suggests.

    A stiff robot (the shipped UR5 without rotor inertia) diverges under RK4 at
    1 ms; each retry takes the replay's ``suggested_dt``, down to
    :data:`REPLAY_DT_FLOOR`.  Returns the last replay (``DIVERGED`` if none held).
    """
    from .simulate import simulate

    sim = simulate(robot, trajectory, dt=replay_dt)
    while not sim.ok and np.isfinite(sim.suggested_dt) and REPLAY_DT_FLOOR <= sim.suggested_dt < replay_dt:
        replay_dt = float(sim.suggested_dt)
        sim = simulate(robot, trajectory, dt=replay_dt)
    return sim


def _measure(robot, trajectory, replay_dt):
    """Energy, control energy, audit worst ratio and replay end error of a trajectory (nan without one),
    and a note for the row's message where the audit or the replay did not pass."""
    if trajectory is None:
        return dict(energy=float("nan"), control_energy=float("nan"), audit_worst=float("nan"),
                    replay_error=float("nan")), ""
    audit = trajectory.audit(robot, dt=AUDIT_DT)
    sim = _replay(robot, trajectory, replay_dt)
    notes = []
    if not audit.continuous:
        jump = audit.worst_jump()
        notes.append(f"audit: the {jump.quantity} of joint {jump.joint} jumps by {jump.jump:.3g} "
                     f"at t = {jump.time:.6g} s")
    if not sim.ok:
        notes.append(f"replay: {sim.message}")
    figures = dict(energy=trajectory.energy(dt=AUDIT_DT), control_energy=trajectory.control_energy(dt=AUDIT_DT),
                   audit_worst=float(audit.worst_ratio), replay_error=float(sim.final_position_error))
    return figures, "; ".join(notes)


@dataclass(frozen=True, eq=False)
class _Setup:
    """What every method of one comparison shares: the task, its robot, the initial path and the settings."""

    task: Task
    robot: object
    #: Building the task's robot model, s (0 where the caller gave the robot).
    robot_time: float
    variables: object
    q_start: np.ndarray
    #: Where the straight path ends: the OCP rows' goal (for a task-space path, on the start's IK branch).
    q_end: np.ndarray
    dp: object
    #: Keyword arguments of ``ptp.solve`` and ``ptp.multistart`` (options, grids, budget, progress).
    ptp_options: dict
    replay_dt: float


@dataclass(frozen=True, eq=False)
class _TimedPtP:
    """A PtP result (a multi-start's best) with the ``timing.total`` of the call that made it, s."""

    result: object
    total_time: float


@dataclass(frozen=True, eq=False)
class _MethodRun:
    """One method's table row and the solver result behind it (None where it broke down)."""

    row: ComparisonRow
    result: object


def _row(setup: _Setup, method: ComparisonMethod, *, status, ok, trajectory, t_e, timing: Timing, t_e_search=float("nan"),
         cost=float("nan"), guess=0.0, solves=0, iterations=0, message="", measured=None):
    """The :class:`ComparisonRow` of a method's motion, measured by :func:`_measure` where ``ok``.

    ``timing`` is the method's own :class:`cpptp.Timing`: the row's build, set-up
    and solve times are its fields, and its total is ``robot_time + timing.total
    + guess`` (``guess``: the total of the method whose motion started this one).
    """
    # measured: ok motions, and converged ones whose own check failed (LIMITS_EXCEEDED,
    # INACCURATE), so that the row shows by how much; not the iterate of a failed solve
    m, note = _measure(setup.robot, trajectory if (ok if measured is None else measured) else None,
                       setup.replay_dt)
    if note:
        message = f"{message} ({note})" if message else note
    robot = setup.robot_time
    return ComparisonRow(task=setup.task.name, method=method.value, status=status, ok=bool(ok), t_e=float(t_e),
                         t_e_search=float(t_e_search), cost=float(cost), robot_time=float(robot),
                         build_time=timing.build, setup_time=timing.setup, solve_time=timing.solve,
                         guess_time=float(guess), total_time=float(robot + timing.total + guess),
                         solves=int(solves), iterations=int(iterations), message=message, **m)


def _failed_row(setup: _Setup, method: ComparisonMethod, exc: Exception) -> ComparisonRow:
    """The row of a method that raised ``exc``: status ``error``, its message, nan figures and times."""
    nan = float("nan")
    return ComparisonRow(task=setup.task.name, method=method.value, status="error", ok=False, t_e=nan,
                         t_e_search=nan, cost=nan, energy=nan, control_energy=nan,
                         robot_time=float(setup.robot_time), build_time=nan, setup_time=nan, solve_time=nan,
                         guess_time=nan, total_time=nan, solves=0, iterations=0, audit_worst=nan,
                         replay_error=nan, message=f"{type(exc).__name__}: {exc}")


def _ptp_solves(res) -> int:
    """DP solves of a PtP search: its evaluations and, where it ran, the re-solve on the final grid."""
    return res.evaluations + (_PTP_EXTRA_SOLVES if res.final_solve_time > 0 else 0)


def _ptp_row(setup: _Setup, method: ComparisonMethod, res, solves: int, timing: Timing) -> ComparisonRow:
    """The row of a PtP result ``res`` found with ``solves`` DP solves in a call timed by ``timing``."""
    return _row(setup, method, status=res.status.value, ok=res.ok and res.cp.ok, trajectory=res.trajectory,
                t_e=res.duration, t_e_search=res.search_duration, cost=res.cost, timing=timing, solves=solves,
                message=res.message)


def _ocp_row(setup: _Setup, method: ComparisonMethod, res, guess_time: float) -> ComparisonRow:
    """The row of an OCP result ``res`` started from a guess whose own call took ``guess_time`` s."""
    return _row(setup, method, status=res.status.value, ok=res.ok and res.trajectory is not None,
                trajectory=res.trajectory, t_e=res.duration, cost=res.cost, timing=res.timing, guess=guess_time,
                iterations=res.iterations, message=res.message,
                measured=res.trajectory is not None and getattr(res, "solver_status", res.status).ok)


def _warm_up(robot, variables) -> None:
    """Load the Numba kernels and CasADi before any clock starts (a first call costs ~0.3 s)."""
    from . import ocp  # noqa: F401  (imports CasADi)
    from .cp import DPOptions, solve

    solve(robot, variables.path(variables.initial), DPOptions(grid=_WARM_UP_GRID))


class _MethodFailed(CpptpError):
    """A method could not run (e.g. no PtP motion to start the hybrid from)."""


def _checked_methods(task, methods, replay_dt) -> tuple:
    """The methods to run (``task.methods`` for None), after checking every argument of :func:`compare`."""
    if not isinstance(task, Task):
        raise CpptpValueError(f"task must be a cpptp.tasks.Task, got {task!r}")
    if not (isinstance(replay_dt, (int, float)) and np.isfinite(replay_dt) and replay_dt > 0):
        raise CpptpValueError(f"replay_dt = {replay_dt!r} must be a finite number > 0 (s)")
    methods = tuple(task.methods if methods is None else methods)
    for m in methods:
        if not isinstance(m, ComparisonMethod):
            raise CpptpValueError(f"methods must be cpptp.tasks.ComparisonMethod members, got {m!r}")
    return methods


def _prepare(task: Task, robot, replay_dt: float, progress: bool) -> _Setup:
    """The shared :class:`_Setup`: the robot built (and timed) unless given, the kernels warmed up."""
    from .cp import DPOptions

    if robot is None:
        t0 = time.perf_counter()
        robot = build_robot(task)
        robot_time = time.perf_counter() - t0
    else:
        robot_time = 0.0
    variables = path_variables(task, robot)
    q_start = start_q(task, robot)
    _warm_up(robot, variables)
    dp = DPOptions(grid=task.grid, levels=task.levels)
    ptp_options = dict(options=dp, final_grid=task.final_grid, max_evaluations=task.max_evaluations,
                       relative_tolerance=task.relative_tolerance, progress=progress)
    q_end = np.asarray(variables.path(variables.initial).q(1.0), dtype=float)
    return _Setup(task=task, robot=robot, robot_time=robot_time, variables=variables, q_start=q_start, q_end=q_end,
                  dp=dp, ptp_options=ptp_options, replay_dt=replay_dt)


class _Methods:
    """Runs the methods of one comparison, keeping the PtP motions that later rows start from."""

    def __init__(self, setup: _Setup, executor):
        self.setup, self.executor = setup, executor
        #: ComparisonMethod.PTP's search, made once and shared with the hybrid OCP.
        self.single: _TimedPtP | None = None
        #: The latest multi-start's best run: the hybrid OCP's guess where there is one.
        self.best_multistart: _TimedPtP | None = None
        #: The latest time–energy PtP search: the time–energy OCP's guess.
        self.time_energy: _TimedPtP | None = None
        self._handlers = {ComparisonMethod.DP_STRAIGHT: self._dp_straight, ComparisonMethod.PTP: self._ptp,
                          ComparisonMethod.PTP_MULTISTART: self._ptp_multistart, ComparisonMethod.OCP: self._ocp,
                          ComparisonMethod.OCP_HYBRID: self._ocp_hybrid, ComparisonMethod.PTP_TIME_ENERGY: self._ptp_time_energy,
                          ComparisonMethod.OCP_TIME_ENERGY: self._ocp_time_energy}

    def run(self, method: ComparisonMethod) -> _MethodRun:
        """The row of ``method``; one that breaks down is a row with status ``error``."""
        try:
            return self._handlers[method](method)
        except CpptpValueError:
            raise
        except (CpptpError, RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            # a method that breaks down is a row with its status, not the end of the table
            return _MethodRun(_failed_row(self.setup, method, exc), None)

    def _run_single(self) -> _TimedPtP:
        """ComparisonMethod.PTP's search from the initial path (made on the first call, then reused)."""
        from .ptp import solve as ptp_solve

        if self.single is None:
            res = ptp_solve(self.setup.robot, self.setup.variables, **self.setup.ptp_options)
            self.single = _TimedPtP(res, res.timing.total)
        return self.single

    def _dp_straight(self, method):
        """The DP on the initial (straight) path, on the final grid."""
        from .cp import solve

        s = self.setup
        res = solve(s.robot, s.variables.path(s.variables.initial), s.dp.replace(grid=s.task.final_grid))
        row = _row(s, method, status=res.status.name.lower(), ok=res.ok, trajectory=res.trajectory,
                   t_e=res.duration, t_e_search=res.duration, cost=res.cost, timing=res.timing, solves=1,
                   message=res.message)
        return _MethodRun(row, res)

    def _ptp(self, method):
        """PtP from the initial path."""
        res = self._run_single().result
        return _MethodRun(_ptp_row(self.setup, method, res, _ptp_solves(res), res.timing), res)

    def _ptp_multistart(self, method):
        """PtP from the initial path and random starts; the row carries the multi-start's status."""
        from .ptp import multistart

        s = self.setup
        res = multistart(s.robot, s.variables, starts=s.task.starts, seed=s.task.seed, executor=self.executor,
                         **s.ptp_options)
        self.best_multistart = _TimedPtP(res.best, res.timing.total)
        # without runs (the initial path is infeasible) its own initial path was the only DP solve
        solves = sum(r.evaluations for r in res.runs) + _MULTISTART_EXTRA_SOLVES if res.runs else 1
        row = _ptp_row(s, method, res.best, solves, res.timing)
        return _MethodRun(dataclasses.replace(row, status=res.status.value, message=res.message), res)

    def _ptp_time_energy(self, method):
        """PtP on eq. 6 with ``k_E = task.energy_weight``."""
        from .ptp import solve as ptp_solve

        s = self.setup
        time_energy = dict(s.ptp_options, options=s.dp.replace(energy_weight=s.task.energy_weight))
        res = ptp_solve(s.robot, s.variables, **time_energy)
        self.time_energy = _TimedPtP(res, res.timing.total)
        return _MethodRun(_ptp_row(s, method, res, _ptp_solves(res), res.timing), res)

    def _solve_ocp(self, method, problem, guess: _TimedPtP | None):
        """The OCP ``problem`` from ``guess``'s motion (None: the OCP's default guess)."""
        from . import ocp

        s = self.setup
        res = ocp.solve(s.robot, problem, ocp_transcription(s.task), guess=None if guess is None else guess.result.trajectory,
                        options=ocp_solver_options(s.task))
        return _MethodRun(_ocp_row(s, method, res, 0.0 if guess is None else guess.total_time), res)

    def _minimum_time(self):
        """The OCP minimum-time problem of the task (its ``ocp.effort`` where given)."""
        from . import ocp

        s = self.setup
        effort = {"effort": s.task.ocp_settings["effort"]} if "effort" in s.task.ocp_settings else {}
        return ocp.MinimumTime(start=s.q_start, goal=s.q_end, **effort)

    def _ocp(self, method):
        """OCP minimum time from its default guess."""
        return self._solve_ocp(method, self._minimum_time(), None)

    def _ocp_hybrid(self, method):
        """OCP minimum time from the best multi-start motion, else from ComparisonMethod.PTP's."""
        problem = self._minimum_time()
        source = self.best_multistart if self.best_multistart is not None else self._run_single()
        if not source.result.ok:
            raise _MethodFailed("no PtP motion to start the hybrid OCP from")
        return self._solve_ocp(method, problem, source)

    def _ocp_time_energy(self, method):
        """OCP ``TimeEnergy(time_weight=1, energy_weight)`` from the time–energy PtP motion where it ran and is ok."""
        from . import ocp

        s = self.setup
        problem = ocp.TimeEnergy(start=s.q_start, goal=s.q_end, time_weight=1.0,
                                 energy_weight=s.task.energy_weight)
        guess = self.time_energy if self.time_energy is not None and self.time_energy.result.ok else None
        return self._solve_ocp(method, problem, guess)


def compare(task: Task, methods=None, executor=None, robot=None, replay_dt: float = REPLAY_DT,
            progress: bool = False) -> Comparison:
    """Run ``task`` through ``methods`` (default ``task.methods``) and measure each motion.

    Parameters
    ----------
    task : Task
        From :func:`cpptp.tasks.load_task`.
    methods : sequence of ComparisonMethod, optional
    executor : concurrent.futures.Executor, optional
        For the multi-start runs (default serial).
    robot : Robot, optional
        Use this robot instead of building it from the task (``robot_time`` is then 0).
    replay_dt : float
        Largest RK4 step of the open-loop replay, s.
    progress : bool
        tqdm bars (stderr) on the PtP searches and multi-start runs.

    Returns
    -------
    Comparison
        One row per method, in the order asked.  The OCP rows get the joint
        configuration where the straight path ends as their goal (for a
        task-space path, the IK continuation's end, on the start's branch).
    """
    methods = _checked_methods(task, methods, replay_dt)
    progress = check.boolean("progress", progress)
    setup = _prepare(task, robot, replay_dt, progress)
    runner = _Methods(setup, executor)
    rows, results = [], {}
    for method in methods:
        run = runner.run(method)
        rows.append(run.row)
        results[method.value] = run.result
    return Comparison(task.name, rows, results, setup.robot)
