"""Joint position limits along a path: the geometry alone decides them (issue 9, section 2)."""

from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import NDArray

from ..paths.base import Path
from ..robots.base import Robot
from ..robots.limits import POSITION_ATOL
from .projection import PathDynamics


def position_violation(pd: PathDynamics, path: Path, robot: Robot) -> tuple[str, float] | None:
    """The first point where ``q(s)`` leaves the joint range, as ``(message, s)``, or None.

    Checked at the grid points and, where a joint's ``q'`` changes sign inside an
    interval, at its extremum there (located by the zero of ``q'`` interpolated
    linearly, and then evaluated on the path itself).
    """
    lim = robot.limits
    if lim.lower_position is None:
        return None
    lower = lim.lower_position
    upper = cast("NDArray[np.float64]", lim.upper_position)     # JointLimits.create sets the two together
    s, q, dq = pd.s, pd.q, pd.dq
    turn_i, turn_k = np.nonzero(dq[:-1] * dq[1:] < 0)
    candidates_s = [s]
    if turn_i.size:
        d0, d1 = dq[turn_i, turn_k], dq[turn_i + 1, turn_k]
        s_turn = s[turn_i] + (s[turn_i + 1] - s[turn_i]) * d0 / (d0 - d1)
        candidates_s.append(s_turn)
        q = np.vstack([q, path.q(s_turn)])
    all_s = np.concatenate(candidates_s)
    over = np.maximum(q - upper, lower - q)
    if not np.any(over > POSITION_ATOL):
        return None
    order = np.argsort(all_s, kind="stable")
    for j in order:
        k = int(np.argmax(over[j]))
        if over[j, k] > POSITION_ATOL:
            side, bound = (("upper_position", upper[k]) if q[j, k] > upper[k]
                           else ("lower_position", lower[k]))
            joint = robot.joint_names[k] if len(robot.joint_names) == robot.n_dof else str(k)
            return (f"the path leaves the joint range at s = {all_s[j]:.6g}: joint {k} ({joint}) is at "
                    f"q = {q[j, k]:.6g} rad, beyond its {side} {bound:.6g} rad; no timing can fix "
                    f"the geometry", float(all_s[j]))
    return None
