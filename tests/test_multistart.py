"""Multi-start path search: deterministic starts, executors give the serial result."""

import math
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

import cpptp
from cpptp import CpptpValueError, ptp
from cpptp.ptp import JointSpaceVariables, TaskSpaceVariables, multistart, start_points
from cpptp.robots import Planar2DoF, load
from cpptp.cp import DPOptions

START = np.array([-5.0, -4.0])
GOAL = np.array([math.pi / 2, 0.0])
# small runs: the point is equality across executors, not the optimum
SMALL = dict(options=DPOptions(grid=100), final_grid=200, max_evaluations=25)


def straight(a, b, k):
    return np.array([a + (b - a) * f for f in np.linspace(0, 1, k)])


@pytest.fixture(scope="module")
def arm():
    return Planar2DoF()


@pytest.fixture(scope="module")
def variables():
    return JointSpaceVariables(straight(START, GOAL, 4), lower=-1.0, upper=1.0)


@pytest.fixture(scope="module")
def serial(arm, variables):
    return multistart(arm, variables, starts=3, seed=7, **SMALL)


def _same_runs(a, b):
    assert [r.index for r in a.runs] == [r.index for r in b.runs]
    for x, y in zip(a.runs, b.runs):
        np.testing.assert_array_equal(x.start, y.start)
        np.testing.assert_array_equal(x.theta, y.theta)
        assert x.search_cost == y.search_cost and x.evaluations == y.evaluations
        np.testing.assert_array_equal(x.history, y.history)
    assert a.best.duration == b.best.duration
    np.testing.assert_array_equal(a.best.theta, b.best.theta)


def test_starts_are_deterministic_within_bounds_and_include_the_straight_path(variables):
    a = start_points(variables, 5, seed=3)
    np.testing.assert_array_equal(a, start_points(variables, 5, seed=3))
    assert a.shape == (6, variables.size)
    np.testing.assert_array_equal(a[0], 0.0)
    assert np.all(a >= variables.lower) and np.all(a <= variables.upper)
    assert not np.array_equal(a, start_points(variables, 5, seed=4))
    assert start_points(variables, 2, seed=3, include_initial=False).shape == (2, variables.size)


def test_best_is_the_best_run_and_no_worse_than_a_single_start(arm, variables, serial):
    assert serial.ok, serial.message
    assert len(serial.runs) == 4 and [r.index for r in serial.runs] == [0, 1, 2, 3]
    best_run = min((r for r in serial.runs if r.ok), key=lambda r: r.search_cost)
    assert serial.best.search_cost == pytest.approx(best_run.search_cost, rel=1e-12)
    single = ptp.solve(arm, variables, **SMALL)
    # run 0 is that single start, so the best can only be as good or better
    assert serial.runs[0].search_cost == pytest.approx(single.search_cost, rel=1e-12)
    assert serial.best.search_cost <= single.search_cost
    # the optima partition the ok runs, best first
    assert sorted(i for o in serial.optima for i in o.runs) == [r.index for r in serial.runs if r.ok]
    costs = [o.cost for o in serial.optima]
    assert costs == sorted(costs)
    assert serial.best.final_grid == 200 and serial.best.cp.s.size == 201
    assert serial.best.trajectory.audit(arm, dt=1e-3).worst_ratio <= 1 + 1e-3
    assert serial.timing.total >= serial.run_timing.runs > 0


#: NLopt's codes of a run that ended ok, by its status.
OK_CODES = {cpptp.Status.OK: {"SUCCESS", "STOPVAL_REACHED", "FTOL_REACHED", "XTOL_REACHED", "MAXTIME_REACHED"},
            cpptp.Status.MAX_EVALUATIONS: {"MAXEVAL_REACHED"}}


def test_each_run_carries_the_one_status_and_nlopts_code_name(serial):
    assert isinstance(serial, cpptp.MultiStartResult)
    assert serial.ok
    for run in serial.runs:
        assert isinstance(run.status, cpptp.Status) and type(run.solver_status) is str
        assert run.ok and run.solver_status in OK_CODES[run.status], (run.status, run.solver_status)
    best_run = min(serial.runs, key=lambda r: (r.search_cost, r.index))
    assert serial.best.status is best_run.status and serial.best.solver_status == best_run.solver_status
    # one rule for every multi-start: the status of the motion handed out
    assert serial.status is serial.best.status


