"""Tests of cpptp.paths: joint-space and task-space paths, IK, rotation helpers."""

import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from cpptp.errors import CpptpValueError, PathError
from cpptp.paths import JointPath, Path, TaskPath, inverse_kinematics
from cpptp.rotations import (cardan_from_matrix, cardan_rate_matrices, cardan_rate_matrix,
                                   cardan_rate_matrix_derivative,
                                   cardan_rate_matrix_derivatives, matrices_from_cardan,
                                   matrix_from_cardan, rotation_log)
from cpptp.robots import Planar2DoF, load


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def rel_err(approx, exact):
    return np.abs(approx - exact).max() / max(np.abs(exact).max(), 1e-300)


def away_from(s, knots, gap=1e-3):
    """The parameters of ``s`` farther than ``gap`` from every knot and from the ends."""
    d = np.abs(s[:, None] - np.asarray(knots)[None, :]).min(axis=1)
    return s[(d > gap) & (s > gap) & (s < 1 - gap)]


def fd_check(path, s, knots=(), tol=1e-6, h=1e-5, orders=(1, 2, 3)):
    """Each analytic derivative against a central difference of the next-lower one."""
    s = away_from(np.asarray(s, dtype=float), list(knots) + [0.0, 1.0], gap=10 * h)
    funcs = [path.q, path.dq, path.ddq, path.dddq]
    for k in orders:
        fd = (funcs[k - 1](s + h) - funcs[k - 1](s - h)) / (2 * h)
        err = rel_err(fd, funcs[k](s))
        assert err < tol, f"order {k}: relative error {err:.3g}"


# --------------------------------------------------------------------------- JointPath

@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5])
def test_joint_path_interpolates_on_chordal_parameters(rng, degree):
    pts = rng.normal(size=(8, 3))
    path = JointPath(pts, degree=degree)
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    expect = np.concatenate([[0.0], np.cumsum(chords)]) / chords.sum()
    np.testing.assert_allclose(path.s_points, expect, rtol=0, atol=1e-15)
    assert path.s_points[0] == 0.0 and path.s_points[-1] == 1.0
    np.testing.assert_allclose(path.q(path.s_points), pts, rtol=0, atol=1e-12)
    for j, sj in enumerate(path.s_points):
        np.testing.assert_allclose(path.q(sj), pts[j], rtol=0, atol=1e-12)
    assert path.degree == degree and path.n_dof == 3 and isinstance(path, Path)


@pytest.mark.parametrize("degree", [3, 4, 5])
@pytest.mark.parametrize("n_points", [4, 6, 9])
def test_joint_path_derivatives_match_finite_differences(rng, degree, n_points):
    path = JointPath(rng.normal(size=(n_points, 2)), degree=degree)
    fd_check(path, np.linspace(0, 1, 97), knots=path.spline.bspline.t)


def test_joint_path_derivatives_are_not_trivially_zero(rng):
    path = JointPath(rng.normal(size=(6, 2)), degree=4)
    s = np.linspace(0, 1, 50)
    for f in (path.dq, path.ddq, path.dddq):
        assert np.abs(f(s)).max() > 1e-2


def test_joint_path_vectorised_and_scalar_agree(rng):
    path = JointPath(rng.normal(size=(5, 4)))
    s = np.linspace(0, 1, 23)
    q, dq, ddq = path.evaluate(s)
    assert q.shape == dq.shape == ddq.shape == (23, 4)
    np.testing.assert_array_equal(q, path.q(s))
    np.testing.assert_array_equal(dq, path.dq(s))
    np.testing.assert_array_equal(ddq, path.ddq(s))
    for k, sk in enumerate(s):
        for f, arr in ((path.q, q), (path.dq, dq), (path.ddq, ddq), (path.dddq, path.dddq(s))):
            out = f(sk)
            assert out.shape == (4,)
            np.testing.assert_allclose(out, arr[k], rtol=1e-14, atol=1e-14)
    assert path.q(np.float64(0.3)).shape == (4,)
    assert path.q(np.array(0.3)).shape == (4,)
    assert path.q([0.3]).shape == (1, 4)


