"""Multi-start path search: BOBYQA from the straight path and from random ``theta``.

BOBYQA stops in the local optimum nearest its start (on the seed arm at grid
300: 2.2270 s from the straight path with two free points, 2.2146 s for the
best of 12 seeded starts with three, tests/test_ocp_hybrid.py), so which motion a user gets
depends on where it starts.  :func:`multistart` runs one search per start and
keeps the best.  Each run is a pure function of picklable inputs (the robot,
the variables and the options, serialised once; the start ``theta``), so any
``concurrent.futures.Executor`` can run them (a process pool, a Dask
``Client.get_executor()``) and gives the serial result for the same seed.
"""

from __future__ import annotations

import pickle
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from .. import validation as check
from ..keywords import checked_keywords
from ..memory import memory_guard
from ..cp import DPOptions, ToolLimits
from ..errors import CpptpValueError
from ..robots.base import Robot, check_robot
from ..result import MultiStartResult, Optimum, Timing
from ..scene import Scene
from ..status import Status
from .nlopt_search import Algorithm, SearchSettings, checked_settings, final_grid_guard
from .problem import Obstacles, PtPProblem, obstacle_tuple, search_options
from .result import FINAL_GRID, PtPResult, blocked_end, finish, infeasible_initial
from .solve import solve
from .variables import PathVariables

#: Peak memory per entry of a start point while :func:`start_points` builds them, bytes: a
#: float64 in the list of rows (with its array header shared by the row) and again in the result.
START_POINT_BYTES_PER_ENTRY = 16
#: Relative difference of search cost below which two runs count as one optimum.
OPTIMUM_RTOL = 1e-3


class PendingRun(Protocol):
    """A submitted run: a ``concurrent.futures.Future`` or anything with its ``result()``."""

    def result(self) -> StartRun: ...


class RunExecutor(Protocol):
    """What :func:`multistart` needs of an executor: ``submit(fn, *args)``, which returns a :class:`PendingRun`.

    Every ``concurrent.futures.Executor`` is one (a ``ProcessPoolExecutor``, a
    Dask ``Client.get_executor()``); :func:`multistart` checks for ``submit``
    only.
    """

    def submit(self, fn: Callable[..., StartRun], /, *args: Any) -> PendingRun: ...


@checked_keywords
@dataclass(frozen=True, eq=False)
class StartRun:
    """One BOBYQA run of a multi-start search (plain data: it crosses process boundaries).

    Attributes
    ----------
    index : int
        Start index (0 is the initial path when ``include_initial``).
    start : ndarray, shape (size,)
        ``theta`` the run started from.
    theta : ndarray, shape (size,)
        Best ``theta`` it found.
    status : cpptp.Status
        Of the run's search (:attr:`cpptp.ptp.PtPResult.status`).
    solver_status : str
        The name of NLopt's return code at the end of the run (``"XTOL_REACHED"``, ...).
    message : str
    search_cost, search_duration : float
        Objective (eq. 6) and ``t_e`` of its best path on the search grid, s.
    evaluations : int
        DP solves.
    timing : cpptp.Timing
        The run's own times, measured inside the worker: those of its search's
        :class:`PtPResult` (``setup`` the initial path, ``solve`` BOBYQA,
        ``total`` the call), s.  Named and typed as every result's ``timing``
        (:mod:`cpptp.result`), so that one reader serves runs and results.
    history : ndarray
        Objective of each evaluation.
    """

    index: int
    start: NDArray[np.float64]
    theta: NDArray[np.float64]
    status: Status
    solver_status: str
    message: str
    search_cost: float
    search_duration: float
    evaluations: int
    timing: Timing
    history: NDArray[np.float64] = field(repr=False)

    @property
    def ok(self) -> bool:
        """Whether the outcome is a success."""
        return self.status.ok


@checked_keywords
@dataclass(frozen=True)
class MultiStartTiming:
    """Wall times of the runs of :func:`multistart`, s (the whole call's are ``cpptp.MultiStartResult.timing``).

    Attributes
    ----------
    setup : float
        Initial path, start points, serialisation.
    runs : float
        All BOBYQA runs, from the first submission to the last result (parallel if the executor is).
    final : float
        Best path rebuilt and re-solved on the final grid.
    total : float
    run_sum : float
        Sum of the runs' own wall times (the serial cost of the runs).
    """

    setup: float
    runs: float
    final: float
    total: float
    run_sum: float


