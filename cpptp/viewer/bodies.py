"""What the page draws of a robot: its bodies and where each is at a configuration.

- A URDF robot with ``urdf=`` (the robot's own file): the ``<visual>``
  elements, read by ``pinocchio.buildGeomFromUrdf`` with coal, ``package://``
  names found as the scene finds its collision meshes
  (:func:`cpptp.robots.packages.default_package_dirs`).
- A URDF robot without it, or whose URDF has no ``<visual>`` (cpptp's
  shipped UR5 and Panda carry no meshes):
  a cylinder of ``link_radius`` from each joint's origin to each child
  joint's origin and each frame fixed on the link (a tool flange), and a
  sphere on each joint and on the base: the kinematic chain, not the arm's real shape.
- The planar seed arm (:class:`cpptp.robots.Planar2DoF`, no URDF): its two
  links as cylinders from its closed-form kinematics, in its x–y plane
  turned upright (the arm's y axis, against gravity, up the page's z).

:class:`RobotDrawing` holds the bodies and computes their placements, the
4×4 transforms from each body's frame to the robot's base frame, frame by frame.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..robots.link_segments import link_segments
from ..robots.packages import default_package_dirs
from ..robots.pinocchio_robot import PinocchioRobot
from ..robots.planar import Planar2DoF
from ..rotations import rot_x, rotation_z_to
from ..validation import describe, file_path, positive
from .checks import ViewerError
from .shapes import Part, homogeneous, shape_parts

__all__ = ["Body", "RobotDrawing", "robot_drawing", "DEFAULT_LINK_RADIUS"]

#: Radius, m, of the cylinders drawn along the links of a robot without meshes.
DEFAULT_LINK_RADIUS = 0.04
#: Colours (0xRRGGBB) of the cylinders along the links and of the spheres on the joints.
LINK_COLOR, JOINT_COLOR = 0x8fa3b8, 0x3d5a80


@dataclass(frozen=True)
class Body:
    """One rigid piece of the robot on the page: a name, its meshcat parts, a colour and an opacity in [0, 1]."""

    name: str
    parts: list[Part]
    color: int
    opacity: float = 1.0


class RobotDrawing:
    """The bodies of a robot and their placements; made by :func:`robot_drawing`.

    Attributes
    ----------
    bodies : list of Body
        In the order of :meth:`placements`' first axis.
    base : ndarray, shape (4, 4)
        The robot's base frame in the page's frame (z up).
    description : str
        What the bodies are, for the page's caption ("the visual meshes of ur5.urdf", ...).
    """

    def __init__(self, bodies: list[Body], base: NDArray[np.float64], description: str) -> None:
        self.bodies = bodies
        self.base = base
        self.description = description

    def placements(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each body's frame in the base frame at configurations ``q`` (F, n): shape (B, F, 4, 4), m."""
        raise NotImplementedError


