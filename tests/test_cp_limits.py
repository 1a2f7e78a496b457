"""Limits between grid points and joint position limits (issue 9, sections 1 and 2)."""

import math

import numpy as np
import pytest

import cpptp
from cpptp import Status
from cpptp.cp import DPOptions, LimitEnforcement, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF

SEED_START = np.array([-5.0, -4.0])
SEED_GOAL = np.array([math.pi / 2, 0.0])
GRID_ONLY = LimitEnforcement.GRID_POINTS
#: Largest t_e cost of holding the limits between grid points against the
#: grid-point-only profile at N = 1000 on these cases (docs/cp.md).
THROUGHOUT_COST_N1000 = 1e-3


@pytest.fixture(scope="module")
def ur5_path():
    rng = np.random.default_rng(5)
    return JointPath(rng.uniform(-2.0, 2.0, size=(5, 6)))


@pytest.mark.parametrize("case", ["seed", "ur5"])
def test_grid_point_only_profiles_overshoot_between_grid_points(case, request):
    """The old scheme: exact at the grid points, over a limit in between by less as N grows."""
    robot = request.getfixturevalue("arm" if case == "seed" else "ur5")
    path = request.getfixturevalue("seed_path" if case == "seed" else "ur5_path")
    overshoot = []
    for N in (250, 1000):
        res = solve(robot, path, options=DPOptions(grid=N, enforcement=GRID_ONLY))
        assert res.ok, res.message
        grid_audit = res.trajectory.audit(robot, dt=None, tolerance=1e-6)
        assert grid_audit.ok, str(grid_audit)
        fine = res.trajectory.audit(robot, dt=1e-3, tolerance=5e-3)
        assert not res.trajectory.audit(robot, dt=1e-3).ok     # measured: 1.00007 (seed), 1.006 (UR5) at N = 250
        overshoot.append(fine.worst_ratio - 1.0)
        assert np.all(res.x <= res.mvc * (1 + 1e-9))
        # at least one limit is active (time-optimal: bang-bang), i.e. not trivially slow
        assert grid_audit.worst_ratio > 1 - 1e-6
    assert 0 < overshoot[1] < overshoot[0]


@pytest.mark.parametrize("N", [250, 1000])
@pytest.mark.parametrize("case", ["seed", "ur5"])
def test_limits_hold_between_grid_points(case, N, request):
    """The default: the audit passes at its default tolerance at 1 ms and at 0.1 ms."""
    robot = request.getfixturevalue("arm" if case == "seed" else "ur5")
    path = request.getfixturevalue("seed_path" if case == "seed" else "ur5_path")
    res = solve(robot, path, options=DPOptions(grid=N))
    assert res.ok, res.message
    for dt in (1e-3, 1e-4):
        audit = res.trajectory.audit(robot, dt=dt)
        assert audit.ok, str(audit)
    assert audit.worst_ratio > 1 - 1e-3          # still time-optimal: a limit is active
    assert res.stats.interior_ratio <= 1 + 1e-9
    assert np.all(res.x <= res.mvc * (1 + 1e-9))
    grid_only = solve(robot, path, options=DPOptions(grid=N, enforcement=GRID_ONLY))
    assert 1.0 <= res.duration / grid_only.duration < (1 + 2e-2 if N == 250 else 1 + THROUGHOUT_COST_N1000)


def test_limits_hold_between_grid_points_with_friction_and_acceleration_limits(seed_path):
    robot = Planar2DoF(viscous=[80.0, 40.0], coulomb=[20.0, 10.0], max_joint_acceleration=[8.0, 12.0])
    path = JointPath([[-2.0, -1.0], [0.5, 1.0], [1.5, -0.5], [0.0, 0.3]])
    for grid in (60, 400):
        res = solve(robot, path, options=DPOptions(grid=grid))
        assert res.ok, res.message
        audit = res.trajectory.audit(robot, dt=2e-4)
        assert audit.ok, str(audit)
        assert not solve(robot, path, options=DPOptions(grid=grid, enforcement=GRID_ONLY)).trajectory.audit(robot, dt=2e-4).ok


def test_joint_leaving_its_range_is_infeasible_before_any_dp(seed_path):
    """Issue 9 section 2: (-5, -4) -> (pi/2, 0) with the range [-1, 1] used to be OK."""
    robot = Planar2DoF(lower_position=-1.0, upper_position=1.0)
    res = solve(robot, seed_path, options=DPOptions(grid=500))
    assert res.status is Status.INFEASIBLE_POSITION and not res.ok
    assert res.fail_s == 0.0 and res.trajectory is None and np.isnan(res.duration)
    assert res.stats.rounds == 0 and res.stats.evaluations == 0
    for text in ("s = 0", "joint 0", "q = -5", "lower_position -1"):
        assert text in res.message, res.message
    # inside the range: unchanged
    assert solve(Planar2DoF(lower_position=-6.0, upper_position=6.0), seed_path, options=DPOptions(grid=200)).ok