def run_start(payload: bytes, index: int, start: NDArray[np.float64]) -> StartRun:
    """One BOBYQA run from ``start``: the unit of work an executor runs.

    ``payload`` is ``pickle.dumps((robot, variables, options))`` (``options`` the keyword
    arguments of :func:`cpptp.ptp.solve`); unpickling gives the
    run its own robot (a Pinocchio robot's workspace must not be shared
    between threads).
    """
    robot, variables, options = pickle.loads(payload)
    res = solve(robot, variables, start=start, final_grid=None, **options)
    return StartRun(index=index, start=np.array(start, dtype=float), theta=np.array(res.theta),
                    status=res.status, solver_status=res.solver_status, message=res.message,
                    search_cost=res.search_cost, search_duration=res.search_duration,
                    evaluations=res.evaluations, timing=res.timing, history=np.array(res.history))


@checked_keywords
def start_points(variables: PathVariables, starts: int, seed: int, include_initial: bool = True
                 ) -> NDArray[np.float64]:
    """The start ``theta`` of every run, shape ``(runs, size)``.

    Row 0 is the initial path (``theta = 0``) when ``include_initial``; then
    ``starts`` points drawn uniformly within the bounds by
    ``numpy.random.default_rng(seed)``.
    """
    check.instance("variables", variables, PathVariables,
                   "a cpptp.ptp PathVariables (JointSpaceVariables or TaskSpaceVariables)")
    starts = check.integer("starts", starts, lower=0)
    seed = check.integer("seed", seed, lower=0)
    include_initial = check.boolean("include_initial", include_initial)
    # refused before a list of that many rows is built (starts = 10**12 would fill the memory)
    memory_guard("starts", starts, float(starts) + 1.0, START_POINT_BYTES_PER_ENTRY * variables.size,
                       "start points")
    rng = np.random.default_rng(seed)
    rows = [variables.initial] if include_initial else []
    width = variables.upper - variables.lower
    rows += [variables.lower + width * rng.random(variables.size) for _ in range(starts)]
    return np.array(rows, dtype=float).reshape(len(rows), variables.size)


def _group(runs: Iterable[StartRun], rtol: float) -> list[Optimum]:
    """The distinct optima of the ok runs, best first: a run within ``rtol`` of a group's best joins it."""
    groups: list[list[StartRun]] = []
    for run in sorted((r for r in runs if r.ok), key=lambda r: (r.search_cost, r.index)):
        head = groups[-1][0] if groups else None
        if head is not None and abs(run.search_cost - head.search_cost) <= rtol * abs(head.search_cost):
            groups[-1].append(run)
        else:
            groups.append([run])
    return [Optimum(cost=g[0].search_cost, duration=g[0].search_duration, runs=tuple(r.index for r in g),
                    theta=g[0].theta) for g in groups]


