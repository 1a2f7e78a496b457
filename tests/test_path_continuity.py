"""Paths say how smooth they are, and the DP refuses those whose q' or q'' jumps."""

import math

import numpy as np
import pytest

from cpptp import ptp
from cpptp.cp import DPOptions, project, solve
from cpptp.errors import CpptpValueError
from cpptp.paths import JointPath, Path, TaskPath
from cpptp.robots import Planar2DoF

CORNER3 = [[-1.0, -1.0], [0.0, 0.0], [1.0, -1.0]]
FIVE = [[-2.0, -1.0], [-1.0, 0.5], [0.0, -0.5], [1.0, 1.0], [1.5, 0.0]]


@pytest.mark.parametrize("points, degree, order, knots", [
    ([[0.0, 0.0], [1.0, 0.5]], 1, math.inf, 0),       # one straight piece
    ([[-1.0, -1.0], [0.0, 0.0], [1.0, -1.0]], 1, 0, 1),   # a polyline: one corner
    (FIVE[:3], 2, math.inf, 0),                       # one parabola
    (FIVE[:4], 2, 1, 1),
    (FIVE, 2, 1, 2),
    (FIVE, 3, 2, 1),
    (FIVE, 4, math.inf, 0),                           # m = d: one Bézier piece
    (FIVE + [[2.0, 1.0]], 4, 3, 1),
    (FIVE, 5, math.inf, 0),                           # fewer points than the degree: one polynomial
])
def test_joint_path_continuity_order_follows_degree_and_knots(points, degree, order, knots):
    path = JointPath(points, degree=degree)
    assert path.continuity_order == order
    assert path.interior_knots.size == knots
    # where the order is finite, the derivative of that order + 1 really jumps at a knot
    if knots:
        s = path.interior_knots[0]
        eps = 1e-9
        jump = path.spline.bspline.derivative(order + 1)
        assert np.abs(jump(s - eps) - jump(s + eps)).max() > 1e-3
        if order >= 1:
            smooth = path.spline.bspline.derivative(order)
            assert np.allclose(smooth(s - eps), smooth(s + eps), rtol=1e-6, atol=1e-6)


def test_task_path_has_its_task_spline_order():
    arm = Planar2DoF()
    q0 = np.array([0.3, 1.2])
    poses = np.array([arm.pose(q0), [0.2, 0.6], [-0.3, 0.5], [-0.5, 0.2], [-0.4, -0.1]])
    assert TaskPath(poses, arm, q0).continuity_order == math.inf   # 5 poses, degree 4: one piece
    assert TaskPath(poses, arm, q0, degree=2).continuity_order == 1
    assert TaskPath(poses, arm, q0, degree=3).continuity_order == 2


def test_a_path_without_a_spline_counts_as_smooth():
    class Circle(Path):
        n_dof = 2

        def _derivatives(self, s, orders):
            return [np.stack([np.cos(s + k * np.pi / 2), np.sin(s + k * np.pi / 2)], axis=1) for k in orders]

    assert Circle().continuity_order == math.inf and Circle().interior_knots.size == 0
    assert solve(Planar2DoF(), Circle(), DPOptions(grid=50)).ok


@pytest.mark.parametrize("points, degree, texts", [
    ([[-1.0, -1.0], [0.0, 0.0], [1.0, -1.0]], 1, ["degree-1 JointPath", "1 interior knot", "s = [0.5]",
                                                   "C^0", "q' jumps", "degree >= 3"]),
    (FIVE, 2, ["degree-2 JointPath", "2 interior knots", "C^1", "q'' jumps", "degree >= 3"]),
])
def test_dp_refuses_a_path_below_c2(points, degree, texts):
    arm = Planar2DoF(max_joint_acceleration=[8.0, 8.0])
    path = JointPath(points, degree=degree)
    for call in (lambda: solve(arm, path, DPOptions(grid=100)), lambda: project(arm, path, 100)):
        with pytest.raises(CpptpValueError) as exc:
            call()
        for text in texts:
            assert text in str(exc.value), str(exc.value)


def test_dp_accepts_low_degrees_that_make_one_piece():
    arm = Planar2DoF()
    assert solve(arm, JointPath([[-1.0, -1.0], [1.0, 0.0]], degree=1), DPOptions(grid=50)).ok
    res = solve(arm, JointPath(FIVE, degree=3), DPOptions(grid=100))
    assert res.ok and res.trajectory.audit(arm, dt=1e-3).ok


def test_ptp_with_degree_one_says_why():
    variables = ptp.JointSpaceVariables([[-1.0, -1.0], [0.0, 0.0], [1.0, -1.0]], degree=1)
    with pytest.raises(CpptpValueError, match=r"degree-1 JointPath .* use degree >= 3"):
        ptp.solve(Planar2DoF(), variables, DPOptions(grid=50))


def test_dp_refuses_it_with_a_reused_projection_too():
    arm = Planar2DoF()
    smooth = project(arm, JointPath(CORNER3, degree=3), 50)
    with pytest.raises(CpptpValueError, match="degree-1 JointPath"):
        solve(arm, JointPath(CORNER3, degree=1), DPOptions(grid=50), dynamics=smooth)
