"""URDF joint types (revolute, continuous, prismatic, fixed, locked) and the shipped Panda.

Each robot here is a small URDF of the test's own, checked against an
independent reference: a closed form, Pinocchio on the full model (its own
cos/sin continuous joints, every joint free), or finite differences
(tests/robot_properties.py).
"""

import math

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from cpptp.cp import DPOptions, solve  # noqa: E402
from cpptp.errors import CpptpValueError  # noqa: E402
from cpptp.paths import JointPath  # noqa: E402
from cpptp.reference import Scheme, toppra_solve  # noqa: E402
from cpptp.robots import from_urdf, load  # noqa: E402
from cpptp.robots.shipped import PANDA_LIMITS, SHIPPED_MODELS  # noqa: E402
from cpptp.robots.urdf_xml import CONTINUOUS_JOINT_RANGE  # noqa: E402

from robot_properties import (check_kinematics_derivatives, check_mass_matrix_spd, check_rnea_terms,  # noqa: E402
                              check_skew_symmetry)

G = 9.81


def inertial(mass, ixx=0.01, iyy=0.01, izz=0.01, xyz="0 0 0", ixy=0.0):
    return (f'<inertial><origin xyz="{xyz}" rpy="0 0 0"/><mass value="{mass!r}"/>'
            f'<inertia ixx="{ixx!r}" ixy="{ixy!r}" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/></inertial>')


def write(tmp_path, body, name="arm"):
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<?xml version="1.0"?>\n<robot name="{name}">\n{body}\n</robot>\n')
    return path


# -- a vertical slider carrying a continuous pendulum: closed form ----------------------------
M1, M2, LC, J2, L_TOOL = 2.0, 1.0, 0.3, 0.05, 0.5

SLIDER_PENDULUM = f"""
<link name="base"/>
<joint name="lift" type="prismatic"><parent link="base"/><child link="carriage"/>
  <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  <limit lower="-0.5" upper="0.5" effort="60" velocity="1.0"/></joint>
<link name="carriage">{inertial(M1, 0.02, 0.02, 0.02)}</link>
<joint name="spin" type="continuous"><parent link="carriage"/><child link="pendulum"/>
  <axis xyz="0 1 0"/><limit effort="20" velocity="3.0"/></joint>
<link name="pendulum">{inertial(M2, 0.01, J2, 0.045, xyz=f"{LC} 0 0")}</link>
<joint name="tool_joint" type="fixed"><parent link="pendulum"/><child link="tool"/>
  <origin xyz="{L_TOOL} 0 0" rpy="0 0 0"/></joint>
<link name="tool"/>
"""


def slider_pendulum_closed_form(q, v, a, payload=0.0):
    """docs/theory.md eq. 1 by Lagrange for z = x (up), pendulum angle θ about y: (M, τ, tool position).

    ``payload``: a point mass (kg) at the tool, rigidly on the pendulum.
    """
    x, th = q
    c, s = math.cos(th), math.sin(th)
    mass, moment, inertia = M2 + payload, M2 * LC + payload * L_TOOL, M2 * LC ** 2 + J2 + payload * L_TOOL ** 2
    m = np.array([[M1 + mass, -moment * c], [-moment * c, inertia]])
    tau = m @ a + np.array([moment * s * v[1] ** 2 + (M1 + mass) * G, -moment * G * c])
    return m, tau, np.array([L_TOOL * c, 0.0, x - L_TOOL * s])


@pytest.fixture(scope="module")
def slider(tmp_path_factory):
    return from_urdf(write(tmp_path_factory.mktemp("u"), SLIDER_PENDULUM), "tool")


def test_prismatic_and_continuous_match_closed_form(slider):
    assert slider.joint_names == ("lift", "spin") and slider.n_dof == 2
    assert [slider.model.joints[j].shortname() for j in (1, 2)] == ["JointModelPZ", "JointModelRY"]
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-20.0, 20.0)])  # many turns: one unbounded angle
        v, a = rng.normal(size=2), rng.normal(size=2)
        m, tau, p = slider_pendulum_closed_form(q, v, a)
        np.testing.assert_allclose(slider.mass_matrix(q), m, atol=1e-12)
        np.testing.assert_allclose(slider.rnea(q, v, a), tau, atol=1e-11)
        np.testing.assert_allclose(slider.forward_kinematics(q)[0], p, atol=1e-12)


