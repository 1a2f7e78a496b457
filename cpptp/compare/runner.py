"""Running a task through its methods: :func:`compare`, one :class:`~cpptp.compare.ComparisonRow` per method.

The methods share one set-up (the robot, the initial path, the DP options);
the PtP motions that later rows start from (the hybrid and time–energy OCP
rows) are kept between them.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from .. import validation as check
from ..errors import CpptpError, CpptpValueError
from ..keywords import checked_keywords
from ..status import Status
from ..tasks import (ComparisonMethod, PathSpace, Task, TaskFileError, build_robot, build_scene, initial_path,
                     ocp_solver_options, ocp_transcription, path_variables, start_q, tool_limits)
from ..tasks.path_table import check_path_methods
from ..tasks.reader import TOOL_LIMITED_METHODS
from .measure import REPLAY_DT
from .path_record import initial_path_record, waypoint_path_record
from .rows import _Outcome, _Setup, _TimedPtP, _failed_row, _ocp_row, _ptp_outcome, _ptp_solves, _row
from .table import Comparison, ComparisonRow

if TYPE_CHECKING:
    from ..cp import CPResult, SectionsResult
    from ..ocp import PreparedOCP, Problem
    from ..paths import Path
    from ..ptp import JointSpaceVariables, TaskSpaceVariables
    from ..ptp.multistart import RunExecutor
    from ..robots import Robot

__all__ = ["compare"]

#: Grid of the warm-up solve: coarse, since it only has to load the DP kernels.
_WARM_UP_GRID = 20
#: DP solves of a multi-start beyond its runs' evaluations: its own initial path, the best
#: path rebuilt, and the re-solve on the final grid.
_MULTISTART_EXTRA_SOLVES = 3


#: The methods that solve an OCP (and so need CasADi).
_OCP_METHODS = frozenset({ComparisonMethod.OCP, ComparisonMethod.OCP_HYBRID, ComparisonMethod.OCP_TIME_ENERGY})


def _warm_up(robot: Robot, initial_path: Path, methods: tuple[ComparisonMethod, ...]) -> None:
    """Load the Numba kernels, and CasADi where an OCP row runs, before any clock starts (~0.3 s each)."""
    from ..cp import DPOptions, solve

    if _OCP_METHODS.intersection(methods):
        from .. import ocp  # noqa: F401  (imports CasADi)

    # a waypoint path with stops is timed section by section: its first section loads the same kernels
    sections = getattr(initial_path, "sections", None)
    solve(robot, initial_path if not sections else sections[0], DPOptions(grid=_WARM_UP_GRID))


class _MethodFailed(CpptpError):
    """A method could not run (e.g. no PtP motion to start the hybrid from)."""


def _checked_methods(task: Task, methods: Iterable[ComparisonMethod] | None,
                     replay_dt: float | None) -> tuple[ComparisonMethod, ...]:
    """The methods to run (``task.methods`` for None), after checking every argument of :func:`compare`."""
    if not isinstance(task, Task):
        raise CpptpValueError(f"task must be a cpptp.tasks.Task, got {task!r}")
    if replay_dt is not None and not (isinstance(replay_dt, (int, float)) and not isinstance(replay_dt, bool)
                                      and np.isfinite(replay_dt) and replay_dt > 0):
        raise CpptpValueError(f"replay_dt = {replay_dt!r} must be a finite number > 0 (s), or None for no replay")
    methods = tuple(task.methods if methods is None else methods)
    for m in methods:
        if not isinstance(m, ComparisonMethod):
            raise CpptpValueError(f"methods must be cpptp.tasks.ComparisonMethod members, got {m!r}")
    refused = [m.value for m in methods if task.tool_limits and m not in TOOL_LIMITED_METHODS]
    if refused:
        raise TaskFileError(f"{task.source}: [limits.tool] is set and methods {refused} do not hold it (the OCP "
                            f"does not know the tool limits); run {sorted(m.value for m in TOOL_LIMITED_METHODS)}")
    if task.space is PathSpace.WAYPOINTS:
        # methods given here, not in the file: the reader's check of methods.run, again
        check_path_methods(task.source, task.space, methods, given=True)
    return methods


def _prepare(task: Task, robot: Robot | None, replay_dt: float | None, progress: bool,
             methods: tuple[ComparisonMethod, ...]) -> _Setup:
    """The shared :class:`_Setup`: the robot built (and timed) unless given, the kernels warmed up."""
    from ..cp import DPOptions

    if robot is None:
        t0 = time.perf_counter()
        robot = build_robot(task)
        robot_time = time.perf_counter() - t0
    else:
        robot_time = 0.0
    variables = None if task.space is PathSpace.WAYPOINTS else path_variables(task, robot)
    path = initial_path(task, robot, variables)
    tool = tool_limits(task, robot)
    q_start = start_q(task, robot)
    scene = build_scene(task, robot)      # its collision model too: no row's clock holds the build
    _warm_up(robot, path, methods)
    dp = DPOptions(grid=task.grid, levels=task.levels)
    ptp_options = dict(options=dp, final_grid=task.final_grid, max_evaluations=task.max_evaluations,
                       relative_tolerance=task.relative_tolerance, progress=progress, tool_limits=tool)
    q_end = np.asarray(path.q(1.0), dtype=float)
    return _Setup(task=task, robot=robot, robot_time=robot_time, variables=variables, initial_path=path,
                  q_start=q_start, q_end=q_end, dp=dp, ptp_options=ptp_options, replay_dt=replay_dt,
                  tool_limits=tool, scene=scene, safety_distance=task.safety_distance)


class _Methods:
    """Runs the methods of one comparison, keeping the PtP motions that later rows start from."""

    def __init__(self, setup: _Setup, executor: RunExecutor | None) -> None:
        self.setup, self.executor = setup, executor
        #: ComparisonMethod.PTP's search, made once and shared with the hybrid OCP.
        self.single: _TimedPtP | None = None
        #: The latest multi-start's best run: the hybrid OCP's guess where there is one.
        self.best_multistart: _TimedPtP | None = None
        #: The latest time–energy PtP search: the time–energy OCP's guess.
        self.time_energy: _TimedPtP | None = None
        #: The minimum-time NLP, built once for the plain and the hybrid OCP rows.
        self._minimum_time_ocp: PreparedOCP | None = None
        self._handlers: dict[ComparisonMethod, Callable[[ComparisonMethod], ComparisonRow]] = {
            ComparisonMethod.DP_INITIAL: self._dp_initial, ComparisonMethod.PTP: self._ptp,
            ComparisonMethod.PTP_MULTISTART: self._ptp_multistart, ComparisonMethod.OCP: self._ocp,
            ComparisonMethod.OCP_HYBRID: self._ocp_hybrid, ComparisonMethod.PTP_TIME_ENERGY: self._ptp_time_energy,
            ComparisonMethod.OCP_TIME_ENERGY: self._ocp_time_energy}

    @property
    def variables(self) -> JointSpaceVariables | TaskSpaceVariables:
        """The PtP search's variables (a waypoint task has none, and :func:`_checked_methods` runs no PtP row on it)."""
        assert self.setup.variables is not None
        return self.setup.variables

    def scene_keywords(self) -> dict[str, Any]:
        """``scene=`` and ``safety_distance=`` for a row's solver call ({} without a scene)."""
        s = self.setup
        return {} if s.scene is None else {"scene": s.scene, "safety_distance": s.safety_distance}

    def run(self, method: ComparisonMethod) -> ComparisonRow:
        """The row of ``method``; one that breaks down is a row with status ``error``."""
        try:
            return self._handlers[method](method)
        except CpptpValueError:
            raise
        except (CpptpError, RuntimeError, ArithmeticError, np.linalg.LinAlgError) as exc:
            # a method that breaks down is a row with its status, not the end of the table
            return _failed_row(self.setup, method, exc)

    def _run_single(self) -> _TimedPtP:
        """ComparisonMethod.PTP's search from the initial path (made on the first call, then reused)."""
        from ..ptp import solve as ptp_solve

        if self.single is None:
            res = ptp_solve(self.setup.robot, self.variables, **self.setup.ptp_options,
                            **self.scene_keywords())
            self.single = _TimedPtP(res, res.timing.total)
        return self.single

    def _dp_initial(self, method: ComparisonMethod) -> ComparisonRow:
        """The DP on the initial path (straight, through the via points, or the waypoint path), on the final grid.

        A waypoint path is timed by ``cp.solve_sections``: rest to rest
        between its stops, with grid points in every blend.
        """
        from ..cp import solve, solve_sections
        from ..paths import WaypointPath

        s = self.setup
        options = s.dp.replace(grid=s.task.final_grid)
        res: CPResult | SectionsResult
        if isinstance(s.initial_path, WaypointPath):
            res = solve_sections(s.robot, s.initial_path, options, tool_limits=s.tool_limits,
                                 **self.scene_keywords())
            record = waypoint_path_record(s.initial_path, options)
        else:
            assert s.variables is not None           # every task but a waypoint task has them
            res = solve(s.robot, s.initial_path, options, tool_limits=s.tool_limits, **self.scene_keywords())
            record = initial_path_record(s.task.space, s.variables, res)
        # a path the scene refuses has no motion to audit: the row's clearance is the path's own
        refused = s.scene is not None and res.status is Status.CONSTRAINT_VIOLATED
        clearance = s.scene.clearance(s.robot, s.initial_path).distance if refused and s.scene is not None else None
        outcome = _Outcome(status=res.status, ok=res.ok, message=res.message, duration=res.duration,
                           search_duration=res.duration, cost=res.cost, timing=res.timing, solves=1,
                           path=record, clearance=clearance)
        return _row(s, method, res, outcome)

    def _ptp(self, method: ComparisonMethod) -> ComparisonRow:
        """PtP from the initial path."""
        res = self._run_single().result
        return _row(self.setup, method, res, _ptp_outcome(self.setup, res, _ptp_solves(res)))

    def _ptp_multistart(self, method: ComparisonMethod) -> ComparisonRow:
        """PtP from the initial path and random starts; the row carries the multi-start's status and timing."""
        from ..ptp import PtPResult, multistart

        s = self.setup
        res = multistart(s.robot, self.variables, starts=s.task.starts, seed=s.task.seed, executor=self.executor,
                         **s.ptp_options, **self.scene_keywords())
        assert isinstance(res.best, PtPResult)     # a PtP multi-start's best run
        self.best_multistart = _TimedPtP(res.best, res.timing.total)
        # without runs (the initial path is infeasible) its own initial path was the only DP solve
        solves = sum(r.evaluations for r in res.runs) + _MULTISTART_EXTRA_SOLVES if res.runs else 1
        best = _ptp_outcome(s, res.best, solves)
        outcome = _Outcome(status=res.status, ok=best.ok, message=res.message, duration=best.duration,
                           search_duration=best.search_duration, cost=best.cost, timing=res.timing, solves=solves,
                           path=best.path)
        return _row(s, method, res, outcome)

    def _ptp_time_energy(self, method: ComparisonMethod) -> ComparisonRow:
        """PtP on eq. 6 with ``k_E = task.energy_weight``."""
        from ..ptp import solve as ptp_solve

        s = self.setup
        time_energy: dict[str, Any] = dict(s.ptp_options, options=s.dp.replace(energy_weight=s.task.energy_weight))
        res = ptp_solve(s.robot, self.variables, **time_energy, **self.scene_keywords())
        self.time_energy = _TimedPtP(res, res.timing.total)
        return _row(s, method, res, _ptp_outcome(s, res, _ptp_solves(res)))

    def _prepared(self, problem: Problem) -> PreparedOCP:
        """The NLP of ``problem`` with the task's transcription and options, ready to solve.

        On a robot with jerk or torque-rate limits the OCP takes them as the
        DP does (the torque a state, ``SolverOptions.torque_state``), checked
        at the DP's controller period where the DP has one (``DPOptions.period``)
        and the task's ``ocp.options`` name none.
        """
        import dataclasses

        from .. import ocp

        s = self.setup
        options = ocp_solver_options(s.task)
        if s.dp.period is not None and "period" not in s.task.ocp_options:
            options = dataclasses.replace(options, period=s.dp.period)
        return ocp.prepare(s.robot, problem, ocp_transcription(s.task), options=options,
                           **self.scene_keywords())

    def _solve_ocp(self, method: ComparisonMethod, prepared: PreparedOCP, guess: _TimedPtP | None) -> ComparisonRow:
        """The prepared OCP from ``guess``'s motion (None: the OCP's default guess).

        The row's ``timing.build`` includes the NLP's build, shared or not
        (:func:`cpptp.ocp.prepare`), so that each row stays what its method
        alone costs.
        """
        res = prepared.solve(None if guess is None else guess.result.trajectory)
        return _ocp_row(self.setup, method, res, 0.0 if guess is None else guess.total_time,
                        prepared.options.period)

    def _minimum_time(self) -> PreparedOCP:
        """The OCP minimum-time problem of the task (its ``ocp.effort`` where given), built once."""
        from .. import ocp

        if self._minimum_time_ocp is None:
            s = self.setup
            effort = {"effort": s.task.ocp_settings["effort"]} if "effort" in s.task.ocp_settings else {}
            self._minimum_time_ocp = self._prepared(ocp.MinimumTime(start=s.q_start, goal=s.q_end, **effort))
        return self._minimum_time_ocp

    def _ocp(self, method: ComparisonMethod) -> ComparisonRow:
        """OCP minimum time from its default guess."""
        return self._solve_ocp(method, self._minimum_time(), None)

    def _ocp_hybrid(self, method: ComparisonMethod) -> ComparisonRow:
        """OCP minimum time from the best multi-start motion, else from ComparisonMethod.PTP's."""
        source = self.best_multistart if self.best_multistart is not None else self._run_single()
        if not source.result.ok:
            raise _MethodFailed("no PtP motion to start the hybrid OCP from")
        return self._solve_ocp(method, self._minimum_time(), source)

    def _ocp_time_energy(self, method: ComparisonMethod) -> ComparisonRow:
        """OCP ``TimeEnergy(time_weight=1, energy_weight)`` from the time–energy PtP motion where it ran and is ok."""
        from .. import ocp

        s = self.setup
        # a task without energy_weight: TimeEnergy refuses the None, naming it
        problem = ocp.TimeEnergy(start=s.q_start, goal=s.q_end, time_weight=1.0,
                                 energy_weight=cast(float, s.task.energy_weight))
        guess = self.time_energy if self.time_energy is not None and self.time_energy.result.ok else None
        return self._solve_ocp(method, self._prepared(problem), guess)


