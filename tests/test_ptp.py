"""Point-to-point search by moving intermediate points (seed 002, section 3)."""

import math

import numpy as np
import pytest

from cpptp import CpptpValueError, Status
from cpptp.cp import DPOptions, solve
from cpptp.paths import JointPath, TaskPath
from cpptp.ptp import (Algorithm, JointSpaceVariables, PtPProblem, SphereObstacle, TaskSpaceVariables,
                       path_frames)
from cpptp.ptp import solve as ptp_solve
from cpptp.robots import Planar2DoF, load

START = np.array([-5.0, -4.0])
GOAL = np.array([math.pi / 2, 0.0])


def straight(a, b, k):
    return np.array([a + (b - a) * f for f in np.linspace(0, 1, k)])


@pytest.fixture(scope="module")
def arm():
    return Planar2DoF()


def test_joint_space_search_is_faster_and_admissible(arm):
    variables = JointSpaceVariables(straight(START, GOAL, 4), lower=-1.0, upper=1.0)
    res = ptp_solve(arm, variables, options=DPOptions(grid=300), max_evaluations=150)
    assert res.ok, res.message
    assert res.duration < res.initial_duration * (1 - 1e-3)
    # the returned motion is what it claims: re-solve the path independently
    again = solve(arm, JointPath(res.points), options=DPOptions(grid=300))
    assert again.duration == pytest.approx(res.search_duration, rel=1e-12)
    # the motion handed out is that path re-solved on the fine grid, and says so
    fine = solve(arm, JointPath(res.points), options=DPOptions(grid=1000))
    assert res.final_grid == 1000 and res.cp.s.size == 1001 and res.search_cp.s.size == 301
    assert fine.duration == pytest.approx(res.duration, rel=1e-12)
    assert res.trajectory.duration == pytest.approx(res.duration, rel=1e-12)
    assert res.trajectory.audit(arm, dt=None, tolerance=1e-6).ok
    # end points fixed, theta within bounds
    np.testing.assert_array_equal(res.points[0], START)
    np.testing.assert_array_equal(res.points[-1], GOAL)
    assert np.all(res.theta >= variables.lower) and np.all(res.theta <= variables.upper)
    assert res.evaluations == res.history.size + 1
    assert res.history.min() == pytest.approx(res.search_cost)


def test_infeasible_paths_get_a_graded_finite_penalty():
    weak = Planar2DoF(max_torque=600.0)
    variables = JointSpaceVariables(straight(START, GOAL, 3), lower=-3.0, upper=3.0)
    problem = PtPProblem(weak, variables, options=DPOptions(grid=200))
    assert problem.initial.feasible
    costs = []
    for theta in ([-3.0, 3.0], [-3.0, 2.5], [-2.8, 3.0]):   # found infeasible by experiment
        ev = problem.evaluate(theta)
        assert not ev.feasible and ev.reason
        costs.append(ev.cost)
    assert np.all(np.isfinite(costs))
    assert min(costs) >= 10 * problem.initial.cost          # above any feasible cost
    assert len(set(np.round(costs, 9))) == 3                # graded, not one constant
    # the cache returns the same evaluation without a new solve
    n = len(problem.history)
    assert problem.evaluate([-3.0, 3.0]).cost == costs[0] and len(problem.history) == n


def test_infeasible_initial_path_is_a_status(arm):
    weak = Planar2DoF(max_torque=100.0)
    res = ptp_solve(weak, JointSpaceVariables(straight(START, GOAL, 3)), options=DPOptions(grid=100))
    assert res.status is Status.INFEASIBLE_INITIAL and not res.ok
    assert "initial path" in res.message


