"""One result protocol: every solver's result on the seed task has the same fields and types.

Seed task: the seed arm from (−5, −4) to (π/2, 0), at rest at both ends.
The reference solvers (toppra, the convex programme) answer the same way.
There are no deprecated names before the first release: an old name is an
error (a TypeError for a keyword, a TaskFileError for a task file's key).
"""

from __future__ import annotations

import dataclasses
import enum
import inspect
import math
import pickle
import warnings

import numpy as np
import pytest

import cpptp
from cpptp import cp, ptp
from cpptp.cp import DPOptions
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
#: Small searches: the protocol is about the result's shape, not its optimality.
SEARCH = dict(options=DPOptions(grid=60), final_grid=200, max_evaluations=12)


@pytest.fixture(scope="module")
def arm():
    return Planar2DoF()


@pytest.fixture(scope="module")
def seed_path():
    return JointPath([START, GOAL])


@pytest.fixture(scope="module")
def variables():
    return ptp.JointSpaceVariables(np.linspace(START, GOAL, 4))


def check_protocol(res, arm, *, audit=True):
    """The fields of cpptp.Result with consistent types, and an audit of the motion."""
    assert isinstance(res, cpptp.Result)
    assert isinstance(res.status, enum.Enum)
    assert isinstance(res.status.ok, bool)
    assert isinstance(res.ok, bool) and res.ok == res.status.ok
    assert isinstance(res.message, str) and res.message
    assert type(res.duration) is float and type(res.cost) is float
    assert type(res.timing) is cpptp.Timing
    parts = [res.timing.build, res.timing.setup, res.timing.solve]
    assert all(type(v) is float and v >= 0.0 for v in parts + [res.timing.total])
    assert res.timing.total >= max(parts)
    assert res.timing.solve > 0.0 and res.timing.total > 0.0
    if res.ok:
        assert isinstance(res.trajectory, cpptp.Trajectory)
        assert res.duration == pytest.approx(res.trajectory.duration, rel=1e-9)
        assert math.isfinite(res.cost)
        if audit:
            assert res.trajectory.audit(arm, dt=1e-3).worst_ratio <= 1.0 + 1e-3
    else:
        assert res.trajectory is None or isinstance(res.trajectory, cpptp.Trajectory)


def test_timing_rejects_negative_and_non_numbers():
    assert cpptp.Timing(build=1, setup=0.5, solve=2, total=4).build == 1.0
    for bad in (dict(solve=-1.0), dict(total=float("nan")), dict(setup=True), dict(build="1")):
        with pytest.raises(cpptp.CpptpValueError, match=f"Timing.{next(iter(bad))}"):
            cpptp.Timing(**bad)


def test_cp_result(arm, seed_path):
    res = cp.solve(arm, seed_path, DPOptions(grid=300))
    check_protocol(res, arm)
    assert res.ok and res.timing.build == 0.0 and res.timing.setup > 0.0
    assert res.options.grid == 300 and res.options.levels == 0
    assert res.trajectory.energy(dt=1e-3) > 0
    infeasible = cp.solve(Planar2DoF(max_torque=100.0), seed_path, DPOptions(grid=100))
    check_protocol(infeasible, arm)
    assert not infeasible.ok and infeasible.trajectory is None and math.isnan(infeasible.cost)


def test_cp_sections_result(arm):
    from cpptp.paths import WaypointPath

    stops = WaypointPath([START, 0.5 * (START + GOAL) + [0.3, -0.3], GOAL], max_deviation=0.0)
    res = cp.solve_sections(arm, stops, DPOptions(grid=200))
    check_protocol(res, arm)
    assert res.ok and len(res.sections) == 2 and res.solver_status == ""
    infeasible = cp.solve_sections(Planar2DoF(max_torque=100.0), stops, DPOptions(grid=100))
    check_protocol(infeasible, arm)
    assert not infeasible.ok and infeasible.trajectory is None and math.isnan(infeasible.cost)


def test_cp_solve_refuses_unknown_keywords_and_options_of_another_type(arm, seed_path):
    with pytest.raises(cpptp.CpptpValueError, match="gird = 80 is not a keyword it takes; it takes robot, path, options"):
        cp.solve(arm, seed_path, gird=80)
    with pytest.raises(cpptp.CpptpValueError, match=r"options = 80 must be a cpptp\.cp\.DPOptions"):
        cp.solve(arm, seed_path, 80)


