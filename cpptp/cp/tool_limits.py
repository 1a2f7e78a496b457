"""The DP's rows for :class:`cpptp.ToolLimits` (docs/cp.md, "Tool limits").

Along the path the tool frame's origin is at ``p(s) = fk(q(s))``, so with
``x = ṡ²`` and ``u = s̈`` (exactly, from the Jacobian and its drift, no finite
differences)::

    p'  = J_v(q) q',                        v = p' ṡ,
    p'' = J_v(q) q'' + J̇_v(q, q') q',       a = p' u + p'' x,
    w'  = J_ω(q) q',                        ω = w' ṡ.

(``J̇(q, q') q'`` is the robot's ``drift(q, q')``: ``J̇`` is linear in the speed,
so at ``q̇ = q'`` it is ``dJ/ds``.)  The speed limits are of the speed-limit
type, ``|p'| sqrt(x) <= v_max`` and ``|w'| sqrt(x) <= ω_max``: bounds on ``x``
that the DP treats as it treats the joint speeds (``PathDynamics.speed_rows``),
between grid points included.

The acceleration ``a`` lies in the plane of ``p'`` and ``p''``: with the unit
tangent ``e = p'/|p'|`` its tangential part is ``a_t = |p'| u + (e·p'') x`` and
its normal part has the length ``a_n = |p'' − (e·p'') e| x >= 0``, so
``|a|² = a_t² + a_n²`` exactly and ``|a| <= a_max`` is a disc in the plane
``(a_t, a_n)``, whose coordinates are linear in ``(u, x)``.  The disc is
replaced by the regular polygon with :data:`POLYGON_SIDES` sides inscribed in
it, with vertices on the ``a_t`` axis: ``POLYGON_SIDES / 2`` two-sided rows
``|cos θ_j a_t + sin θ_j a_n| <= a_max cos(π/K)``, ``θ_j = (2j+1)π/K``.  The
polygon lies inside the disc (the limit is never exceeded) and holds at least
``cos(π/K)`` of it in every direction (98.1 % for K = 16), all of it along the
tangent where ``a_n = 0`` (a straight line).  A per-axis box
``|a_x|, |a_y|, |a_z| <= a_max/√3`` would take 3 rows instead of 8 but give up
to 42 % away (along an axis).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray

from ..robots.base import Robot, ToolKinematics
from ..tool_audit import ToolLimits, check_tool_limits, tool_kinematics, tool_motion

__all__ = ["ToolLimits", "check_tool_limits", "tool_rows", "with_tool_limits", "POLYGON_SIDES"]
from .projection import ExtraLimits, PathDynamics

#: Sides of the polygon inscribed in the disc ``|a| <= a_max`` (even; half as many rows).
POLYGON_SIDES = 16
#: ``|p'|`` below this fraction of its largest value on the path: the tool origin stands
#: still there (a pure rotation), its tangent is undefined and ``a = p'' x`` is normal.
STILL_RTOL = 1e-9


def path_derivatives(kinematics: ToolKinematics, q: NDArray[np.float64], dq: NDArray[np.float64],
                     ddq: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                          NDArray[np.float64]]:
    """``p'``, ``p''`` and ``w'`` of the module docstring at path points ``q, q', q''`` (K, n); each (K, 3).

    The tool's motion with ``q'`` as the joint speed and ``q''`` as the
    acceleration (:func:`cpptp.tool_audit.tool_motion`, which the audit uses
    on the sampled motion): ``p'' = J_v q'' + J̇_v(q, q') q'``.
    """
    motion = tool_motion(kinematics, q, dq, ddq)
    return motion.velocity, motion.acceleration, motion.angular_velocity


def tool_rows(kinematics: ToolKinematics, pd: PathDynamics, limits: ToolLimits) -> ExtraLimits:
    """The rows of ``limits`` at the points of ``pd`` (its ``q, q', q''``), to be its ``extra``."""
    p1, p2, w1 = path_derivatives(kinematics, pd.q, pd.dq, pd.ddq)
    n_grid = pd.s.size
    speeds, max_speeds = [], []
    if limits.max_speed is not None:
        speeds.append(np.linalg.norm(p1, axis=1))
        max_speeds.append(limits.max_speed)
    if limits.max_angular_speed is not None:
        speeds.append(np.linalg.norm(w1, axis=1))
        max_speeds.append(limits.max_angular_speed)
    A = np.zeros((n_grid, 0))
    B = np.zeros((n_grid, 0))
    bound = np.zeros(0)
    if limits.max_acceleration is not None:
        A, B, bound = _acceleration_rows(p1, p2, limits.max_acceleration)
    return ExtraLimits(A=np.ascontiguousarray(A), B=np.ascontiguousarray(B), lo=-bound, hi=bound.copy(),
                       speed=np.ascontiguousarray(np.stack(speeds, axis=1) if speeds else np.zeros((n_grid, 0))),
                       max_speed=np.array(max_speeds, dtype=float))


def _acceleration_rows(p1: NDArray[np.float64], p2: NDArray[np.float64], max_acceleration: float
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The polygon's rows ``A, B`` (K, POLYGON_SIDES/2) and their bound (POLYGON_SIDES/2,)."""
    speed = np.linalg.norm(p1, axis=1)
    moving = speed > STILL_RTOL * float(speed.max(initial=0.0))
    tangent = np.where(moving[:, None], p1 / np.where(moving, speed, 1.0)[:, None], 0.0)
    along = np.einsum("ij,ij->i", tangent, p2)
    normal = np.linalg.norm(p2 - along[:, None] * tangent, axis=1)
    a_t = (np.where(moving, speed, 0.0), along)         # (A, B) of a_t
    a_n = (np.zeros_like(speed), normal)                # (A, B) of a_n
    theta = (2 * np.arange(POLYGON_SIDES // 2) + 1) * math.pi / POLYGON_SIDES
    c, s = np.cos(theta)[None, :], np.sin(theta)[None, :]
    A = c * a_t[0][:, None] + s * a_n[0][:, None]
    B = c * a_t[1][:, None] + s * a_n[1][:, None]
    bound = np.full(theta.size, max_acceleration * math.cos(math.pi / POLYGON_SIDES))
    return A, B, bound


def with_tool_limits(pd: PathDynamics, robot: Robot, limits: ToolLimits | None) -> PathDynamics:
    """``pd`` with the rows of ``limits`` as its ``extra`` (None or no limit set: without any)."""
    if limits is None or not limits.any:
        return pd if pd.extra is None else dataclasses.replace(pd, extra=None)
    return dataclasses.replace(pd, extra=tool_rows(tool_kinematics(robot, limits), pd, limits))

