"""The OCP avoids obstacles (issue 19, item 5): ``ocp.solve(..., scene=, safety_distance=)``.

The references are coal's, never the NLP's: the smooth obstacle distances
against coal's distance from a point (a sphere of no size), the spheres
that bound the links against coal's distance from the link's own geometry,
and the returned motion against the scene's exact clearance audit at every
1 ms sample (:meth:`cpptp.scene.Scene.audit`, through ``Trajectory.audit``).
"""

from __future__ import annotations

import numpy as np
import pytest
from erd import erd_ur5

pytest.importorskip("casadi")
pytest.importorskip("pinocchio")
coal = pytest.importorskip("coal")

import casadi as ca  # noqa: E402

import cpptp  # noqa: E402
from cpptp import ocp  # noqa: E402
from cpptp.ocp.collision import CollisionModel, obstacle_primitive, smooth_distance  # noqa: E402
from cpptp.robots import load  # noqa: E402
from cpptp.scene import Box, Capsule, Cylinder, Mesh, Scene, Sphere  # noqa: E402
from cpptp.scene.cell import convex_hull  # noqa: E402
from cpptp.scene.obstacles import placement  # noqa: E402

from fixture_cell import Q_GOAL, Q_LIFTED, Q_START, SAFETY_DISTANCE, fixture_scene  # noqa: E402

#: Problem of the OCP rows: minimum time, Legendre collocation, N = 50 (as tests/test_ocp_ur5.py).
N = 50


@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


def _coal_point_distance(obstacle, point):
    """coal's signed distance from ``point`` to ``obstacle`` (a sphere of 1e-9 m at the point).

    A mesh is taken as its convex hull, a solid (coal's distance to the triangles is to the surface).
    """
    shape = convex_hull(obstacle.shape())
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    request.enable_signed_distance = True
    pose = placement(obstacle.position, obstacle.rpy)
    coal.distance(shape, coal.Transform3s(np.asarray(pose.rotation), np.asarray(pose.translation)),
                  coal.Sphere(1e-9), coal.Transform3s(np.eye(3), np.asarray(point, dtype=float)), request, result)
    return result.min_distance


def _mesh_file(tmp_path):
    """A tetrahedron in an ASCII STL file."""
    v = np.array([[0, 0, 0], [0.3, 0, 0], [0, 0.2, 0], [0, 0, 0.25]], dtype=float)
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    lines = ["solid t"]
    for f in faces:
        lines += ["facet normal 0 0 0", "outer loop", *[f"vertex {x} {y} {z}" for x, y, z in v[list(f)]],
                  "endloop", "endfacet"]
    path = tmp_path / "tetra.stl"
    path.write_text("\n".join(lines + ["endsolid t"]) + "\n")
    return path


def test_smooth_obstacle_distances_never_exceed_coal(tmp_path):
    """Every primitive's smooth distance is at most coal's outside it and negative inside it, and within
    a centimetre of coal's near the surface."""
    obstacles = [Box(size=(0.2, 0.3, 0.4), position=(0.1, -0.2, 0.3), rpy=(0.3, -0.2, 0.7)),
                 Sphere(radius=0.15, position=(-0.2, 0.1, 0.0)),
                 Cylinder(radius=0.1, length=0.5, position=(0.0, 0.3, -0.1), rpy=(1.0, 0.2, 0.0)),
                 Capsule(radius=0.08, length=0.3, position=(0.2, 0.2, 0.2), rpy=(0.0, 0.9, 0.4)),
                 Mesh(file=_mesh_file(tmp_path), position=(0.3, 0.0, -0.2), rpy=(0.1, 0.2, 0.3))]
    rng = np.random.default_rng(7)
    point = ca.SX.sym("p", 3)
    for obstacle in obstacles:
        f = ca.Function("d", [point], [smooth_distance(obstacle_primitive(obstacle, "o"), point)])
        size = 0.25 if isinstance(obstacle, Mesh) else 0.5
        points = np.asarray(obstacle.position) + rng.uniform(-size, size, (2000, 3))
        smooth = np.array([float(f(p)) for p in points])
        exact = np.array([_coal_point_distance(obstacle, p) for p in points])
        # outside, coal's GJK distance is exact; inside only the sign is compared (coal's EPA depth of a
        # point inside a cylinder is not the distance to its nearest face: -0.089 m where that is 0.014 m)
        clear = exact >= 0
        assert np.all(smooth[clear] <= exact[clear] + 1e-9), (type(obstacle).__name__,
                                                               float((smooth - exact)[clear].max()))
        assert np.all(smooth[~clear] < 0), type(obstacle).__name__
        if not isinstance(obstacle, Mesh):              # a mesh is its bounding box: far more conservative
            near = np.abs(exact) < 0.05
            assert near.sum() > 30 and float((exact - smooth)[near].max()) < 0.01, type(obstacle).__name__
        assert np.any(exact < 0) and np.any(exact > 0)        # points inside and outside were tried