def test_fixed_joint_payload_rides_on_its_parent(tmp_path):
    """A point mass on a fixed joint beyond the tool: Pinocchio merges it into the pendulum's body."""
    payload = 0.4
    body = SLIDER_PENDULUM + f"""<joint name="payload_joint" type="fixed"><parent link="tool"/><child link="load"/>
      </joint><link name="load">{inertial(payload, 0.0, 0.0, 0.0)}</link>"""
    robot = from_urdf(write(tmp_path, body), "load")
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, v, a = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-7, 7)]), rng.normal(size=2), rng.normal(size=2)
        m, tau, p = slider_pendulum_closed_form(q, v, a, payload)
        np.testing.assert_allclose(robot.mass_matrix(q), m, atol=1e-12)
        np.testing.assert_allclose(robot.rnea(q, v, a), tau, atol=1e-11)
        np.testing.assert_allclose(robot.forward_kinematics(q)[0], p, atol=1e-12)


def test_continuous_limits(slider, tmp_path):
    lim = slider.limits
    np.testing.assert_array_equal(lim.max_torque, [60.0, 20.0])       # N for the slider, Nm for the pendulum
    np.testing.assert_array_equal(lim.max_joint_speed, [1.0, 3.0])
    np.testing.assert_array_equal(lim.lower_position, [-0.5, -CONTINUOUS_JOINT_RANGE])
    np.testing.assert_array_equal(lim.upper_position, [0.5, CONTINUOUS_JOINT_RANGE])
    # a robot of continuous joints only has no position limits at all
    only = write(tmp_path, """<link name="base"/>
      <joint name="spin" type="continuous"><parent link="base"/><child link="disc"/><axis xyz="0 0 1"/>
      <limit effort="5" velocity="2"/></joint>""" + f'<link name="disc">{inertial(1.0, 0.01, 0.01, 0.02)}</link>')
    robot = from_urdf(only, "disc")
    assert robot.limits.lower_position is None and robot.limits.upper_position is None


@pytest.mark.parametrize("limit", ["", '<limit velocity="2"/>'])
def test_continuous_joint_without_effort_names_the_joint(tmp_path, limit):
    body = f"""<link name="base"/><joint name="spin" type="continuous"><parent link="base"/><child link="disc"/>
      <axis xyz="0 0 1"/>{limit}</joint><link name="disc">{inertial(1.0, 0.01, 0.01, 0.02)}</link>"""
    path = write(tmp_path, body)
    with pytest.raises(CpptpValueError, match=r"max_torque\[0\] \(joint 0 'spin'\) = 0\.0 must be > 0 \(taken from"):
        from_urdf(path, "disc")
    assert from_urdf(path, "disc", max_torque=5.0, max_joint_speed=2.0).limits.max_torque[0] == 5.0


def test_slider_pendulum_properties(slider):
    rng = np.random.default_rng(4)
    check_mass_matrix_spd(slider, rng)
    check_skew_symmetry(slider, rng)
    check_rnea_terms(slider, rng)
    check_kinematics_derivatives(slider, rng)


# -- revolute + locked + continuous against Pinocchio on the full model ------------------------
ARM = f"""
<link name="base">{inertial(5.0)}</link>
<joint name="j0" type="revolute"><parent link="base"/><child link="l0"/><origin xyz="0 0 0.3" rpy="0 0 0"/>
  <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="50" velocity="2"/></joint>
<link name="l0">{inertial(3.0, 0.05, 0.06, 0.04, xyz="0 0 0.1", ixy=0.001)}</link>
<joint name="j1" type="revolute"><parent link="l0"/><child link="l1"/><origin xyz="0 0.1 0.2" rpy="1.5707963 0 0"/>
  <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
<link name="l1">{inertial(2.0, 0.01, 0.08, 0.08, xyz="0.2 0 0")}</link>
<joint name="wrist" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0" rpy="0 0.3 0"/>
  <axis xyz="0.6 0 0.8"/><limit lower="-1.5" upper="1.5" effort="20" velocity="3"/></joint>
<link name="l2">{inertial(1.0, 0.004, 0.003, 0.005, xyz="0.1 0.02 0")}</link>
<joint name="roll" type="continuous"><parent link="l2"/><child link="l3"/><origin xyz="0.2 0 0" rpy="0 1.5707963 0"/>
  <axis xyz="0 0 1"/><limit effort="10" velocity="4"/></joint>
<link name="l3">{inertial(0.5, 0.002, 0.002, 0.001, xyz="0 0.03 0.05")}</link>
<joint name="flange" type="fixed"><parent link="l3"/><child link="tool"/><origin xyz="0 0 0.1" rpy="0.2 0 0"/></joint>
<link name="tool"/>
"""
WRIST_LOCKED_AT = 0.7


