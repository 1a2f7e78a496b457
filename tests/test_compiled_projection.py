"""The compiled projection (``Robot.rigid_path_terms``) against Pinocchio, and the DP on it.

``PinocchioRobot.rigid_path_terms`` runs one Numba RNEA over all the points of a
path (:mod:`cpptp.robots.tree_kernels`).  The references are Pinocchio's own algorithms called point by
point: ``rnea`` (without gravity for ``a`` and ``b``) and, as a second
algorithm, ``crba`` and ``computeCoriolisMatrix`` (``a = M q'``,
``b = M q'' + C q'``) with ``computeGeneralizedGravity``; and, for the DP, the
rnea-based projection the base class ``Robot`` computes.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from cpptp.cp import DPOptions, LimitEnforcement, project, solve  # noqa: E402
from cpptp.paths import JointPath  # noqa: E402
from cpptp.robots import Robot, available, from_urdf, load  # noqa: E402
from cpptp.robots.pinocchio_robot import PinocchioRobot  # noqa: E402
from cpptp.robots.rigid_tree import RigidTree  # noqa: E402

from robustness_cases import problem  # noqa: E402

#: Relative error allowed against Pinocchio, per point, in the infinity norm.
RTOL = 1e-12


class RneaProjection(PinocchioRobot):
    """The same robot projected by the base class's three ``rnea_batch`` calls (Pinocchio, point by point)."""

    rigid_path_terms = Robot.rigid_path_terms


def _reference_robot(robot: Robot) -> Robot:
    """``robot`` with the projection of the base class (the code before the compiled one).

    The seed arm keeps it (its ``rnea_batch`` is its closed form): it is its own reference.
    """
    if isinstance(robot, PinocchioRobot):
        return RneaProjection(robot.model, robot.tool_frame, limits=robot.limits, friction=robot.friction,
                              name=robot.name)
    assert type(robot).rigid_path_terms is Robot.rigid_path_terms
    return robot


def _pinocchio_terms(model, q, dq, ddq):
    """``a, b, c`` from Pinocchio's rnea point by point, and again from crba, the Coriolis matrix and gravity."""
    free = pin.Model(model)
    free.gravity.linear[:] = 0.0
    data, free_data = model.createData(), free.createData()
    zero = np.zeros(model.nv)
    by_rnea = [np.array([pin.rnea(free, free_data, qk, zero, dqk) for qk, dqk in zip(q, dq)]),
               np.array([pin.rnea(free, free_data, qk, dqk, ddqk) for qk, dqk, ddqk in zip(q, dq, ddq)]),
               np.array([pin.rnea(model, data, qk, zero, zero) for qk in q])]
    a, b, c = [], [], []
    for qk, dqk, ddqk in zip(q, dq, ddq):
        mass = pin.crba(model, data, qk)
        mass = np.triu(mass) + np.triu(mass, 1).T
        coriolis = pin.computeCoriolisMatrix(model, data, qk, dqk)
        a.append(mass @ dqk)
        b.append(mass @ ddqk + coriolis @ dqk)
        c.append(pin.computeGeneralizedGravity(model, data, qk))
    return by_rnea, [np.array(a), np.array(b), np.array(c)]


def _assert_close(got, want, label):
    """Each row of ``got`` within RTOL of ``want``'s row, relative to the row's largest entry."""
    scale = np.abs(want).max(axis=1, keepdims=True)
    error = np.abs(got - want) / np.maximum(scale, 1e-300)
    worst = int(np.argmax(error.max(axis=1)))
    assert error.max() <= RTOL, f"{label}: relative error {error.max():.3g} at point {worst}"


def _random_points(n, seed, count=40):
    rng = np.random.default_rng(seed)
    return rng.uniform(-3.0, 3.0, (count, n)), rng.uniform(-2.0, 2.0, (count, n)), rng.uniform(-5.0, 5.0, (count, n))


def _check_against_pinocchio(robot, seed, label):
    q, dq, ddq = _random_points(robot.n_dof, seed)
    got = robot.rigid_path_terms(q, dq, ddq)
    by_rnea, by_crba = _pinocchio_terms(robot.model, q, dq, ddq)
    for name, x, y, z in zip("abc", got, by_rnea, by_crba):
        _assert_close(x, y, f"{label}: {name} against rnea")
        _assert_close(x, z, f"{label}: {name} against crba/Coriolis/gravity")


