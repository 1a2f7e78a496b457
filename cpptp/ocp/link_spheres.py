"""Spheres that hold each link's collision geometry, for the OCP's obstacle constraints (docs/ocp.md, "Obstacles").

IPOPT needs constraints it can differentiate; coal's distance between a
link's mesh or capsule and an obstacle is not one.  So each robot object of
the scene's cell (:meth:`cpptp.scene.Scene.cell`: capsules along the links,
or a URDF's collision meshes) is covered by spheres fixed in its joint's
frame, each placed by the symbolic forward kinematics:

- a sphere: itself;
- a capsule of radius ``r`` and half length ``l``: ``k + 1`` spheres centred
  on its segment at spacing ``2 l / k`` (both ends included), of radius
  ``sqrt(r² + (l / k)²)``: each slab of the cylinder between two centres
  lies in the spheres at its ends, each end cap in the sphere at its end.
  ``k`` is the smallest for which that radius is at most
  :data:`SPHERE_INFLATION` ``× r``;
- any other shape (a mesh's convex hull, a box, a cylinder): its local
  bounding box, cut along its longest edge into near-cubes, each in the
  sphere through its corners.

Every point of the object lies in one of its spheres, so the sphere's
distance to an obstacle is never more than the object's: conservative.
Objects on the base (joint 0) do not move and get no spheres (the exact
check of the result, :meth:`cpptp.scene.Scene.audit`, still sees them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robots.base import Robot
from ..scene import Scene
from ..scene.links import robot_model, speed_bounds

__all__ = ["LinkSpheres", "SPHERE_INFLATION", "link_spheres", "covering_spheres"]

#: A capsule's covering spheres are at most this many times its radius.
SPHERE_INFLATION = 1.1


@dataclass(frozen=True)
class LinkSpheres:
    """The spheres covering a robot's moving collision objects in a scene.

    Attributes
    ----------
    joint : ndarray of int, shape (S,)
        The Pinocchio joint (1 ... n) whose frame carries each sphere.
    centre : ndarray, shape (S, 3)
        Centres in that joint's frame, m.
    radius : ndarray, shape (S,)
        Radii, m.
    owner : ndarray of int, shape (S,)
        Index of the covered object in the cell's ``GeometryModel``.
    link : tuple of str
        Per sphere, the link name the scene's results use.
    speed : ndarray, shape (S, n)
        ``C[s, k]``: the largest speed of sphere ``s``'s centre per unit speed
        of joint ``k``, m/(rad/s) (:func:`cpptp.scene.links.speed_bounds`).
    """

    joint: NDArray[np.intp]
    centre: NDArray[np.float64]
    radius: NDArray[np.float64]
    owner: NDArray[np.intp]
    link: tuple[str, ...]
    speed: NDArray[np.float64]

    @property
    def count(self) -> int:
        """S, the number of spheres."""
        return int(self.radius.size)


def covering_spheres(shape: Any, placement: Any) -> list[tuple[NDArray[np.float64], float]]:
    """``[(centre (3,), radius), ...]`` in the joint frame whose union holds ``shape`` placed by ``placement``.

    ``shape`` is a coal shape, ``placement`` a ``pinocchio.SE3`` (the object's
    pose in its joint's frame).  See the module for the construction.
    """
    import coal

    rotation = np.asarray(placement.rotation, dtype=float)
    origin = np.asarray(placement.translation, dtype=float)
    if isinstance(shape, coal.Sphere):
        return [(origin.copy(), float(shape.radius))]
    if isinstance(shape, coal.Capsule):
        r, half = float(shape.radius), float(shape.halfLength)
        k = max(1, math.ceil(half / (r * math.sqrt(SPHERE_INFLATION ** 2 - 1.0)) - 1e-12)) if half > 0 else 0
        if k == 0:
            return [(origin.copy(), r)]
        radius = math.hypot(r, half / k)
        z = np.linspace(-half, half, k + 1)
        return [(origin + rotation @ np.array([0.0, 0.0, zi]), radius) for zi in z]
    shape.computeLocalAABB()
    low = np.asarray(shape.aabb_local.min_, dtype=float)
    high = np.asarray(shape.aabb_local.max_, dtype=float)
    size = high - low
    axis = int(np.argmax(size))
    others = np.delete(size, axis)
    k = max(1, math.ceil(size[axis] / max(float(others.max()), 1e-3) - 1e-12))
    step = np.zeros(3)
    step[axis] = size[axis] / k
    piece = size.copy()
    piece[axis] /= k
    radius = 0.5 * float(np.linalg.norm(piece))
    first = low + 0.5 * piece
    return [(origin + rotation @ (first + i * step), radius) for i in range(k)]


def link_spheres(robot: Robot, scene: Scene) -> LinkSpheres:
    """The spheres covering ``robot``'s moving collision objects in ``scene`` (see the module).

    Raises
    ------
    cpptp.scene.SceneError
        ``robot`` has no Pinocchio model (the planar seed arm).
    """
    import coal
    import pinocchio

    model = robot_model(robot)
    cell = scene.cell(robot)
    n_robot = cell.geometry.ngeoms - len(scene.obstacles)
    joints, centres, radii, owners, links = [], [], [], [], []
    for index in range(n_robot):
        obj = cell.geometry.geometryObjects[index]
        if obj.parentJoint == 0:
            continue
        name = str(model.frames[obj.parentFrame].name)
        for centre, radius in covering_spheres(obj.geometry, obj.placement):
            joints.append(obj.parentJoint)
            centres.append(centre)
            radii.append(radius)
            owners.append(index)
            links.append(name)
    # the speed bound of each centre: speed_bounds on points (spheres of no size) at the centres
    points = pinocchio.GeometryModel()
    for i, (joint, centre) in enumerate(zip(joints, centres)):
        points.addGeometryObject(pinocchio.GeometryObject(f"centre{i}", joint, 0, pinocchio.SE3(np.eye(3), centre),
                                                          coal.Sphere(1e-12)))
    limits = robot.limits
    speed = speed_bounds(model, points, limits.lower_position, limits.upper_position, robot.joint_names)
    return LinkSpheres(np.asarray(joints, dtype=np.intp), np.array(centres, dtype=float).reshape(-1, 3),
                       np.asarray(radii, dtype=float), np.asarray(owners, dtype=np.intp), tuple(links),
                       np.asarray(speed, dtype=float).reshape(len(joints), robot.n_dof))
