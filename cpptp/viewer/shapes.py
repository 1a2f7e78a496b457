"""coal shapes as meshcat (three.js) geometry, and a scene's obstacles read without importing :mod:`cpptp.scene`.

A shape becomes one or more *parts*: a meshcat geometry and the 4×4 transform
from the shape's own frame to the part's (three.js draws a cylinder along its
y axis, coal along z; a capsule is a cylinder and two spheres).  A triangle
mesh (a URDF's visual or collision mesh, a :class:`cpptp.scene.Mesh`) is
sent as its vertices and triangles, as coal read them, scale included, so
that the page needs no file beside it.

meshcat is imported when a page is made: :func:`meshcat_modules`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..rotations import rot_x, rot_y, rot_z
from ..validation import describe
from .checks import ViewerError

__all__ = ["Part", "meshcat_modules", "shape_parts", "scene_obstacles", "homogeneous"]

#: three.js's cylinder runs along y, coal's along z: the turn about x from one to the other.
_Y_TO_Z = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Part:
    """One meshcat geometry and its placement (4×4, m) in the frame of the shape it belongs to."""

    geometry: Any
    placement: NDArray[np.float64]


def meshcat_modules() -> SimpleNamespace:
    """meshcat's ``geometry``, ``commands``, ``animation`` and ``path`` modules, and its ``viewer`` folder.

    Importing meshcat imports its server, whose pyzmq import warns that
    ``zmq.eventloop.ioloop`` is deprecated; the page uses none of it, so that
    one warning is silenced here (the tests turn every warning into an error).
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"zmq\.eventloop\.ioloop is deprecated", category=DeprecationWarning)
        import meshcat
        import meshcat.animation
        import meshcat.commands
        import meshcat.geometry
        import meshcat.path
    return SimpleNamespace(geometry=meshcat.geometry, commands=meshcat.commands, animation=meshcat.animation,
                           path=meshcat.path, assets=meshcat.viewer_assets_path())


def homogeneous(rotation: NDArray[np.float64], translation: NDArray[np.float64]) -> NDArray[np.float64]:
    """The 4×4 transform of a rotation (3, 3) and a translation (3,), m."""
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def _triangles(shape: Any) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A coal triangle mesh's vertices (V, 3), m, and triangles (T, 3), indices into them."""
    vertices = np.asarray(shape.vertices(), dtype=float).reshape(-1, 3)
    count = int(shape.num_tris)
    faces = np.empty((count, 3), dtype=np.int64)
    # coal hands out one triangle at a time; 10⁵ triangles (a UR5's visual meshes) take 0.3 s
    for k in range(count):
        triangle = shape.tri_indices(k)
        faces[k] = (triangle[0], triangle[1], triangle[2])
    return vertices, faces


def shape_parts(shape: Any, name: str) -> list[Part]:
    """The meshcat parts of a coal shape (Box, Sphere, Cylinder, Capsule, Ellipsoid, triangle mesh).

    Raises
    ------
    ViewerError
        Another kind of shape (a height field, an octree, a cone, a convex
        hull without its mesh): the message names ``name`` and the kind.
    """
    import coal

    mc = meshcat_modules().geometry
    if isinstance(shape, coal.Box):
        return [Part(mc.Box(list(2.0 * np.asarray(shape.halfSide, dtype=float))), np.eye(4))]
    if isinstance(shape, coal.Sphere):
        return [Part(mc.Sphere(float(shape.radius)), np.eye(4))]
    if isinstance(shape, coal.Ellipsoid):
        return [Part(mc.Ellipsoid(list(np.asarray(shape.radii, dtype=float))), np.eye(4))]
    if isinstance(shape, (coal.Cylinder, coal.Capsule)):
        radius, half = float(shape.radius), float(shape.halfLength)
        parts = [Part(mc.Cylinder(2.0 * half, radius), _Y_TO_Z)]
        if isinstance(shape, coal.Capsule):
            for end in (-half, half):
                parts.append(Part(mc.Sphere(radius), homogeneous(np.eye(3), np.array([0.0, 0.0, end]))))
        return parts
    if isinstance(shape, coal.BVHModelBase) and int(shape.num_tris) > 0:
        vertices, faces = _triangles(shape)
        return [Part(mc.TriangularMeshGeometry(vertices, faces), np.eye(4))]
    raise ViewerError(f"{name}: the viewer cannot draw a coal {type(shape).__name__} (it draws boxes, spheres, "
                      "cylinders, capsules, ellipsoids and triangle meshes)")


def _placement(position: object, rpy: object) -> NDArray[np.float64]:
    """The 4×4 transform of a position (m) and URDF roll-pitch-yaw (rad): ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    roll, pitch, yaw = (float(v) for v in np.asarray(rpy, dtype=float).reshape(3))
    return homogeneous(rot_z(yaw) @ rot_y(pitch) @ rot_x(roll), np.asarray(position, dtype=float).reshape(3))


def scene_obstacles(scene: object) -> list[tuple[str, Any, NDArray[np.float64]]]:
    """``(name, coal shape, placement 4×4)`` of every obstacle of ``scene``, in the robot's base frame.

    Read through what a :class:`cpptp.scene.Scene` holds, ``obstacles`` and
    ``names``, and each obstacle's ``shape()``, ``position`` and ``rpy``: the
    viewer sits below the scene's layer and does not import it (as
    ``Trajectory.audit`` calls ``scene.audit``).

    Raises
    ------
    ViewerError
        ``scene`` has no obstacles and names (it is not a Scene).
    """
    obstacles, names = getattr(scene, "obstacles", None), getattr(scene, "names", None)
    if obstacles is None or names is None or len(obstacles) != len(names):
        raise ViewerError(f"scene = {describe(scene)} is not a cpptp.scene.Scene (no obstacles and names)")
    return [(str(name), obstacle.shape(), _placement(obstacle.position, obstacle.rpy))
            for obstacle, name in zip(obstacles, names)]