@pytest.mark.parametrize("name", [name for name in available() if name != "planar2dof"])
@pytest.mark.parametrize("seed", [0, 1])
def test_shipped_urdf_robots_equal_pinocchio(name, seed):
    robot = load(name)
    assert isinstance(robot, PinocchioRobot)
    if name == "ur5":
        assert np.all(robot.armature > 0)           # the shipped UR5's rotor inertia is in M
    _check_against_pinocchio(robot, seed, name)


def _unaligned_tree_model():
    """A branching tree of every joint type cpptp takes, at odd placements, with armature."""
    rng = np.random.default_rng(11)

    def unit(v):
        v = np.asarray(v, dtype=float)
        return v / np.linalg.norm(v)

    model = pin.Model()
    model.name = "tree"
    joints = [(0, pin.JointModelRX()), (1, pin.JointModelRevoluteUnaligned(unit([0.3, -0.5, 0.8]))),
              (2, pin.JointModelPY()), (2, pin.JointModelPrismaticUnaligned(unit([0.6, 0.0, -0.8]))),
              (4, pin.JointModelRY()), (1, pin.JointModelPX()), (6, pin.JointModelRZ()),
              (7, pin.JointModelPZ())]
    for k, (parent, joint) in enumerate(joints):
        placement = pin.SE3(pin.exp3(rng.uniform(-2.0, 2.0, 3)), rng.uniform(-0.4, 0.4, 3))
        jid = model.addJoint(parent, joint, placement, f"j{k}")
        com = rng.uniform(-0.2, 0.2, 3)
        root = rng.uniform(-1.0, 1.0, (3, 3))
        inertia = root @ root.T + 0.1 * np.eye(3)
        model.appendBodyToJoint(jid, pin.Inertia(float(rng.uniform(0.5, 4.0)), com, inertia), pin.SE3.Identity())
        model.addBodyFrame(f"link{k}", jid, pin.SE3.Identity(), 0)
    model.armature = rng.uniform(0.0, 0.3, model.nv)
    model.effortLimit[:] = 100.0
    model.velocityLimit[:] = 3.0
    return model


def test_every_joint_type_on_a_branching_tree_equals_pinocchio():
    model = _unaligned_tree_model()
    kinds = {model.joints[j].shortname() for j in range(1, model.njoints)}
    assert {"JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned", "JointModelPX", "JointModelPY",
            "JointModelPZ", "JointModelRX", "JointModelRY", "JointModelRZ"} <= kinds
    assert any(model.parents[j] != j - 1 for j in range(1, model.njoints))     # a tree, not a chain
    robot = PinocchioRobot(model, "link7")
    for seed in (0, 1, 2):
        _check_against_pinocchio(robot, seed, "tree")


def test_locked_joints_are_reduced_away_and_the_rest_match():
    # the shipped Panda locks its two fingers; lock an arm joint too, away from zero
    robot = load("panda", locked_joints={"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02,
                                         "panda_joint4": -1.2},
                 max_joint_acceleration=None, max_joint_jerk=None, max_torque_rate=None)
    assert robot.n_dof == 6 and robot.model.nv == 6
    assert RigidTree.from_model(robot.model).n_dof == 6
    _check_against_pinocchio(robot, 5, "panda, joint 4 locked")


def _erd_robots_folder():
    import importlib.metadata

    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not root.is_dir():
        pytest.skip(f"example-robot-data has no robots folder at {root}")
    return root


def _erd_robot(path: Path):
    """The URDF as benchmarks/urdf_census.py loads it (last link as tool, mimic joints locked), or None if refused."""
    from cpptp.errors import CpptpValueError

    root = ET.parse(path).getroot()
    links = [link.get("name") for link in root.iter("link")]
    mimic = {j.get("name"): 0.0 for j in root.iter("joint") if j.find("mimic") is not None and j.get("type") != "fixed"}
    for locked in ({}, mimic) if mimic else ({},):
        try:
            return from_urdf(path, links[-1] if links else "base_link", locked_joints=locked or None)
        except CpptpValueError:
            continue
    return None


