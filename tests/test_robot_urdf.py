"""URDF robots through Pinocchio (cpptp.robots.urdf, pinocchio_robot) and the shipped UR5 (cpptp.robots.shipped)."""

import math
import subprocess
import sys

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

import cpptp  # noqa: E402
from cpptp.errors import CpptpValueError, ModelFileError, UnknownRobotError  # noqa: E402
from cpptp.robots import Planar2DoF, available, from_urdf, load  # noqa: E402
from cpptp.robots.pinocchio_robot import PinocchioRobot  # noqa: E402
from cpptp.robots.shipped import SHIPPED_MODELS, model_path  # noqa: E402

from robot_properties import (check_kinematics_derivatives, check_mass_matrix_spd, check_rnea_terms,  # noqa: E402
                              check_skew_symmetry, random_state, rk4_energy_drift)

UR5_DH = dict(  # UR's standard DH table for the UR5 (CB3)
    d=[0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823],
    a=[0.0, -0.425, -0.39225, 0.0, 0.0, 0.0],
    alpha=[math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0],
)
UR5_MASS = [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879]
UR5_COM_DH = [  # centre of mass of link i in DH frame i (UR's published table)
    [0.0, -0.02561, 0.00193], [0.2125, 0.0, 0.11336], [0.15, 0.0, 0.0265],
    [0.0, -0.0018, 0.01634], [0.0, 0.0018, 0.01634], [0.0, 0.0, -0.001159],
]


def dh_frames(q):
    """Standard DH: T_{i-1,i} = Rz(θ) Tz(d) Tx(a) Rx(α); returns the 4×4 T_0i, i = 1..6."""
    t = np.eye(4)
    out = []
    for qi, d, a, al in zip(q, UR5_DH["d"], UR5_DH["a"], UR5_DH["alpha"]):
        ct, st, ca, sa = math.cos(qi), math.sin(qi), math.cos(al), math.sin(al)
        t = t @ np.array([[ct, -st * ca, st * sa, a * ct],
                          [st, ct * ca, -ct * sa, a * st],
                          [0.0, sa, ca, d],
                          [0.0, 0.0, 0.0, 1.0]])
        out.append(t)
    return out


@pytest.fixture
def rng():
    return np.random.default_rng(7)


@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


@pytest.fixture(scope="module")
def ur5_rigid():
    return load("ur5", friction=None)


# -- UR5 dynamics ------------------------------------------------------------------------

def test_ur5_loads_with_published_limits(ur5):
    assert isinstance(ur5, PinocchioRobot) and ur5.name == "ur5" and ur5.n_dof == 6
    assert ur5.joint_names == ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                               "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
    np.testing.assert_array_equal(ur5.limits.max_torque, [150, 150, 150, 28, 28, 28])
    np.testing.assert_allclose(ur5.limits.max_joint_speed, [math.pi] * 6)
    np.testing.assert_allclose(ur5.limits.lower_position, [-2 * math.pi] * 6)
    np.testing.assert_allclose(ur5.limits.upper_position, [2 * math.pi] * 6)
    assert ur5.limits.max_joint_acceleration is not None
    assert (ur5.limits.max_joint_acceleration > 0).all()
    assert not ur5.friction.is_zero
    assert ur5.tool_frame == "tool0"
    # issue 16: the assumed rotor inertia of a 101:1 gear is part of the shipped model (the task
    # files' UR5 and the API's are one robot); rotor_inertia=None leaves the URDF's zero armature
    np.testing.assert_allclose(ur5.armature, 101.0 ** 2 * np.array([3e-5, 3e-5, 3e-5, 1e-5, 1e-5, 1e-5]),
                               rtol=1e-12)
    np.testing.assert_array_equal(load("ur5", rotor_inertia=None).armature, 0.0)


def test_ur5_dynamics_properties(ur5, rng):
    check_mass_matrix_spd(ur5, rng)
    check_skew_symmetry(ur5, rng)
    check_rnea_terms(ur5, rng)           # friction on: rnea = M a + C v + g + τ_f, and FD inverts it


