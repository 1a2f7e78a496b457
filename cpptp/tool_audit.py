"""Limits on the tool's motion: :class:`ToolLimits`, the tool frame's kinematics and the audit's tool checks.

The tool frame's linear velocity, linear acceleration and angular velocity at
joint states ``(q, q̇, q̈)`` are, with the world-aligned Jacobian ``J = (J_v; J_ω)``
of the frame and its drift ``J̇ q̇`` (:meth:`cpptp.robots.Robot.drift`)::

    v = J_v q̇,     a = J_v q̈ + J̇_v q̇,     ω = J_ω q̇.

:func:`tool_checks` evaluates them at the samples of an audit, from the
sampled joint motion alone (never from a solver's constraint rows), and
compares their Euclidean norms with the limits.  The DP's rows for the same
limits are in :mod:`cpptp.cp.tool_limits`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from . import validation as check
from .errors import CpptpValueError
from .keywords import checked_keywords
from .robots.base import Robot, ToolKinematics
from .robots.limits import MAX_LIMIT
from .robots.pinocchio_robot import PinocchioRobot, frame_id

__all__ = ["ToolLimits", "TOOL_JOINT", "TOOL_CHECKS", "check_tool_limits", "tool_kinematics", "tool_motion",
           "tool_checks"]

#: The ``joint`` of an audit's :class:`~cpptp.audit.LimitCheck` on the tool (no joint index is negative).
TOOL_JOINT = -1
#: The names of the audit's tool checks (``LimitCheck.limit``), by the :class:`ToolLimits` field they check.
TOOL_CHECKS = {"max_speed": "tool speed", "max_acceleration": "tool acceleration",
               "max_angular_speed": "tool angular speed"}


@checked_keywords
@dataclass(frozen=True)
class ToolLimits:
    """Limits on the motion of a frame of the robot (the tool), in SI units; None: no limit.

    Parameters
    ----------
    frame : str, optional
        The frame whose origin and orientation are limited: None for the
        robot's tool frame; a frame name of the model for a robot built from a
        URDF (:class:`cpptp.robots.PinocchioRobot`; the name is checked when
        the limits meet the robot).
    max_speed : float, optional
        ``|v| <= max_speed``, m/s: the Euclidean norm of the frame origin's
        linear velocity in the world.
    max_acceleration : float, optional
        ``|a| <= max_acceleration``, m/s²: the norm of its (classical) linear
        acceleration.  The DP holds it through an inscribed 16-sided polygon
        (see :mod:`cpptp.cp.tool_limits`): never above the limit, and at least
        ``cos(π/16) = 98.1 %`` of it in every direction, exactly all of it
        along the path's tangent where the path does not curve.
    max_angular_speed : float, optional
        ``|ω| <= max_angular_speed``, rad/s: the norm of the frame's angular velocity.

    Raises
    ------
    cpptp.errors.CpptpValueError
        A limit that is not a finite number in ``(0, 1e100]``, or a frame that is not a non-empty string.
    """

    frame: str | None = None
    max_speed: float | None = None
    max_acceleration: float | None = None
    max_angular_speed: float | None = None

    def __post_init__(self) -> None:
        if self.frame is not None and (not isinstance(self.frame, str) or not self.frame):
            raise CpptpValueError(f"ToolLimits: frame = {check.describe(self.frame)} must be None (the robot's "
                                  f"tool frame) or the name of a frame of the robot's model")
        units = {"max_speed": "m/s", "max_acceleration": "m/s²", "max_angular_speed": "rad/s"}
        for name, unit in units.items():
            value = check.real(f"ToolLimits: {name}", getattr(self, name), lower=0.0, lower_open=True,
                               upper=MAX_LIMIT, allow_none=True, unit=unit)
            object.__setattr__(self, name, value)

    @property
    def any(self) -> bool:
        """Whether any limit is set."""
        return any(getattr(self, name) is not None for name in TOOL_CHECKS)


def check_tool_limits(name: str, value: object) -> ToolLimits | None:
    """``value`` as the ``tool_limits`` argument of an entry point: None or a :class:`ToolLimits`."""
    if value is not None and not isinstance(value, ToolLimits):
        raise CpptpValueError(f"{name} = {check.describe(value)} must be None or a cpptp.cp.ToolLimits")
    return value


def tool_kinematics(robot: Robot, limits: ToolLimits) -> ToolKinematics:
    """The kinematics of ``limits.frame`` on ``robot``: the robot itself for its own tool frame.

    Raises
    ------
    cpptp.errors.CpptpValueError
        A frame the model does not have (the message lists frames that it
        has), or a frame name on a robot that has only its tool frame.
    """
    frame = limits.frame
    if frame is None:
        return robot
    if isinstance(robot, PinocchioRobot):
        if frame == robot.tool_frame:
            return robot
        frame_id(robot.model, frame, "tool_limits.frame")      # the named error, listing the frames there are
        return PinocchioRobot(robot.model, frame, limits=robot.limits, friction=robot.friction, name=robot.name)
    raise CpptpValueError(f"tool_limits.frame = {frame!r}: robot {robot.name!r} ({type(robot).__name__}) has "
                          f"only its tool frame; pass frame=None")


class ToolMotion(NamedTuple):
    """The tool frame's motion at ``K`` samples, world-aligned, each of shape (K, 3).

    Attributes
    ----------
    velocity : ndarray
        Linear velocity of the frame origin, m/s.
    acceleration : ndarray
        Its classical linear acceleration, m/s².
    angular_velocity : ndarray
        Angular velocity, rad/s.
    """

    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    angular_velocity: NDArray[np.float64]


def tool_motion(kinematics: ToolKinematics, q: NDArray[np.float64], qd: NDArray[np.float64],
                qdd: NDArray[np.float64]) -> ToolMotion:
    """``v = J_v q̇``, ``a = J_v q̈ + J̇_v q̇``, ``ω = J_ω q̇`` at joint states (K, n) each."""
    count = q.shape[0]
    v, a, w = np.empty((count, 3)), np.empty((count, 3)), np.empty((count, 3))
    for i in range(count):
        jac = kinematics.jacobian(q[i])
        v[i] = jac[:3] @ qd[i]
        w[i] = jac[3:] @ qd[i]
        a[i] = jac[:3] @ qdd[i] + kinematics.drift(q[i], qd[i])[:3]
    return ToolMotion(v, a, w)


class ToolUse(NamedTuple):
    """The worst sample of one tool limit: the fields of :class:`cpptp.audit.LimitCheck` but the joint."""

    limit: str
    ratio: float
    time: float
    value: float
    bound: float


def tool_checks(robot: Robot, limits: ToolLimits | None, t: NDArray[np.float64], q: NDArray[np.float64],
                qd: NDArray[np.float64], qdd: NDArray[np.float64]) -> list[ToolUse]:
    """The worst use of each tool limit set in ``limits`` over samples ``t`` (K,), ``q, qd, qdd`` (K, n).

    Returns
    -------
    list of ToolUse
        One per limit set, in the order speed, acceleration, angular speed
        (``"tool speed"`` m/s, ``"tool acceleration"`` m/s², ``"tool angular speed"`` rad/s);
        empty for None or no limit set.  A non-finite sample passes no limit.
    """
    if limits is None or not limits.any or t.size == 0:
        return []
    motion = tool_motion(tool_kinematics(robot, limits), q, qd, qdd)
    norms = {"max_speed": motion.velocity, "max_acceleration": motion.acceleration,
             "max_angular_speed": motion.angular_velocity}
    uses = []
    for field, name in TOOL_CHECKS.items():
        bound = getattr(limits, field)
        if bound is None:
            continue
        value = np.linalg.norm(norms[field], axis=1)
        ratio = np.where(np.isnan(value), np.inf, value / bound)
        i = int(np.argmax(ratio))
        uses.append(ToolUse(name, float(ratio[i]), float(t[i]), float(value[i]), float(bound)))
    return uses
