"""Start and goal of the optimal control problems: their forms, their shapes, and states no motion can have.

A boundary is a joint vector ``(n,)`` (at rest), a state ``(q, q̇)`` as one
flat array ``(2n,)``, or the pair ``(q, q̇)`` ``(2, n)``.  A malformed one
(another shape, NaN) raises :class:`cpptp.errors.CpptpValueError`; one that
is well formed but outside what the robot can be in (a position outside the
joint range, a speed above ``max_joint_speed``) is a
:class:`BoundaryInfeasibility`, which the solver answers with a status
(docs/errors.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .. import validation as check
from ..validation import describe, finite_array
from ..errors import CpptpValueError
from ..robots.base import Robot, check_boundary_state
from ..robots.limits import POSITION_ATOL
from ..status import Status


def state_forms(n: int | str = "n") -> str:
    """The shapes a boundary state may have, for messages (``n``: the robot's joints, or the letter)."""
    flat = "2n" if n == "n" else 2 * n
    return (f"have shape ({n},) (q alone, at rest there), ({flat},) (the state (q, qd) as one flat array) "
            f"or (2, {n}) (the pair (q, qd) of two joint vectors)")


def boundary_vector(name: str, value: object) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    """A boundary state as one flat array (a pair ``(q, qd)`` becomes ``[q, qd]``), and the shape given.

    Its length is checked against the robot at solve time (:func:`boundary_state`).
    """
    if isinstance(value, (tuple, list)) and len(value) == 2 and all(
            isinstance(v, (tuple, list, np.ndarray)) for v in value) and len(value[0]) != len(value[1]):
        raise CpptpValueError(f"{name} = {describe(value)}: q has {len(value[0])} entries and qd "
                              f"{len(value[1])}; {name} must {state_forms()}")
    arr = check.numeric_array(name, value)
    given = arr.shape
    if arr.ndim == 2 and arr.shape[0] == 2:
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            row, k = (int(i) for i in bad[0])
            raise CpptpValueError(f"{name}[{row}][{k}] ({('q', 'qd')[row]} of joint {k}) = "
                                  f"{describe(arr[row, k])} is not finite")
        arr = arr.reshape(-1)           # rows q and qd, in the flat layout (q, qd)
    arr = finite_array(name, arr)
    if arr.ndim != 1:
        raise CpptpValueError(f"{name} must {state_forms()}, got shape {given}")
    if arr.size == 0:
        raise CpptpValueError(f"{name} must not be empty")
    return arr, given


def boundary_state(robot: Robot, name: str, value: NDArray[np.float64],
                   given: tuple[int, ...]) -> NDArray[np.float64]:
    """The boundary state ``(q, q̇)`` (2n,) of ``value`` (flat, given with shape ``given``)."""
    n = robot.n_dof
    if value.shape not in ((n,), (2 * n,)):
        raise CpptpValueError(f"{name} must {state_forms(n)} for a robot with {n} joints, "
                              f"got shape {given}")
    return check_boundary_state(name, value, n)


@dataclass(frozen=True)
class BoundaryInfeasibility:
    """Why a start or goal cannot be a boundary of any motion of the robot (internal).

    ``status`` is :attr:`cpptp.Status.INFEASIBLE_POSITION` (outside the joint
    range) or :attr:`cpptp.Status.INFEASIBLE_SPEED` (above ``max_joint_speed``), the
    solve's answer; ``message`` names the boundary, the joint (0-based index
    and name), the value and the range.
    """

    status: Status
    message: str


def _joint(robot: Robot, k: int) -> str:
    """Joint ``k`` as the messages name it: 0-based index and name."""
    names = getattr(robot, "joint_names", ())
    return f"{k} ({names[k]})" if len(names) == robot.n_dof else str(k)


def boundary_infeasibility(robot: Robot, name: str, x: NDArray[np.float64]) -> BoundaryInfeasibility | None:
    """The first joint whose position (then speed) at boundary ``name`` no motion can have, or None."""
    n = robot.n_dof
    lim = robot.limits
    verb = "start" if name == "start" else "end"
    if lim.lower_position is not None and lim.upper_position is not None:   # both or neither
        for k in range(n):
            lo, hi = float(lim.lower_position[k]), float(lim.upper_position[k])
            # the same allowance as the DP's position check, so that both answer one task alike
            if not lo - POSITION_ATOL <= x[k] <= hi + POSITION_ATOL:
                side, bound = ("upper_position", hi) if x[k] > hi else ("lower_position", lo)
                return BoundaryInfeasibility(Status.INFEASIBLE_POSITION, (
                    f"{name} position of joint {_joint(robot, k)} = {float(x[k])!r} rad is outside "
                    f"[{lo!r}, {hi!r}] rad, beyond its {side} {bound!r}: no motion can {verb} there"))
    for k in range(n):
        vmax = float(lim.max_joint_speed[k])
        if abs(x[n + k]) > vmax:
            return BoundaryInfeasibility(Status.INFEASIBLE_SPEED, (
                f"{name} speed of joint {_joint(robot, k)} = {float(x[n + k])!r} rad/s exceeds its "
                f"max_joint_speed {vmax!r} rad/s: no motion can {verb} there"))
    return None