def test_ur5_friction_enters_rnea(ur5, ur5_rigid, rng):
    q, v, a = random_state(ur5, rng)
    diff = ur5.rnea(q, v, a) - ur5_rigid.rnea(q, v, a)
    np.testing.assert_allclose(diff, ur5.friction.viscous * v + ur5.friction.coulomb * np.sign(v),
                               atol=1e-10)


def test_ur5_gravity_and_energy_consistent(ur5_rigid, rng):
    # g = ∂V/∂q, and Pinocchio's kinetic energy is ½ vᵀ M v.
    h = 1e-6
    for _ in range(5):
        q, v, _ = random_state(ur5_rigid, rng)
        dv = [(ur5_rigid.potential_energy(q + h * e) - ur5_rigid.potential_energy(q - h * e)) / (2 * h)
              for e in np.eye(6)]
        np.testing.assert_allclose(ur5_rigid.gravity(q), dv, atol=1e-6)
        np.testing.assert_allclose(ur5_rigid.kinetic_energy(q, v),
                                   0.5 * v @ ur5_rigid.mass_matrix(q) @ v, rtol=1e-12)


def test_ur5_kinematics_derivatives(ur5, rng):
    check_kinematics_derivatives(ur5, rng)


def test_results_are_copies_not_views(ur5):
    q1, q2 = np.full(6, 0.3), np.full(6, -1.1)
    p1, r1 = ur5.forward_kinematics(q1)
    j1, m1, g1 = ur5.jacobian(q1), ur5.mass_matrix(q1), ur5.gravity(q1)
    c1, d1 = ur5.coriolis_matrix(q1, q1), ur5.drift(q1, q1)
    saved = [x.copy() for x in (p1, r1, j1, m1, g1, c1, d1)]
    ur5.forward_kinematics(q2), ur5.jacobian(q2), ur5.mass_matrix(q2), ur5.gravity(q2)
    ur5.coriolis_matrix(q2, q2), ur5.drift(q2, q2), ur5.rnea(q2, q2, q2)
    for before, after in zip(saved, (p1, r1, j1, m1, g1, c1, d1)):
        np.testing.assert_array_equal(before, after)


def test_pickle_and_deepcopy_give_an_equal_robot_with_its_own_workspace(rng):
    """A process pool or a deepcopy gets the same robot (friction, gears, limits) and its own Data."""
    import copy
    import pickle

    robot = load("ur5", gear_ratio=[101.0] * 6, rotor_inertia=[1e-5] * 6)
    for twin in (pickle.loads(pickle.dumps(robot)), copy.deepcopy(robot)):
        assert type(twin) is PinocchioRobot and twin.data is not robot.data
        assert twin.name == robot.name and twin.tool_frame == robot.tool_frame
        np.testing.assert_array_equal(twin.armature, robot.armature)
        np.testing.assert_array_equal(twin.limits.max_torque, robot.limits.max_torque)
        np.testing.assert_array_equal(twin.friction.coulomb, robot.friction.coulomb)
        q, v, a = rng.normal(size=(3, 6))
        np.testing.assert_array_equal(twin.rnea(q, v, a), robot.rnea(q, v, a))
        np.testing.assert_array_equal(twin.forward_kinematics(q)[0], robot.forward_kinematics(q)[0])


def test_ur5_energy_conserved_short(ur5_rigid):
    q0 = np.array([0.3, -1.0, 1.2, -0.5, 0.8, 0.1])
    v0 = np.array([2.0, -1.5, 2.5, 3.0, -2.5, 3.0])
    drift = rk4_energy_drift(ur5_rigid, q0, v0, duration=2.0, dt=1e-3)
    assert drift < 1e-6
    # also against the kinetic energy alone (the zero of V is arbitrary)
    e0 = ur5_rigid.kinetic_energy(q0, v0) + ur5_rigid.potential_energy(q0)
    assert drift * abs(e0) / ur5_rigid.kinetic_energy(q0, v0) < 1e-5