@checked_keywords
def multistart(robot: Robot, variables: PathVariables, starts: int = 8, seed: int = 0,
               executor: RunExecutor | None = None, *,
               options: DPOptions | None = None, include_initial: bool = True,
               final_grid: int | None = FINAL_GRID, algorithm: Algorithm = Algorithm.BOBYQA,
               max_evaluations: int = 200, relative_tolerance: float = 1e-4,
               initial_step: float | None = None, obstacles: Obstacles = (), safety_distance: float = 0.0,
               optimum_relative_tolerance: float = OPTIMUM_RTOL, progress: bool = False,
               tool_limits: ToolLimits | None = None, scene: Scene | None = None) -> MultiStartResult:
    """BOBYQA from the initial path and from ``starts`` random ``theta``; the best is kept.

    Parameters
    ----------
    robot : Robot
    variables : PathVariables
    starts : int
        Random starts, drawn uniformly within the bounds (:func:`start_points`).
    seed : int
        Seed of ``numpy.random.default_rng``: the same seed gives the same starts
        and, runs being deterministic, the same result with any executor.
    executor : RunExecutor (a concurrent.futures.Executor), optional
        Runs the searches (``submit``, then ``result`` in start order); default
        serial in this process.  A ``ProcessPoolExecutor`` or a Dask
        ``distributed.Client(...).get_executor()`` work unchanged.
    include_initial : bool
        Also start from the initial path (``theta = 0``), as run 0.
    options, final_grid, algorithm, max_evaluations, relative_tolerance, initial_step, obstacles, \
safety_distance, tool_limits, scene
        As in :func:`cpptp.ptp.solve`, for every run; ``final_grid`` applies to the best only.  A
        ``scene`` travels to the runs pickled without its collision model; each run builds its own.
    optimum_relative_tolerance : float
        Runs whose search costs differ by less than this (relative) are one optimum.
    progress : bool
        Show a tqdm bar of the finished runs (on stderr).

    Returns
    -------
    cpptp.MultiStartResult
        ``status``: ``OK`` where at least one run ended ok, ``INFEASIBLE_INITIAL`` if
        the initial path has no feasible profile (no run is made), ``FAILED`` if no
        run ended ok.  ``best``: the :class:`PtPResult` of the best ok run (else run 0)
        re-solved on ``final_grid``; ``runs``: the :class:`StartRun` of every start, in
        start order; ``optima``: :class:`cpptp.Optimum` per distinct optimum, best
        first (``cost`` and ``duration`` on the search grid, s; ``theta`` of its best
        run); ``timing``: ``setup`` the initial path, start points and serialisation,
        ``solve`` the runs and the re-solve (``build`` 0); ``run_timing``: a
        :class:`MultiStartTiming`.
    """
    t0 = time.perf_counter()
    options = search_options(options)
    check_robot("robot", robot)
    plan = _checked_plan(variables=variables, starts=starts, seed=seed, include_initial=include_initial,
                         algorithm=algorithm, max_evaluations=max_evaluations, relative_tolerance=relative_tolerance,
                         initial_step=initial_step, final_grid=final_grid, progress=progress, executor=executor,
                         optimum_relative_tolerance=optimum_relative_tolerance)
    settings = plan.settings
    final_grid_guard(settings.final_grid, robot.n_dof, options.resolved_levels)
    obstacles = obstacle_tuple(obstacles)
    run_options = dict(options=options, algorithm=settings.algorithm, max_evaluations=settings.max_evaluations,
                       relative_tolerance=settings.relative_tolerance, initial_step=settings.initial_step,
                       obstacles=obstacles, safety_distance=safety_distance, tool_limits=tool_limits,
                       scene=scene)
    problem = PtPProblem(robot, variables, options, obstacles, safety_distance, tool_limits=tool_limits,
                         scene=scene)
    blocked = problem.end_collision()
    if blocked is not None:
        return _no_runs(t0, blocked_end(robot, problem, blocked, t0, time.perf_counter() - t0))
    if not problem.initial.feasible:
        return _infeasible_initial(robot, problem, t0)
    thetas = start_points(variables, plan.starts, plan.seed, plan.include_initial)
    # PinocchioRobot pickles by its model and settings and unpickles with its own workspace
    payload = pickle.dumps((robot, variables, run_options), protocol=pickle.HIGHEST_PROTOCOL)
    t_runs = time.perf_counter()
    runs = _run_starts(payload, thetas, 0 if plan.include_initial else 1, plan.executor, settings.progress)
    return _best_of(robot, problem, runs, plan, _Clock(start=t0, runs=t_runs, final=time.perf_counter()))


@dataclass(frozen=True, eq=False)
class _Plan:
    """The checked arguments of :func:`multistart`: which runs, where they run, how they are grouped."""

    starts: int
    seed: int
    include_initial: bool
    executor: RunExecutor | None
    optimum_relative_tolerance: float
    settings: SearchSettings


def _checked_plan(*, variables: PathVariables, starts: int, seed: int, include_initial: bool, algorithm: Algorithm,
                  max_evaluations: int, relative_tolerance: float, initial_step: float | None,
                  final_grid: int | None, progress: bool, executor: RunExecutor | None,
                  optimum_relative_tolerance: float) -> _Plan:
    """The :class:`_Plan` of :func:`multistart`'s arguments, each checked (raises naming the argument)."""
    starts = check.integer("starts", starts, lower=0)
    seed = check.integer("seed", seed, lower=0)
    include_initial = check.boolean("include_initial", include_initial)
    settings = checked_settings(algorithm, max_evaluations, relative_tolerance, initial_step, final_grid, progress)
    if starts == 0 and not include_initial:
        raise CpptpValueError("multistart needs starts >= 1 or include_initial=True")
    if not isinstance(variables, PathVariables):
        raise CpptpValueError(f"variables must be a cpptp.ptp PathVariables, got {variables!r}")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise CpptpValueError(f"executor = {executor!r} must be a concurrent.futures.Executor (has submit)")
    check.real("optimum_relative_tolerance", optimum_relative_tolerance, lower=0.0, upper=1.0, upper_open=True)
    return _Plan(starts=starts, seed=seed, include_initial=include_initial, executor=executor,
                 optimum_relative_tolerance=optimum_relative_tolerance, settings=settings)