def test_ptp_results(arm, variables):
    single = ptp.solve(arm, variables, **SEARCH)
    check_protocol(single, arm)
    assert single.ok and single.options.grid == 60 and single.cp.s.size == 201
    assert single.timing.total >= single.final_solve_time > 0.0
    assert type(single.status) is cpptp.Status and type(single.solver_status) is str and single.solver_status
    multi = ptp.multistart(arm, variables, starts=1, seed=0, **SEARCH)
    check_protocol(multi, arm)
    assert multi.ok and multi.cost <= single.cost * (1 + 1e-9)
    assert multi.timing.total >= multi.run_timing.runs > 0.0
    assert type(multi) is cpptp.MultiStartResult and type(multi.status) is cpptp.Status
    assert type(multi.run_timing) is ptp.MultiStartTiming and all(type(o) is cpptp.Optimum for o in multi.optima)
    for run in multi.runs:
        assert type(run.status) is cpptp.Status and type(run.solver_status) is str and run.solver_status


def test_ptp_passes_the_dp_options_unchanged(arm, variables):
    options = DPOptions(grid=50, energy_weight=0.5, levels=8, relative_tolerance=1e-6)
    problem = ptp.PtPProblem(arm, variables, options)
    assert problem.options is options
    assert problem.initial.cp.options.energy_weight == 0.5 and problem.initial.cp.options.levels == 8
    assert problem.initial.cp.s.size == 51
    # grid None: the search grid
    assert ptp.PtPProblem(arm, variables, DPOptions(energy_weight=0.5)).options.grid == ptp.SEARCH_GRID


def test_ptp_multistart_without_options_searches_on_the_search_grid(arm, variables):
    res = ptp.multistart(arm, variables, starts=0, final_grid=None, max_evaluations=4,
                         optimum_relative_tolerance=0.01, options=None)
    assert res.ok and res.best.options.grid == ptp.SEARCH_GRID


def test_ocp_result(arm):
    ocp = pytest.importorskip("cpptp.ocp")
    res = ocp.solve(arm, ocp.MinimumTime(start=START, goal=GOAL), ocp.MultipleShooting(40))
    check_protocol(res, arm, audit=False)   # 40 held-torque intervals: audited in test_ocp_seed
    assert res.ok and res.timing.build > 0.0
    assert res.duration == pytest.approx(2.2, abs=0.2)
    multi = ocp.multistart(arm, ocp.MinimumTime(start=START, goal=GOAL), ocp.MultipleShooting(20), starts=1)
    check_protocol(multi, arm, audit=False)
    assert multi.cost == multi.best.cost and multi.timing.total >= multi.timing.build
    assert type(res.status) is cpptp.Status and res.solver_status == "Solve_Succeeded"
    assert type(multi) is cpptp.MultiStartResult and type(multi.status) is cpptp.Status
    assert all(type(o) is cpptp.Optimum for o in multi.optima)
    for run in multi.runs:
        assert type(run.status) is cpptp.Status and type(run.solver_status) is str and run.solver_status


def test_mpc_result(arm):
    mpc = pytest.importorskip("cpptp.mpc")
    nmpc = mpc.NMPC(arm, target=GOAL, solver=mpc.RealTimeIteration())
    run = mpc.simulate_closed_loop(nmpc, arm, START, 0.2, progress=False, prepare=True)
    check_protocol(run, arm, audit=False)   # a 0.2 s piece of the loop, not a motion to the goal
    assert run.duration == pytest.approx(0.2)
    assert run.timing.setup > 0.0 and run.timing.solve == pytest.approx(float(np.sum(run.solve_time)))
    assert run.cost == pytest.approx(float(np.sum(run.stage_cost)))
    assert isinstance(run.trajectory, cpptp.Trajectory)
    assert type(run.status) is cpptp.Status and run.solver_status == ""
    assert all(type(s) is cpptp.Status for s in run.step_status)
    assert all(type(s) is str and s for s in run.step_solver_status)


def test_toppra_result(arm, seed_path):
    pytest.importorskip("toppra")
    from cpptp.reference import toppra_solve

    res = toppra_solve(arm, seed_path, grid=300)
    check_protocol(res, arm)    # the audit at 1 ms also sees between toppra's grid points
    assert res.status is cpptp.Status.OK and res.cost == res.duration
    assert res.timing.build == 0.0 and res.timing.setup > 0.0
    assert res.timing.total >= res.timing.setup + res.timing.solve
    assert res.trajectory.source == "toppra" and res.trajectory.t.size == 301
    # the same time-optimal problem, limits at the grid points: the DP's optimum to its search accuracy
    dp = cp.solve(arm, seed_path, DPOptions(grid=300, enforcement=cp.LimitEnforcement.GRID_POINTS))
    assert res.duration == pytest.approx(dp.duration, rel=1e-3)
    weak = toppra_solve(Planar2DoF(max_torque=100.0), seed_path, grid=100)
    check_protocol(weak, arm)
    assert weak.status is cpptp.Status.INFEASIBLE and weak.trajectory is None
    assert math.isnan(weak.cost) and "not controllable" in weak.message