#: A few example-robot-data files that cover a prismatic joint (Baxter, the Panda's finger), unaligned
#: revolute axes (TIAGo Pro, Alex with hands), a branching tree (a quadruped) and an arm (Kinova).
ERD_QUICK = ("baxter_description/urdf/baxter.urdf", "tiago_pro_description/robots/tiago_pro.urdf",
             "solo_description/robots/solo12.urdf", "kinova_description/robots/kinova.urdf",
             "panda_description/urdf/panda.urdf", "alex_description/urdf/alex_sake_hands.urdf")


@pytest.mark.parametrize("relative", ERD_QUICK)
def test_example_robot_data_files_equal_pinocchio(relative):
    path = _erd_robots_folder() / relative
    if not path.is_file():
        pytest.skip(f"example-robot-data has no {relative}")
    robot = _erd_robot(path)
    assert robot is not None, f"{relative} no longer loads"
    _check_against_pinocchio(robot, 3, relative)


def test_every_loadable_example_robot_data_file_equals_pinocchio():
    root = _erd_robots_folder()
    checked = 0
    for path in sorted(root.rglob("*.urdf")):
        robot = _erd_robot(path)
        if robot is None:
            continue
        _check_against_pinocchio(robot, 7, str(path.relative_to(root)))
        checked += 1
    assert checked >= 30          # benchmarks/urdf_census.py: 39 of 69 load


def test_projection_arrays_equal_the_rnea_projection():
    robot = load("ur5")                                   # friction and rotor inertia of the shipped model
    path = JointPath(np.random.default_rng(8).uniform(-1.2, 1.2, size=(5, 6)))
    got, want = project(robot, path, 300), project(_reference_robot(robot), path, 300)
    for name in ("a", "b", "c", "viscous", "coulomb", "q", "dq", "ddq"):
        x, y = getattr(got, name), getattr(want, name)
        # the reference's a and b come from rnea less g: round-off of the size of g's
        scale = np.maximum(np.abs(y).max(axis=1, keepdims=True), np.abs(want.c).max(axis=1, keepdims=True))
        assert np.all(np.abs(x - y) <= RTOL * scale), name


#: The seeded problems: the first 30 UR5 problems of the robustness suite's generator (random limits,
#: friction or none, acceleration limits or none, boundary speeds); its seed-arm problems project as before.
SUITE_SEED = 77


def _suite():
    problems, k = [], 0
    while len(problems) < 30:
        p = problem(SUITE_SEED, k, grids=(100, 200))
        k += 1
        if isinstance(p.robot, PinocchioRobot):
            problems.append(p)
    return problems


@pytest.mark.parametrize("enforcement", [LimitEnforcement.THROUGHOUT, LimitEnforcement.GRID_POINTS])
def test_dp_durations_are_unchanged_on_a_seeded_suite(enforcement):
    solved = 0
    for p in _suite():
        options = DPOptions(grid=p.grid, enforcement=enforcement)
        got = solve(p.robot, p.path, options=options, **p.speeds)
        want = solve(_reference_robot(p.robot), p.path, options=options, **p.speeds)
        assert got.status is want.status, p.label
        if want.status.ok:
            solved += 1
            assert abs(got.duration - want.duration) <= 1e-12 * want.duration, (
                f"{p.label}: {got.duration!r} against {want.duration!r}")
    assert solved >= 15


def test_dp_durations_are_unchanged_on_the_issue_case():
    # issue 18's UR5 case: a random 5-point joint path in ±1.2 rad, no friction, N = 1000
    robot = load("ur5", friction=None)
    path = JointPath(np.random.default_rng(0).uniform(-1.2, 1.2, size=(5, 6)))
    reference = _reference_robot(robot)
    for enforcement in LimitEnforcement:
        options = DPOptions(grid=1000, enforcement=enforcement)
        got, want = solve(robot, path, options=options), solve(reference, path, options=options)
        assert got.status.ok and want.status.ok
        assert abs(got.duration - want.duration) <= 1e-12 * want.duration, enforcement


def test_a_copy_and_a_pickle_project_alike():
    import copy
    import pickle

    robot = load("ur5")
    q, dq, ddq = _random_points(6, 9, count=5)
    first = robot.rigid_path_terms(q, dq, ddq)
    for other in (copy.copy(robot), copy.deepcopy(robot), pickle.loads(pickle.dumps(robot))):
        for x, y in zip(other.rigid_path_terms(q, dq, ddq), first):
            np.testing.assert_array_equal(x, y)


