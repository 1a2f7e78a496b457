"""Tool paths on the 7-joint Panda: redundancy resolved by the null space or a held joint (issue 20, item 1).

Every check is independent of the path's own numbers: the tool pose from the
robot's forward kinematics, the derivatives from central differences of
``q(s)``, the optimality of the null-space solution from a self-motion made
here (the SVD null vector of the robot's Jacobian and Newton back onto the
pose), the DP's duration from toppra on the same joint path.
"""

import numpy as np
import pytest

from cpptp.cp import DPOptions, LimitEnforcement, solve
from cpptp.errors import CpptpValueError
from cpptp.paths import Batched, HeldJoint, NullSpace, ReferencePosture, TaskPath, newton_ik
from cpptp.reference import Scheme, toppra_solve
from cpptp.robots import load
from cpptp.rotations import matrices_from_cardan

#: A Panda posture near its "ready" pose, elbow bent, wrist up.
Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
#: The tool offsets (m, rad) of the two seeded tool lines from the pose at Q0.
STRAIGHT = np.array([np.zeros(6), [0.1, 0.2, -0.1, 0.2, -0.1, 0.3]])
CURVED = np.array([np.zeros(6), [0.08, 0.1, 0.05, 0.1, 0.0, 0.2], [0.15, 0.05, 0.1, 0.0, 0.1, 0.3],
                   [0.1, -0.1, 0.0, -0.1, 0.15, 0.1]])


@pytest.fixture(scope="module")
def panda():
    """The Panda without friction, jerk or torque-rate limits (toppra plans with neither)."""
    return load("panda", friction=None, max_joint_jerk=None, max_torque_rate=None)


def _path(panda, offsets, **kwargs):
    return TaskPath(panda.pose(Q0) + offsets, panda, Q0, **kwargs)


@pytest.fixture(scope="module", params=["straight", "curved"])
def tool_path(request, panda):
    rng = np.random.default_rng(20)
    offsets = STRAIGHT if request.param == "straight" else CURVED + rng.uniform(-0.02, 0.02, CURVED.shape) * \
        (np.arange(len(CURVED)) > 0)[:, None]
    return _path(panda, offsets)


def _margin(panda, q):
    """Smallest distance to a joint position limit, rad (negative: past it), over the rows of ``q``."""
    lim = panda.limits
    return float(np.minimum(q - lim.lower_position, lim.upper_position - q).min())


def test_default_on_the_panda_is_the_null_space(panda, tool_path):
    assert tool_path.redundancy == NullSpace()
    assert tool_path.n_dof == 7


def test_tool_pose_is_exact_at_10k_samples_and_limits_hold(panda, tool_path):
    s = np.linspace(0.0, 1.0, 10_001)
    q = tool_path.q(s)
    target = tool_path.pose(s)
    rotations = matrices_from_cardan(target[:, 3:])
    worst = 0.0
    for k in range(len(s)):
        p, rot = panda.forward_kinematics(q[k])
        worst = max(worst, float(np.abs(p - target[k, :3]).max()), float(np.abs(rot - rotations[k]).max()))
    assert worst <= 1e-9
    assert _margin(panda, q) > 0.0
    assert np.abs(q[-1] - q[0]).max() > 0.1      # the joints really move


def test_derivatives_match_finite_differences(tool_path):
    s = np.linspace(0.02, 0.98, 31)
    h = 1e-5
    q, dq, ddq = tool_path.evaluate(s)
    fd1 = (tool_path.q(s + h) - tool_path.q(s - h)) / (2 * h)
    fd2 = (tool_path.dq(s + h) - tool_path.dq(s - h)) / (2 * h)
    assert np.abs(fd1 - dq).max() <= 1e-7 * np.abs(dq).max()
    assert np.abs(fd2 - ddq).max() <= 1e-6 * np.abs(ddq).max()
    assert np.abs(ddq).max() > 1e-2


def _unit_null(panda, q):
    return np.linalg.svd(panda.jacobian(q))[2][-1]


def _h(panda, q):
    """The Liégeois joint-limit objective, as JointLimitDistance defines it (weights up to a factor)."""
    lim = panda.limits
    mid, span = 0.5 * (lim.lower_position + lim.upper_position), lim.upper_position - lim.lower_position
    return float((((q - mid) / span) ** 2).sum())


def test_null_space_solution_is_a_minimum_along_the_self_motion(panda, tool_path):
    """Moved along its self-motion (both ways), every sampled configuration gets a larger objective."""
    for s in np.linspace(0.0, 1.0, 9):
        q = tool_path.q(s)
        p, rot = panda.forward_kinematics(q)
        for step in (-0.02, 0.02):
            moved = newton_ik(panda, p, rot, q + step * _unit_null(panda, q)).q
            assert np.abs(moved - q).max() > 0.01
            assert _h(panda, moved) > _h(panda, q)


