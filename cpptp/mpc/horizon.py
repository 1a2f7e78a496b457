"""The NMPC's horizon problem as one parametric NLP, built once (internal).

Direct multiple shooting on ``N`` intervals of length ``h = T_h / N`` with a
held torque per interval, the integrator of :mod:`cpptp.ocp` (its
``MultipleShooting`` objects and step formulas) and the CasADi dynamics of
:func:`cpptp.ocp.symbolic_dynamics`.

Decision vector ``z = (vec X, vec W)``: node states ``X`` (2n, N+1) and
scaled torques ``W`` (n, N), ``u = s ∘ w`` with the control scale ``s``.
Parameter vector ``p = (x̂, vec X_r, vec W_r)``: the measured state and the
reference states and scaled torques over the horizon (the target and its
holding torque for regulation, a sampled trajectory for tracking).

Cost (docs/theory.md section 8, discretised at the nodes)::

    V = Σ_k h [(x_k − x_r,k)ᵀ Q (x_k − x_r,k) + (w_k − w_r,k)ᵀ R (w_k − w_r,k)]
        + (x_N − x_r,N)ᵀ P (x_N − x_r,N)

Constraints: ``x_0 = x̂`` (an equality, not a bound, so that a real-time
iteration embeds the new measurement linearly), the shooting gaps, the
optional terminal region ``(x_N − x_r,N)ᵀ P (x_N − x_r,N) ≤ c``, speed and
joint-range bounds on ``x_1 … x_N`` (``x_0`` is measured: noise may put it
past a bound) and torque bounds on ``w``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..robots.base import Robot
from ..ocp.dynamics import symbolic_dynamics
from ..ocp.defects import integrator_step
from ..ocp.transcription import MultipleShooting


@dataclass(eq=False)
class HorizonNLP:
    """Symbolic NLP of one horizon and the bookkeeping to pack and unpack it.

    Attributes
    ----------
    n_dof, intervals : int
    interval : float
        ``h``, s.
    z, p : casadi.SX
        Decision and parameter vectors.
    objective, constraints : casadi.SX
        ``f(z, p)`` and ``g(z, p)``.
    lbz, ubz, lbg, ubg : ndarray
        Bounds of ``z`` and ``g``.
    control_scale : ndarray, shape (n,)
        ``u = control_scale * w``, Nm.
    gauss_newton_hessian : casadi.Function
        ``(z, p) -> ∇²f``: the Hessian of the (quadratic) objective alone, the
        Gauss–Newton approximation of the Lagrangian's Hessian.
    step : casadi.Function
        One interval of the model: ``(x, u) -> x⁺`` (u in Nm).
    terminal_row : int or None
        Row of ``g`` holding the terminal-region constraint.
    """

    n_dof: int
    intervals: int
    interval: float
    z: ca.SX
    p: ca.SX
    objective: ca.SX
    constraints: ca.SX
    lbz: NDArray[np.float64]
    ubz: NDArray[np.float64]
    lbg: NDArray[np.float64]
    ubg: NDArray[np.float64]
    control_scale: NDArray[np.float64]
    gauss_newton_hessian: ca.Function
    step: ca.Function
    terminal_row: int | None

    @property
    def n_z(self) -> int:
        return self.z.numel()

    def pack(self, X: ArrayLike, W: ArrayLike) -> NDArray[np.float64]:
        """``X (N+1, 2n), W (N, n) -> z``."""
        return np.concatenate([np.asarray(X, float).ravel(), np.asarray(W, float).ravel()])

    def unpack(self, z: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``z -> X (N+1, 2n), W (N, n)``."""
        z = np.asarray(z, dtype=float).ravel()
        n, big_n = self.n_dof, self.intervals
        split = 2 * n * (big_n + 1)
        return z[:split].reshape(big_n + 1, 2 * n), z[split:].reshape(big_n, n)

    def parameters(self, x_hat: ArrayLike, X_ref: ArrayLike, W_ref: ArrayLike) -> NDArray[np.float64]:
        """``x̂ (2n,), X_r (N+1, 2n), W_r (N, n) -> p``."""
        return np.concatenate([np.asarray(x_hat, float).ravel(), np.asarray(X_ref, float).ravel(),
                               np.asarray(W_ref, float).ravel()])