@pytest.mark.slow
def test_ur5_energy_conserved_fine_step(ur5_rigid):
    q0 = np.array([0.3, -1.0, 1.2, -0.5, 0.8, 0.1])
    v0 = np.array([2.0, -1.5, 2.5, 3.0, -2.5, 3.0])
    drift = rk4_energy_drift(ur5_rigid, q0, v0, duration=2.0, dt=1e-4)
    e0 = ur5_rigid.kinetic_energy(q0, v0) + ur5_rigid.potential_energy(q0)
    assert drift < 1e-6
    assert drift * abs(e0) / ur5_rigid.kinetic_energy(q0, v0) < 1e-8


# -- UR5 data against the DH table -------------------------------------------------------

def test_ur5_zero_pose_matches_dh(ur5):
    p, rot = ur5.forward_kinematics(np.zeros(6))
    t06 = dh_frames(np.zeros(6))[-1]
    np.testing.assert_allclose(p, t06[:3, 3], atol=1e-12)
    np.testing.assert_allclose(rot, t06[:3, :3], atol=1e-12)
    # the textbook closed form of the zero pose
    np.testing.assert_allclose(p, [-0.425 - 0.39225, -(0.10915 + 0.0823), 0.089159 - 0.09465], atol=1e-12)


def test_ur5_pose_matches_dh_everywhere(ur5, rng):
    for _ in range(20):
        q = rng.uniform(-2 * np.pi, 2 * np.pi, 6)
        p, rot = ur5.forward_kinematics(q)
        t06 = dh_frames(q)[-1]
        np.testing.assert_allclose(p, t06[:3, 3], atol=1e-12)
        np.testing.assert_allclose(rot, t06[:3, :3], atol=1e-12)


def test_ur5_masses_and_centres_of_mass_match_published(ur5, rng):
    model, data = ur5.model, ur5.data
    for i in range(6):
        assert model.inertias[i + 1].mass == pytest.approx(UR5_MASS[i], abs=1e-12)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        pin.forwardKinematics(model, data, q)
        frames = dh_frames(q)
        for i in range(6):
            got = data.oMi[i + 1].act(model.inertias[i + 1].lever)
            expect = frames[i][:3, :3] @ UR5_COM_DH[i] + frames[i][:3, 3]
            np.testing.assert_allclose(got, expect, atol=1e-12, err_msg=f"link {i + 1}")


def test_shipped_model_found_as_package_resource():
    assert set(SHIPPED_MODELS) == {"ur5", "panda"}
    for name in SHIPPED_MODELS:
        res = model_path(name)
        assert res.is_file() and "<robot" in res.read_text(encoding="utf-8")
    assert available() == ("planar2dof", "ur5", "panda")


# -- gears, motors, armature, overrides --------------------------------------------------

def test_gear_ratio_motor_torque_and_rotor_inertia(rng):
    bare = load("ur5", friction=None, rotor_inertia=None)
    gear = np.array([101.0, 101.0, 101.0, 101.0, 101.0, 101.0])
    motor = np.array([1.25, 1.25, 1.25, 0.25, 0.25, 0.25])
    rotor = np.array([4e-5, 4e-5, 4e-5, 1e-5, 1e-5, 1e-5])
    geared = load("ur5", friction=None, gear_ratio=gear, max_motor_torque=motor, rotor_inertia=rotor)
    np.testing.assert_allclose(geared.limits.max_torque, gear * motor)
    np.testing.assert_allclose(geared.armature, gear ** 2 * rotor)
    for _ in range(5):
        q, v, a = random_state(geared, rng)
        np.testing.assert_allclose(geared.mass_matrix(q) - bare.mass_matrix(q),
                                   np.diag(gear ** 2 * rotor), atol=1e-12)
        np.testing.assert_allclose(geared.rnea(q, v, a) - bare.rnea(q, v, a),
                                   gear ** 2 * rotor * a, atol=1e-10)
    check_skew_symmetry(geared, rng, trials=3)
    check_rnea_terms(geared, rng, trials=3)