def test_convex_reference_result(arm, seed_path):
    pytest.importorskip("cvxpy")
    from cpptp.reference import convex_solve

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)   # cvxpy on Clarabel's reduced-accuracy stop
        res = convex_solve(arm, seed_path, grid=100)
        bare = convex_solve(None, None, dynamics=cp.project(arm, seed_path, 100))
    check_protocol(res, arm)
    assert res.status is cpptp.Status.OK, res.message
    assert res.timing.build == 0.0 and res.timing.setup > 0.0
    assert res.timing.total >= res.timing.setup + res.timing.solve
    assert res.trajectory.source == "convex" and res.cost == pytest.approx(res.duration, rel=1e-12)
    # without the robot and the path there is no exact motion to hand out
    assert bare.ok and bare.trajectory is None and bare.duration == pytest.approx(res.duration, rel=1e-9)
    # refused before any solve: a result with its status, and no solver time
    fast = convex_solve(arm, seed_path, grid=40, end_speed=1e3)
    assert isinstance(fast, cpptp.Result) and fast.ok is False and math.isnan(fast.cost)
    assert fast.status is cpptp.Status.INFEASIBLE and "end_speed" in fast.message and fast.trajectory is None
    assert fast.timing.solve == 0.0 and fast.timing.total >= fast.timing.setup > 0.0


def test_cp_replay_and_reference_results_carry_a_status_and_the_solvers_own_code(arm, seed_path):
    """``cpptp.Status`` on an ok and a failing case of each; ``solver_status`` a str ("" for cpptp's own)."""
    pytest.importorskip("toppra")
    pytest.importorskip("cvxpy")
    from cpptp.reference import convex_solve, toppra_solve

    weak = Planar2DoF(max_torque=100.0)     # holding the arm out on this path needs more
    dp = cp.solve(arm, seed_path, DPOptions(grid=100))
    # a plant with stiff viscous friction: RK4 at steps of up to 0.1 s is unstable for it
    replays = [cpptp.simulate(arm, dp.trajectory, dt=0.1),
               cpptp.simulate(Planar2DoF(viscous=1e5), dp.trajectory, dt=0.1)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)   # cvxpy on Clarabel's reduced-accuracy stop
        convex = [convex_solve(arm, seed_path, grid=40), convex_solve(weak, seed_path, grid=40)]
    expected = [
        (dp, cpptp.Status.OK, ""),
        (cp.solve(weak, seed_path, DPOptions(grid=100)), cpptp.Status.INFEASIBLE, ""),
        (replays[0], cpptp.Status.OK, ""),
        (replays[1], cpptp.Status.DIVERGED, ""),
        (toppra_solve(arm, seed_path, grid=100), cpptp.Status.OK, "Ok"),
        (toppra_solve(weak, seed_path, grid=100), cpptp.Status.INFEASIBLE, "FailUncontrollable"),
        (convex[0], cpptp.Status.OK, "optimal"),
        (convex[1], cpptp.Status.INFEASIBLE, "infeasible"),
    ]
    for res, status, solver_status in expected:
        assert type(res.status) is cpptp.Status and res.status is status, (type(res).__name__, res.message)
        assert type(res.solver_status) is str and res.solver_status == solver_status, type(res).__name__
        assert res.ok is status.ok


def test_results_are_built_from_keywords():
    """No positional construction left: a reordering of fields cannot silently swap values."""
    import ast
    import pathlib

    names = {"CPResult", "PtPResult", "MultiStartResult", "OCPResult", "ClosedLoopResult", "Timing",
             "StartRun", "MultiStartTiming", "CPStatistics", "ToppraResult", "ConvexResult"}
    root = pathlib.Path(cpptp.__file__).parent
    offenders = []
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", None)) in names \
                    and node.args:
                offenders.append(f"{path.relative_to(root)}:{node.lineno}")
    assert offenders == []


def test_dp_options_validate_and_replace():
    options = DPOptions(grid=100, energy_weight=1.0)
    assert options.resolved_levels == 40 and DPOptions().resolved_levels == 0
    assert options.replace(grid=200).grid == 200 and options.grid == 100
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.grid = 5
    for bad, name in ((dict(energy_weight=-1.0), "energy_weight"), (dict(levels=1), "levels"),
                      (dict(relative_tolerance=0.0), "relative_tolerance"), (dict(enforcement="throughout"),
                                                                             "enforcement"),
                      (dict(grid="100"), "grid"), (dict(levels=0, energy_weight=1.0), "levels = 0")):
        with pytest.raises(cpptp.CpptpValueError, match=name):
            DPOptions(**bad)


# -- tolerance names: the full word, qualified by what it bounds ----------------------

