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

The broad phase (:meth:`Cell.sphere_bounds`): each robot object lies in a
sphere (its local bounding box's centre and half diagonal), each obstacle in
its own oriented bounding box.  One forward-kinematics pass in numpy over
all configurations places the spheres; the distance from a sphere to a box
(or to the other sphere of a self pair) is a lower bound of the pair's
distance wherever it is positive.  :func:`cpptp.scene.bound.refine` leaves
to coal only the pairs whose bound does not prove them farther than the
minimum.
"""

from __future__ import annotations

import operator
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robots.pinocchio_robot import PinocchioRobot
from .links import capsule_geometry, robot_model, speed_bounds, urdf_geometry
from .obstacles import Obstacle, SceneError, placement

__all__ = ["Cell", "Spheres", "build_cell", "convex_hull"]


@dataclass
class Cell:
    """A robot's collision model with the scene's obstacles (built by :func:`build_cell`).

    Attributes
    ----------
    model, data : pinocchio.Model, pinocchio.Data
        The robot's kinematics (its own copy of the workspace).
    geometry, geometry_data : pinocchio.GeometryModel, pinocchio.GeometryData
        Robot objects first, then one object per obstacle; the pairs checked
        (every pair stays active in ``geometry_data``).
    pair_names : list of (str, str)
        Per pair: (link, obstacle) or (link, link) for a self-collision pair.
    pair_bounds : ndarray, shape (P, n_dof)
        ``C[a] + C[b]`` of :func:`cpptp.scene.links.speed_bounds` per pair
        (obstacles: 0), without the joints that carry both objects (they
        move the pair rigidly and leave its distance as it is).
    spheres : Spheres or None
        The broad phase (``None``: every pair goes through coal).
    near_data : pinocchio.GeometryData or None
        A second ``GeometryData`` (built on first use) whose active pairs
        are the subset :meth:`distances` was last asked for.
    """

    model: Any
    data: Any
    geometry: Any
    geometry_data: Any
    pair_names: list[tuple[str, str]]
    pair_bounds: NDArray[np.float64]
    spheres: Spheres | None = None
    near_data: Any = field(default=None, repr=False)
    _active: NDArray[np.bool_] | None = field(default=None, repr=False)

    def distances(self, q: NDArray[np.float64], pairs: NDArray[np.intp] | None = None) -> NDArray[np.float64]:
        """Signed distance, m, at configurations ``q`` (K, n) of ``pairs`` (indices; default all): (K, len(pairs)).

        A subset is evaluated in :attr:`near_data`, where only those pairs
        are active, so coal's GJK runs on them alone.
        """
        import pinocchio

        q = np.atleast_2d(np.asarray(q, dtype=float))
        count = len(self.pair_names)
        chosen = np.arange(count) if pairs is None else np.asarray(pairs, dtype=np.intp)
        geometry_data = self.geometry_data
        if chosen.size < count:
            # a subset in the second GeometryData: the first keeps every pair for any other caller
            if self.near_data is None:
                self.near_data = pinocchio.GeometryData(self.geometry)
            geometry_data = self.near_data
            active = np.zeros(count, dtype=bool)
            active[chosen] = True
            if self._active is None or not np.array_equal(active, self._active):
                for index in range(count):
                    if active[index]:
                        geometry_data.activateCollisionPair(index)
                    else:
                        geometry_data.deactivateCollisionPair(index)
                self._active = active
        out = np.empty((q.shape[0], chosen.size))
        # a Python list of the results once: each item stays a reference into GeometryData's vector,
        # and reading through the list is 8x faster than indexing the bound vector per sample
        every = list(geometry_data.distanceResults)
        results = [every[index] for index in chosen]
        size = len(results)
        distance = operator.attrgetter("min_distance")
        for row, config in enumerate(q):
            pinocchio.computeDistances(self.model, self.data, self.geometry, geometry_data, config)
            out[row] = np.fromiter(map(distance, results), float, size)
        return out

    def sphere_bounds(self, q: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """A lower bound, m, of every pair's distance at ``q`` (K, n), valid where positive: (K, P).

        ``None`` where the broad phase cannot place the spheres (a joint
        type other than revolute or prismatic about x, y or z).
        """
        return None if self.spheres is None else self.spheres.bounds(np.atleast_2d(np.asarray(q, dtype=float)))


@dataclass(frozen=True)
class Spheres:
    """The broad phase of a :class:`Cell`: robot objects in spheres, obstacles in oriented boxes.

    Attributes
    ----------
    joints : list of (int, int, int, ndarray, ndarray)
        Per joint of the model after the root: (parent, kind, axis, placement
        rotation (3, 3), placement translation (3,)); kind 0 revolute, 1
        prismatic; axis 0, 1, 2 for x, y, z.  Each row's q index is its order.
    object_joints : ndarray, shape (G,)
        The joint carrying each robot object.
    centres : ndarray, shape (G, 3)
        Each robot object's sphere centre in its joint's frame, m.
    radii : ndarray, shape (G,)
        The spheres' radii, m.
    first, second : ndarray, shape (P,)
        Per pair: its robot object, and its obstacle's index (into the
        arrays below) or, for a self pair, the other robot object.
    is_self : ndarray of bool, shape (P,)
        Whether the pair is two robot objects.
    box_rotations, box_centres, box_halves : ndarray, shape (O, 3, 3), (O, 3), (O, 3)
        Each obstacle's bounding box: its frame in the base frame, its
        centre in the base frame, its half sizes along its own axes, m.
    """

    joints: list[tuple[int, int, int, NDArray[np.float64], NDArray[np.float64]]]
    object_joints: NDArray[np.intp]
    centres: NDArray[np.float64]
    radii: NDArray[np.float64]
    first: NDArray[np.intp]
    second: NDArray[np.intp]
    is_self: NDArray[np.bool_]
    box_rotations: NDArray[np.float64]
    box_centres: NDArray[np.float64]
    box_halves: NDArray[np.float64]

    def placed_centres(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """The spheres' centres in the base frame at ``q`` (K, n), m: shape (K, G, 3)."""
        k = q.shape[0]
        # (K, 3, 3) frames times a constant matrix or vector: one matrix product over the stacked rows
        rotations = [np.broadcast_to(np.eye(3), (k, 3, 3))]
        origins = [np.zeros((k, 3))]
        for index, (parent, kind, axis, rotation, translation) in enumerate(self.joints):
            above = rotations[parent].reshape(3 * k, 3)
            frame = (above @ rotation).reshape(k, 3, 3)
            origin = origins[parent] + (above @ translation).reshape(k, 3)
            value = q[:, index]
            if kind == 0:                        # a rotation about the joint's own axis: two columns turn
                i, j = (axis + 1) % 3, (axis + 2) % 3
                cos, sin = np.cos(value)[:, None], np.sin(value)[:, None]
                col_i, col_j = frame[:, :, i].copy(), frame[:, :, j].copy()
                frame[:, :, i] = cos * col_i + sin * col_j
                frame[:, :, j] = cos * col_j - sin * col_i
            else:
                origin = origin + frame[:, :, axis] * value[:, None]
            rotations.append(frame)
            origins.append(origin)
        out = np.empty((k, self.radii.size, 3))
        for g, (joint, centre) in enumerate(zip(self.object_joints, self.centres)):
            out[:, g] = origins[joint] + (rotations[joint].reshape(3 * k, 3) @ centre).reshape(k, 3)
        return out

    def bounds(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`Cell.sphere_bounds`."""
        centres = self.placed_centres(q)                                   # (K, G, 3)
        k, g = centres.shape[:2]
        out = np.empty((k, self.first.size))
        robot = np.flatnonzero(~self.is_self)
        if robot.size:
            # every centre in every box's frame at once: p^T R_o for all o in one product, columns by axis
            # then box (numpy sums over a short last axis slowly: the three axes are added by hand)
            o = self.box_halves.shape[0]
            turned = centres.reshape(k * g, 3) @ self.box_rotations.transpose(1, 2, 0).reshape(3, 3 * o)
            local = turned.reshape(k, g, 3, o)
            offsets = np.einsum("oba,ob->ao", self.box_rotations, self.box_centres)
            squared = np.zeros((k, g, o))
            for axis in range(3):
                outside = np.abs(local[:, :, axis] - offsets[axis]) - self.box_halves[:, axis]
                np.maximum(outside, 0.0, out=outside)
                squared += outside * outside
            gaps = np.sqrt(squared) - self.radii[:, None]
            out[:, robot] = gaps[:, self.first[robot], self.second[robot]]
        own = np.flatnonzero(self.is_self)
        if own.size:
            a, b = self.first[own], self.second[own]
            step = centres[:, a] - centres[:, b]
            length = np.sqrt(step[:, :, 0] ** 2 + step[:, :, 1] ** 2 + step[:, :, 2] ** 2)
            out[:, own] = length - self.radii[a] - self.radii[b]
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
    return Cell(model, model.createData(), geometry, geometry_data, pair_names, np.array(pair_bounds),
                _spheres(model, geometry, n_robot))


#: Pinocchio's joint types the broad phase places: (kind, axis), kind 0 revolute, 1 prismatic.
_JOINT_KINDS = {"JointModelRX": (0, 0), "JointModelRY": (0, 1), "JointModelRZ": (0, 2),
                "JointModelPX": (1, 0), "JointModelPY": (1, 1), "JointModelPZ": (1, 2)}


def _spheres(model: Any, geometry: Any, n_robot: int) -> Spheres | None:
    """The broad phase of a cell; ``None`` where a joint is not one :data:`_JOINT_KINDS` names."""
    joints = []
    for joint in range(1, model.njoints):
        kind = _JOINT_KINDS.get(model.joints[joint].shortname())
        if kind is None or model.joints[joint].idx_q != joint - 1:
            return None
        placement = model.jointPlacements[joint]
        joints.append((int(model.parents[joint]), kind[0], kind[1], np.array(placement.rotation),
                       np.array(placement.translation)))
    objects = geometry.geometryObjects
    centres, radii = [], []
    for obj in objects[:n_robot]:
        obj.geometry.computeLocalAABB()
        centres.append(obj.placement.act(np.asarray(obj.geometry.aabb_center, dtype=float)))
        radii.append(float(obj.geometry.aabb_radius))
    rotations, box_centres, halves = [], [], []
    for obj in objects[n_robot:]:
        obj.geometry.computeLocalAABB()
        low, high = np.asarray(obj.geometry.aabb_local.min_), np.asarray(obj.geometry.aabb_local.max_)
        rotations.append(np.array(obj.placement.rotation))
        box_centres.append(obj.placement.act(0.5 * (low + high)))
        halves.append(0.5 * (high - low))
    first = np.array([pair.first for pair in geometry.collisionPairs], dtype=np.intp)
    second = np.array([pair.second for pair in geometry.collisionPairs], dtype=np.intp)
    is_self = second < n_robot
    second = np.where(is_self, second, second - n_robot)
    return Spheres(joints, np.array([obj.parentJoint for obj in objects[:n_robot]], dtype=np.intp),
                   np.array(centres).reshape(-1, 3), np.array(radii), first, second, is_self,
                   np.array(rotations).reshape(-1, 3, 3), np.array(box_centres).reshape(-1, 3),
                   np.array(halves).reshape(-1, 3))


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