def test_overrides_and_planar_by_name():
    r = load("ur5", max_torque=100.0, max_joint_speed=[1, 2, 3, 4, 5, 6], position_limits=False,
             max_joint_acceleration=None, friction={"viscous": 1.0}, tool_frame="wrist_3_link")
    np.testing.assert_array_equal(r.limits.max_torque, [100.0] * 6)
    np.testing.assert_array_equal(r.limits.max_joint_speed, [1, 2, 3, 4, 5, 6])
    assert r.limits.lower_position is None and r.limits.max_joint_acceleration is None
    np.testing.assert_array_equal(r.friction.coulomb, 0.0)
    np.testing.assert_array_equal(r.friction.viscous, 1.0)
    # wrist_3_link is 0.0823 m behind tool0 along the tool z axis
    p_tool, rot = load("ur5").forward_kinematics(np.full(6, 0.4))
    p_w3, _ = r.forward_kinematics(np.full(6, 0.4))
    np.testing.assert_allclose(p_tool - p_w3, 0.0823 * rot[:, 2], atol=1e-12)
    p = load("planar2dof", b1=180, b2=45)
    assert isinstance(p, Planar2DoF) and (p.b1, p.b2) == (180, 45)
    assert load("UR5").n_dof == 6


# -- Planar2DoF against a Pinocchio model of the same arm ---------------------------------

G = 9.81
P2 = 245.3 / G            # m2 lc2, so that g2 = m2 lc2 g exactly
L1 = 25.0 / P2            # b4 = m2 l1 lc2 = 25  →  l1 = b4 g / g2 ≈ 0.9998 m
M1, M2 = 60.0, 50.0
LC1, LC2 = (80.0 - M2 * L1) / M1, P2 / M2            # m1 lc1 + m2 l1 = g1 / g = 80
I2 = 23.5 - M2 * LC2 ** 2                            # b3 = I2 + m2 lc2²
I1 = 200.0 - 23.5 - M1 * LC1 ** 2 - M2 * L1 ** 2     # b1 = I1 + m1 lc1² + m2 l1² + b3 = 200

# The arm moves in the world x–z plane: joint axes along −y, so a link at angle q
# points to (cos q, 0, sin q) and Pinocchio's gravity −z is the arm's "−y".
PLANAR_URDF = f"""<?xml version="1.0"?>
<robot name="planar_check">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="4.71238898038469"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="{LC1!r} 0 0" rpy="0 0 0"/><mass value="{M1!r}"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="{I1!r}" iyz="0" izz="{I1!r}"/></inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="{L1!r} 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-10" upper="10" effort="1000" velocity="4.71238898038469"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="{LC2!r} 0 0" rpy="0 0 0"/><mass value="{M2!r}"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="{I2!r}" iyz="0" izz="{I2!r}"/></inertial>
  </link>
  <joint name="hand_joint" type="fixed">
    <parent link="link2"/><child link="hand"/><origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hand"/>
</robot>
"""


@pytest.fixture(scope="module")
def planar_pair(tmp_path_factory):
    path = tmp_path_factory.mktemp("urdf") / "planar.urdf"
    path.write_text(PLANAR_URDF)
    friction = {"viscous": [5.0, 2.0], "coulomb": [3.0, 1.0]}
    # armature 99 on joint 2 through the motor route: i² J_m = 1² · 99
    urdf = from_urdf(path, "hand", friction=friction, gear_ratio=[1.0, 1.0], rotor_inertia=[0.0, 99.0])
    return Planar2DoF(viscous=friction["viscous"], coulomb=friction["coulomb"]), urdf


def test_planar_parameters_are_physical():
    assert I1 > 0 and I2 > 0 and LC1 > 0 and abs(L1 - 1.0) < 1e-3


def test_planar2dof_matches_pinocchio(planar_pair, rng):
    closed, urdf = planar_pair
    np.testing.assert_allclose(urdf.limits.max_torque, closed.limits.max_torque)
    np.testing.assert_allclose(urdf.limits.max_joint_speed, closed.limits.max_joint_speed)
    np.testing.assert_allclose(urdf.armature, [0.0, 99.0])
    for _ in range(20):
        q, v, a = (rng.uniform(-np.pi, np.pi, 2), 2 * rng.normal(size=2), 5 * rng.normal(size=2))
        np.testing.assert_allclose(urdf.mass_matrix(q), closed.mass_matrix(q), rtol=0, atol=1e-9)
        np.testing.assert_allclose(urdf.gravity(q), closed.gravity(q), rtol=0, atol=1e-9)
        np.testing.assert_allclose(urdf.coriolis_matrix(q, v), closed.coriolis_matrix(q, v), rtol=0, atol=1e-9)
        np.testing.assert_allclose(urdf.rnea(q, v, a), closed.rnea(q, v, a), rtol=0, atol=1e-9)
        tau = 300 * rng.normal(size=2)
        np.testing.assert_allclose(urdf.forward_dynamics(q, v, tau), closed.forward_dynamics(q, v, tau),
                                   rtol=0, atol=1e-9)
        np.testing.assert_allclose(urdf.potential_energy(q), closed.potential_energy(q), rtol=0, atol=1e-9)


