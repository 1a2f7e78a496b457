"""One robot in one scene: its geometry and the obstacles in a ``pinocchio.GeometryModel``, and the pairs checked.

Meshes (a URDF's, a :class:`~cpptp.scene.Mesh` obstacle's) are replaced by
their convex hulls unless the scene says otherwise (:func:`convex_hull`).

:class:`Cell` is what :class:`cpptp.scene.Scene` builds once per robot: the
robot's collision objects (from its URDF, or capsules along its links), the
obstacles fixed in the base frame, and the collision pairs: every robot
object against every obstacle, and, with ``self_collision``, robot objects
against each other except on the same link, on adjacent links (a joint
between them; for capsules also two joints apart) and those an SRDF's
``<disable_collisions>`` names.
"""

from __future__ import annotations

import operator
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robots.pinocchio_robot import PinocchioRobot
from .links import capsule_geometry, robot_model, speed_bounds, urdf_geometry
from .obstacles import Obstacle, SceneError, placement

__all__ = ["Cell", "build_cell", "convex_hull"]


@dataclass
class Cell:
    """A robot's collision model with the scene's obstacles (built by :func:`build_cell`).

    Attributes
    ----------
    model, data : pinocchio.Model, pinocchio.Data
        The robot's kinematics (its own copy of the workspace).
    geometry, geometry_data : pinocchio.GeometryModel, pinocchio.GeometryData
        Robot objects first, then one object per obstacle; the pairs checked.
    pair_names : list of (str, str)
        Per pair: (link, obstacle) or (link, link) for a self-collision pair.
    pair_bounds : ndarray, shape (P, n_dof)
        ``C[a] + C[b]`` of :func:`cpptp.scene.links.speed_bounds` per pair
        (obstacles: 0), without the joints that carry both objects (they
        move the pair rigidly and leave its distance as it is).
    """

    model: Any
    data: Any
    geometry: Any
    geometry_data: Any
    pair_names: list[tuple[str, str]]
    pair_bounds: NDArray[np.float64]

    def distances(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed distance of every pair, m, at configurations ``q`` (K, n): shape (K, P)."""
        import pinocchio

        q = np.atleast_2d(np.asarray(q, dtype=float))
        out = np.empty((q.shape[0], len(self.pair_names)))
        # a Python list of the results once: each item stays a reference into GeometryData's vector,
        # and reading through the list is 8x faster than indexing the bound vector per sample
        results = list(self.geometry_data.distanceResults)
        size = len(results)
        distance = operator.attrgetter("min_distance")
        for row, config in enumerate(q):
            pinocchio.computeDistances(self.model, self.data, self.geometry, self.geometry_data, config)
            out[row] = np.fromiter(map(distance, results), float, size)
        return out


def build_cell(robot: object, obstacles: Sequence[Obstacle], names: Sequence[str], srdf: str | None,
               urdf: str | None, package_dirs: Sequence[str] | None, link_radius: float,
               self_collision: bool, convex_hulls: bool) -> Cell:
    """Build the :class:`Cell` of ``robot`` with ``obstacles`` (see :class:`cpptp.scene.Scene`)."""
    import pinocchio

    model = robot_model(robot)
    assert isinstance(robot, PinocchioRobot)
    geometry = urdf_geometry(model, urdf, package_dirs) if urdf is not None else capsule_geometry(model,
                                                                                                 link_radius)
    if convex_hulls:
        for obj in geometry.geometryObjects:
            obj.geometry = convex_hull(obj.geometry)
    n_robot = geometry.ngeoms
    if self_collision:
        _add_self_pairs(model, geometry, n_robot, 1 if urdf is not None else 2)
        if srdf is not None:
            _remove_srdf_pairs(model, geometry, srdf)
    for obstacle, name in zip(obstacles, names):
        if geometry.existGeometryName(name):
            raise SceneError(f"obstacle name {name!r} is also the name of a link's collision object")
        shape = convex_hull(obstacle.shape()) if convex_hulls else obstacle.shape()
        obj = pinocchio.GeometryObject(name, 0, 0, placement(obstacle.position, obstacle.rpy), shape)
        index = geometry.addGeometryObject(obj)
        for link in range(n_robot):
            geometry.addCollisionPair(pinocchio.CollisionPair(link, index))
    limits = robot.limits
    bounds = speed_bounds(model, geometry, limits.lower_position, limits.upper_position, robot.joint_names)
    pair_names, pair_bounds = [], []
    for pair in geometry.collisionPairs:
        first, second = pair.first, pair.second
        pair_names.append((_label(model, geometry, first, n_robot), _label(model, geometry, second, n_robot)))
        bound = bounds[first] + bounds[second]
        # a joint that carries both objects moves them as one rigid body: their distance does not change
        shared = set(_ancestors(model, geometry.geometryObjects[first].parentJoint)) & set(
            _ancestors(model, geometry.geometryObjects[second].parentJoint))
        bound[[joint - 1 for joint in shared if joint > 0]] = 0.0
        pair_bounds.append(bound)
    if not pair_names:
        raise SceneError("the scene has nothing to check: no obstacles and no self-collision pairs")
    geometry_data = pinocchio.GeometryData(geometry)
    return Cell(model, model.createData(), geometry, geometry_data, pair_names, np.array(pair_bounds))


def convex_hull(shape: Any) -> Any:
    """The convex hull of a triangle mesh (coal's ``buildConvexHull``, qhull); any other shape as it is.

    The hull holds the mesh, so a distance to it is never more than the
    mesh's: a clearance proved on hulls holds for the meshes.  GJK answers a
    hull in microseconds and gives a true penetration depth; two meshes'
    bounding-volume trees take milliseconds and only estimate one.
    """
    import coal

    if not isinstance(shape, coal.BVHModelBase):
        return shape
    shape.buildConvexHull(True, "Qt")
    return shape.convex


def _label(model: Any, geometry: Any, index: int, n_robot: int) -> str:
    """A link's name for a robot object, the obstacle's name for an obstacle."""
    obj = geometry.geometryObjects[index]
    return str(model.frames[obj.parentFrame].name) if index < n_robot else str(obj.name)


def _add_self_pairs(model: Any, geometry: Any, n_robot: int, skipped: int) -> None:
    """Every pair of robot objects but those whose links are at most ``skipped`` joints apart in the chain.

    ``skipped = 1`` (a URDF's geometry): not on one link, not on two links
    joined by a joint.  ``skipped = 2`` (capsules): nor on a link and its
    grandparent, since capsules along a compact wrist (the UR5's) overlap
    there in every configuration.
    """
    import pinocchio

    objects = geometry.geometryObjects
    for a in range(n_robot):
        for b in range(a + 1, n_robot):
            if _joints_apart(model, objects[a].parentJoint, objects[b].parentJoint) > skipped:
                geometry.addCollisionPair(pinocchio.CollisionPair(a, b))


def _ancestors(model: Any, joint: int) -> list[int]:
    """``joint`` and the joints above it, up to the root (0)."""
    chain = [joint]
    while joint > 0:
        joint = model.parents[joint]
        chain.append(joint)
    return chain


def _joints_apart(model: Any, joint_a: int, joint_b: int) -> int:
    """How many joints lie between two joints' links along the tree (0: the same link)."""
    up_a, up_b = _ancestors(model, joint_a), _ancestors(model, joint_b)
    common = next(j for j in up_a if j in up_b)
    return up_a.index(common) + up_b.index(common)


def _remove_srdf_pairs(model: Any, geometry: Any, srdf: str) -> None:
    import pinocchio

    if not os.path.isfile(srdf):
        raise SceneError(f"srdf = {srdf!r}: file not found")
    try:
        pinocchio.removeCollisionPairs(model, geometry, srdf, False)
    except (ValueError, RuntimeError) as exc:
        raise SceneError(f"srdf = {srdf!r}: Pinocchio cannot read its <disable_collisions>: {exc}") from exc