def _sphere_model_check(robot, scene, configurations):
    """Per (link, obstacle) pair: coal's distance, and the sphere model's smallest distance."""
    model = CollisionModel(robot, scene, 0.0)
    exact_all, model_all = [], []
    for q in configurations:
        exact = scene.distances(robot, q)
        table = model.distances(q)[0]
        for (link, obstacle), d in exact.items():
            if obstacle not in scene.names:
                continue
            mine = np.array([name == link for name in model.spheres.link])
            if mine.any():
                exact_all.append(d)
                model_all.append(float(table[mine, scene.names.index(obstacle)].min()))
    return np.array(exact_all), np.array(model_all)


def test_link_spheres_never_report_more_clearance_than_coal(ur5):
    """The spheres hold the links' capsules: where coal finds a clearance the spheres find no more,
    and where coal finds a collision the spheres find one too."""
    scene = fixture_scene()
    rng = np.random.default_rng(3)
    # random configurations, and some about the fixture path, where the distances are small
    around = Q_START + rng.uniform(0, 1, (150, 1)) * (Q_GOAL - Q_START) + rng.normal(0, 0.3, (150, 6))
    configurations = np.vstack((rng.uniform(-np.pi, np.pi, (150, 6)), around))
    exact, model = _sphere_model_check(ur5, scene, configurations)
    clear = exact >= 0
    assert np.all(model[clear] <= exact[clear]), float((model - exact)[clear].max())
    assert np.all(model[~clear] < 0)
    assert clear.sum() > 100 and (~clear).sum() > 20              # both cases were met
    near = clear & (exact < 0.05)
    assert near.sum() > 20 and float((exact - model)[near].max()) < 0.02     # and the model is not vacuous


def test_link_spheres_hold_a_urdf_collision_meshes(tmp_path):
    """The same on example-robot-data's UR5 with its collision meshes (their convex hulls)."""
    from cpptp.robots import from_urdf

    _, urdf = erd_ur5()
    robot = from_urdf(urdf, "tool0")
    scene = Scene([Box(size=(0.2, 0.3, 0.4), position=(-0.6, -0.1, 0.15), name="fixture"),
                   Sphere(radius=0.1, position=(0.3, 0.3, 0.4), name="ball")], urdf=urdf, self_collision=False)
    rng = np.random.default_rng(5)
    exact, model = _sphere_model_check(robot, scene, rng.uniform(-np.pi, np.pi, (120, 6)))
    clear = exact >= 0
    assert np.all(model[clear] <= exact[clear]), float((model - exact)[clear].max())
    assert np.all(model[~clear] < 0)
    assert clear.sum() > 100 and (~clear).sum() > 5


@pytest.fixture(scope="module")
def prepared(ur5):
    return ocp.prepare(ur5, ocp.MinimumTime(Q_START, Q_GOAL), ocp.Collocation(N=N), scene=fixture_scene(),
                       safety_distance=SAFETY_DISTANCE)


@pytest.mark.slow
def test_minimum_time_ocp_with_the_fixture_is_collision_free_by_the_exact_check(ur5, prepared):
    res = prepared.solve(ocp.LinearGuess(via=(Q_LIFTED,)))
    assert res.ok, res.message
    # the exact check, made here on the returned motion: coal's distances every 1 ms, proved between
    audit = res.trajectory.audit(ur5, dt=1e-3, scene=fixture_scene(), safety_distance=SAFETY_DISTANCE)
    assert audit.ok, str(audit)
    assert audit.clearance.ok and audit.clearance.distance >= SAFETY_DISTANCE, audit.clearance.message
    assert res.clearance is not None and res.clearance.ok
    np.testing.assert_allclose(res.trajectory.q[0], Q_START, atol=1e-9)
    assert np.abs(res.trajectory.q[-1] - Q_GOAL).max() < 2e-3


@pytest.mark.slow
def test_the_same_ocp_without_the_scene_collides(ur5):
    """Not vacuous: without the scene the OCP's motion from the same guess goes through the fixture."""
    res = ocp.solve(ur5, ocp.MinimumTime(Q_START, Q_GOAL), ocp.Collocation(N=N), ocp.LinearGuess(via=(Q_LIFTED,)))
    assert res.ok, res.message
    assert res.clearance is None
    clearance = fixture_scene().audit(res.trajectory, ur5, safety_distance=SAFETY_DISTANCE)
    assert clearance.status is cpptp.Status.CONSTRAINT_VIOLATED and clearance.distance < 0, clearance.message


