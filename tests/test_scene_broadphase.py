"""The clearance's broad phase (issue 19, a check cheaper than the DP): pairs proved far by bounding spheres.

The fast path must give what every pair evaluated by coal gives: the same
proved ``distance``, ``pair``, ``s`` and ``status`` as the same scene with
the broad phase switched off (``cell.spheres = None``: every pair through
coal), and a ``distance`` below coal's own minimum over 10⁴ samples per
path (and within the tolerance of it).  The sphere bounds themselves are
checked against coal's distances and Pinocchio's placements.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from cpptp import Status
from cpptp.paths import JointPath
from cpptp.robots import load
from cpptp.scene import Box, Capsule, Cylinder, Scene, Sphere

OBSTACLES = [
    Box(size=(1.2, 1.2, 0.05), position=(0.0, 0.0, -0.3), name="table"),
    Box(size=(0.2, 0.2, 0.4), position=(0.7, 0.0, 0.2), name="fixture"),
    Box(size=(0.3, 0.1, 0.3), position=(0.0, 0.7, 0.5), rpy=(0.3, 0.0, 0.4), name="shelf"),
    Sphere(radius=0.1, position=(-0.6, 0.3, 0.6), name="ball"),
    Cylinder(radius=0.08, length=1.5, position=(-0.6, -0.6, 0.75), rpy=(0.2, 0.1, 0.0), name="post"),
    Capsule(radius=0.05, length=0.8, position=(0.0, -0.8, 0.4), rpy=(0.0, 1.57, 0.0), name="rail"),
]
DENSE = 10_000


@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


def _path(seed):
    rng = np.random.default_rng(seed)
    points = rng.uniform(-2.0, 2.0, (3, 6))
    points[:, 1] = rng.uniform(-2.2, -0.9, 3)           # shoulder up: the arm mostly above the table
    points[:, 2] = rng.uniform(-2.0, 2.0, 3)
    return JointPath(points)


def _all_pairs(scene, robot):
    """The same scene with the broad phase off: every pair through coal."""
    scene.cell(robot).spheres = None
    return scene


def _same(fast, reference, scene, robot, path):
    """``fast`` gives what ``reference`` (every pair through coal) gives.

    coal warm-starts GJK from a pair's previous query, so the same distance
    can differ in its last bits after another sequence of queries; where a
    pair's distance is constant (a tie), ``s`` may land on another sample
    of the same value.
    """
    assert (fast.status, fast.pair, fast.n_samples) == (reference.status, reference.pair, reference.n_samples)
    assert fast.distance == pytest.approx(reference.distance, abs=1e-12)
    assert fast.sampled_distance == pytest.approx(reference.sampled_distance, abs=1e-12)
    at_s = scene.distances(robot, path.q(np.array([fast.s]))[0])[fast.pair]
    assert at_s == pytest.approx(reference.sampled_distance, abs=1e-12)


def _dense(scene, robot, path):
    """coal's distance of every pair at 10⁴ samples: (s, (K, P))."""
    s = np.linspace(0.0, 1.0, DENSE)
    return s, scene.cell(robot).distances(path.q(s))


def _rate(scene, robot, path):
    """How fast, m per unit s, any pair's distance can change along ``path``."""
    speeds = np.abs(path.dq(np.linspace(0.0, 1.0, DENSE))).max(axis=0)
    return float((scene.cell(robot).pair_bounds @ speeds).max())


@pytest.mark.parametrize("self_collision", [False, True])
def test_sphere_bounds_hold_against_coal_and_the_centres_are_pinocchios(ur5, self_collision):
    cell = Scene(OBSTACLES, self_collision=self_collision).cell(ur5)
    q = np.random.default_rng(7).uniform(-3.0, 3.0, (300, 6))
    bounds = cell.sphere_bounds(q)
    exact = cell.distances(q)
    positive = bounds > 0
    assert positive.mean() > 0.5 and (~positive).any()          # not vacuous, nor trivially loose
    assert np.all(bounds[positive] <= exact[positive] + 1e-9)
    centres = cell.spheres.placed_centres(q)
    data, geometry_data = cell.model.createData(), pin.GeometryData(cell.geometry)
    for k in range(0, 300, 37):
        pin.updateGeometryPlacements(cell.model, data, cell.geometry, geometry_data, q[k])
        for g in range(centres.shape[1]):
            shape = cell.geometry.geometryObjects[g].geometry
            expected = geometry_data.oMg[g].act(np.asarray(shape.aabb_center))
            assert np.allclose(centres[k, g], expected, atol=1e-12)
            # the sphere holds the whole object: every corner of its local box
            corners = np.array(np.meshgrid(*zip(shape.aabb_local.min_, shape.aabb_local.max_))).reshape(3, -1).T
            placed = np.array([geometry_data.oMg[g].act(c) for c in corners])
            assert np.linalg.norm(placed - centres[k, g], axis=1).max() <= cell.spheres.radii[g] + 1e-12