@pytest.fixture(scope="module")
def arm_files(tmp_path_factory):
    path = write(tmp_path_factory.mktemp("u"), ARM)
    full = pin.buildModelFromUrdf(str(path))   # Pinocchio's own reading: roll is a cos/sin joint
    return path, full


def full_state(full, names, q, v, a, locked):
    """The full model's (q, v, a): free joints from ours, locked ones at their value and at rest."""
    fq, fv, fa = pin.neutral(full), np.zeros(full.nv), np.zeros(full.nv)
    values = dict(locked)
    values.update(zip(names, q))
    for j in range(1, full.njoints):
        name, jm = full.names[j], full.joints[j]
        if jm.nq == 2:  # JointModelRUB*: (cos, sin)
            fq[jm.idx_q:jm.idx_q + 2] = math.cos(values[name]), math.sin(values[name])
        else:
            fq[jm.idx_q] = values[name]
        if name in names:
            k = names.index(name)
            fv[jm.idx_v], fa[jm.idx_v] = v[k], a[k]
    cols = [full.joints[full.getJointId(n)].idx_v for n in names]
    return fq, fv, fa, cols


@pytest.mark.parametrize("locked", [{}, {"wrist": WRIST_LOCKED_AT}], ids=["all-free", "wrist-locked"])
def test_arm_matches_full_pinocchio_model(arm_files, locked):
    path, full = arm_files
    assert [full.joints[j].shortname() for j in range(1, full.njoints)][-1] == "JointModelRUBZ"
    robot = from_urdf(path, "tool", locked_joints=locked or None)
    names = [n for n in ("j0", "j1", "wrist", "roll") if n not in locked]
    assert robot.joint_names == tuple(names)
    data = full.createData()
    tool = full.getFrameId("tool")
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rng = np.random.default_rng(11)
    for _ in range(10):
        q = rng.uniform(-1.4, 1.4, robot.n_dof)
        q[-1] = rng.uniform(-10.0, 10.0)  # roll: beyond ±π
        v, a = 2 * rng.normal(size=robot.n_dof), 3 * rng.normal(size=robot.n_dof)
        fq, fv, fa, cols = full_state(full, names, q, v, a, locked)
        np.testing.assert_allclose(robot.rnea(q, v, a), pin.rnea(full, data, fq, fv, fa)[cols], atol=1e-12)
        m_full = pin.crba(full, data, fq)
        m_full = np.triu(m_full) + np.triu(m_full, 1).T
        np.testing.assert_allclose(robot.mass_matrix(q), m_full[np.ix_(cols, cols)], atol=1e-12)
        pin.forwardKinematics(full, data, fq)
        placement = pin.updateFramePlacement(full, data, tool)
        p, rot = robot.forward_kinematics(q)
        np.testing.assert_allclose(p, placement.translation, atol=1e-12)
        np.testing.assert_allclose(rot, placement.rotation, atol=1e-12)
        jac = pin.computeFrameJacobian(full, data, fq, tool, lwa)
        np.testing.assert_allclose(robot.jacobian(q), jac[:, cols], atol=1e-12)
        pin.forwardKinematics(full, data, fq, fv, np.zeros(full.nv))
        drift = pin.getFrameClassicalAcceleration(full, data, tool, lwa).vector
        np.testing.assert_allclose(robot.drift(q, v), drift, atol=1e-11)


def test_locked_arm_properties(arm_files):
    robot = from_urdf(arm_files[0], "tool", locked_joints={"wrist": WRIST_LOCKED_AT})
    rng = np.random.default_rng(12)
    check_mass_matrix_spd(robot, rng)
    check_rnea_terms(robot, rng)
    check_kinematics_derivatives(robot, rng)
    # locked at a bound of its range is allowed
    assert from_urdf(arm_files[0], "tool", locked_joints={"wrist": 1.5}).n_dof == 3