def test_results_carry_the_one_status_and_nlopts_code_name(arm):
    variables = JointSpaceVariables(straight(START, GOAL, 4), lower=-1.0, upper=1.0)
    converged = ptp_solve(arm, variables, options=DPOptions(grid=60), max_evaluations=150, final_grid=None)
    assert converged.status is Status.OK and converged.ok
    assert converged.trajectory.joint_names == arm.joint_names and converged.trajectory.robot_name == arm.name
    assert converged.solver_status in ("FTOL_REACHED", "XTOL_REACHED") and "tolerance reached" in converged.message
    budget = ptp_solve(arm, variables, options=DPOptions(grid=60), max_evaluations=5, final_grid=None)
    assert budget.status is Status.MAX_EVALUATIONS and budget.ok
    assert budget.solver_status == "MAXEVAL_REACHED" and "evaluation budget spent" in budget.message
    # no path keeps clear of an obstacle around the whole workspace: NLopt ran, the status says so
    everywhere = SphereObstacle(center=[0.0, 0.0], radius=100.0)
    blocked = ptp_solve(arm, variables, options=DPOptions(grid=60), max_evaluations=5, final_grid=None,
                        obstacles=everywhere)
    assert blocked.status is Status.CONSTRAINT_VIOLATED and not blocked.ok
    assert type(blocked.solver_status) is str and blocked.solver_status
    assert "no evaluated path kept the safety distance" in blocked.message
    # the initial path has no profile: NLopt did not run
    weak = ptp_solve(Planar2DoF(max_torque=100.0), variables, options=DPOptions(grid=60))
    assert weak.status is Status.INFEASIBLE_INITIAL and weak.solver_status == "" and not weak.ok


def test_a_search_stopped_by_an_exception_in_its_objective_failed(arm, monkeypatch):
    """NLopt stops on an exception of the objective (its FORCED_STOP); the result is FAILED, and says why."""
    from cpptp.ptp.nlopt_search import Search

    def broken(self, theta, grad):
        raise RuntimeError("objective broke")

    monkeypatch.setattr(Search, "objective", broken)
    variables = JointSpaceVariables(straight(START, GOAL, 3))
    res = ptp_solve(arm, variables, options=DPOptions(grid=60), max_evaluations=5, final_grid=None)
    assert res.status is Status.FAILED and not res.ok
    assert res.solver_status == "FORCED_STOP"
    assert res.message == "NLopt stopped: RuntimeError: objective broke"
    np.testing.assert_array_equal(res.theta, variables.initial)     # the initial path is handed out


def test_planar_task_space_with_an_obstacle():
    arm = Planar2DoF()
    q0 = np.array([0.3, 1.2])
    q1 = np.array([1.6, 0.6])
    p0, p1 = arm.pose(q0), arm.pose(q1)
    poses = straight(p0, p1, 4)
    mid = 0.5 * (p0 + p1)
    obstacle = SphereObstacle(center=mid, radius=0.05)
    variables = TaskSpaceVariables(poses, arm, q0, normal=(-0.25, 0.25))
    assert variables.size == 2
    res = ptp_solve(arm, variables, options=DPOptions(grid=200), max_evaluations=120, obstacles=[obstacle],
                   safety_distance=0.05)
    assert res.ok, res.message
    # clearance checked independently on the joint motion at 1 ms
    fine = res.trajectory.resample(1e-3)
    hand = np.array([arm.hand_position(q) for q in fine.q])
    assert obstacle.distance(hand).min() >= 0.05 - 2e-3
    assert res.min_clearance >= -1e-5
    assert res.trajectory.audit(arm, dt=None, tolerance=1e-6).ok


def test_path_frames_are_orthonormal():
    ur5 = load("ur5")
    qa = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
    qb = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])
    path = TaskPath(straight(ur5.pose(qa), ur5.pose(qb), 4), ur5, qa)
    t, n, b = path_frames(path, np.array([0.3, 0.6]))
    for k in range(2):
        frame = np.stack([t[k], n[k], b[k]])
        np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-12)
    direction = ur5.pose(qb)[:3] - ur5.pose(qa)[:3]
    np.testing.assert_allclose(t[0], direction / np.linalg.norm(direction), atol=1e-9)


@pytest.mark.slow
def test_ur5_moves_away_from_the_wrist_singularity():
    """Seed 002 section 4.1: the straight line passes near q5 = 0; PtP shortens it."""
    ur5 = load("ur5")
    qa = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
    qb = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])
    poses = straight(ur5.pose(qa), ur5.pose(qb), 4)
    variables = TaskSpaceVariables(poses, ur5, qa, normal=(-0.2, 0.2), binormal=(-0.2, 0.2),
                                   angles=(-0.3, 0.3))
    res = ptp_solve(ur5, variables, options=DPOptions(grid=300), max_evaluations=150)
    assert res.ok, res.message
    assert res.duration < 0.95 * res.initial_duration
    s = np.linspace(0, 1, 201)
    wrist_initial = np.abs(res.initial_cp.trajectory.q[:, 4]).min()
    wrist_best = np.abs(res.path.q(s)[:, 4]).min()
    assert wrist_best > wrist_initial
    assert res.trajectory.audit(ur5, dt=None, tolerance=1e-6).ok
    # the end poses are kept
    np.testing.assert_allclose(ur5.pose(res.path.q(1.0))[:3], poses[-1, :3], atol=1e-9)