def test_dp_duration_matches_toppra_frictionless(panda, tool_path):
    res = solve(panda, tool_path, options=DPOptions(grid=400, enforcement=LimitEnforcement.GRID_POINTS))
    ref = toppra_solve(panda, tool_path, grid=400, scheme=Scheme.INTERPOLATION)
    assert res.ok, res.message
    assert np.isfinite(ref.duration)
    assert abs(res.duration / ref.duration - 1.0) < 5e-4


def test_held_joint_follows_its_spline_and_the_tool_pose(panda):
    values = [0.0, 0.3, 0.1, -0.2]
    path = _path(panda, CURVED, redundancy=HeldJoint("panda_joint3", values))
    np.testing.assert_allclose(path.q(path.s_points)[:, 2], values, rtol=0, atol=1e-12)
    s = np.linspace(0.0, 1.0, 501)
    q = path.q(s)
    for k in range(0, len(s), 10):
        p, _ = panda.forward_kinematics(q[k])
        np.testing.assert_allclose(p, path.pose(s[k])[:3], rtol=0, atol=1e-9)
    h = 1e-5
    inner = s[5:-5:25]
    fd = (path.dq(inner + h) - path.dq(inner - h)) / (2 * h)
    assert np.abs(fd - path.ddq(inner)).max() <= 1e-6 * np.abs(path.ddq(inner)).max()


def test_null_space_keeps_the_joints_off_a_limit_a_held_joint_runs_into(panda):
    """Holding joint 5 at its start value drives another joint past its limit on this line; the
    null-space motion from the same start configuration keeps a wide margin."""
    offsets = np.array([np.zeros(6), [0.3, 0.0, -0.3, 0.0, 0.0, 0.0]])
    free = _path(panda, offsets)
    q_start = free.q(0.0)
    held = TaskPath(panda.pose(Q0) + offsets, panda, q_start, redundancy=HeldJoint("panda_joint5", q_start[4]))
    s = np.linspace(0.0, 1.0, 1001)
    assert _margin(panda, held.q(s)) < 0.0
    assert _margin(panda, free.q(s)) > 0.5
    assert not solve(panda, held, options=DPOptions(grid=200)).ok
    assert solve(panda, free, options=DPOptions(grid=200)).ok


def test_reference_posture_pulls_towards_the_posture(panda):
    near = _path(panda, STRAIGHT, redundancy=NullSpace(ReferencePosture(Q0)))
    far = _path(panda, STRAIGHT, redundancy=NullSpace(ReferencePosture(Q0 + [0, 0, 0.6, 0, 0, 0, 0])))
    np.testing.assert_allclose(near.q(0.0), Q0, rtol=0, atol=1e-12)     # Q0 reaches the first pose: h = 0 there
    assert far.q(0.0)[2] > near.q(0.0)[2] + 0.2


def test_batched_continuation_gives_the_same_nodes(panda):
    one = _path(panda, CURVED, grid_points=257)
    batched = _path(panda, CURVED, grid_points=257, continuation=Batched())
    assert one.q_grid.shape == batched.q_grid.shape
    np.testing.assert_allclose(batched.q_grid, one.q_grid, rtol=0, atol=1e-12)


def test_redundancy_is_refused_on_a_six_joint_arm():
    ur5 = load("ur5")
    q = np.array([0.1, -1.2, 1.5, -1.9, -1.5, 0.3])
    with pytest.raises(CpptpValueError, match="redundancy"):
        TaskPath(ur5.pose(q) + np.array([np.zeros(6), [0.1, 0, 0, 0, 0, 0]]), ur5, q, redundancy=NullSpace())


def test_closed_form_jacobian_derivatives_match_finite_differences(panda):
    from cpptp.paths.chain_derivatives import jacobian_rates, null_gradient_matrix, second_rate_times

    rng = np.random.default_rng(3)
    q = Q0 + rng.uniform(-0.5, 0.5, 7)
    v, u = rng.normal(size=7), rng.normal(size=7)
    jac = panda.jacobian(q)[None]
    lin, ang = jacobian_rates(jac, v[None])[:2]
    rate = np.concatenate([lin, ang], axis=1)[0]
    h = 1e-6
    np.testing.assert_allclose(rate, (panda.jacobian(q + h * v) - panda.jacobian(q - h * v)) / (2 * h),
                               rtol=0, atol=1e-8)
    np.testing.assert_allclose(rate @ v, panda.drift(q, v), rtol=0, atol=1e-12)
    np.testing.assert_allclose(null_gradient_matrix(jac, u[None])[0] @ v, rate @ u, rtol=0, atol=1e-12)
    h = 1e-4
    second = (panda.jacobian(q + h * v) - 2 * panda.jacobian(q) + panda.jacobian(q - h * v)) / h ** 2
    np.testing.assert_allclose(second_rate_times(jac, v[None], u[None])[0], second @ u, rtol=0, atol=1e-6)