def test_two_points_give_the_straight_line_at_default_degree():
    p0, p1 = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
    path = JointPath([p0, p1])
    assert path.degree == 4
    s = np.linspace(0, 1, 101)
    np.testing.assert_allclose(path.q(s), p0 + s[:, None] * (p1 - p0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(path.dq(s), np.broadcast_to(p1 - p0, (101, 2)), rtol=0, atol=1e-11)
    np.testing.assert_allclose(path.ddq(s), 0.0, atol=1e-9)
    np.testing.assert_allclose(path.dddq(s), 0.0, atol=1e-8)
    # arc length from q(0) is proportional to s
    np.testing.assert_allclose(np.linalg.norm(path.q(s) - p0, axis=1), s * np.linalg.norm(p1 - p0),
                               atol=1e-12)


def test_fewer_points_than_degree_give_the_interpolating_polynomial(rng):
    pts = rng.normal(size=(3, 2))
    path = JointPath(pts, degree=5)
    np.testing.assert_allclose(path.q(path.s_points), pts, atol=1e-12)
    s = np.linspace(0, 1, 11)
    # a parabola: constant second derivative, zero third
    np.testing.assert_allclose(path.ddq(s), np.broadcast_to(path.ddq(0.5), (11, 2)), atol=1e-9)
    np.testing.assert_allclose(path.dddq(s), 0.0, atol=1e-8)
    poly = [np.polyfit(path.s_points, pts[:, k], 2) for k in range(2)]
    np.testing.assert_allclose(path.q(s), np.stack([np.polyval(c, s) for c in poly], axis=1), atol=1e-12)


def test_degree_one_is_piecewise_linear(rng):
    pts = rng.normal(size=(4, 2))
    path = JointPath(pts, degree=1)
    sj = path.s_points
    mid = 0.5 * (sj[1] + sj[2])
    np.testing.assert_allclose(path.q(mid), 0.5 * (pts[1] + pts[2]), atol=1e-14)
    np.testing.assert_allclose(path.ddq(np.linspace(0, 1, 9)), 0.0)
    np.testing.assert_allclose(path.dddq(np.linspace(0, 1, 9)), 0.0)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pts=st.integers(2, 8).flatmap(lambda m: st.integers(1, 4).flatmap(
           lambda n: arrays(np.float64, (m, n), elements=st.floats(-10, 10, allow_nan=False, width=64)))),
       degree=st.integers(1, 6))
def test_property_random_points_are_interpolated(pts, degree):
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assume(chords.min() > 1e-2 * max(chords.max(), 1e-300) and chords.min() > 1e-3)
    path = JointPath(pts, degree=degree)
    assert np.all(np.diff(path.s_points) > 0)
    scale = max(1.0, np.abs(pts).max())
    np.testing.assert_allclose(path.q(path.s_points), pts, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(path.q(0.0), pts[0], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(path.q(1.0), pts[-1], rtol=0, atol=1e-12 * scale)


# ----------------------------------------------------------------------- bad input

@pytest.mark.parametrize("s, text", [(1.5, "1.5"), (-0.1, "-0.1"), (float("nan"), "nan"),
                                     ([0.2, 1.0 + 1e-9], "s[1]"), ([[0.1]], "shape")])
def test_s_outside_range_raises(s, text):
    path = JointPath([[0.0, 0.0], [1.0, 1.0]])
    with pytest.raises(CpptpValueError, match=re.escape(text)):
        path.q(s)
    with pytest.raises(CpptpValueError):
        path.evaluate(s)


def test_s_within_tolerance_is_clipped():
    path = JointPath([[0.0, 0.0], [1.0, 1.0]])
    np.testing.assert_array_equal(path.q(1.0 + 5e-13), path.q(1.0))
    np.testing.assert_array_equal(path.q(-5e-13), path.q(0.0))


@pytest.mark.parametrize("points, degree, texts", [
    ([1.0, 2.0, 3.0], 4, ["points", "shape"]),
    ([[1.0, 2.0]], 4, ["points", "at least 2"]),
    ([[0.0, 1.0], [1.0, float("nan")], [2.0, 0.0]], 4, ["points[(1, 1)]", "nan"]),
    ([[0.0, 1.0], [1.0, 2.0], [float("inf"), 0.0]], 4, ["points[(2, 0)]", "inf"]),
    ([[0.0, 1.0], [1.0, 2.0], [1.0, 2.0], [3.0, 0.0]], 4, ["points[1] and points[2]", "coincide"]),
    ([[0.0, 1.0], [1.0, 2.0]], 0, ["degree", "0"]),
    ([[0.0, 1.0], [1.0, 2.0]], -2, ["degree", "-2"]),
    ([[0.0, 1.0], [1.0, 2.0]], 2.5, ["degree", "2.5"]),
    ([[0.0, 1.0], [1.0, 2.0]], True, ["degree", "True"]),
    ([["a", 1.0], [1.0, 2.0]], 4, ["points", "numeric"]),
])
def test_joint_path_bad_input(points, degree, texts):
    with pytest.raises(CpptpValueError) as exc:
        JointPath(points, degree=degree)
    for t in texts:
        assert t in str(exc.value)


def test_integral_float_degree_accepted():
    assert JointPath([[0.0], [1.0]], degree=3.0).degree == 3


# ------------------------------------------------------------------ rotation helpers

def test_vectorised_cardan_helpers_match_scalar(rng):
    ang = rng.uniform(-3, 3, size=(10, 3))
    rates = rng.normal(size=(10, 3))
    mats, e, de = matrices_from_cardan(ang), cardan_rate_matrices(ang), cardan_rate_matrix_derivatives(ang, rates)
    for k in range(10):
        np.testing.assert_allclose(mats[k], matrix_from_cardan(ang[k]), atol=1e-15)
        np.testing.assert_allclose(e[k], cardan_rate_matrix(ang[k]), atol=1e-15)
        np.testing.assert_allclose(de[k], cardan_rate_matrix_derivative(ang[k], rates[k]), atol=1e-15)


def test_rotation_log(rng):
    from scipy.spatial.transform import Rotation

    vecs = [rng.normal(size=3) for _ in range(5)]
    vecs += [1e-6 * rng.normal(size=3), np.zeros(3)]
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    vecs += [(math.pi - 1e-7) * axis, (math.pi - 1e-3) * axis, math.pi * axis]
    for v in vecs:
        theta = np.linalg.norm(v)
        if theta > math.pi:
            v = v * (theta - 2 * math.pi * math.floor((theta + math.pi) / (2 * math.pi))) / theta
        rot = Rotation.from_rotvec(v).as_matrix()
        got = rotation_log(rot)
        np.testing.assert_allclose(Rotation.from_rotvec(got).as_matrix(), rot, atol=1e-12)
        assert np.linalg.norm(got) <= math.pi + 1e-12
        if np.linalg.norm(v) < math.pi - 1e-6:
            np.testing.assert_allclose(got, v, atol=1e-10)


# -------------------------------------------------------------- TaskPath, planar arm

@pytest.fixture(scope="module")
def planar():
    return Planar2DoF()


@pytest.fixture(scope="module")
def planar_path(planar):
    q0 = np.array([0.3, 1.2])
    poses = np.array([planar.pose(q0), [0.2, 0.6], [-0.3, 0.5], [-0.5, 0.2], [-0.4, -0.1]])
    return TaskPath(poses, planar, q0)


def test_planar_task_path_follows_the_spline(planar, planar_path):
    path = planar_path
    s = np.linspace(0, 1, 1001)
    q = path.q(s)
    hand = np.array([planar.pose(qk) for qk in q])
    np.testing.assert_allclose(hand, path.pose(s), rtol=0, atol=1e-9)
    np.testing.assert_allclose(path.pose(path.s_points), path.poses, rtol=0, atol=1e-12)
    np.testing.assert_allclose(q[0], [0.3, 1.2], atol=1e-12)
    assert path.n_dof == 2 and q.shape == (1001, 2)


def test_planar_task_path_matches_analytic_ik_on_the_branch(planar, planar_path):
    s = np.linspace(0, 1, 57)
    q = planar_path.q(s)
    assert np.all(np.sin(q[:, 1]) > 0)
    # sin q2 > 0 is the elbow below the shoulder-hand line: elbow_up=False
    ana = np.array([planar.inverse_kinematics(p, elbow_up=False) for p in planar_path.pose(s)])
    diff = (q - ana + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(diff, 0.0, atol=1e-9)


def test_planar_task_path_derivatives_match_finite_differences(planar_path):
    s = np.linspace(0, 1, 41)
    fd_check(planar_path, s, orders=(1, 2))
    fd_check(planar_path, s, knots=planar_path.spline.bspline.t, orders=(3,), tol=1e-5, h=1e-4)


def test_planar_task_path_evaluate_agrees(planar_path):
    s = np.linspace(0, 1, 33)
    q, dq, ddq = planar_path.evaluate(s)
    np.testing.assert_allclose(q, planar_path.q(s), atol=1e-13)
    np.testing.assert_allclose(dq, planar_path.dq(s), atol=1e-12)
    np.testing.assert_allclose(ddq, planar_path.ddq(s), atol=1e-10)
    np.testing.assert_allclose(planar_path.dq(0.25), dq[8], atol=1e-12)
    # dddq: one-sided differences at the ends continue the central ones inside
    # (against second-order one-sided differences of ddq with a much smaller step)
    h = 1e-5
    for a, sign in ((0.0, 1.0), (1e-3, 1.0), (1.0, -1.0)):
        f = planar_path.ddq(a + sign * h * np.arange(3))
        ref = sign * (-3 * f[0] + 4 * f[1] - f[2]) / (2 * h)
        assert rel_err(planar_path.dddq(a), ref) < 1e-5
    assert planar_path.dddq(0.0).shape == (2,) and planar_path.dddq([0.0, 1.0]).shape == (2, 2)


def test_planar_task_path_eq2_eq3(planar, planar_path):
    """J q' = w and J q'' + J̇ q' = w' with w the spline's s-derivatives."""
    s = np.linspace(0, 1, 13)
    q, dq, ddq = planar_path.evaluate(s)
    w, wp = planar_path.spline(s, 1), planar_path.spline(s, 2)
    for k in range(len(s)):
        jac = planar.jacobian(q[k])[:2]
        np.testing.assert_allclose(jac @ dq[k], w[k], atol=1e-10)
        np.testing.assert_allclose(jac @ ddq[k] + planar.drift(q[k], dq[k])[:2], wp[k], atol=1e-9)


def test_planar_other_branch_and_unwrapped_start(planar):
    poses = np.array([[0.6, 0.2], [0.3, 0.6], [-0.2, 0.5]])
    up = planar.inverse_kinematics(poses[0], elbow_up=True)
    path = TaskPath(poses, planar, up)
    assert np.all(np.sin(path.q(np.linspace(0, 1, 21))[:, 1]) < 0)
    # the elbow is above the line from the shoulder to the hand (gravity along -y)
    for q in path.q(np.linspace(0, 1, 5)):
        hand = planar.hand_position(q)
        elbow = planar.l1 * np.array([math.cos(q[0]), math.sin(q[0])])
        assert hand[0] * elbow[1] - hand[1] * elbow[0] > 0
    # a start shifted by whole turns stays there: no wrapping of the angles
    down = planar.inverse_kinematics(poses[0], elbow_up=False)
    shifted = down + np.array([-2 * math.pi, 2 * math.pi])
    path2 = TaskPath(poses, planar, shifted)
    np.testing.assert_allclose(path2.q(0.0), shifted, atol=1e-12)
    np.testing.assert_allclose(path2.q(1.0) - 2 * math.pi * np.array([-1, 1]),
                               planar.inverse_kinematics(poses[-1], elbow_up=False), atol=1e-9)


def test_planar_ik_round_trip(planar, rng):
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, 2)
        if abs(math.sin(q[1])) < 0.1:
            continue
        got = inverse_kinematics(planar, planar.pose(q), q + rng.uniform(-0.05, 0.05, 2))
        np.testing.assert_allclose(got, q, atol=1e-9)


def test_ik_unreachable_raises(planar):
    with pytest.raises(PathError, match="did not converge"):
        inverse_kinematics(planar, [1.5, 0.0], [0.1, 0.5])


def message_s(exc):
    return float(re.search(r"s = ([-+0-9.e]+)", str(exc.value)).group(1))


def test_planar_unreachable_pose_names_s(planar):
    q0 = np.array([0.3, 1.2])
    poses = np.array([planar.pose(q0), [1.2, 0.0]])
    with pytest.raises(PathError, match="unreachable") as exc:
        TaskPath(poses, planar, q0)
    s_fail = message_s(exc)
    # the straight line leaves the reach circle |p| = 1 at s_fail
    p = planar.pose(q0) + s_fail * (poses[1] - planar.pose(q0))
    assert 0 < s_fail < 1
    assert abs(np.linalg.norm(p) - 1.0) < 1e-6


def test_planar_singular_path_raises(planar):
    # ends stretched out at full reach l1 + l2 = 1
    with pytest.raises(PathError, match="singular") as exc:
        TaskPath([[0.5, 0.0], [1.0, 0.0]], planar, planar.inverse_kinematics([0.5, 0.0]))
    assert message_s(exc) == 1.0
    assert "singular value" in str(exc.value)
    # starts stretched out
    with pytest.raises(PathError, match="singular") as exc:
        TaskPath([[1.0, 0.0], [0.5, 0.3]], planar, [0.0, 0.0])
    assert message_s(exc) == 0.0
    # folds through the origin (q2 = pi, J singular) half way, a grid point
    with pytest.raises(PathError, match="singular") as exc:
        TaskPath([[-0.3, 0.0], [0.3, 0.0]], planar, planar.inverse_kinematics([-0.3, 0.0]))
    assert abs(message_s(exc) - 0.5) < 1e-9


def test_planar_start_far_from_first_pose_raises(planar):
    with pytest.raises(PathError, match="s = 0"):
        TaskPath([[1.5, 0.0], [0.5, 0.3]], planar, [0.3, 1.0])


class _SixDofPlanar(Planar2DoF):
    @property
    def task_dim(self):
        return 6


@pytest.mark.parametrize("kwargs, texts", [
    (dict(poses=[[0.5, 0.2, 0.0], [0.3, 0.5, 0.0]]), ["poses", "shape"]),
    (dict(poses=[[0.5, 0.2]]), ["poses", "at least 2"]),
    (dict(poses=[[0.5, 0.2], [float("nan"), 0.5]]), ["poses[(1, 0)]", "nan"]),
    (dict(poses=[[0.5, 0.2], [0.3, 0.5], [0.3, 0.5]]), ["poses[1] and poses[2]"]),
    (dict(degree=0), ["degree"]),
    (dict(q_start=[0.1, 0.2, 0.3]), ["q_start", "shape"]),
    (dict(q_start=[0.1, float("inf")]), ["q_start[1]", "inf"]),
    (dict(length_scale=-1.0), ["length_scale", "-1.0"]),
    (dict(singular_tolerance=0.0), ["singular_tolerance", "0.0"]),
    (dict(grid_points=1), ["grid_points"]),
    (dict(robot=_SixDofPlanar()), ["n_dof", "task_dim"]),
    (dict(robot="ur5"), ["robot"]),
])
def test_task_path_bad_input(planar, kwargs, texts):
    args = dict(poses=[[0.5, 0.2], [0.3, 0.5]], robot=planar, q_start=[0.1, 1.0])
    args.update(kwargs)
    with pytest.raises(CpptpValueError) as exc:
        TaskPath(**args)
    for t in texts:
        assert t in str(exc.value)


def test_task_path_s_out_of_range(planar_path):
    with pytest.raises(CpptpValueError, match="1.01"):
        planar_path.q(1.01)
    with pytest.raises(CpptpValueError, match=r"s\[2\]"):
        planar_path.evaluate([0.1, 0.2, -1.0])


# --------------------------------------------------------------------- TaskPath, UR5

@pytest.fixture(scope="module")
def ur5():
    import cpptp.robots

    return cpptp.robots.load("ur5")


UR5_Q0 = np.array([0.1, -1.2, 1.5, -1.9, -1.5, 0.3])
UR5_MOVES = np.array([[0, 0, 0, 0, 0, 0], [0.1, 0.05, 0.05, 0.2, -0.1, 0.3],
                      [0.15, -0.1, 0.1, 0.3, 0.1, -0.2], [0.0, -0.2, 0.05, 0.1, 0.2, 0.1]])


@pytest.fixture(scope="module")
def ur5_path(ur5):
    return TaskPath(ur5.pose(UR5_Q0) + UR5_MOVES, ur5, UR5_Q0)


def test_ur5_task_path_follows_the_spline(ur5, ur5_path):
    s = np.linspace(0, 1, 301)
    q = ur5_path.q(s)
    target = ur5_path.pose(s)
    rots = matrices_from_cardan(target[:, 3:])
    for k in range(len(s)):
        p, rot = ur5.forward_kinematics(q[k])
        np.testing.assert_allclose(p, target[k, :3], rtol=0, atol=1e-9)
        np.testing.assert_allclose(rot, rots[k], rtol=0, atol=1e-9)
    np.testing.assert_allclose(q[0], UR5_Q0, atol=1e-10)
    # the joints really move
    assert np.abs(q[-1] - q[0]).max() > 0.1


def test_ur5_task_path_derivatives_match_finite_differences(ur5_path):
    s = np.linspace(0, 1, 23)
    fd_check(ur5_path, s, orders=(1, 2))
    fd_check(ur5_path, s, knots=ur5_path.spline.bspline.t, orders=(3,), tol=1e-5, h=1e-4)


def test_ur5_eq2_eq3(ur5, ur5_path):
    s = np.linspace(0, 1, 7)
    q, dq, ddq = ur5_path.evaluate(s)
    z0, z1, z2 = (ur5_path.spline(s, k) for k in range(3))
    for k in range(len(s)):
        e = cardan_rate_matrix(z0[k, 3:])
        ed = cardan_rate_matrix_derivative(z0[k, 3:], z1[k, 3:])
        w = np.concatenate([z1[k, :3], e @ z1[k, 3:]])
        wp = np.concatenate([z2[k, :3], ed @ z1[k, 3:] + e @ z2[k, 3:]])
        jac = ur5.jacobian(q[k])
        np.testing.assert_allclose(jac @ dq[k], w, atol=1e-10)
        np.testing.assert_allclose(jac @ ddq[k] + ur5.drift(q[k], dq[k]), wp, atol=1e-9)


def test_ur5_ik_round_trip(ur5, rng):
    for _ in range(10):
        q = UR5_Q0 + rng.uniform(-0.5, 0.5, 6)
        got = inverse_kinematics(ur5, ur5.pose(q), q + rng.uniform(-0.03, 0.03, 6))
        np.testing.assert_allclose(got, q, atol=1e-9)


def test_ur5_angles_are_unwrapped(ur5):
    pose0 = ur5.pose(UR5_Q0)
    pose1 = pose0.copy()
    pose1[:3] += [0.05, 0.05, 0.0]
    # the same rotation as pose0 with gamma + 0.1, written with gamma - 2 pi + 0.1
    pose1[5] += 0.1 - 2 * math.pi
    path = TaskPath([pose0, pose1], ur5, UR5_Q0)
    assert abs(path.poses[1, 5] - (pose0[5] + 0.1)) < 1e-12
    assert np.abs(path.q(1.0) - UR5_Q0).max() < 0.5


def test_ur5_pure_reorientation_needs_length_scale(ur5):
    pose0 = ur5.pose(UR5_Q0)
    pose1 = pose0 + np.array([0, 0, 0, 0.0, 0.0, 0.4])
    path = TaskPath([pose0, pose1], ur5, UR5_Q0)
    np.testing.assert_allclose(ur5.forward_kinematics(path.q(1.0))[1],
                               matrix_from_cardan(pose1[3:]), atol=1e-9)
    with pytest.raises(CpptpValueError, match=r"poses\[0\] and poses\[1\] coincide"):
        TaskPath([pose0, pose1], ur5, UR5_Q0, length_scale=0.0)


def test_ur5_wrist_singularity_raises(ur5):
    q0 = UR5_Q0.copy()
    q0[4] = 0.0      # wrist singular: joints 4 and 6 aligned
    pose0 = ur5.pose(q0)
    with pytest.raises(PathError, match="singular") as exc:
        TaskPath([pose0, pose0 + [0.05, 0, 0, 0, 0, 0]], ur5, q0)
    assert message_s(exc) == 0.0


def test_ur5_unreachable_raises(ur5):
    pose0 = ur5.pose(UR5_Q0)
    far = pose0.copy()
    far[:3] = [2.0, 0.0, 0.3]
    with pytest.raises(PathError, match="s = ") as exc:
        TaskPath([pose0, far], ur5, UR5_Q0)
    assert 0.0 < message_s(exc) < 1.0


def test_singular_point_between_grid_points_is_found_by_the_continuation(planar):
    # Through the origin with the arm folded (q2 = pi): the joints move smoothly, but J is
    # singular at s = 0.5, which a 200-point grid does not hit.  det J changes sign there,
    # so the continuation refines onto it and refuses the path, naming s = 0.5.
    with pytest.raises(PathError, match="singular") as exc:
        TaskPath([[-0.3, 0.0], [0.3, 0.0]], planar, planar.inverse_kinematics([-0.3, 0.0]),
                 grid_points=200)
    assert abs(message_s(exc) - 0.5) < 1e-6


# -- regressions found in review -------------------------------------------------------

def _ur5_wrist_line():
    ur5 = load("ur5")
    qa = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
    qb = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])
    poses = np.array([ur5.pose(qa + (qb - qa) * f) for f in np.linspace(0, 1, 6)])
    return ur5, qa, poses


def test_continuation_does_not_switch_branch_near_the_wrist_singularity():
    ur5, qa, poses = _ur5_wrist_line()
    coarse = TaskPath(poses, ur5, qa)
    fine = TaskPath(poses, ur5, qa, grid_points=2001)
    np.testing.assert_allclose(coarse.q_grid[-1], fine.q_grid[-1], atol=1e-9)
    s = np.linspace(0.50, 0.51, 41)               # where the old continuation jumped branches
    np.testing.assert_allclose(coarse.q(s), fine.q(s), atol=1e-9)
    # det J keeps its sign along the whole path
    dets = [np.linalg.det(ur5.jacobian(q)) for q in coarse.q(np.linspace(0, 1, 201))]
    assert np.all(np.sign(dets) == np.sign(dets[0]))


@pytest.mark.parametrize("beta", [math.pi / 2, math.pi / 2 - 1e-12, -math.pi / 2, 1.2])
def test_cardan_angles_at_and_near_gimbal_lock(beta):
    rot = matrix_from_cardan([0.3, beta, 0.2])
    np.testing.assert_allclose(matrix_from_cardan(cardan_from_matrix(rot)), rot, atol=1e-14)


def test_poses_across_beta_half_pi_keep_the_short_turn():
    from cpptp.paths.task import _continuous_cardan

    # the second pose is given in the other Cardan form (what robot.pose returns past β = π/2)
    first = np.array([0.3, 1.45, 0.2])
    second_rot = matrix_from_cardan([0.35, 1.65, 0.25])
    second = cardan_from_matrix(second_rot)
    assert abs(second[1]) <= math.pi / 2
    out = _continuous_cardan(np.array([first, second]))
    np.testing.assert_allclose(matrix_from_cardan(out[1]), second_rot, atol=1e-14)
    assert np.max(np.abs(out[1] - out[0])) < 0.3


def test_q_start_far_from_the_first_pose_raises():
    ur5, qa, poses = _ur5_wrist_line()
    with pytest.raises(PathError, match="from q_start"):
        TaskPath(poses, ur5, qa + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), start_tolerance=0.5)