# -- the DP on these robots, audited and against toppra ---------------------------------------

@pytest.mark.parametrize("case", ["slider", "locked-arm"])
def test_dp_solve_and_audit(case, slider, arm_files):
    if case == "slider":
        robot, points = slider, [[-0.3, -1.0], [0.1, 3.0], [0.4, 7.5]]    # θ past 2π
    else:
        robot = from_urdf(arm_files[0], "tool", locked_joints={"wrist": WRIST_LOCKED_AT})
        points = [[-1.0, -0.5, -4.0], [0.5, 0.8, 2.0], [1.2, -0.2, 8.0]]
    path = JointPath(points)
    res = solve(robot, path, options=DPOptions(grid=400))
    assert res.ok, res.message
    assert res.trajectory.audit(robot, dt=None, tolerance=1e-6).ok
    fine = res.trajectory.audit(robot, dt=1e-3, tolerance=5e-3)
    assert fine.ok, str(fine)
    assert fine.worst_ratio > 1 - 1e-3       # some limit is active: a time-optimal motion, not a slow one
    ref = toppra_solve(robot, path, grid=400, scheme=Scheme.INTERPOLATION)
    assert abs(res.duration / ref.duration - 1.0) < 5e-4


# -- the shipped Panda ------------------------------------------------------------------------
# Franka's Craig (modified) DH table of the Panda (FCI documentation, "Robot and interface
# specifications"): a_{i-1}, d_i, α_{i-1} for joints 1–7, then the flange d = 0.107 m; the hand
# is turned by −π/4 about the flange z axis and its TCP lies 0.1034 m further along it.
PANDA_MDH = [(0.0, 0.333, 0.0), (0.0, 0.0, -math.pi / 2), (0.0, 0.316, math.pi / 2),
             (0.0825, 0.0, math.pi / 2), (-0.0825, 0.384, -math.pi / 2), (0.0, 0.0, math.pi / 2),
             (0.088, 0.0, math.pi / 2)]


def panda_tcp(q):
    def tx(a, alpha):
        ca, sa = math.cos(alpha), math.sin(alpha)
        return np.array([[1, 0, 0, a], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1.0]])

    def tz(theta, d):
        c, s = math.cos(theta), math.sin(theta)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, d], [0, 0, 0, 1.0]])

    t = np.eye(4)
    for (a, d, alpha), qi in zip(PANDA_MDH, q):
        t = t @ tx(a, alpha) @ tz(qi, d)
    return t @ tz(0.0, 0.107) @ tz(-math.pi / 4, 0.1034)


@pytest.fixture(scope="module")
def panda():
    return load("panda")


