"""The obstacles of a work cell: boxes, spheres, cylinders, capsules and meshes, as coal shapes.

Every obstacle is placed by a ``position`` (m) and roll-pitch-yaw angles
``rpy`` (rad, URDF's convention: ``R = Rz(yaw) Ry(pitch) Rx(roll)``) in the
robot's base frame, the frame of its URDF root link.  Cylinders and capsules
have their axis along their own z axis, centred on ``position``.  coal
(imported when a shape is built) holds the geometry.

Examples
--------
>>> from cpptp.scene import Box, Sphere
>>> table = Box(size=(1.0, 0.6, 0.05), position=(0.5, 0.0, -0.03), name="table")
>>> ball = Sphere(radius=0.1, position=(0.4, 0.2, 0.3))
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..validation import describe, file_path, finite_array, positive

__all__ = ["SceneError", "Box", "Sphere", "Cylinder", "Capsule", "Mesh", "Obstacle", "placement"]


class SceneError(CpptpValueError):
    """An obstacle, a scene or a robot's collision geometry is not valid (the message names which)."""


def _vector3(name: str, value: object) -> tuple[float, float, float]:
    arr = finite_array(name, value, (3,), error=SceneError)
    return float(arr[0]), float(arr[1]), float(arr[2])


def _name(value: object) -> str | None:
    if value is not None and (not isinstance(value, str) or not value):
        raise SceneError(f"name = {describe(value)} must be a non-empty str or None")
    return value


def placement(position: tuple[float, float, float], rpy: tuple[float, float, float]) -> Any:
    """The ``pinocchio.SE3`` of ``position`` (m) and roll-pitch-yaw ``rpy`` (rad) in the base frame."""
    import pinocchio

    rotation = pinocchio.rpy.rpyToMatrix(*rpy)
    return pinocchio.SE3(np.asarray(rotation, dtype=float), np.asarray(position, dtype=float))


@checked_keywords
@dataclass(frozen=True)
class Box:
    """A box with edge lengths ``size = (x, y, z)``, m, centred on ``position``.

    Attributes
    ----------
    size : tuple of 3 float
        Edge lengths, m, each > 0.
    position : tuple of 3 float
        Centre, m, in the robot's base frame.
    rpy : tuple of 3 float
        Roll, pitch, yaw, rad.
    name : str, optional
        How results name it; default ``"box<i>"`` (``i`` its index in the scene).
    """

    size: tuple[float, float, float]
    position: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str | None = None

    def __post_init__(self) -> None:
        size = _vector3("size", self.size)
        if min(size) <= 0:
            raise SceneError(f"size = {size} m must have every edge > 0")
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "position", _vector3("position", self.position))
        object.__setattr__(self, "rpy", _vector3("rpy", self.rpy))
        object.__setattr__(self, "name", _name(self.name))

    def shape(self) -> Any:
        """The coal shape (in its own frame)."""
        import coal

        return coal.Box(*self.size)


@checked_keywords
@dataclass(frozen=True)
class Sphere:
    """A sphere of ``radius`` (m, > 0) centred on ``position`` (m); ``name`` as :class:`Box`."""

    radius: float
    position: tuple[float, float, float]
    name: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", positive("radius", self.radius, unit="m", error=SceneError))
        object.__setattr__(self, "position", _vector3("position", self.position))
        object.__setattr__(self, "name", _name(self.name))

    @property
    def rpy(self) -> tuple[float, float, float]:
        """No rotation: a sphere has none."""
        return (0.0, 0.0, 0.0)

    def shape(self) -> Any:
        """The coal shape (in its own frame)."""
        import coal

        return coal.Sphere(self.radius)


@dataclass(frozen=True)
class _Axial:
    """What a cylinder and a capsule share: a ``radius`` and ``length`` (m, > 0) along the z axis."""

    radius: float
    length: float
    position: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", positive("radius", self.radius, unit="m", error=SceneError))
        object.__setattr__(self, "length", positive("length", self.length, unit="m", error=SceneError))
        object.__setattr__(self, "position", _vector3("position", self.position))
        object.__setattr__(self, "rpy", _vector3("rpy", self.rpy))
        object.__setattr__(self, "name", _name(self.name))


@checked_keywords
@dataclass(frozen=True)
class Cylinder(_Axial):
    """A cylinder of ``radius`` and ``length`` (m, > 0) along its z axis, centred on ``position``.

    ``rpy`` (rad) turns its axis; ``name`` as :class:`Box`.
    """

    def shape(self) -> Any:
        """The coal shape (in its own frame)."""
        import coal

        return coal.Cylinder(self.radius, self.length)


@checked_keywords
@dataclass(frozen=True)
class Capsule(_Axial):
    """A capsule: the points within ``radius`` of a segment of ``length`` (m) along its z axis.

    Centred on ``position``; ``rpy`` (rad) turns its axis; ``name`` as :class:`Box`.
    ``length`` is the segment's (the capsule is ``length + 2 radius`` long).
    """

    def shape(self) -> Any:
        """The coal shape (in its own frame)."""
        import coal

        return coal.Capsule(self.radius, self.length)


@checked_keywords
@dataclass(frozen=True)
class Mesh:
    """A triangle mesh read from ``file`` (STL, OBJ, DAE: whatever coal's assimp loader reads).

    Attributes
    ----------
    file : str or os.PathLike
        The mesh file; its vertices are in its own frame, in the file's units times ``scale``.
    position, rpy
        Placement of the mesh's frame, m and rad.
    scale : tuple of 3 float
        Scale per axis (> 0), e.g. ``(1e-3,) * 3`` for a file in mm.
    name : str, optional
        As :class:`Box`; default ``"mesh<i>"``.

    Notes
    -----
    coal answers a mesh's distance through its bounding-volume tree; where
    the mesh penetrates a shape, the negative depth is coal's estimate for
    the triangles (not a convex body's exact penetration depth).
    """

    file: str | os.PathLike[str]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    name: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "file", file_path("file", self.file, must_exist=True, error=SceneError))
        scale = _vector3("scale", self.scale)
        if min(scale) <= 0:
            raise SceneError(f"scale = {scale} must have every factor > 0")
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "position", _vector3("position", self.position))
        object.__setattr__(self, "rpy", _vector3("rpy", self.rpy))
        object.__setattr__(self, "name", _name(self.name))
        self.shape()           # an unreadable file is refused here, not at the first check

    def shape(self) -> Any:
        """The coal mesh (a bounding-volume tree of its triangles)."""
        import coal

        try:
            mesh = coal.MeshLoader().load(str(self.file), np.asarray(self.scale, dtype=float))
        except Exception as exc:   # coal raises its own C++ errors for unreadable files
            lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
            reason = next((line for line in lines if line.startswith("No suitable reader")), lines[-1] if lines
                          else type(exc).__name__)
            raise SceneError(f"file = {str(self.file)!r}: coal cannot read this mesh: {reason}") from exc
        if mesh.num_tris == 0:
            raise SceneError(f"file = {str(self.file)!r}: the mesh has no triangles")
        return mesh


#: Any obstacle of a scene.
Obstacle = Union[Box, Sphere, Cylinder, Capsule, Mesh]
