"""The work cell (issue 19): obstacles, the links' collision geometry and the clearance between samples.

Known answers are computed here without cpptp.scene: from Pinocchio's joint
placements (the capsules' segments are joint origins) and the closed-form
distance of a sphere or a box face to a segment, or from coal's own
distance queries on meshes read by coal's loader.  The bound between
samples is checked against 10⁴ samples per interval.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from erd import erd_ur5

from cpptp import Status, Trajectory
from cpptp.errors import CpptpValueError
from cpptp.paths import JointPath
from cpptp.robots import from_urdf, load
from cpptp.scene import Box, Mesh, Scene, Sphere, audit_clearance

RADIUS = 0.05       # the capsules' radius (the default)
Q_START = np.array([1.2, -1.2, 1.4, -1.57, -1.57, 0.0])
Q_END = np.array([-1.2, -1.2, 1.4, -1.57, -1.57, 0.0])


@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


def _joint_origins(robot, q):
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    return [np.array(data.oMi[j].translation) for j in range(robot.model.njoints)]


def _segment_distance(point, a, b):
    t = np.clip(np.dot(point - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(point - (a + t * (b - a))))


def test_sphere_beside_the_upper_arm_is_at_the_closed_form_distance(ur5):
    q = np.array([0.3, -1.0, 1.2, -1.0, -1.57, 0.2])
    origins = _joint_origins(ur5, q)
    shoulder, elbow = origins[2], origins[3]            # the upper arm's capsule: joint 2 to joint 3
    axis = (elbow - shoulder) / np.linalg.norm(elbow - shoulder)
    normal = np.cross(axis, [0.0, 0.0, 1.0])
    normal /= np.linalg.norm(normal)
    centre = 0.5 * (shoulder + elbow) + 0.25 * normal
    scene = Scene([Sphere(radius=0.07, position=centre, name="ball")], self_collision=False)
    expected = _segment_distance(centre, shoulder, elbow) - 0.07 - RADIUS
    assert expected == pytest.approx(0.25 - 0.07 - RADIUS)
    assert scene.distances(ur5, q)[("upper_arm_link", "ball")] == pytest.approx(expected, abs=1e-9)


def test_penetrating_sphere_gives_the_negative_depth(ur5):
    q = np.zeros(6)
    origins = _joint_origins(ur5, q)
    centre = 0.5 * (origins[2] + origins[3])            # on the upper arm's axis
    scene = Scene([Sphere(radius=0.03, position=centre)], self_collision=False)
    assert scene.distances(ur5, q)[("upper_arm_link", "sphere0")] == pytest.approx(-(0.03 + RADIUS), abs=1e-9)


def test_box_face_below_the_elbow_is_at_the_closed_form_distance(ur5):
    # arm stretched horizontally (q = 0: the upper arm and forearm along -x at the shoulder's height)
    q = np.zeros(6)
    origins = _joint_origins(ur5, q)
    assert abs(origins[3][2] - origins[2][2]) < 1e-12        # horizontal upper arm
    elbow = origins[3]
    top = elbow[2] - 0.2                                      # box top 0.2 m below the elbow, rotated 0.3 rad
    box = Box(size=(0.1, 0.1, 0.1), position=(elbow[0], elbow[1], top - 0.05), rpy=(0.0, 0.0, 0.3), name="block")
    scene = Scene([box], self_collision=False)
    # the nearest points of the upper arm and the forearm are at the elbow, right above the top face
    distances = scene.distances(ur5, q)
    assert distances[("upper_arm_link", "block")] == pytest.approx(0.2 - RADIUS, abs=1e-9)
    assert distances[("forearm_link", "block")] == pytest.approx(0.2 - RADIUS, abs=1e-9)


def _collision_elements(urdf, share):
    """(link, mesh file or None, box size or None, origin SE3) per <collision>, read from the XML here."""
    out = []
    for link in ET.parse(urdf).getroot().iter("link"):
        for collision in link.findall("collision"):
            origin = collision.find("origin")
            xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()] if origin is not None else [0, 0, 0]
            rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()] if origin is not None else [0, 0, 0]
            pose = pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))
            mesh, box = collision.find("geometry/mesh"), collision.find("geometry/box")
            file = None if mesh is None else os.path.join(share, mesh.get("filename").replace("package://", ""))
            size = [float(v) for v in box.get("size").split()] if box is not None else None
            out.append((link.get("name"), file, size, pose))
    return out


def _hull(mesh):
    mesh.buildConvexHull(True, "Qt")
    return mesh.convex


@pytest.mark.parametrize("hulls", [True, False])
def test_link_meshes_match_coals_own_distance_queries(hulls):
    import coal

    share, urdf = erd_ur5()
    robot = from_urdf(urdf, "tool0")
    obstacles = [Box(size=(0.3, 0.2, 0.4), position=(0.3, 0.3, 0.3), rpy=(0.2, 0.1, 0.4), name="crate"),
                 Sphere(radius=0.12, position=(-0.3, 0.2, 0.5), name="ball")]
    scene = Scene(obstacles, urdf=urdf, self_collision=False, convex_hulls=hulls)
    elements = _collision_elements(urdf, share)
    loader = coal.MeshLoader()
    shapes = [(_hull(loader.load(file, np.ones(3))) if hulls else loader.load(file, np.ones(3))) if file
              else coal.Box(*size) for _, file, size, _ in elements]
    data = robot.model.createData()
    request = coal.DistanceRequest()
    rng = np.random.default_rng(19)
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, 6)
        pin.framesForwardKinematics(robot.model, data, q)
        found = scene.distances(robot, q)
        for obstacle in obstacles:
            pose_obstacle = pin.SE3(pin.rpy.rpyToMatrix(*obstacle.rpy), np.array(obstacle.position))
            expected: dict[str, float] = {}
            for (link, _, _, origin), shape in zip(elements, shapes):
                pose = data.oMf[robot.model.getFrameId(link)] * origin
                result = coal.DistanceResult()
                value = coal.distance(shape, coal.Transform3s(pose.rotation, pose.translation), obstacle.shape(),
                                      coal.Transform3s(pose_obstacle.rotation, pose_obstacle.translation),
                                      request, result)
                expected[link] = min(value, expected.get(link, math.inf))
            for link, value in expected.items():
                assert found[(link, obstacle.name)] == pytest.approx(value, abs=1e-6), (link, obstacle.name, q)


def _random_path(seed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(-1.5, 1.5, (3, 6))
    points[:, 1] = rng.uniform(-2.0, -1.0, 3)           # shoulder up: the arm above the floor
    points[:, 2] = rng.uniform(0.8, 1.8, 3)
    return JointPath(points)


OBSTACLES = [Box(size=(0.3, 0.3, 0.3), position=(-0.35, 0.25, 0.35), name="crate"),
             Sphere(radius=0.1, position=(0.3, -0.3, 0.45), name="ball")]


@pytest.mark.parametrize("seed, tolerance, meshes", [(1, 1e-3, False), (2, 1e-3, False), (3, 0.02, False),
                                                    (4, 0.02, False), (5, 0.02, True), (6, 1e-3, True)])
def test_bound_between_samples_holds_against_dense_sampling(ur5, seed, tolerance, meshes):
    # a loose tolerance stops the bisection early, where only the bound keeps the result below the samples;
    # self-collision pairs too (their bound leaves out the joints that carry both links)
    path = _random_path(seed)
    if meshes:
        urdf = erd_ur5()[1]
        robot, scene = from_urdf(urdf, "tool0"), Scene(OBSTACLES, urdf=urdf)
    else:
        robot, scene = ur5, Scene(OBSTACLES, self_collision=True)
    grid = np.linspace(0.0, 1.0, 5)
    result = scene.clearance(robot, path, s=grid, tolerance=tolerance)
    assert result.status in (Status.OK, Status.CONSTRAINT_VIOLATED)
    cell = scene.cell(robot)
    knots = np.unique(np.concatenate((grid, path.interior_knots)))
    dense_min = math.inf
    for a, b in zip(knots[:-1], knots[1:]):                   # 10⁴ samples per interval
        dense = cell.distances(path.q(np.linspace(a, b, 10_000)))
        dense_min = min(dense_min, float(dense.min()))
    assert result.distance <= dense_min
    assert dense_min - result.distance <= tolerance + 1e-6
    assert result.sampled_distance >= result.distance


def test_thin_obstacle_between_samples_is_found(ur5):
    # a thin plate that the tool flange crosses between two samples of a coarse grid
    path = JointPath([Q_START, Q_END])
    origins = _joint_origins(ur5, 0.5 * (Q_START + Q_END))
    # q1 = 0 in the middle: the flange moves along y there, across the plate
    plate = Box(size=(0.05, 0.005, 0.05), position=origins[6], name="plate")
    scene = Scene([plate])
    coarse = np.array([0.0, 0.4, 0.6, 1.0])
    cell = scene.cell(ur5)
    assert cell.distances(path.q(coarse)).min() > 0          # the samples alone miss it
    result = scene.clearance(ur5, path, s=coarse)
    assert result.status is Status.CONSTRAINT_VIOLATED
    assert result.pair[1] == "plate" and result.sampled_distance < 0
    assert 0.4 < result.s < 0.6


def test_ur5_straight_path_through_a_fixture_names_the_pair(ur5):
    path = JointPath([Q_START, Q_END])
    origins = _joint_origins(ur5, 0.5 * (Q_START + Q_END))
    fixture = Box(size=(0.06, 0.06, 0.06), position=0.5 * (origins[2] + origins[3]), name="fixture")
    scene = Scene([fixture])
    result = scene.check_path(ur5, path, safety_distance=0.01)
    assert result.status is Status.CONSTRAINT_VIOLATED and not result.ok
    assert result.pair == ("upper_arm_link", "fixture")
    assert result.s == pytest.approx(0.5, abs=0.01)
    assert result.depth == pytest.approx(0.03 + RADIUS, abs=2e-3)     # the axis through the box's centre
    assert "upper_arm_link" in result.message and "fixture" in result.message
    clear = Scene([Box(size=(0.06, 0.06, 0.06), position=(0.0, 0.0, -0.5), name="fixture")])
    assert clear.check_path(ur5, path, safety_distance=0.01).status is Status.OK


def test_audit_of_a_sampled_motion_finds_the_collision_in_time(ur5):
    duration = 2.0
    t = np.linspace(0.0, duration, 201)
    blend = 3 * (t / duration) ** 2 - 2 * (t / duration) ** 3          # rest to rest
    blend_d = (6 * t / duration**2 - 6 * t**2 / duration**3)
    blend_dd = 6 / duration**2 - 12 * t / duration**3
    delta = Q_END - Q_START
    motion = Trajectory(t=t, q=Q_START + blend[:, None] * delta, qd=blend_d[:, None] * delta,
                        qdd=blend_dd[:, None] * delta, tau=np.zeros((t.size, 6)))
    origins = _joint_origins(ur5, 0.5 * (Q_START + Q_END))
    scene = Scene([Box(size=(0.06, 0.06, 0.06), position=0.5 * (origins[2] + origins[3]), name="fixture")])
    result = audit_clearance(motion, ur5, scene, dt=0.01)
    assert result.status is Status.CONSTRAINT_VIOLATED
    assert result.pair == ("upper_arm_link", "fixture")
    assert result.s == pytest.approx(1.0, abs=0.02)        # a time, s: the middle of the motion
    assert scene.audit(motion, ur5, dt=0.01) == result
    clear = Scene([Box(size=(0.06, 0.06, 0.06), position=(0.0, 0.0, -0.5), name="fixture")])
    assert clear.audit(motion, ur5, dt=0.01, safety_distance=0.01).status is Status.OK


def test_srdf_disables_a_self_collision_pair(ur5, tmp_path):
    srdf = tmp_path / "ur5.srdf"
    srdf.write_text('<robot name="ur5"><disable_collisions link1="forearm_link" link2="wrist_3_link" '
                    'reason="Never"/></robot>')
    plain = Scene([Sphere(radius=0.1, position=(0, 0, -1))], self_collision=True)
    assert ("forearm_link", "wrist_3_link") in plain.distances(ur5, np.zeros(6))
    pruned = Scene([Sphere(radius=0.1, position=(0, 0, -1))], srdf=srdf, self_collision=True)
    assert ("forearm_link", "wrist_3_link") not in pruned.distances(ur5, np.zeros(6))
    assert ("shoulder_link", "wrist_3_link") in pruned.distances(ur5, np.zeros(6))


def test_mesh_obstacle_is_at_coals_distance_from_the_upper_arm(ur5):
    import coal

    share, _ = erd_ur5()
    stl = os.path.join(share, "example-robot-data/robots/ur_description/meshes/ur5/collision/forearm.stl")
    q = np.array([0.4, -1.1, 1.0, -1.2, -1.57, 0.0])
    origins = _joint_origins(ur5, q)
    shoulder, elbow = origins[2], origins[3]
    mesh = Mesh(file=stl, position=(0.3, -0.4, 0.2), rpy=(0.1, 0.2, 0.3), scale=(1.5, 1.5, 1.5))
    found = Scene([mesh], convex_hulls=False).distances(ur5, q)[("upper_arm_link", "mesh0")]
    hull = Scene([mesh]).distances(ur5, q)[("upper_arm_link", "mesh0")]
    # the capsule rebuilt here from the joint origins, the mesh by coal's loader
    axis = (elbow - shoulder) / np.linalg.norm(elbow - shoulder)
    z = np.array([0.0, 0.0, 1.0])
    rotation = pin.Quaternion.FromTwoVectors(z, axis).matrix()
    capsule = coal.Capsule(RADIUS, float(np.linalg.norm(elbow - shoulder)))
    triangles = coal.MeshLoader().load(stl, np.full(3, 1.5))
    result = coal.DistanceResult()
    expected = coal.distance(capsule, coal.Transform3s(rotation, 0.5 * (shoulder + elbow)), triangles,
                             coal.Transform3s(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), np.array([0.3, -0.4, 0.2])),
                             coal.DistanceRequest(), result)
    assert expected > 0.05                       # apart: the distance itself, not a depth estimate
    assert found == pytest.approx(expected, abs=1e-6)
    hull_expected = coal.distance(capsule, coal.Transform3s(rotation, 0.5 * (shoulder + elbow)), _hull(triangles),
                                  coal.Transform3s(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), np.array([0.3, -0.4, 0.2])),
                                  coal.DistanceRequest(), coal.DistanceResult())
    assert hull == pytest.approx(hull_expected, abs=1e-6)
    assert hull <= found + 1e-9                  # the hull holds the mesh: never farther


def test_self_collision_is_checked_by_default_with_a_urdf_only(ur5):
    share, urdf = erd_ur5()
    meshes = from_urdf(urdf, "tool0")
    ball = Sphere(radius=0.1, position=(0.0, 0.0, -1.0), name="ball")
    capsule_pairs = Scene([ball]).cell(ur5).pair_names
    assert all(second == "ball" for _, second in capsule_pairs)
    mesh_pairs = Scene([ball], urdf=urdf).cell(meshes).pair_names
    self_pairs = [pair for pair in mesh_pairs if pair[1] != "ball"]
    assert ("shoulder_link", "forearm_link") in self_pairs
    assert ("shoulder_link", "upper_arm_link") not in self_pairs            # joined by a joint
    folded = np.array([0.0, -1.5, 3.0, -1.5, -1.5, 0.0])                    # the forearm back onto the upper arm
    result = Scene([ball], urdf=urdf).check_path(meshes, JointPath([folded - [0, 0, 0.1, 0, 0, 0], folded]))
    assert result.status is Status.CONSTRAINT_VIOLATED, result.message
    assert result.pair == ("upper_arm_link", "wrist_1_link") and result.s == 1.0


def test_self_collision_bound_holds_against_dense_sampling():
    # the elbow folds towards the upper arm and back: only self pairs, closest between the coarse samples
    urdf = erd_ur5()[1]
    robot = from_urdf(urdf, "tool0")
    scene = Scene([], urdf=urdf)
    base = np.array([0.3, -1.5, 2.2, -1.5, -1.5, 0.0])
    folded = base + [0.0, 0.0, 0.75, 0.0, 0.0, 0.0]
    path = JointPath([base, folded, base])
    grid = np.array([0.0, 0.3, 0.7, 1.0])
    result = scene.clearance(robot, path, s=grid, tolerance=0.02)
    cell = scene.cell(robot)
    knots = np.unique(np.concatenate((grid, path.interior_knots)))
    dense = np.concatenate([cell.distances(path.q(np.linspace(a, b, 10_000))).min(axis=1)
                            for a, b in zip(knots[:-1], knots[1:])])
    assert cell.distances(path.q(knots)).min() > dense.min() + 0.02       # the samples alone miss the closest
    assert result.distance <= dense.min()
    assert dense.min() - result.distance <= 0.02 + 1e-6


def test_a_scene_pickles_for_a_process_pool(ur5):
    import pickle

    scene = Scene([Box(size=(0.2, 0.2, 0.2), position=(0.4, 0.1, 0.3), name="crate")])
    q = np.array([0.3, -1.0, 1.2, -1.0, -1.57, 0.2])
    before = scene.distances(ur5, q)                   # builds the cell, which does not pickle
    copy = pickle.loads(pickle.dumps(scene))
    assert copy.distances(ur5, q) == before


def test_cp_solve_refuses_a_colliding_path_and_the_audit_sees_the_scene(ur5):
    """cp.solve(scene=) is a status naming the pair before any DP work; Trajectory.audit(scene=) checks clearance."""
    from cpptp import cp

    path = JointPath([Q_START, Q_END])
    origins = _joint_origins(ur5, 0.5 * (Q_START + Q_END))
    blocked = Scene([Box(size=(0.06, 0.06, 0.06), position=0.5 * (origins[2] + origins[3]), name="fixture")])
    refused = cp.solve(ur5, path, cp.DPOptions(grid=200), scene=blocked, safety_distance=0.01)
    assert refused.status is Status.CONSTRAINT_VIOLATED and refused.trajectory is None
    assert "upper_arm_link" in refused.message and "fixture" in refused.message
    assert refused.fail_s == pytest.approx(0.5, abs=0.01) and refused.stats.evaluations == 0
    clear = Scene([Box(size=(0.06, 0.06, 0.06), position=(0.0, 0.0, -0.5), name="fixture")])
    free = cp.solve(ur5, path, cp.DPOptions(grid=200), scene=clear, safety_distance=0.01)
    plain = cp.solve(ur5, path, cp.DPOptions(grid=200))
    assert free.ok and free.duration == plain.duration
    # the motion the DP made without the scene, audited with it: the clearance fails the audit
    audit = plain.trajectory.audit(ur5, scene=blocked, safety_distance=0.01)
    assert not audit.ok and audit.clearance is not None and audit.clearance.pair == ("upper_arm_link", "fixture")
    assert "fixture" in str(audit)
    assert plain.trajectory.audit(ur5, scene=clear).ok and plain.trajectory.audit(ur5).clearance is None
    with pytest.raises(CpptpValueError, match="scene = 'cell' must be a cpptp.scene.Scene"):
        cp.solve(ur5, path, scene="cell")