def test_joint_leaving_its_range_between_grid_points_is_found():
    """q0(s) = 4 s (1 - s) peaks at 1 at s = 0.5, where no grid point lies."""
    path = JointPath([[0.0, 0.0], [1.0, 0.5], [0.0, 1.0]])
    robot = Planar2DoF(lower_position=-3.0, upper_position=[0.95, 3.0])
    grid = [0.0, 0.3, 0.7, 1.0]
    assert np.all(path.q(np.array(grid))[:, 0] < 0.95)
    res = solve(robot, path, options=DPOptions(grid=grid))
    assert res.status is Status.INFEASIBLE_POSITION
    assert res.fail_s == pytest.approx(0.5, abs=1e-6)
    assert "joint 0" in res.message and "upper_position 0.95" in res.message


def test_enforcement_must_be_a_member():
    with pytest.raises(cpptp.CpptpValueError, match="enforcement"):
        solve(Planar2DoF(), JointPath([SEED_START, SEED_GOAL]), options=DPOptions(grid=50, enforcement="grid_points"))


def test_ptp_penalises_a_path_that_leaves_the_joint_range():
    """Issue 9 section 2: moved points that push a joint out of its range cost a penalty."""
    from cpptp.ptp import JointSpaceVariables, PtPProblem

    robot = Planar2DoF(lower_position=[-5.2, -4.2], upper_position=[1.7, 0.5])
    points = np.linspace(SEED_START, SEED_GOAL, 4)
    problem = PtPProblem(robot, JointSpaceVariables(points, lower=-3.0, upper=3.0), options=DPOptions(grid=100))
    assert problem.initial.feasible
    inside = problem.evaluate(np.zeros(4))
    # the second intermediate point's joint 1 moved +2.5 rad: q1 = -1.33 + 2.5 > 0.5 there
    theta = np.zeros(4)
    theta[3] = 2.5
    out = problem.evaluate(theta)
    assert not out.feasible and out.cp.status is Status.INFEASIBLE_POSITION
    assert np.isfinite(out.cost) and out.cost > 10 * inside.cost


def test_limits_hold_between_grid_points_on_a_task_space_path():
    """The midpoints of a TaskPath come from its own IK continuation, like its grid points."""
    from cpptp.paths import TaskPath

    arm = Planar2DoF()
    q0 = np.array([0.3, 1.2])
    poses = np.array([arm.pose(q0), [0.2, 0.6], [-0.3, 0.5], [-0.5, 0.2], [-0.4, -0.1]])
    path = TaskPath(poses, arm, q0)
    res = solve(arm, path, options=DPOptions(grid=200))
    assert res.ok, res.message
    assert res.trajectory.audit(arm, dt=1e-3).ok
    grid_only = solve(arm, path, options=DPOptions(grid=200, enforcement=GRID_ONLY))
    assert not grid_only.trajectory.audit(arm, dt=1e-3).ok       # measured 1.000023
    assert 1.0 <= res.duration / grid_only.duration < 1 + 1e-4   # measured 8e-6


@pytest.mark.parametrize("N", [50, 51])
def test_coulomb_jump_at_a_reversal_gets_its_margin(N):
    """Joint 1 reverses at s = 0.5: its Coulomb torque jumps by up to 2 r = 300 of 400 Nm.

    N = 50 puts the reversal on a grid point, where the joint stands still (no
    Coulomb torque at the grid point; -r right after it: grid-point-only 1.374);
    N = 51 puts it inside an interval.
    """
    robot = Planar2DoF(coulomb=[0.0, 150.0], max_torque=[3000.0, 400.0])
    path = JointPath([[-1.0, -0.5], [0.0, 1.0], [1.0, -0.5]])
    grid_only = solve(robot, path, options=DPOptions(grid=N, enforcement=GRID_ONLY))
    assert grid_only.trajectory.audit(robot, dt=1e-4).worst_ratio > (1.3 if N == 50 else 1.0)
    res = solve(robot, path, options=DPOptions(grid=N))
    assert res.ok, res.message
    audit = res.trajectory.audit(robot, dt=1e-4)
    assert audit.ok, str(audit)
