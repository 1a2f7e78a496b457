"""Pinned intermediate points of the PtP variables: the search never moves them (issue 20, the via fix)."""

from __future__ import annotations

import numpy as np
import pytest

from cpptp.ptp import JointSpaceVariables, TaskSpaceVariables
from cpptp.robots import load

rng = np.random.default_rng(7)


def _random_theta(variables):
    return rng.uniform(variables.lower, variables.upper)


def test_joint_variables_move_only_the_free_rows():
    points = np.array([[0.0, 0.0], [0.5, 0.2], [1.0, 0.5], [1.5, 0.4], [2.0, 1.0]])
    free = JointSpaceVariables(points)
    pinned = JointSpaceVariables(points, pinned=[2])
    assert pinned.size == free.size - 2
    for _ in range(5):
        moved = pinned.points(_random_theta(pinned))
        assert np.array_equal(moved[[0, 2, 4]], points[[0, 2, 4]])
        assert np.abs(moved[[1, 3]] - points[[1, 3]]).max() > 0


@pytest.mark.parametrize("angles", [None, (-0.2, 0.2)])
def test_task_variables_leave_a_pinned_pose_and_its_held_value(angles):
    panda = load("panda")
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
    start = panda.pose(q0)
    goal = start + np.array([0.2, 0.1, 0.05, 0.0, 0.0, 0.0])
    poses = np.array([start + f * (goal - start) for f in np.linspace(0.0, 1.0, 5)])
    kwargs = {} if angles is None else {"angles": angles}
    full = TaskSpaceVariables(poses, panda, q0, held="panda_joint3", **kwargs)
    pinned = TaskSpaceVariables(poses, panda, q0, held="panda_joint3", pinned=[2], **kwargs)
    assert pinned.size == full.size * 2 // 3           # one of the three intermediate poses
    for _ in range(3):
        theta = _random_theta(pinned)
        moved = pinned.points(theta)
        assert np.array_equal(moved[2], pinned.base[2])
        assert np.abs(moved[[1, 3]] - pinned.base[[1, 3]]).max() > 0
        # the held joint's value at the pinned pose stays the initial path's
        held = pinned._options(theta, {})["redundancy"].values
        assert held[2] == pinned.held_values[2] and np.abs(held[[1, 3]] - pinned.held_values[[1, 3]]).max() > 0
    # the path through them is built (the IK along the moved poses holds the pinned one)
    path = pinned.path(np.zeros(pinned.size))
    assert np.allclose(panda.pose(path.q(path.s_points[2])), poses[2], atol=1e-9)