# -- bad input ---------------------------------------------------------------------------

def _ur5_text():
    return model_path("ur5").read_text(encoding="utf-8")


def test_missing_urdf_file(tmp_path):
    with pytest.raises(ModelFileError, match=r"path .*nope\.urdf.*not found"):
        from_urdf(tmp_path / "nope.urdf", "tool0")


def test_unreadable_urdf_file(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelFileError, match=r"bad\.urdf"):
        from_urdf(bad, "a")


def test_unknown_tool_frame():
    with pytest.raises(ModelFileError, match=r"tool_frame 'flange'.*'tool0'"):
        load("ur5", tool_frame="flange")


def test_unknown_robot_name():
    with pytest.raises(UnknownRobotError, match=r"'ur10'.*planar2dof.*ur5"):
        load("ur10")
    with pytest.raises(cpptp.CpptpValueError):
        load(None)


def test_zero_effort_in_urdf_without_override(tmp_path):
    text = _ur5_text().replace('effort="28.0" velocity="3.141592653589793"/>\n  </joint>\n\n  <link name="wrist_3_link">',
                               'effort="0.0" velocity="3.141592653589793"/>\n  </joint>\n\n  <link name="wrist_3_link">')
    assert text != _ur5_text()
    path = tmp_path / "ur5_zero.urdf"
    path.write_text(text)
    with pytest.raises(CpptpValueError, match=r"max_torque\[5\] \(joint 5 'wrist_3_joint'\) = 0\.0.*URDF"):
        from_urdf(path, "tool0")
    assert from_urdf(path, "tool0", max_torque=28.0).limits.max_torque[5] == 28.0