def _infeasible_initial(robot: Robot, problem: PtPProblem, started: float) -> MultiStartResult:
    """The result when the initial path has no feasible profile: no run is made."""
    return _no_runs(started, infeasible_initial(robot, problem, started, time.perf_counter() - started))


def _no_runs(started: float, best: PtPResult) -> MultiStartResult:
    """The result of a multi-start that makes no run, ``best`` (a result made without a search) its motion."""
    elapsed = time.perf_counter() - started
    return MultiStartResult(status=best.status, message=best.message, best=best,
                            runs=[], optima=[], timing=Timing(setup=elapsed, total=elapsed),
                            run_timing=MultiStartTiming(setup=elapsed, runs=0.0, final=0.0, total=elapsed,
                                                        run_sum=0.0))


def _run_starts(payload: bytes, thetas: NDArray[np.float64], first_index: int, executor: RunExecutor | None,
                progress: bool) -> list[StartRun]:
    """Every run's :class:`StartRun`, in start order, here or on ``executor`` (a tqdm bar where asked)."""
    if executor is None:
        pending = (run_start(payload, first_index + k, th) for k, th in enumerate(thetas))
    else:
        futures = [executor.submit(run_start, payload, first_index + k, th) for k, th in enumerate(thetas)]
        pending = (f.result() for f in futures)   # start order, so that any executor gives the serial result
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(thetas), desc="multi-start", unit="run", leave=False)
    runs = []
    try:
        for run in pending:
            if not isinstance(run, StartRun):
                # a broken executor (or a future that drops the result) would fail later, far from here
                raise CpptpValueError(f"executor = {executor!r}: the result of run {first_index + len(runs)} is "
                                      f"{check.describe(run)}, not the StartRun that run_start returned")
            runs.append(run)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return runs


@dataclass(frozen=True)
class _Clock:
    """``time.perf_counter()`` where the call began, the runs began and the runs ended, s."""

    start: float
    runs: float
    final: float


def _run_counts(runs: list[StartRun]) -> str:
    """How the runs ended, in words: converged apart from stopped at their evaluation budget (ok too), failed."""
    budget = sum(r.status is Status.MAX_EVALUATIONS for r in runs)
    converged = sum(r.ok for r in runs) - budget
    failed = len(runs) - converged - budget
    return (f"{converged} converged, {budget} stopped at {'its' if budget == 1 else 'their'} evaluation budget, "
            f"{failed} failed")


def _best_of(robot: Robot, problem: PtPProblem, runs: list[StartRun], plan: _Plan, clock: _Clock) -> MultiStartResult:
    """The result: the best ok run (else run 0) rebuilt and re-solved on the final grid, the optima grouped."""
    optima = _group(runs, plan.optimum_relative_tolerance)
    ok_runs = [r for r in runs if r.ok]
    chosen_run = min(ok_runs, key=lambda r: (r.search_cost, r.index)) if ok_runs else runs[0]
    # the best path rebuilt here (runs are deterministic: the same path and DP result)
    chosen = problem.evaluate(chosen_run.theta)
    best = finish(robot, problem, status=chosen_run.status, solver_status=chosen_run.solver_status,
                  message=chosen_run.message, theta=chosen_run.theta, chosen=chosen,
                  final_grid=plan.settings.final_grid, evaluations=chosen_run.evaluations,
                  history=chosen_run.history, started=clock.final - chosen_run.timing.total)
    t_end = time.perf_counter()
    message = (f"best of {len(runs)} runs ({_run_counts(runs)}): run {chosen_run.index}, "
               f"t_e {chosen_run.search_duration:.6g} s on the search grid; {len(optima)} distinct "
               f"{'optimum' if len(optima) == 1 else 'optima'}")
    run_timing = MultiStartTiming(setup=clock.runs - clock.start, runs=clock.final - clock.runs,
                                  final=t_end - clock.final, total=t_end - clock.start,
                                  run_sum=float(sum(r.timing.total for r in runs)))
    timing = Timing(build=0.0, setup=clock.runs - clock.start, solve=t_end - clock.runs, total=t_end - clock.start)
    # one rule for every multi-start (ocp.multistart too): the status is that of the motion handed out
    return MultiStartResult(status=best.status, message=message,
                            best=best, runs=runs, optima=optima, timing=timing, run_timing=run_timing)