@pytest.mark.slow
def test_a_collision_the_nlp_does_not_see_is_a_status(ur5, monkeypatch):
    """Never a silent collision: with the NLP's obstacle rows switched off, the exact check still
    runs on the result and its status says CONSTRAINT_VIOLATED, naming the pair."""
    monkeypatch.setattr(CollisionModel, "active", property(lambda self: False))
    res = ocp.solve(ur5, ocp.MinimumTime(Q_START, Q_GOAL), ocp.Collocation(N=N), scene=fixture_scene(),
                    safety_distance=SAFETY_DISTANCE)
    assert res.converged
    assert res.status is cpptp.Status.CONSTRAINT_VIOLATED and not res.ok
    assert "fixture" in res.message and "collision" in res.message, res.message
    assert res.clearance is not None and res.clearance.distance < 0


def test_symbolic_joint_placements_are_pinocchios_and_the_sphere_speed_bound_holds(ur5):
    """The forward kinematics that places the spheres is Pinocchio's, and no centre moves faster than
    ``Σ_k C[s, k] |q̇_k|`` (finite differences of Pinocchio's placements at random states)."""
    import pinocchio

    from cpptp.ocp.link_spheres import link_spheres
    from cpptp.robots.symbolic import joint_placements

    q_sym = ca.SX.sym("q", 6)
    frames = ca.Function("frames", [q_sym], [ca.horzcat(*[ca.horzcat(r, p) for r, p in joint_placements(ur5, q_sym)])])
    spheres = link_spheres(ur5, fixture_scene())
    model, data = ur5.model, ur5.model.createData()

    def centres(q):
        pinocchio.forwardKinematics(model, data, q)
        return np.array([data.oMi[int(j)].act(c) for j, c in zip(spheres.joint, spheres.centre)])

    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(50):
        q, qd = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-3, 3, 6)
        pinocchio.forwardKinematics(model, data, q)
        mine = np.asarray(frames(q)).reshape(3, 6, 4)           # [row, joint, (R | p)]
        for j in range(6):
            np.testing.assert_allclose(mine[:, j, :3], data.oMi[j + 1].rotation, atol=1e-12)
            np.testing.assert_allclose(mine[:, j, 3], data.oMi[j + 1].translation, atol=1e-12)
        step = 1e-7
        speed = np.linalg.norm(centres(q + step * qd) - centres(q), axis=1) / step
        bound = spheres.speed @ np.abs(qd)
        assert np.all(speed <= bound * (1 + 1e-6) + 1e-9), float((speed - bound).max())
        worst = max(worst, float((speed / bound).max()))
    assert worst > 0.3            # the bound is not vacuous (it is a worst case over configurations)


@pytest.mark.slow
def test_the_ocp_row_of_the_fixture_task_is_collision_free_by_the_exact_check(ur5):
    """Issue 19's test: ``compare`` on examples/tasks/ur5_fixture.toml, the hybrid OCP row (minimum
    time from the PtP motion around the fixture), audited here against the fixture cell built in
    Python at every 1 ms sample."""
    from cli_run import TASKS

    from cpptp.compare import compare
    from cpptp.tasks import ComparisonMethod, load_task

    task = load_task(TASKS / "ur5_fixture.toml")
    rows = compare(task, methods=[ComparisonMethod.PTP, ComparisonMethod.OCP_HYBRID], replay_dt=None).rows
    ptp_row, row = rows
    assert ptp_row.ok, ptp_row.message
    assert row.status is cpptp.Status.OK and row.ok, row.message
    reference = fixture_scene()
    motion = row.trajectory
    clearance = reference.audit(motion, ur5, dt=1e-3, safety_distance=SAFETY_DISTANCE)
    assert clearance.ok and clearance.distance >= SAFETY_DISTANCE, clearance.message
    times = np.linspace(0.0, motion.duration, int(motion.duration / 1e-3) + 1)
    dense = min(min(reference.distances(ur5, q).values()) for q in motion.sampler.sample(times)[0])
    assert dense >= SAFETY_DISTANCE
    assert motion.audit(ur5, dt=1e-3).ok
    # no claim that the OCP beats the PtP here: its spheres and margin between nodes keep it 0.058 m
    # from the fixture where the PtP path keeps 0.040 m, and it ended 1 % slower (docs/ocp.md)
