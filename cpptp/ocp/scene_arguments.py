"""The OCP's ``scene=`` and ``safety_distance=`` checked, and its obstacle constraints built only where a scene is given.

Kept apart from :mod:`cpptp.ocp.collision` so that an OCP without a scene
imports neither it nor :mod:`cpptp.scene`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import CpptpValueError
from ..robots.base import Robot

if TYPE_CHECKING:
    from ..scene import Scene
    from .collision import CollisionModel

__all__ = ["checked_safety_distance", "collision_model"]


def checked_safety_distance(scene: Scene | None, safety_distance: float) -> float:
    """``safety_distance`` checked: m, >= 0, and > 0 only with a scene."""
    from ..validation import nonnegative

    value = nonnegative("safety_distance", safety_distance, unit="m")
    if scene is None and value > 0:
        raise CpptpValueError(f"safety_distance = {value:g} m needs a scene: pass scene=cpptp.scene.Scene(...)")
    return value


def collision_model(robot: Robot, scene: Scene | None, safety_distance: float) -> CollisionModel | None:
    """The obstacle constraints of ``scene`` (None without one); a bad scene or robot raises here."""
    if scene is None:
        return None
    from ..scene import Scene, SceneError
    from ..validation import instance
    from .collision import CollisionModel

    instance("scene", scene, Scene, "a cpptp.scene.Scene", error=SceneError)
    return CollisionModel(robot, scene, safety_distance)