class _Payload(PinocchioRobot):
    """A UR5 whose inverse dynamics it declares itself: 5 N m more on joint 1, in rnea_batch alone."""

    def rnea_batch(self, q, v, a):
        out = super().rnea_batch(q, v, a)
        out[:, 1] += 5.0
        return out


def test_a_subclass_with_its_own_inverse_dynamics_is_projected_from_it():
    from cpptp.robots.base import rigid_path_terms_rows

    base = load("ur5")
    robot = _Payload(base.model, base.tool_frame, limits=base.limits, friction=base.friction)
    q, dq, ddq = _random_points(6, 12, count=10)
    a, b, c = rigid_path_terms_rows(robot, q, dq, ddq)
    ta, tb, tc = robot.rigid_path_terms(q, dq, ddq)          # the class's compiled terms: the model only
    np.testing.assert_allclose(c[:, 1] - tc[:, 1], 5.0, rtol=1e-12)
    _assert_close(a, ta, "payload: a")
    # the DP's torque rows are the robot's rnea_batch, which the audit checks
    path = JointPath(np.random.default_rng(8).uniform(-1.2, 1.2, size=(4, 6)))
    pd = project(robot, path, 50)
    x, u = np.full(51, 0.3), np.full(51, 0.1)
    sd = np.sqrt(x)[:, None]
    tau = robot.rnea_batch(pd.q, pd.dq * sd, pd.dq * u[:, None] + pd.ddq * x[:, None])
    np.testing.assert_allclose(pd.torque(np.arange(51), x, u), tau, rtol=1e-9, atol=1e-9)
    # the rest of the tree: the compiled terms where the class declares no dynamics of its own
    for x_, y_ in zip(rigid_path_terms_rows(base, q, dq, ddq), base.rigid_path_terms(q, dq, ddq)):
        np.testing.assert_array_equal(x_, y_)


@pytest.mark.parametrize("shapes, name", [(((5, 6), (5, 6), (4, 6)), "ddq"), (((5, 6), (5, 7), (5, 6)), "dq"),
                                          (((6,), (6,), (6,)), "q")])
def test_rigid_path_terms_refuses_arrays_of_other_shapes(shapes, name):
    # The compiled pass reads rows and columns without bounds checks: a wrong shape is refused first.
    from cpptp.errors import CpptpValueError

    robot = load("ur5")
    q, dq, ddq = (np.zeros(shape) for shape in shapes)
    with pytest.raises(CpptpValueError, match=rf"^{name} must have shape"):
        robot.rigid_path_terms(q, dq, ddq)


def test_the_kernel_compiles_one_signature_for_every_robot_and_input_layout():
    # A second signature is a second compilation (about a second on a first run): the solves of the
    # shipped URDF robots and inputs of other layouts (read-only, Fortran-ordered, float32, int32
    # parents in a tree built by hand) all reach the kernel as the same array types.
    from cpptp.robots import tree_kernels

    for name in available():
        robot = load(name)
        if not isinstance(robot, PinocchioRobot):
            continue
        low, high = robot.limits.lower_position, robot.limits.upper_position
        path = JointPath(low + (high - low) * np.random.default_rng(4).uniform(0.3, 0.7, size=(3, robot.n_dof)))
        assert solve(robot, path, options=DPOptions(grid=50)).status.ok, name
    robot = load("ur5")
    q, dq, ddq = _random_points(6, 13, count=7)
    want = robot.rigid_path_terms(q, dq, ddq)
    frozen = [x.copy() for x in (q, dq, ddq)]
    for x in frozen:
        x.flags.writeable = False
    tree = robot.rigid_tree
    by_hand = RigidTree(parents=tree.parents.astype(np.int32), placements=np.asfortranarray(tree.placements),
                        motion=tree.motion.astype(np.float32).astype(np.float64), inertias=tree.inertias,
                        armature=tree.armature, gravity=tree.gravity)
    for got in (robot.rigid_path_terms(*frozen), robot.rigid_path_terms(*(np.asfortranarray(x) for x in (q, dq, ddq))),
                robot.rigid_tree.path_terms(*(x.astype(np.float32) for x in (q, dq, ddq))),
                by_hand.path_terms(q, dq, ddq)):
        assert all(np.all(np.isfinite(x)) for x in got)
    for x, y in zip(robot.rigid_path_terms(*frozen), want):
        np.testing.assert_array_equal(x, y)
    assert len(tree_kernels.path_terms.signatures) == 1, tree_kernels.path_terms.signatures
