"""PtP on the 7-joint Panda: TaskSpaceVariables moving the held joint at the intermediate poses (issue 20, item 2)."""

import numpy as np
import pytest

from cpptp.cp import DPOptions
from cpptp.paths import HeldJoint, TaskPath
from cpptp.ptp import TaskSpaceVariables, solve
from cpptp.robots import load

Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
#: A 0.35 m sideways tool line through four poses.
SIDEWAYS = np.array([0.0, 0.35, 0.0, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def panda():
    """The Panda without jerk or torque-rate limits (the DP does not plan with them)."""
    return load("panda", max_joint_jerk=None, max_torque_rate=None)


@pytest.fixture(scope="module")
def poses(panda):
    return np.array([panda.pose(Q0) + f * SIDEWAYS for f in np.linspace(0.0, 1.0, 4)])


def _variables(panda, poses, held_bounds):
    return TaskSpaceVariables(poses, panda, Q0, normal=(-0.05, 0.05), binormal=(-0.05, 0.05),
                              held="panda_joint3", held_bounds=held_bounds)


def test_theta_moves_the_held_joint_at_the_intermediate_poses(panda, poses):
    variables = _variables(panda, poses, (-0.3, 0.3))
    assert variables.size == 3 * 2
    np.testing.assert_array_equal(variables.lower[-2:], [-0.3, -0.3])
    initial = TaskPath(poses, panda, Q0)          # the default NullSpace() path gives the held values
    np.testing.assert_allclose(variables.held_values, initial.q(initial.s_points)[:, 2], rtol=0, atol=0)
    theta = np.array([0.0, 0.0, 0.0, 0.0, 0.2, -0.1])
    path = variables.path(theta)
    assert isinstance(path.redundancy, HeldJoint)
    np.testing.assert_allclose(path.q(path.s_points)[:, 2], variables.held_values + [0.0, 0.2, -0.1, 0.0],
                               rtol=0, atol=1e-12)
    grid_path = variables.path_for_grid(theta, 100)
    np.testing.assert_allclose(grid_path.q(path.s_points), path.q(path.s_points), rtol=0, atol=1e-10)


@pytest.mark.slow
def test_moving_the_held_joint_buys_time_over_holding_it_fixed(panda, poses):
    """The same search with the held joint on its initial values (bounds 0) and free to move ±0.3 rad."""
    search = dict(max_evaluations=400, relative_tolerance=1e-7, initial_step=0.02)
    fixed = solve(panda, _variables(panda, poses, (0.0, 0.0)), DPOptions(grid=100), **search)
    moved = solve(panda, _variables(panda, poses, (-0.3, 0.3)), DPOptions(grid=100), **search)
    assert fixed.ok and moved.ok, (fixed.message, moved.message)
    assert np.abs(moved.theta[-2:]).max() > 0.01
    assert moved.duration < 0.99 * fixed.duration
    audit = moved.trajectory.audit(panda, dt=1e-3)
    assert audit.ok, audit


def test_theta_moves_the_arm_angle_at_the_intermediate_poses(panda):
    from cpptp.paths import ArmAngle
    from test_redundant_task_path import _arm_angle

    poses = np.array([panda.pose(Q0) + f * np.array([-0.2, 0.1, 0.2, 0.0, 0.0, 0.0])
                      for f in np.linspace(0.0, 1.0, 4)])
    variables = TaskSpaceVariables(poses, panda, Q0, held=ArmAngle(0.0), held_bounds=(-0.3, 0.3))
    initial = TaskPath(poses, panda, Q0)
    np.testing.assert_allclose(variables.held_values, [_arm_angle(panda, q) for q in initial.q(initial.s_points)],
                               rtol=0, atol=1e-12)
    theta = np.zeros(variables.size)
    theta[-2:] = [0.15, -0.1]
    path = variables.path(theta)
    assert isinstance(path.redundancy, ArmAngle)
    np.testing.assert_allclose([_arm_angle(panda, q) for q in path.q(path.s_points)],
                               variables.held_values + [0.0, 0.15, -0.1, 0.0], rtol=0, atol=1e-11)