def test_panda_has_franka_limits(panda):
    assert panda.n_dof == 7 and panda.joint_names == tuple(f"panda_joint{k}" for k in range(1, 8))
    assert panda.tool_frame == "panda_hand_tcp"
    lim = panda.limits
    np.testing.assert_array_equal(lim.max_torque, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_array_equal(lim.max_joint_speed, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_array_equal(lim.max_joint_acceleration, [15, 7.5, 10, 12.5, 15, 20, 20])
    np.testing.assert_array_equal(lim.lower_position, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    np.testing.assert_array_equal(lim.upper_position, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    np.testing.assert_array_equal(lim.max_joint_jerk, [7500, 3750, 5000, 6250, 7500, 10000, 10000])
    np.testing.assert_array_equal(lim.max_torque_rate, [1000] * 7)
    for key in ("max_torque", "max_joint_speed", "max_joint_acceleration", "max_joint_jerk", "max_torque_rate"):
        np.testing.assert_array_equal(getattr(lim, key), PANDA_LIMITS[key])
    assert panda.friction.is_zero


def test_panda_kinematics_match_franka_dh(panda):
    rng = np.random.default_rng(8)
    for q in [np.zeros(7)] + [rng.uniform(panda.limits.lower_position, panda.limits.upper_position)
                              for _ in range(10)]:
        p, rot = panda.forward_kinematics(q)
        t = panda_tcp(q)
        np.testing.assert_allclose(p, t[:3, 3], atol=1e-12)
        np.testing.assert_allclose(rot, t[:3, :3], atol=1e-12)


def test_panda_dynamics(panda):
    rng = np.random.default_rng(9)
    check_mass_matrix_spd(panda, rng, trials=5)
    check_rnea_terms(panda, rng, trials=5)
    check_kinematics_derivatives(panda, rng, trials=2)
    # the locked hand and fingers ride on joint 7: every mass of the file but the fixed base link's
    moved = sum(panda.model.inertias[j].mass for j in range(1, panda.model.njoints))
    assert moved == pytest.approx(4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555
                                  + 0.735522 + 0.73 + 2 * 0.015, abs=1e-12)


def test_panda_finger_unlocked_and_mimic_refused():
    with pytest.raises(CpptpValueError, match=r"'panda_finger_joint2' mimics joint 'panda_finger_joint1'"):
        load("panda", locked_joints={})
    eight = load("panda", locked_joints={"panda_finger_joint2": 0.0}, max_joint_acceleration=None,
                 max_joint_jerk=None, max_torque_rate=None)
    assert eight.n_dof == 8 and eight.joint_names[-1] == "panda_finger_joint1"
    assert eight.model.joints[8].shortname() == "JointModelPY"
    np.testing.assert_array_equal([eight.limits.lower_position[7], eight.limits.upper_position[7]], [0.0, 0.04])
    assert eight.limits.max_joint_speed[7] == 0.2     # m/s
    check_rnea_terms(eight, np.random.default_rng(10), trials=3)
    # the 7-joint defaults do not fit 8 joints: the message says so
    with pytest.raises(CpptpValueError, match=r"max_joint_acceleration must be a scalar or have shape \(8,\)"):
        load("panda", locked_joints={"panda_finger_joint2": 0.0})


def test_ocp_dynamics_accept_continuous_prismatic_and_locked(slider, arm_files):
    """One angle per continuous joint (nq = nv) is what cpptp.ocp's CasADi recursion needs."""
    from cpptp.ocp.dynamics import symbolic_dynamics

    locked = from_urdf(arm_files[0], "tool", locked_joints={"wrist": WRIST_LOCKED_AT})
    rng = np.random.default_rng(13)
    for robot in (slider, locked):
        dyn = symbolic_dynamics(robot)
        for _ in range(5):
            q, v, a = rng.uniform(-3, 3, robot.n_dof), rng.normal(size=robot.n_dof), rng.normal(size=robot.n_dof)
            np.testing.assert_allclose(np.array(dyn.inverse_dynamics(q, v, a)).ravel(), robot.rnea(q, v, a),
                                       atol=1e-9)
            np.testing.assert_allclose(np.array(dyn.mass_matrix(q)), robot.mass_matrix(q), atol=1e-9)


def test_mimic_on_a_fixed_joint_is_ignored(tmp_path):
    """Talos' grippers carry <mimic> on fixed joints: nothing is coupled, the file loads."""
    body = SLIDER_PENDULUM.replace(
        '<origin xyz="0.5 0 0" rpy="0 0 0"/></joint>',
        '<origin xyz="0.5 0 0" rpy="0 0 0"/><mimic joint="spin" multiplier="1.0"/></joint>')
    assert "<mimic" in body
    robot = from_urdf(write(tmp_path, body), "tool")
    reference = from_urdf(write(tmp_path, SLIDER_PENDULUM, name="plain"), "tool")
    assert tuple(robot.joint_names) == tuple(reference.joint_names) == ("lift", "spin")
    q, v, a = np.array([0.1, 0.7]), np.array([0.3, -1.2]), np.array([0.5, 2.0])
    np.testing.assert_array_equal(robot.rnea(q, v, a), reference.rnea(q, v, a))
    # on a moving joint the same element is still refused, naming the joint
    moving = SLIDER_PENDULUM.replace('<axis xyz="0 1 0"/><limit effort="20" velocity="3.0"/></joint>',
                                     '<axis xyz="0 1 0"/><limit effort="20" velocity="3.0"/>'
                                     '<mimic joint="lift"/></joint>')
    with pytest.raises(CpptpValueError, match=r"'spin' mimics joint 'lift'"):
        from_urdf(write(tmp_path, moving, name="coupled"), "tool")