@pytest.mark.parametrize("kwargs, match", [
    ({"lower": 0.1}, "lower"), ({"upper": -0.1}, "upper"),
])
def test_bad_bounds(kwargs, match):
    with pytest.raises(CpptpValueError, match=match):
        JointSpaceVariables(straight(START, GOAL, 3), **kwargs)


def test_bad_options(arm):
    v = JointSpaceVariables(straight(START, GOAL, 3))
    with pytest.raises(CpptpValueError, match="algorithm"):
        ptp_solve(arm, v, algorithm="bobyqa")
    with pytest.raises(CpptpValueError, match="max_evaluations"):
        ptp_solve(arm, v, max_evaluations=0)
    with pytest.raises(CpptpValueError, match="theta"):
        v.points(np.full(v.size, 10.0))
    with pytest.raises(CpptpValueError, match="points needs at least 3"):
        JointSpaceVariables(straight(START, GOAL, 2))
    with pytest.raises(CpptpValueError, match="obstacles"):
        ptp_solve(arm, v, obstacles=[(0.0, 0.0)])
    assert Algorithm.COBYLA.value == "LN_COBYLA"


# -- regressions found in review -------------------------------------------------------

def test_coinciding_points_at_a_bound_are_penalised_not_fatal(arm):
    variables = JointSpaceVariables([[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]], lower=-1.0, upper=1.0)
    problem = PtPProblem(arm, variables, options=DPOptions(grid=100))
    ev = problem.evaluate([1.0, 0.0])            # moves point 1 onto point 2
    assert not ev.feasible and "coincide" in ev.reason
    assert ev.cost == pytest.approx(3 * problem.penalty_base)
    res = ptp_solve(arm, variables, options=DPOptions(grid=100), max_evaluations=60, initial_step=1.0)
    assert res.ok, res.message


def test_initial_path_is_solved_once(arm):
    variables = JointSpaceVariables(straight(START, GOAL, 3))
    problem = PtPProblem(arm, variables, options=DPOptions(grid=100))
    assert problem.evaluate(variables.initial) is problem.initial
    assert problem.history == []


def test_grade_ranks_paths_without_any_speed_as_worse():
    from cpptp.ptp.problem import infeasibility_grade

    weak = Planar2DoF(max_torque=300.0)
    no_speed = solve(weak, JointPath(straight(START, GOAL, 2)), options=DPOptions(grid=100))
    assert no_speed.status.name == "INFEASIBLE"
    start_only = solve(Planar2DoF(max_torque=600.0), JointPath([[0.0, 0.0], [1.0, 0.0]]), options=DPOptions(grid=100))
    assert start_only.status.name == "INFEASIBLE_START"
    assert infeasibility_grade(no_speed) > 1.0 >= infeasibility_grade(start_only)


def test_obstacle_dimension_and_bounds_are_checked(arm):
    v = JointSpaceVariables(straight(START, GOAL, 3))
    with pytest.raises(CpptpValueError, match="coordinates"):
        PtPProblem(arm, v, obstacles=[SphereObstacle([0.0, 0.0, 1.0], 0.1)])
    with pytest.raises(CpptpValueError, match="radius"):
        SphereObstacle([0.0, 0.0], "big")
    with pytest.raises(CpptpValueError, match="zero width"):
        ptp_solve(arm, JointSpaceVariables(straight(START, GOAL, 3), lower=0.0, upper=0.0))


# -- issue 7: never slower than the initial path, feasible, deterministic, above the OCP ----------

#: The DP's audit at 1 ms on the seed arm at N = 1000 is 1.0000033 (docs/cp.md): limits are
#: met at the grid points and overshot between them by the curvature of q(s) only.
AUDIT_1MS_RTOL = 1e-4