def test_solver_options_pass_their_tolerances_to_ipopt(arm):
    ocp = pytest.importorskip("cpptp.ocp")
    options = ocp.SolverOptions(tolerance=3e-7, acceptable_tolerance=2e-5)
    casadi = options.casadi_options(arm)
    assert casadi["ipopt.tol"] == 3e-7 and casadi["ipopt.acceptable_tol"] == 2e-5
    default = ocp.SolverOptions()
    assert default.resolved_tolerance(arm) == ocp.options.EXACT_HESSIAN_TOL   # closed form: exact Hessian


def test_inverse_kinematics_tolerance_and_ok(arm):
    from cpptp.paths import IKResult, inverse_kinematics, newton_ik

    q = np.array([0.3, 1.1])
    position, guess = arm.pose(q), q + 0.05
    res = newton_ik(arm, position, None, guess, tolerance=1e-10)
    assert res.ok is True and res.residual <= 1e-10
    assert IKResult(q=q, ok=False, residual=1.0, iterations=0).ok is False and not hasattr(res, "converged")
    np.testing.assert_allclose(inverse_kinematics(arm, position, guess, tolerance=1e-10), q, rtol=0.0, atol=1e-9)
    for function in (newton_ik, inverse_kinematics):       # the tolerance has one name
        with pytest.raises(cpptp.CpptpValueError, match="tol = 1e-10 is not a keyword it takes"):
            function(arm, *((position, None) if function is newton_ik else (position,)), guess, tol=1e-10)
    # a tolerance the iteration cannot reach: refused with the pose error, not a silent answer
    with pytest.raises(cpptp.CpptpValueError, match="did not converge"):
        inverse_kinematics(arm, position, guess, tolerance=1e-30, max_iter=3)


def test_task_path_tolerance_names(arm):
    from cpptp.paths import TaskPath

    q_start = np.array([0.1, 1.0])
    poses = [arm.pose(q_start), arm.pose([0.6, 0.8])]
    path = TaskPath(poses, arm, q_start, singular_tolerance=1e-7, ik_tolerance=1e-11)
    assert path.singular_tolerance == 1e-7 and path.ik_tolerance == 1e-11
    for short in ("singular_tol", "ik_tol"):
        with pytest.raises(cpptp.CpptpValueError, match=f"{short} = 1e-07 is not a keyword it takes"):
            TaskPath(poses, arm, q_start, **{short: 1e-7})


def test_task_file_ocp_options_take_the_new_names_only():
    from cpptp.tasks import TaskFileError, ocp_solver_options, parse_task

    data = {"name": "t", "robot": {"name": "planar2dof"}, "start": {"q": [0.1, 1.0]}, "goal": {"q": [0.6, 0.8]},
            "path": {"space": "task", "points": 3, "normal": [-0.01, 0.01]},
            "ocp": {"options": {"tolerance": 1e-6, "acceptable_tolerance": 1e-4}}}
    task = parse_task(data, "new.toml")
    pytest.importorskip("cpptp.ocp")
    options = ocp_solver_options(task)
    assert options.tolerance == 1e-6 and options.acceptable_tolerance == 1e-4
    old = parse_task(dict(data, ocp={"options": {"tol": 1e-6}}), "old.toml")
    with pytest.raises(TaskFileError, match=r"old\.toml: ocp\.options = .*tol"):
        ocp_solver_options(old)


# -- weight names: energy_weight is k_E everywhere, time_weight k_T -------------------

def test_time_energy_weights_are_named_as_the_dps(arm):
    ocp = pytest.importorskip("cpptp.ocp")
    problem = ocp.TimeEnergy(START, GOAL, time_weight=2.0, energy_weight=0.5)
    assert (problem.time_weight, problem.energy_weight) == (2.0, 0.5)
    assert ocp.TimeEnergy(START, GOAL, 2.0, 0.5).energy_weight == 0.5     # positional order: time, energy
    assert "k_E" not in repr(problem)
    assert dataclasses.replace(problem, energy_weight=3.0).energy_weight == 3.0
    assert pickle.loads(pickle.dumps(problem)).time_weight == 2.0
    assert "energy_weight" in inspect.signature(ocp.TimeEnergy).parameters
    assert "k_E" not in inspect.signature(ocp.TimeEnergy).parameters
    with pytest.raises(cpptp.CpptpValueError, match=r"time_weight = 0\.0 must be"):
        ocp.TimeEnergy(START, GOAL, time_weight=0.0)
    # the cost of eq. 6 at the guess's nodes
    terms = problem.terms(arm)
    u = np.array([100.0, -300.0])
    assert terms.lagrange(None, u) == pytest.approx(2.0 + 0.5 * float(np.sum((u / arm.limits.max_torque) ** 2)))