@pytest.mark.parametrize("seed", [12, 13, 18, 19, 22])
def test_fast_clearance_is_the_all_pairs_clearance_and_holds_against_dense_coal(ur5, seed):
    # seeds 13, 18 and 19 come closer than the safety distance (three different pairs), 12 and 22 keep it
    path = _path(seed)
    grid = np.linspace(0.0, 1.0, 300)
    scene = Scene(OBSTACLES)
    fast = scene.check_path(ur5, path, safety_distance=0.05, s=grid)
    active = np.asarray(scene.cell(ur5).near_data.activeCollisionPairs)
    assert 0 < active.sum() < active.size / 2                   # coal saw only the near pairs
    assert all(scene.cell(ur5).geometry_data.activeCollisionPairs)      # the cell's own data keeps them all
    reference = _all_pairs(Scene(OBSTACLES), ur5).check_path(ur5, path, safety_distance=0.05, s=grid)
    _same(fast, reference, scene, ur5, path)
    s, dense = _dense(scene, ur5, path)
    dense_min = float(dense.min())
    assert fast.distance <= dense_min
    # within the tolerance of the true minimum, which lies at most rate · ds / 2 under the dense samples
    assert dense_min - fast.distance <= fast.tolerance + 0.5 * _rate(scene, ur5, path) / (DENSE - 1)
    pair_min = min(dense[:, p].min() for p, name in enumerate(scene.cell(ur5).pair_names) if name == fast.pair)
    assert pair_min - dense_min <= fast.tolerance


def test_a_pair_far_at_the_samples_but_close_between_them_is_kept(ur5):
    # the tool flange sweeps through a small ball between two samples of a coarse grid; at the samples
    # its sphere bound is far above the table's distance, which is all a naive culling would compare
    q_start, q_end = np.array([1.2, -1.2, 1.4, -1.57, -1.57, 0.0]), np.array([-1.2, -1.2, 1.4, -1.57, -1.57, 0.0])
    path = JointPath([q_start, q_end])
    data = ur5.model.createData()
    pin.forwardKinematics(ur5.model, data, path.q(np.array([0.25]))[0])
    flange = np.array(data.oMi[6].translation)
    table = Box(size=(3.0, 3.0, 0.05), position=(0.0, 0.0, -0.105), name="table")   # 3 cm under the base link
    scene = Scene([table, Sphere(radius=0.02, position=flange, name="pin")])
    coarse = np.linspace(0.0, 1.0, 3)
    cell = scene.cell(ur5)
    spheres = cell.sphere_bounds(path.q(coarse))
    exact = cell.distances(path.q(coarse))
    pin_pairs = [p for p, name in enumerate(cell.pair_names) if name[1] == "pin"]
    assert spheres[:, pin_pairs].min() > exact.min() + 0.04          # far at every sample
    result = scene.clearance(ur5, path, s=coarse)
    reference = _all_pairs(Scene([table, Sphere(radius=0.02, position=flange, name="pin")]), ur5).clearance(
        ur5, path, s=coarse)
    _same(result, reference, scene, ur5, path)
    assert result.status is Status.CONSTRAINT_VIOLATED and result.pair[1] == "pin"
    s, dense = _dense(scene, ur5, path)
    assert dense.min() < 0 and result.distance <= dense.min()
    assert abs(result.s - s[np.argmin(dense.min(axis=1))]) < 0.01


def test_self_collision_pairs_are_still_checked(ur5):
    # the elbow folds the forearm back onto the upper arm and out again: a self pair is the minimum,
    # between the coarse samples, while the obstacles stay far
    base = np.array([0.3, -1.5, 2.0, -1.5, -1.5, 0.0])
    path = JointPath([base, base + [0.0, 0.0, 0.9, 0.0, 0.0, 0.0], base])
    scene = Scene(OBSTACLES, self_collision=True)
    coarse = np.array([0.0, 0.3, 0.7, 1.0])
    result = scene.clearance(ur5, path, s=coarse, tolerance=1e-3)
    cell = scene.cell(ur5)
    kept = [cell.pair_names[p] for p in np.flatnonzero(np.asarray(cell.near_data.activeCollisionPairs))]
    assert result.pair in kept and len(kept) < len(cell.pair_names) / 2       # the far obstacles left out
    reference = _all_pairs(Scene(OBSTACLES, self_collision=True), ur5).clearance(ur5, path, s=coarse,
                                                                                 tolerance=1e-3)
    _same(result, reference, scene, ur5, path)
    s, dense = _dense(scene, ur5, path)
    closest = cell.pair_names[int(np.argmin(dense.min(axis=0)))]
    assert closest[1] not in {o.name for o in OBSTACLES}                 # a link against a link
    assert result.pair == closest
    assert result.distance <= dense.min()
    assert dense.min() - result.distance <= result.tolerance + 0.5 * _rate(scene, ur5, path) / (DENSE - 1)