def _arm_angle(panda, q):
    """ψ of the Panda at ``q``, from the joint origins of Pinocchio's forward kinematics, in NumPy."""
    import pinocchio as pin

    data = panda.model.createData()
    pin.forwardKinematics(panda.model, data, q)
    s, e, w = (data.oMi[panda.model.getJointId(f"panda_joint{k}")].translation for k in (2, 4, 6))
    u = (w - s) / np.linalg.norm(w - s)
    e_perp = (e - s) - ((e - s) @ u) * u
    z_perp = np.array([0.0, 0.0, 1.0]) - u[2] * u
    return np.arctan2(u @ np.cross(z_perp, e_perp), z_perp @ e_perp)


def test_arm_angle_follows_its_spline_with_the_tool_pose_exact(panda):
    from cpptp.paths import ArmAngle

    values = [0.0, 0.25, 0.4, 0.3]
    path = _path(panda, CURVED, redundancy=ArmAngle(values))
    assert abs(_arm_angle(panda, Q0)) < 1e-12           # q3 = 0: the elbow in the vertical plane
    np.testing.assert_allclose(path.q(0.0), Q0, rtol=0, atol=1e-12)
    np.testing.assert_allclose([_arm_angle(panda, q) for q in path.q(path.s_points)], values, rtol=0, atol=1e-11)
    s = np.linspace(0.0, 1.0, 2001)
    q = path.q(s)
    target = path.pose(s)
    for k in range(0, len(s), 20):
        p, _ = panda.forward_kinematics(q[k])
        np.testing.assert_allclose(p, target[k, :3], rtol=0, atol=1e-9)
    inner = np.linspace(0.02, 0.98, 25)
    h = 1e-5
    fd1 = (path.q(inner + h) - path.q(inner - h)) / (2 * h)
    fd2 = (path.dq(inner + h) - path.dq(inner - h)) / (2 * h)
    assert np.abs(fd1 - path.dq(inner)).max() <= 1e-7 * np.abs(path.dq(inner)).max()
    assert np.abs(fd2 - path.ddq(inner)).max() <= 1e-6 * np.abs(path.ddq(inner)).max()


def test_a_fold_of_the_null_space_solution_is_a_path_error_naming_s(panda):
    """On this line the minimum of the objective meets a singular augmented Jacobian near s = 0.93."""
    from cpptp.errors import PathError

    with pytest.raises(PathError, match=r"singular Jacobian at s = 0\.9"):
        _path(panda, np.array([np.zeros(6), [0.0, 0.3, 0.3, 0.0, 0.0, 0.0]]))


def test_null_space_on_a_chain_with_a_prismatic_joint(tmp_path):
    """The closed-form Jacobian derivatives hold for prismatic joints too (their columns [z; 0])."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from urdf_texts import inertial, joint, link, robot, write
    from cpptp.paths.chain_derivatives import jacobian_rates, second_rate_times
    from cpptp.robots import from_urdf

    parts = [link("l0")]
    for k in range(1, 8):
        kind = "prismatic" if k == 4 else "revolute"
        parts += [joint(f"j{k}", f"l{k - 1}", f"l{k}", axis=("0 0 1", "0 1 0", "1 0 0")[k % 3], kind=kind),
                  link(f"l{k}", inertial("0.5"))]
    arm = from_urdf(write(tmp_path, "arm7.urdf", robot(*parts)), "l7")
    q = np.array([0.1, 0.4, -0.3, 0.2, 0.5, -0.4, 0.3])
    v, u = np.linspace(0.5, -0.3, 7), np.cos(np.arange(7.0))
    rate = np.concatenate(jacobian_rates(arm.jacobian(q)[None], v[None])[:2], axis=1)[0]
    h = 1e-6
    np.testing.assert_allclose(rate, (arm.jacobian(q + h * v) - arm.jacobian(q - h * v)) / (2 * h), rtol=0, atol=1e-8)
    h = 1e-4
    second = (arm.jacobian(q + h * v) - 2 * arm.jacobian(q) + arm.jacobian(q - h * v)) / h ** 2
    np.testing.assert_allclose(second_rate_times(arm.jacobian(q)[None], v[None], u[None])[0], second @ u,
                               rtol=0, atol=1e-6)
    poses = arm.pose(q) + np.array([np.zeros(6), [0.05, 0.02, -0.03, 0.0, 0.0, 0.1]])
    path = TaskPath(poses, arm, q)
    inner = np.linspace(0.05, 0.95, 11)
    h = 1e-5
    fd = (path.dq(inner + h) - path.dq(inner - h)) / (2 * h)
    assert np.abs(fd - path.ddq(inner)).max() <= 1e-6 * np.abs(path.ddq(inner)).max()
