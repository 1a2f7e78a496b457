"""The work cell: obstacles, the robot's collision geometry (coal through Pinocchio) and clearance checks.

- :class:`Scene`: obstacles (:class:`Box`, :class:`Sphere`, :class:`Cylinder`,
  :class:`Capsule`, :class:`Mesh`) in the robot's base frame, an optional
  SRDF of disabled self-collision pairs, the robot's geometry from its URDF
  or capsules along its links.
- :meth:`Scene.clearance` / :meth:`Scene.check_path`: the smallest signed
  distance along a path, proved between samples (:class:`Clearance`).
- :func:`audit_clearance`: the same for a sampled motion (a Trajectory).
"""

from __future__ import annotations

from .audit import audit_clearance
from .obstacles import Box, Capsule, Cylinder, Mesh, Obstacle, SceneError, Sphere
from .scene import DEFAULT_LINK_RADIUS, DEFAULT_TOLERANCE, Clearance, Scene

__all__ = ["Scene", "Clearance", "Box", "Sphere", "Cylinder", "Capsule", "Mesh", "Obstacle", "SceneError",
           "audit_clearance", "DEFAULT_TOLERANCE", "DEFAULT_LINK_RADIUS"]