@pytest.mark.parametrize("kwargs, match", [
    ({"max_torque": [150, 150, -1.0, 28, 28, 28]}, r"max_torque\[2\] \(joint 2 'elbow_joint'\) = -1\.0"),
    ({"max_joint_speed": 0.0}, r"max_joint_speed\[0\] \(joint 0 'shoulder_pan_joint'\) = 0\.0"),
    ({"max_joint_acceleration": [1, 1, 1, 1, -5, 1]}, r"max_joint_acceleration\[4\].*wrist_2_joint.*-5"),
    ({"friction": {"viscous": [float("nan")] + [0.0] * 5}}, r"friction viscous\[0\] \(joint 0 'shoulder_pan_joint'\) = nan is not finite"),
    ({"friction": {"coulomb": [1, 1, 1, 1, 1, -1.0]}}, r"coulomb\[5\].*-1\.0"),
    ({"friction": {"viscus": 1.0}}, r"unknown keys \['viscus'\]"),
    ({"friction": "lots"}, r"friction must be"),
    ({"gear_ratio": [100.0] * 5, "max_motor_torque": 1.0}, r"gear_ratio must be a scalar or have shape \(6,\).*got shape \(5,\)"),
    ({"gear_ratio": [100, 100, 0, 100, 100, 100], "max_motor_torque": 1.0}, r"gear_ratio\[2\].*0\.0"),
    # the shipped UR5 has a gear ratio (with its rotor inertia): drop it to reach these checks
    ({"gear_ratio": None, "max_motor_torque": 1.0}, r"max_motor_torque needs gear_ratio"),
    ({"gear_ratio": None, "rotor_inertia": 1e-5}, r"rotor_inertia needs gear_ratio"),
    ({"gear_ratio": 100, "rotor_inertia": [1e-5] * 5 + [-1e-5]}, r"rotor_inertia\[5\].*-1e-05"),
    ({"gear_ratio": 100, "max_motor_torque": 1.0, "max_torque": 100.0}, r"not both"),
    ({"position_limits": ([0.0] * 6, [0.0] * 6)}, r"joint 0 'shoulder_pan_joint'.*lower position limit 0\.0"),
    ({"position_limits": "yes"}, r"position_limits must be"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(CpptpValueError, match=match):
        load("ur5", **kwargs)


def test_bad_state_shape(ur5):
    with pytest.raises(CpptpValueError, match=r"q must have shape \(6,\), got shape \(5,\)"):
        ur5.mass_matrix(np.zeros(5))
    with pytest.raises(CpptpValueError, match=r"v must have shape \(6,\)"):
        ur5.drift(np.zeros(6), np.zeros(7))


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_floating_and_planar_joints_rejected(tmp_path, kind):
    path = tmp_path / "arm.urdf"
    path.write_text(f"""<?xml version="1.0"?><robot name="arm"><link name="base"/>
      <joint name="free" type="{kind}"><parent link="base"/><child link="l1"/></joint>
      <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
      </inertial></link></robot>""")
    with pytest.raises(ModelFileError, match=rf"arm\.urdf.*joint 'free': type '{kind}' is not supported"):
        from_urdf(path, "l1")


def test_pinocchio_continuous_joint_model_rejected_with_hint():
    model = pin.buildModelFromXML("""<robot name="spin"><link name="base"/>
      <joint name="spin" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
      <limit effort="10" velocity="1"/></joint>
      <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
      </inertial></link></robot>""")
    with pytest.raises(CpptpValueError, match=r"joint 0 'spin' is a JointModelRUBZ.*from_urdf.*one angle"):
        PinocchioRobot(model, "l1")


def test_free_flyer_model_rejected():
    model = pin.buildModelFromXML(_ur5_text(), pin.JointModelFreeFlyer())
    with pytest.raises(CpptpValueError, match=r"FreeFlyer.*fixed base"):
        PinocchioRobot(model, "tool0")


# -- import hygiene ----------------------------------------------------------------------

def test_import_does_not_load_pinocchio():
    code = ("import sys, cpptp, cpptp.robots, cpptp.robots.urdf, cpptp.robots.shipped, cpptp.robots.pinocchio_robot\n"
            "cpptp.robots.available()\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('pinocchio', 'casadi', 'matplotlib'))\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)


# -- numbers Pinocchio's parser would not read (issue 16): refused, naming the element ------------
# Before, " 4.0 " and "1_0" passed cpptp's checks (Python's float reads both) while Pinocchio's
# parser refused them on stderr and built the link massless; a negative velocity named no joint.

@pytest.mark.parametrize("old, new, match", [
    ('<mass value="4.0"/>', '<mass value=" 4.0 "/>', r"link 'base_link' <inertial>: <mass value=' 4\.0 '> must be a number"),
    ('<mass value="4.0"/>', '<mass value="4_0"/>', r"link 'base_link' <inertial>: <mass value='4_0'> must be a number"),
    ('effort="150.0" velocity="3.141592653589793"', 'effort="150.0" velocity="-1"',
     r"joint 'shoulder_pan_joint': <limit velocity='-1'> must be >= 0 rad/s"),
    ('effort="150.0" velocity="3.141592653589793"', 'effort="-150.0" velocity="3.141592653589793"',
     r"joint 'shoulder_pan_joint': <limit effort='-150\.0'> must be >= 0 N m"),
])
def test_urdf_numbers_are_read_as_pinocchio_reads_them(tmp_path, old, new, match):
    text = _ur5_text().replace(old, new, 1)
    assert text != _ur5_text()
    path = tmp_path / "ur5_bad.urdf"
    path.write_text(text)
    with pytest.raises(ModelFileError, match=match):
        from_urdf(path, "tool0")


def test_a_shipped_robot_takes_the_name_it_is_given():
    # issue 16: load("ur5", name=...) raised "got multiple values for argument 'name'"
    assert load("ur5", name="my_arm").name == "my_arm"
    assert load("ur5").name == "ur5"