@checked_keywords
def compare(task: Task, methods: Iterable[ComparisonMethod] | None = None, executor: RunExecutor | None = None,
            robot: Robot | None = None, replay_dt: float | None = REPLAY_DT, progress: bool = False) -> Comparison:
    """Run ``task`` through ``methods`` (default ``task.methods``) and measure each motion.

    Parameters
    ----------
    task : Task
        From :func:`cpptp.tasks.load_task`.
    methods : iterable of ComparisonMethod, optional
    executor : RunExecutor (a concurrent.futures.Executor), optional
        For the multi-start runs (default serial).
    robot : Robot, optional
        Use this robot instead of building it from the task (``robot_time`` is then 0).
    replay_dt : float or None
        Largest RK4 step of the open-loop replay, s; None: no replay (each
        row's ``replay_error`` is nan; the audit at 1 ms still runs).
    progress : bool
        tqdm bars (stderr) on the PtP searches and multi-start runs.

    Returns
    -------
    Comparison
        One row per method, in the order asked, each with the method's
        result.  The OCP rows get the joint configuration where the straight
        path ends as their goal (for a task-space path, the IK
        continuation's end, on the start's branch).
    """
    methods = _checked_methods(task, methods, replay_dt)
    progress = check.boolean("progress", progress)
    setup = _prepare(task, robot, replay_dt, progress, methods)
    runner = _Methods(setup, executor)
    return Comparison(task.name, [runner.run(method) for method in methods], setup.robot)
