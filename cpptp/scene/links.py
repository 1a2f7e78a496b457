"""A robot's collision geometry as a ``pinocchio.GeometryModel``, and how fast each of its pieces can move.

Two sources:

- the ``<collision>`` elements of a URDF (:func:`urdf_geometry`), read by
  ``pinocchio.buildGeomFromUrdf`` with coal; ``package://`` mesh names are
  resolved in ``package_dirs``;
- capsules along the links (:func:`capsule_geometry`), for models without
  collision geometry (cpptp's shipped UR5 and Panda carry none): one capsule
  of a given radius from each joint's origin to the origin of each of its
  child joints and to each frame fixed on it (a tool flange), all in the
  joint's frame.  An approximation of the arm's volume, not its real shape.

:func:`speed_bounds` gives, for each geometry object, a bound on the speed of
any of its points per unit joint speed, valid in every configuration (the
interval bound of :mod:`cpptp.scene.bound` needs it).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robots.link_segments import link_segments
from ..robots.packages import default_package_dirs
from ..robots.pinocchio_robot import PinocchioRobot
from ..rotations import rotation_z_to
from .obstacles import SceneError

__all__ = ["urdf_geometry", "capsule_geometry", "speed_bounds", "robot_model"]

#: Pinocchio's joint types that translate (their speed moves every point at that speed).
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


def robot_model(robot: object) -> Any:
    """The ``pinocchio.Model`` of ``robot``; a robot without one is refused (:class:`SceneError`)."""
    if not isinstance(robot, PinocchioRobot):
        raise SceneError(f"robot = {getattr(robot, 'name', type(robot).__name__)!r} has no Pinocchio model: "
                         "a scene checks URDF robots only (from_urdf, load('ur5'), load('panda')), "
                         "not the planar seed arm")
    return robot.model


def urdf_geometry(model: Any, urdf: str, package_dirs: Sequence[str] | None) -> Any:
    """The ``<collision>`` geometry of ``urdf`` on ``model`` (a robot built from the same file).

    Raises
    ------
    SceneError
        The file has no collision geometry, a mesh cannot be found, or the
        file does not describe ``model``'s links.
    """
    import pinocchio

    dirs = list(package_dirs) if package_dirs is not None else default_package_dirs(urdf)
    try:
        geometry = pinocchio.buildGeomFromUrdf(model, urdf, pinocchio.GeometryType.COLLISION, package_dirs=dirs)
    except (ValueError, RuntimeError, IndexError) as exc:
        raise SceneError(f"urdf = {urdf!r}: Pinocchio cannot read its collision geometry with package_dirs "
                         f"= {dirs}: {exc}") from exc
    if geometry.ngeoms == 0:
        raise SceneError(f"urdf = {urdf!r} has no <collision> elements; leave urdf=None for capsules along "
                         "the links")
    return geometry


def capsule_geometry(model: Any, radius: float) -> Any:
    """Capsules of ``radius`` (m) from each joint's origin to its children's origins and fixed frames.

    Each capsule is named ``"<link>_capsule<i>"`` and hangs on the link's own
    frame (``parentFrame``), so that an SRDF's link names find it.
    """
    import coal
    import pinocchio

    geometry = pinocchio.GeometryModel()
    for link in link_segments(model):
        joint, frame_id, link_name = link.joint, link.frame, link.name
        segments = link.ends
        if not segments and joint > 0:
            segments = [np.zeros(3)]     # a link with no extent: a sphere at its origin
        for index, end in enumerate(segments):
            length = float(np.linalg.norm(end))
            shape = coal.Capsule(radius, length) if length > 0 else coal.Sphere(radius)
            pose = pinocchio.SE3(rotation_z_to(end), end / 2.0)
            obj = pinocchio.GeometryObject(f"{link_name}_capsule{index}", joint, frame_id, pose, shape)
            geometry.addGeometryObject(obj)
    return geometry


def bounding_radius(obj: Any) -> float:
    """The radius, m, of a sphere about the origin of ``obj``'s joint frame that holds the whole object."""
    shape = obj.geometry
    shape.computeLocalAABB()
    centre = obj.placement.act(np.asarray(shape.aabb_center, dtype=float))
    return float(np.linalg.norm(centre) + shape.aabb_radius)


def speed_bounds(model: Any, geometry: Any, lower: NDArray[np.float64] | None,
                 upper: NDArray[np.float64] | None, joint_names: Sequence[str]) -> NDArray[np.float64]:
    """``C[g, k]``: the largest speed (m/s) of any point of object ``g`` per unit speed of joint ``k``.

    A revolute joint ``k`` moves a point ``p`` at ``|q̇_k| · dist(p, axis_k) ≤
    |q̇_k| · |p − o_k|`` (``o_k`` the joint's origin, on its axis); by the
    triangle inequality ``|p − o_k|`` is at most the sum of the joint
    offsets from ``k`` down to the object's joint plus the object's bounding
    radius, whatever the configuration.  A prismatic joint moves every point
    below it at ``|q̇_k|`` and lengthens the chain by at most its largest
    ``|q|``, which needs its position limits.  Joints that do not carry the
    object contribute 0.  So ``|ṗ| ≤ Σ_k C[g, k] |q̇_k|`` for every point.

    Raises
    ------
    SceneError
        A prismatic joint carries geometry and has no position limits.
    """
    n = model.nv
    bounds = np.zeros((geometry.ngeoms, n))
    for g, obj in enumerate(geometry.geometryObjects):
        reach = bounding_radius(obj)
        joint = obj.parentJoint
        while joint > 0:                      # from the object's joint up to the root
            k = joint - 1
            kind = model.joints[joint].shortname()
            if kind in _PRISMATIC:
                bounds[g, k] = 1.0
                if lower is None or upper is None:
                    raise SceneError(f"prismatic joint {joint_names[k]!r} has no position limits: the clearance "
                                     "bound between samples needs them")
                reach += max(abs(float(lower[k])), abs(float(upper[k])))
            else:
                bounds[g, k] = reach
            reach += float(np.linalg.norm(model.jointPlacements[joint].translation))
            joint = model.parents[joint]
    return bounds