def test_the_message_counts_converged_runs_apart_from_those_stopped_at_their_budget(arm, variables):
    res = multistart(arm, variables, starts=3, seed=7, options=DPOptions(grid=100), final_grid=None,
                     max_evaluations=16)
    statuses = [r.status for r in res.runs]
    # the case this test is about: some runs converge, some stop at the budget
    assert set(statuses) == {cpptp.Status.OK, cpptp.Status.MAX_EVALUATIONS}
    converged, budget = statuses.count(cpptp.Status.OK), statuses.count(cpptp.Status.MAX_EVALUATIONS)
    assert (converged, budget) == (3, 1)
    assert "best of 4 runs (3 converged, 1 stopped at its evaluation budget, 0 failed): run " in res.message
    assert res.message.endswith(f"on the search grid; {len(res.optima)} distinct optima") and len(res.optima) > 1


def test_each_run_carries_its_own_timing(serial):
    for run in serial.runs:
        assert isinstance(run.timing, cpptp.Timing)
        assert run.timing.total >= run.timing.setup + run.timing.solve - 1e-9 and run.timing.solve > 0.0
    assert serial.run_timing.run_sum == pytest.approx(sum(r.timing.total for r in serial.runs), rel=1e-12)


def test_process_pool_equals_serial(arm, variables, serial):
    with ProcessPoolExecutor(max_workers=2) as pool:
        parallel = multistart(arm, variables, starts=3, seed=7, executor=pool, **SMALL)
    _same_runs(serial, parallel)


def test_thread_pool_with_a_pinocchio_robot_equals_serial():
    """Threads share the process: each run unpickles its own robot (its own Pinocchio workspace)."""
    ur5 = load("ur5")
    qa = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
    qb = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])
    v = TaskSpaceVariables(straight(ur5.pose(qa), ur5.pose(qb), 3), ur5, qa, normal=(-0.1, 0.1),
                           binormal=(-0.1, 0.1))
    opts = dict(options=DPOptions(grid=60), final_grid=None, max_evaluations=6)
    a = multistart(ur5, v, starts=1, seed=1, **opts)
    with ThreadPoolExecutor(max_workers=2) as pool:
        b = multistart(ur5, v, starts=1, seed=1, executor=pool, **opts)
    _same_runs(a, b)


def test_dask_executor_equals_serial(arm, variables, serial):
    distributed = pytest.importorskip("distributed")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2,
                            dashboard_address=":0") as client:
        on_dask = multistart(arm, variables, starts=3, seed=7, executor=client.get_executor(), **SMALL)
    _same_runs(serial, on_dask)


def test_infeasible_initial_path_is_a_status():
    weak = Planar2DoF(max_torque=100.0)
    res = multistart(weak, JointSpaceVariables(straight(START, GOAL, 3)), starts=2, options=DPOptions(grid=50))
    assert res.status is cpptp.Status.INFEASIBLE_INITIAL and not res.ok
    assert res.runs == [] and "initial path" in res.message


def test_no_run_ended_ok_is_failed(arm, variables, monkeypatch):
    """Every run's NLopt stops on an exception of the objective: FAILED, each run saying so."""
    from cpptp.ptp.nlopt_search import Search

    def broken(self, theta, grad):
        raise RuntimeError("objective broke")

    monkeypatch.setattr(Search, "objective", broken)
    res = multistart(arm, variables, starts=1, seed=0, options=DPOptions(grid=50), max_evaluations=5,
                     final_grid=None)
    assert isinstance(res, cpptp.MultiStartResult) and res.status is cpptp.Status.FAILED and not res.ok
    assert [r.status for r in res.runs] == [cpptp.Status.FAILED] * 2
    assert [r.solver_status for r in res.runs] == ["FORCED_STOP"] * 2
    assert res.optima == []
    assert res.best.status is cpptp.Status.FAILED and res.best.solver_status == "FORCED_STOP"
    assert "(0 converged, 0 stopped at their evaluation budget, 2 failed)" in res.message
    assert res.message.endswith("; 0 distinct optima")


@pytest.mark.parametrize("kwargs, match", [
    (dict(starts=-1), "starts"), (dict(starts=1.5), "starts"), (dict(seed=-2), "seed"),
    (dict(starts=0, include_initial=False), "starts >= 1"), (dict(executor="pool"), "executor"),
    (dict(optimum_relative_tolerance=2.0), "optimum_relative_tolerance"),
])
def test_bad_arguments_name_themselves(arm, variables, kwargs, match):
    with pytest.raises(CpptpValueError, match=match):
        multistart(arm, variables, **kwargs)