def test_empty_evaluation():
    ur5, qa, poses = _ur5_wrist_line()
    path = TaskPath(poses, ur5, qa)
    for arr in path.evaluate(np.array([])):
        assert arr.shape == (0, 6)


def test_max_joint_step_too_small_is_a_value_error(planar):
    """A max_joint_step that would need millions of IK points is refused up front, naming the value."""
    q0 = np.array([0.3, 1.2])
    poses = np.array([planar.pose(q0), [0.2, 0.6]])
    with pytest.raises(CpptpValueError, match=r"max_joint_step = 1e-09 rad must be >= 1e-06"):
        TaskPath(poses, planar, q0, max_joint_step=1e-9)


def test_small_max_joint_step_and_few_grid_points_still_follow_the_path(planar):
    """Refinement is not capped by grid_points: a coarse grid with a fine joint step still works."""
    q0 = np.array([0.3, 1.2])
    poses = np.array([planar.pose(q0), [0.2, 0.6], [-0.3, 0.5]])
    path = TaskPath(poses, planar, q0, grid_points=2, max_joint_step=0.01)
    s = np.linspace(0.0, 1.0, 9)
    np.testing.assert_allclose(np.array([planar.pose(q) for q in path.q(s)]), path.pose(s), atol=1e-9)
    assert path.s_grid.size > 100                     # refined far beyond the 2 grid points