class _PinocchioDrawing(RobotDrawing):
    def __init__(self, model: Any, geometry: Any, bodies: list[Body], description: str) -> None:
        super().__init__(bodies, np.eye(4), description)
        self._model, self._geometry = model, geometry

    def placements(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        import pinocchio

        data, geometry_data = self._model.createData(), pinocchio.GeometryData(self._geometry)
        out = np.empty((len(self.bodies), q.shape[0], 4, 4))
        for k, config in enumerate(q):
            pinocchio.forwardKinematics(self._model, data, config)
            pinocchio.updateGeometryPlacements(self._model, data, self._geometry, geometry_data)
            for b, placement in enumerate(geometry_data.oMg):
                out[b, k] = placement.homogeneous
        return out


class _PlanarDrawing(RobotDrawing):
    def __init__(self, robot: Planar2DoF, radius: float) -> None:
        import coal

        self._lengths = (float(robot.l1), float(robot.l2))
        joint = shape_parts(coal.Sphere(1.3 * radius), "a joint")
        bodies = [Body(f"link{i + 1}", shape_parts(coal.Cylinder(radius, length), f"link{i + 1}"), LINK_COLOR)
                  for i, length in enumerate(self._lengths)]
        bodies += [Body("shoulder", joint, JOINT_COLOR), Body("elbow", joint, JOINT_COLOR)]
        # the arm's y axis (gravity acts along -y) up the page's z axis
        super().__init__(bodies, homogeneous(rot_x(math.pi / 2.0), np.zeros(3)), "links from its kinematics")

    def placements(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        l1, l2 = self._lengths
        zero = np.zeros(q.shape[0])
        elbow = np.stack([l1 * np.cos(q[:, 0]), l1 * np.sin(q[:, 0]), zero], axis=1)
        hand = elbow + np.stack([l2 * np.cos(q[:, 0] + q[:, 1]), l2 * np.sin(q[:, 0] + q[:, 1]), zero], axis=1)
        out = np.tile(np.eye(4), (len(self.bodies), q.shape[0], 1, 1))
        for b, (start, end) in enumerate(((np.zeros_like(elbow), elbow), (elbow, hand))):
            for k in range(q.shape[0]):      # each link's frame: at its middle, z along it
                out[b, k, :3, :3] = rotation_z_to(end[k] - start[k])
            out[b, :, :3, 3] = 0.5 * (start + end)
        out[3, :, :3, 3] = elbow
        return out


def _color(rgba: Sequence[float]) -> tuple[int, float]:
    """0xRRGGBB and the opacity of an RGBA colour in [0, 1]."""
    r, g, b, a = (min(1.0, max(0.0, float(v))) for v in rgba)
    return (round(255 * r) << 16) | (round(255 * g) << 8) | round(255 * b), a


def _check_same_robot(model: Any, urdf: str) -> None:
    """Refuse a URDF that is not ``model``'s: a joint it lacks, or (no joints locked) one placed otherwise.

    Pinocchio hangs each ``<visual>`` on the joint of its link's name; the
    file of another robot with the same names would draw every mesh in the
    wrong place.  A robot with locked joints (``from_urdf(locked_joints=)``)
    has joints moved by them, so there only the names are compared.
    """
    import pinocchio

    try:
        file_model = pinocchio.buildModelFromUrdf(urdf)
    except (ValueError, RuntimeError) as exc:
        raise ViewerError(f"urdf = {urdf!r}: Pinocchio cannot read it: {exc}") from exc
    same_size = file_model.njoints == model.njoints
    for joint in range(1, model.njoints):
        name = model.names[joint]
        if not file_model.existJointName(name):
            raise ViewerError(f"urdf = {urdf!r} has no joint {name!r}: it is not the file robot "
                              f"{model.name!r} was built from")
        other = file_model.jointPlacements[file_model.getJointId(name)]
        if same_size and not other.isApprox(model.jointPlacements[joint], 1e-6):
            raise ViewerError(f"urdf = {urdf!r} places joint {name!r} otherwise than the robot's model "
                              f"({other.translation.round(4).tolist()} m against "
                              f"{model.jointPlacements[joint].translation.round(4).tolist()} m from its "
                              "parent): it is not the file the robot was built from")


def _visual_geometry(model: Any, urdf: str, package_dirs: Sequence[str] | None) -> Any:
    import pinocchio

    _check_same_robot(model, urdf)
    dirs = list(package_dirs) if package_dirs is not None else default_package_dirs(urdf)
    try:
        geometry = pinocchio.buildGeomFromUrdf(model, urdf, pinocchio.GeometryType.VISUAL, package_dirs=dirs)
    except (ValueError, RuntimeError, IndexError) as exc:
        raise ViewerError(f"urdf = {urdf!r}: Pinocchio cannot read its visual geometry with package_dirs = "
                          f"{dirs}: {exc}") from exc
    return geometry


def _stick_geometry(model: Any, radius: float) -> Any:
    """Cylinders from each joint's origin to its children's origins and fixed frames, spheres on the joints."""
    import coal
    import pinocchio

    geometry = pinocchio.GeometryModel()
    for link in link_segments(model):
        joint, frame_id, name = link.joint, link.frame, link.name
        unique: list[NDArray[np.float64]] = []
        for end in link.ends:
            if all(np.linalg.norm(end - seen) > 1e-9 for seen in unique):
                unique.append(end)
        for index, end in enumerate(unique):
            pose = pinocchio.SE3(rotation_z_to(end), end / 2.0)
            cylinder = coal.Cylinder(radius, float(np.linalg.norm(end)))
            geometry.addGeometryObject(pinocchio.GeometryObject(f"{name}_segment{index}", joint, frame_id, pose,
                                                                cylinder))
        # a sphere on every joint, and on the base (the root of the chain)
        geometry.addGeometryObject(pinocchio.GeometryObject(f"{name}_joint", joint, frame_id,
                                                            pinocchio.SE3.Identity(), coal.Sphere(1.3 * radius)))
    return geometry


def robot_drawing(robot: object, urdf: str | os.PathLike[str] | None = None,
                  package_dirs: Sequence[str] | None = None,
                  link_radius: float = DEFAULT_LINK_RADIUS) -> RobotDrawing:
    """The :class:`RobotDrawing` of ``robot`` (see the module for what each kind of robot looks like).

    Parameters
    ----------
    robot : PinocchioRobot or Planar2DoF
    urdf : str or os.PathLike, optional
        The URDF the robot was built from, whose ``<visual>`` meshes are drawn.
    package_dirs : sequence of str, optional
        Where ``package://`` names are found (default: the URDF's folder,
        three of its parents, example-robot-data's ``share``).
    link_radius : float
        m, > 0: the cylinders along the links without ``urdf``.

    Raises
    ------
    ViewerError
        A robot the viewer cannot draw, ``urdf`` for the planar arm, a
        missing or unreadable URDF or mesh, the URDF of another robot.
    """
    radius = positive("link_radius", link_radius, unit="m", error=ViewerError)
    if package_dirs is not None and (isinstance(package_dirs, (str, bytes))
                                     or not all(isinstance(d, str) for d in package_dirs)):
        raise ViewerError(f"package_dirs = {describe(package_dirs)} must be a list of folder names")
    if isinstance(robot, Planar2DoF):
        if urdf is not None:
            raise ViewerError(f"urdf = {describe(urdf)}: the planar arm has no URDF; leave urdf=None")
        return _PlanarDrawing(robot, radius)
    if not isinstance(robot, PinocchioRobot):
        raise ViewerError(f"robot = {describe(robot)}: the viewer draws URDF robots (from_urdf, load('ur5'), "
                          "load('panda')) and the planar arm (Planar2DoF) only")
    model = robot.model
    meshes, description = None, "cylinders along the links"
    if urdf is not None:
        name = file_path("urdf", urdf, must_exist=True, error=ViewerError)
        meshes = _visual_geometry(model, name, package_dirs)
        description = (f"the visual meshes of {os.path.basename(name)}" if meshes.ngeoms > 0 else
                       f"cylinders along the links ({os.path.basename(name)} has no <visual> elements)")
    geometry = meshes if meshes is not None and meshes.ngeoms > 0 else _stick_geometry(model, radius)
    bodies = []
    for obj in geometry.geometryObjects:
        if geometry is not meshes:
            color, opacity = (JOINT_COLOR if obj.name.endswith("_joint") else LINK_COLOR), 1.0
        else:
            color, opacity = _color(obj.meshColor)
        bodies.append(Body(str(obj.name), shape_parts(obj.geometry, f"link {obj.name!r}"), color, opacity))
    return _PinocchioDrawing(model, geometry, bodies, description)
