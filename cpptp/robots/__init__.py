"""Robot models: the seed's planar arm in closed form and URDF robots via Pinocchio.

``from_urdf`` and ``load`` import Pinocchio only when called.  URDF joints may be
revolute, continuous (one angle), prismatic or fixed; ``locked_joints`` freezes any of them.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

from ..keywords import checked_keywords
from .base import Robot
from .limits import Friction, JointLimits
from .planar import Planar2DoF

if TYPE_CHECKING:
    from .pinocchio_robot import PinocchioRobot

__all__ = ["Robot", "JointLimits", "Friction", "Planar2DoF", "from_urdf", "load", "available"]


def from_urdf(path: str | os.PathLike[str], tool_frame: str, **kwargs: Any) -> PinocchioRobot:
    """Load a URDF robot through Pinocchio; see :func:`cpptp.robots.urdf.from_urdf`."""
    from .urdf import from_urdf as _from_urdf

    return _from_urdf(path, tool_frame, **kwargs)


def load(name: str, /, **kwargs: Any) -> Robot:
    """Load a robot shipped with cpptp by name; see :func:`cpptp.robots.shipped.load`."""
    from .shipped import load as _load

    return _load(name, **kwargs)


@checked_keywords
def available() -> tuple[str, ...]:
    """Names accepted by :func:`load`."""
    from .shipped import SHIPPED_MODELS

    return ("planar2dof",) + tuple(SHIPPED_MODELS)