def test_never_slower_than_the_initial_path_feasible_and_deterministic(arm):
    variables = JointSpaceVariables(straight(START, GOAL, 4), lower=-1.0, upper=1.0)
    a = ptp_solve(arm, variables, options=DPOptions(grid=200), final_grid=600, max_evaluations=60)
    b = ptp_solve(arm, variables, options=DPOptions(grid=200), final_grid=600, max_evaluations=60)
    assert a.ok, a.message
    np.testing.assert_array_equal(a.theta, b.theta)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.duration == b.duration and a.evaluations == b.evaluations
    # on the search grid and on the final grid
    assert a.search_duration <= a.initial_duration
    initial_fine = solve(arm, JointPath(straight(START, GOAL, 4)), options=DPOptions(grid=600))
    assert a.duration <= initial_fine.duration
    audit = a.trajectory.audit(arm, dt=1e-3, tolerance=AUDIT_1MS_RTOL)
    assert audit.ok, str(audit)


def test_a_start_elsewhere_is_searched_from_there(arm):
    variables = JointSpaceVariables(straight(START, GOAL, 4), lower=-1.0, upper=1.0)
    start = np.array([0.5, -0.5, 0.2, 0.3])
    res = ptp_solve(arm, variables, options=DPOptions(grid=100), final_grid=None, max_evaluations=5, start=start)
    problem = PtPProblem(arm, variables, options=DPOptions(grid=100))
    assert res.history[0] == pytest.approx(problem.evaluate(start).cost, rel=1e-12)
    assert res.final_grid is None and res.cp is res.search_cp
    with pytest.raises(CpptpValueError, match="theta"):
        ptp_solve(arm, variables, start=np.full(4, 3.0))
    with pytest.raises(CpptpValueError, match="final_grid"):
        ptp_solve(arm, variables, final_grid=0)


#: How far a PtP duration may lie below the OCP's minimum time and still be consistent.
#: The free-motion OCP is a lower bound for any path; both figures carry discretisation
#: error: Legendre collocation moves 0.02 % from N = 50 to 100 (2.17346 -> 2.17300 s,
#: docs/ocp.md), and the DP converges from above (2.235864 s at N = 1000, 2.234177 s at
#: 5000, docs/cp.md) and holds its limits between grid points too.
#: 0.1 % is five times the larger of these.
DISCRETISATION_RTOL = 1e-3


@pytest.mark.slow
def test_best_ptp_is_not_below_the_best_ocp_minimum_time(arm):
    from cpptp import ocp
    from cpptp.ptp import multistart

    best_ocp = ocp.solve(arm, ocp.MinimumTime(START, GOAL), ocp.Collocation(100))
    assert best_ocp.ok, best_ocp.message
    assert best_ocp.duration == pytest.approx(2.1730, abs=5e-4)     # optimum A of docs/ocp.md
    variables = JointSpaceVariables(straight(START, GOAL, 5), lower=-2.5, upper=2.5)
    res = multistart(arm, variables, starts=4, seed=0, max_evaluations=150)
    assert res.ok, res.message
    for run in res.runs:
        assert run.search_duration >= best_ocp.duration * (1 - DISCRETISATION_RTOL)
    assert res.best.duration >= best_ocp.duration * (1 - DISCRETISATION_RTOL)
    assert res.best.trajectory.audit(arm, dt=1e-3, tolerance=AUDIT_1MS_RTOL).ok


def test_progress_bars_count_the_solves_and_runs_on_stderr(capsys):
    """progress=True: a tqdm bar on stderr per PtP search and multi-start; the result is unchanged."""
    import math as _math

    from cpptp.cp import DPOptions
    from cpptp.ptp import JointSpaceVariables, multistart
    from cpptp.ptp import solve as ptp_solve
    from cpptp.robots import Planar2DoF

    arm = Planar2DoF()
    points = np.array([[-5.0, -4.0], [-3.0, -2.5], [-1.0, -1.0], [_math.pi / 2, 0.0]])
    variables = JointSpaceVariables(points, lower=-0.5, upper=0.5)
    options = DPOptions(grid=100)
    quiet = ptp_solve(arm, variables, options, max_evaluations=12, final_grid=None)
    capsys.readouterr()
    loud = ptp_solve(arm, variables, options, max_evaluations=12, final_grid=None, progress=True)
    err = capsys.readouterr().err
    assert "PtP search" in err and "/12 " in err      # one tick per DP solve of the budget
    assert loud.duration == quiet.duration and loud.evaluations == quiet.evaluations
    multi = multistart(arm, variables, starts=2, seed=1, options=options, max_evaluations=8, final_grid=None,
                       progress=True)
    err = capsys.readouterr().err
    assert "multi-start" in err and "/3 " in err      # one tick per run: the initial path and 2 starts
    assert multi.ok
