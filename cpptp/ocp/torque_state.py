"""The rows of the OCP with the torque as a state and its rate as the control (internal).

``SolverOptions.torque_state`` (docs/ocp.md, "Jerk and torque-rate limits"):
the static torque the motion starts and ends at, the jerk rows (the mean jerk
of every interval, ``(q̈_{i+1} − q̈_i) / h``), and the rest a soft goal ends at.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..robots.base import Robot

if TYPE_CHECKING:
    from .defects import Transcribed
    from .nlp import Blocks, Decision, Index


def rest_torque(robot: Robot, state: NDArray[np.float64]) -> NDArray[np.float64]:
    """The torque that holds ``state = (q, q̇)`` at zero acceleration, ``rnea(q, q̇, 0)``, Nm (the robot's own)."""
    n = robot.n_dof
    return np.asarray(robot.rnea_batch(state[None, :n], state[None, n:], np.zeros((1, n)))[0], dtype=float)


def node_accelerations(b: Blocks, dv: Decision, tr: Transcribed) -> tuple[ca.MX, ca.MX]:
    """``q̈`` at the start and the end node of every interval, each ``(n, N)``, rad/s² (torque as a state:
    one value per node, the torque being continuous there)."""
    if tr.node_acc is not None:
        return tr.node_acc
    a = b.acc.map(dv.N + 1)(dv.X, ca.DM.zeros(b.n, dv.N + 1), b.eps)
    return a[:, :-1], a[:, 1:]


def jerk_rows(robot: Robot, b: Blocks, dv: Decision, tr: Transcribed, row: int
              ) -> tuple[ca.MX, NDArray[np.float64], Index]:
    """The jerk rows ``(q̈_{i+1} − q̈_i) / (h j_max)`` in ``[−1, 1]``: (g, bound, index ``(N, n, 1)``).

    The change of ``q̈`` across an interval is its mean jerk there; the largest
    jerk inside it is checked on the replay and tightened (:mod:`cpptp.ocp.refine`).
    """
    n, big_n = robot.n_dof, dv.N
    jmax = np.asarray(robot.limits.max_joint_jerk, dtype=float)
    a_s, a_e = node_accelerations(b, dv, tr)
    jerk = (a_e - a_s) * (big_n / dv.T)
    g = ca.vec(jerk / ca.repmat(ca.DM(jmax), 1, big_n))
    index = row + np.arange(n * big_n).reshape((n, big_n), order="F")
    return g, np.ones(n * big_n), index.T[:, :, None]


def soft_goal_rest(b: Blocks, dv: Decision) -> ca.MX:
    """``(τ − rnea(q, q̇, 0)) / u_s = 0`` at the last node: a soft goal ends at zero acceleration too."""
    n = b.n
    x_end = dv.X[:, -1]
    static = b.dyn.inverse_dynamics_eps(x_end[:n], x_end[n:2 * n], ca.DM.zeros(n), b.eps)
    return (ca.DM(b.torque_scale) * x_end[2 * n:] - static) / ca.DM(b.torque_scale)
