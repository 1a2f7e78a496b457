"""Real descriptions from the ``example-robot-data`` package (test extra): the Panda and a Kinova arm.

The package ships URDF files only (no Python module); it is found through its
distribution metadata.  Every test here is ``slow``.
"""

import importlib.metadata

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from cpptp.cp import DPOptions, solve  # noqa: E402
from cpptp.paths import JointPath  # noqa: E402
from cpptp.reference import Scheme, toppra_solve  # noqa: E402
from cpptp.robots import from_urdf, load  # noqa: E402
from cpptp.robots.shipped import PANDA_FINGERS_CLOSED  # noqa: E402
from cpptp.robots.urdf_xml import CONTINUOUS_JOINT_RANGE  # noqa: E402

from robot_properties import check_kinematics_derivatives, check_rnea_terms, check_skew_symmetry  # noqa: E402
from test_urdf_joints import full_state  # noqa: E402

pytestmark = pytest.mark.slow

KINOVA_CONTINUOUS = ("j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6")
KINOVA_TOOL = "j2s6s200_end_effector"


@pytest.fixture(scope="module")
def robots_dir():
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    root = dist.locate_file("cmeel.prefix/share/example-robot-data/robots")
    if not root.is_dir():
        pytest.skip(f"example-robot-data has no robots folder at {root}")
    return root


@pytest.fixture(scope="module")
def kinova_file(robots_dir):
    return robots_dir / "kinova_description" / "robots" / "kinova.urdf"


@pytest.fixture(scope="module")
def kinova(kinova_file):
    return from_urdf(kinova_file, KINOVA_TOOL)


def test_shipped_panda_is_the_upstream_file_without_meshes(robots_dir):
    upstream = from_urdf(robots_dir / "panda_description" / "urdf" / "panda.urdf", "panda_hand_tcp",
                         locked_joints=dict(PANDA_FINGERS_CLOSED))
    shipped = load("panda", max_joint_acceleration=None)
    np.testing.assert_array_equal(shipped.limits.max_torque, upstream.limits.max_torque)
    np.testing.assert_array_equal(shipped.limits.max_joint_speed, upstream.limits.max_joint_speed)
    np.testing.assert_array_equal(shipped.limits.lower_position, upstream.limits.lower_position)
    rng = np.random.default_rng(21)
    for _ in range(10):
        q, v, a = rng.uniform(-2, 2, 7), rng.normal(size=7), rng.normal(size=7)
        np.testing.assert_array_equal(shipped.rnea(q, v, a), upstream.rnea(q, v, a))
        np.testing.assert_array_equal(shipped.mass_matrix(q), upstream.mass_matrix(q))
        np.testing.assert_array_equal(shipped.forward_kinematics(q)[0], upstream.forward_kinematics(q)[0])


def test_kinova_continuous_joints_match_full_model(kinova, kinova_file):
    full = pin.buildModelFromUrdf(str(kinova_file))
    kinds = {full.names[j]: full.joints[j].shortname() for j in range(1, full.njoints)}
    assert all(kinds[name].startswith("JointModelRUB") for name in KINOVA_CONTINUOUS)
    assert kinova.n_dof == 6 and full.nq == 9
    for k, name in enumerate(kinova.joint_names):
        bound = CONTINUOUS_JOINT_RANGE if name in KINOVA_CONTINUOUS else None
        if bound is not None:
            assert kinova.limits.upper_position[k] == bound and kinova.limits.lower_position[k] == -bound
    data, tool = full.createData(), full.getFrameId(KINOVA_TOOL)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    names = list(kinova.joint_names)
    rng = np.random.default_rng(22)
    for _ in range(10):
        q, v, a = rng.uniform(-8, 8, 6), rng.normal(size=6), rng.normal(size=6)
        fq, fv, fa, cols = full_state(full, names, q, v, a, {})
        np.testing.assert_allclose(kinova.rnea(q, v, a), pin.rnea(full, data, fq, fv, fa)[cols], atol=1e-12)
        m = pin.crba(full, data, fq)
        np.testing.assert_allclose(kinova.mass_matrix(q), (np.triu(m) + np.triu(m, 1).T)[np.ix_(cols, cols)],
                                   atol=1e-13)
        pin.forwardKinematics(full, data, fq)
        np.testing.assert_allclose(kinova.forward_kinematics(q)[0],
                                   pin.updateFramePlacement(full, data, tool).translation, atol=1e-12)
        np.testing.assert_allclose(kinova.jacobian(q), pin.computeFrameJacobian(full, data, fq, tool, lwa)[:, cols],
                                   atol=1e-12)
        pin.forwardKinematics(full, data, fq, fv, np.zeros(full.nv))
        np.testing.assert_allclose(kinova.drift(q, v),
                                   pin.getFrameClassicalAcceleration(full, data, tool, lwa).vector, atol=1e-11)
    rng = np.random.default_rng(23)
    check_skew_symmetry(kinova, rng, trials=3)
    check_rnea_terms(kinova, rng, trials=3)
    check_kinematics_derivatives(kinova, rng, trials=2)


@pytest.mark.parametrize("case", ["panda", "kinova"])
def test_dp_matches_toppra_on_real_robots(case, kinova):
    if case == "panda":
        # torque, speed and Franka's acceleration limits; the DP does not plan with jerk or torque rate
        robot = load("panda", max_joint_jerk=None, max_torque_rate=None)
        rng = np.random.default_rng(31)
        lo, hi = robot.limits.lower_position, robot.limits.upper_position
        points = lo + (hi - lo) * rng.uniform(0.1, 0.9, size=(4, 7))
    else:
        robot = kinova                              # torque and speed limits
        points = np.array([[-4.0, 2.0, 1.5, -3.0, 2.0, -5.0],
                           [0.5, 3.0, 3.0, 1.0, 3.5, 0.0],
                           [7.0, 4.0, 4.5, 6.5, 4.0, 7.0]])   # continuous joints past ±2π
    path = JointPath(points)
    res = solve(robot, path, options=DPOptions(grid=1000))
    ref = toppra_solve(robot, path, grid=1000, scheme=Scheme.INTERPOLATION)
    assert res.ok, res.message
    assert abs(res.duration / ref.duration - 1.0) < 5e-4
    np.testing.assert_allclose(np.sqrt(res.x), np.sqrt(ref.x), atol=2e-3 * np.sqrt(res.x).max())
    fine = res.trajectory.audit(robot, dt=1e-3, tolerance=5e-3)
    assert fine.ok, str(fine)