def stage_weights(Q: ArrayLike, R: ArrayLike, interval: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``h Q`` and ``h R`` of the discretised stage cost."""
    return interval * np.asarray(Q, float), interval * np.asarray(R, float)


def build_horizon(robot: Robot, method: MultipleShooting, horizon: float, Q: ArrayLike, R: ArrayLike, P: ArrayLike,
                  region_level: float | None, control_scale: ArrayLike, coulomb_epsilon: float,
                  speed_margin: float = 0.0) -> HorizonNLP:
    """Assemble the NLP of the module docstring for ``robot`` (the controller's model).

    ``speed_margin``: the predicted speeds are bounded by ``(1 − speed_margin) q̇_max``.
    """
    n = robot.n_dof
    big_n = method.N
    h = horizon / big_n
    dyn = symbolic_dynamics(robot, coulomb_epsilon)
    scale = np.asarray(control_scale, dtype=float)

    xs, us = ca.SX.sym("x", 2 * n), ca.SX.sym("u", n)
    xe = xs
    for _ in range(method.steps):
        xe = integrator_step(method.integrator, dyn.ode, xe, us, h / method.steps)
    step = ca.Function("step", [xs, us], [xe], ["x", "u"], ["x_next"])

    X = ca.SX.sym("X", 2 * n, big_n + 1)
    W = ca.SX.sym("W", n, big_n)
    x_hat = ca.SX.sym("x_hat", 2 * n)
    X_ref = ca.SX.sym("X_ref", 2 * n, big_n + 1)
    W_ref = ca.SX.sym("W_ref", n, big_n)
    # Row-major flattening (node after node), matching HorizonNLP.pack
    z = ca.vertcat(ca.vec(X), ca.vec(W))
    p = ca.vertcat(x_hat, ca.vec(X_ref), ca.vec(W_ref))

    U = ca.diag(ca.DM(scale)) @ W
    x_next = step.map(big_n)(X[:, :-1], U)
    g = [X[:, 0] - x_hat, ca.vec(X[:, 1:] - x_next)]
    lbg: list[ArrayLike] = [np.zeros(2 * n * (big_n + 1))]
    ubg: list[ArrayLike] = [np.zeros(2 * n * (big_n + 1))]
    qh, rh = stage_weights(Q, R, h)
    dx, dw = X - X_ref, W - W_ref
    f: ca.SX | int = 0
    for k in range(big_n):
        f += ca.bilin(ca.DM(qh), dx[:, k], dx[:, k]) + ca.bilin(ca.DM(rh), dw[:, k], dw[:, k])
    terminal_value = ca.bilin(ca.DM(np.asarray(P, float)), dx[:, big_n], dx[:, big_n])
    f += terminal_value
    terminal_row = None
    if region_level is not None:
        terminal_row = 2 * n * (big_n + 1)
        g.append(terminal_value)
        lbg.append([-np.inf])
        ubg.append([float(region_level)])

    lim = robot.limits
    vmax = (1.0 - speed_margin) * np.asarray(lim.max_joint_speed, dtype=float)
    qlo = lim.lower_position if lim.lower_position is not None else np.full(n, -np.inf)
    qhi = lim.upper_position if lim.upper_position is not None else np.full(n, np.inf)
    x_lo = np.tile(np.r_[qlo, -vmax], (big_n + 1, 1))
    x_hi = np.tile(np.r_[qhi, vmax], (big_n + 1, 1))
    x_lo[0], x_hi[0] = -np.inf, np.inf
    w_hi = np.tile(np.asarray(lim.max_torque, float) / scale, (big_n, 1))
    # The casadi vec() above is column-major on (2n, N+1): node after node, as pack() writes.
    lbz = np.concatenate([x_lo.ravel(), (-w_hi).ravel()])
    ubz = np.concatenate([x_hi.ravel(), w_hi.ravel()])

    hess = ca.hessian(f, z)[0]
    gn = ca.Function("gauss_newton_hessian", [z, p], [hess], ["z", "p"], ["H"])
    return HorizonNLP(n, big_n, h, z, p, f, ca.vertcat(*g), lbz, ubz, np.concatenate(lbg),
                      np.concatenate(ubg), scale, gn, step, terminal_row)
