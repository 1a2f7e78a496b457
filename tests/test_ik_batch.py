"""Batched Newton IK (`paths.ik_batch.newton_ik_batch`) against `newton_ik` point by point."""

import numpy as np
import pytest

from cpptp.paths.ik import kinematics, newton_ik
from cpptp.paths.ik_batch import newton_ik_batch
from cpptp.rotations import matrices_from_cardan
from cpptp.robots import Planar2DoF, load


def _targets(robot, q):
    poses = np.array([robot.pose(qk) for qk in q])
    if robot.task_dim == 6:
        return poses[:, :3], matrices_from_cardan(poses[:, 3:])
    return poses[:, :2], None


@pytest.mark.parametrize("name", ["ur5", "planar"])
def test_batched_newton_gives_every_point_the_numbers_of_newton_ik(name):
    robot = load("ur5") if name == "ur5" else Planar2DoF()
    rng = np.random.default_rng(3)
    n = robot.n_dof
    q_true = rng.uniform(-2.0, 2.0, (40, n))
    pos, rot = _targets(robot, q_true)
    # near guesses (one or two steps), far ones (step limit, line search), and unreachable targets
    guess = q_true + np.concatenate([rng.normal(0, 1e-4, (15, n)), rng.normal(0, 0.8, (25, n))])
    pos = pos.copy()
    pos[-3:] *= 10.0
    kin = kinematics(robot)
    batch = newton_ik_batch(kin, pos, rot, guess, tolerance=1e-12, max_iter=20)
    for k in range(len(guess)):
        one = newton_ik(robot, pos[k], None if rot is None else rot[k], guess[k], tolerance=1e-12,
                        max_iter=20, kin=kin)
        assert np.array_equal(batch.q[k], one.q)
        assert batch.ok[k] == one.ok and batch.residual[k] == one.residual
        assert batch.iterations[k] == one.iterations
        assert np.array_equal(batch.jacobian[k], one.jacobian)
    assert batch.ok[:15].all() and not batch.ok[-3:].any()
    assert batch.iterations.max() > 2        # the far guesses took the long way


def test_batched_newton_with_nothing_to_do_returns_the_guess():
    robot = load("ur5")
    q = np.array([[-0.6, -1.3, 1.6, -1.8, 0.3, 0.0]])
    pos, rot = _targets(robot, q)
    res = newton_ik_batch(kinematics(robot), pos, rot, q, tolerance=1e-9)
    assert res.ok.all() and res.iterations.tolist() == [0] and np.array_equal(res.q, q)
