"""The dynamics constraints ("defects") of each transcription, on the NLP's variables (internal).

:func:`transcribe` hands the method to its own function; each adds the
variables it needs (collocation states, accelerations) to the decision
vector and returns a :class:`Transcribed`: the equality constraints, the
running cost, and where the acceleration limits are to be imposed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..robots.base import Robot
from ..runge_kutta import rk4_step
from .transcription import Collocation, HermiteSimpson, Integrator, Method, MultipleShooting

if TYPE_CHECKING:
    from .nlp import Blocks, Decision, Index, Scaling

#: What the step formulas run on: NumPy arrays and CasADi expressions alike (arithmetic only).
Value = Any


@dataclass
class Transcribed:
    """What one transcription adds to the NLP.

    Attributes
    ----------
    defects : list of casadi.MX
        Equality constraints (= 0), in the order of the constraint vector.
    running : casadi.MX
        The integrated running cost over ``[0, 1]`` (scaled time).
    acc_points : list of (states, scaled controls)
        Where ``|q̈| <= a_max`` is imposed by forward dynamics: node starts,
        node ends, inner points (empty where accelerations are variables).
    z_times : ndarray or None
        Scaled times of the inner state variables ``Z``.
    z_idx : ndarray or None
        x-indices of ``Z``, shape ``(2n, N z_per)``.
    z_per : int
        Inner state points per interval.
    acc_in_x : ndarray or None
        ``(N, n, m)`` x-indices of acceleration variables (implicit collocation).
    node_acc : (casadi.MX, casadi.MX) or None
        ``q̈`` at each interval's start and end node, each ``(n, N)`` rad/s²,
        where the transcription has them as variables (implicit collocation);
        None: the forward dynamics at the nodes give them.
    """

    defects: list[ca.MX]
    running: ca.MX
    acc_points: list[tuple[ca.MX, ca.MX]]
    z_times: NDArray[np.float64] | None = None
    z_idx: Index | None = None
    z_per: int = 0
    acc_in_x: Index | None = field(default=None, repr=False)
    node_acc: tuple[ca.MX, ca.MX] | None = field(default=None, repr=False)


def integrator_step(integrator: Integrator, f: Callable[[Value, Value], Value], x: Value, u: Value,
                    h: Value) -> Value:
    """One explicit step of ``integrator`` for ``ẋ = f(x, u)`` (NumPy or CasADi alike)."""
    if integrator is Integrator.EULER:
        return x + h * f(x, u)
    if integrator is Integrator.MIDPOINT:
        return x + h * f(x + 0.5 * h * f(x, u), u)
    if integrator is Integrator.HEUN:
        k1 = f(x, u)
        return x + 0.5 * h * (k1 + f(x + h * k1, u))
    return rk4_step(f, x, h, u)


def transcribe(method: Method, robot: Robot, b: Blocks, dv: Decision, sc: Scaling) -> Transcribed:
    """The defects of ``method`` (MultipleShooting, Collocation or HermiteSimpson)."""
    if isinstance(method, MultipleShooting):
        return _shooting(method, robot, b, dv, sc)
    if isinstance(method, Collocation):
        return _collocation(method, robot, b, dv, sc)
    if isinstance(method, HermiteSimpson):
        return _hermite_simpson(method, robot, b, dv, sc)
    raise TypeError(method)  # pragma: no cover - checked by the caller


def _shooting(method: MultipleShooting, robot: Robot, b: Blocks, dv: Decision, sc: Scaling) -> Transcribed:
    nx = b.nx
    z = ca.vertcat(b.xs, 0)
    for _ in range(method.steps):
        z = integrator_step(method.integrator, b.f_aug, z, b.ws, b.hs / method.steps)
    step = ca.Function("F", [b.xs, b.ws, b.hs, b.es], [z])
    out = step.map(dv.N)(dv.X[:, :-1], dv.W, dv.hvec, b.eps)
    return Transcribed([ca.vec(dv.X[:, 1:] - out[:nx, :])], ca.sum2(out[nx, :]),
                       [(dv.X[:, :-1], dv.W), (dv.X[:, 1:], dv.W)])


def _collocation(method: Collocation, robot: Robot, b: Blocks, dv: Decision, sc: Scaling) -> Transcribed:
    n, big_n, d, nx = robot.n_dof, dv.N, method.degree, b.nx
    xs, ws, hs, es = b.xs, b.ws, b.hs, b.es
    X, W = dv.X, dv.W
    lim = robot.limits
    tau, cmat, dvec, bvec = method.coefficients()
    z_times = (dv.s_nodes[:-1, None] + tau[None, 1:] / big_n).ravel()
    Z, z_idx = dv.vars.add("Z", nx, big_n * d, np.tile(sc.state_lower[:, None], (1, big_n * d)),
                           np.tile(sc.state_upper[:, None], (1, big_n * d)))
    implicit = method.implicit if method.implicit is not None else robot.n_dof > 2
    ascale, uscale = sc.acceleration, sc.torque
    if implicit:
        # accelerations at the collocation points are variables, the dynamics the
        # inverse-dynamics residual (RNEA: far cheaper second derivatives than ABA)
        amax_b = (np.asarray(lim.max_joint_acceleration, dtype=float) if sc.has_acceleration_limit
                  else np.full(n, np.inf))
        a_lo = np.tile(-amax_b[:, None] / ascale[:, None], (1, big_n * d))
        A, a_idx = dv.vars.add("A", n, big_n * d, a_lo, -a_lo)
        # and at both ends of each interval under its held torque (start: node i,
        # end: node i+1 approached from the left), where |q̈| usually peaks
        As, as_idx = dv.vars.add("As", n, big_n, a_lo[:, :big_n], -a_lo[:, :big_n])
        Ae, ae_idx = dv.vars.add("Ae", n, big_n, a_lo[:, :big_n], -a_lo[:, :big_n])
    # interval k owns the columns k d … k d + d − 1 of Z, flattened into one column here
    zc = ca.SX.sym("zc", nx * d)
    ac = ca.SX.sym("ac", n * d)
    pts = [xs] + [zc[j * nx:(j + 1) * nx] for j in range(d)]
    defects, quad = [], 0
    for j in range(1, d + 1):
        xp = sum(cmat[r, j] * pts[r] for r in range(d + 1))
        if implicit:
            aj = ca.DM(ascale) * ac[(j - 1) * n:j * n]
            qj, vj = pts[j][:n], pts[j][n:2 * n]
            xdot = ca.vertcat(vj, aj, b.rate_of(ws)) if b.torque_state else ca.vertcat(vj, aj)
            defects.append(hs * xdot - xp)
            defects.append((b.dyn.inverse_dynamics_eps(qj, vj, aj, es) - b.torque_of(pts[j], ws))
                           / ca.DM(uscale))
        else:
            defects.append(hs * b.rhs(pts[j], ws) - xp)
        quad = quad + bvec[j] * hs * b.lag(pts[j], ws)
    x_end = sum(dvec[r] * pts[r] for r in range(d + 1))
    ins = ([xs, zc, ac, ws, hs] if implicit else [xs, zc, ws, hs]) + [es]
    colf = ca.Function("C", ins, [ca.vertcat(*defects), x_end, quad])
    args = [X[:, :-1], ca.reshape(Z, nx * d, big_n)]
    if implicit:
        args.append(ca.reshape(A, n * d, big_n))
    dfc, xend, qd = colf.map(big_n)(*args, W, dv.hvec, b.eps)
    g = [ca.vec(dfc), ca.vec(X[:, 1:] - xend)]
    out = Transcribed(g, ca.sum2(qd), [], z_times, z_idx, d)
    if implicit:
        aa = ca.SX.sym("a", n)
        resf = ca.Function("R", [xs, aa, ws, es], [(b.dyn.inverse_dynamics_eps(
            xs[:n], xs[n:2 * n], ca.DM(ascale) * aa, es) - b.torque_of(xs, ws)) / ca.DM(uscale)])
        g.append(ca.vec(resf.map(big_n)(X[:, :-1], As, W, b.eps)))
        g.append(ca.vec(resf.map(big_n)(X[:, 1:], Ae, W, b.eps)))
        scale_n = ca.repmat(ca.DM(ascale), 1, big_n)
        out.node_acc = (scale_n * As, scale_n * Ae)
        out.acc_in_x = np.concatenate([as_idx[:, :, None], ae_idx[:, :, None],
                                       a_idx.reshape(n, big_n, d)], axis=2).transpose(1, 0, 2)
    else:
        w_rep = ca.horzcat(*[ca.repmat(W[:, k], 1, d) for k in range(big_n)])
        out.acc_points = [(X[:, :-1], W), (X[:, 1:], W), (Z, w_rep)]
    return out


def _hermite_simpson(method: HermiteSimpson, robot: Robot, b: Blocks, dv: Decision, sc: Scaling) -> Transcribed:
    big_n, nx = dv.N, b.nx
    xs, ws, hs = b.xs, b.ws, b.hs
    Z, z_idx = dv.vars.add("Z", nx, big_n, np.tile(sc.state_lower[:, None], (1, big_n)),
                           np.tile(sc.state_upper[:, None], (1, big_n)))
    x1, xm = ca.SX.sym("x1", nx), ca.SX.sym("xm", nx)
    f0, f1, fm = b.rhs(xs, ws), b.rhs(x1, ws), b.rhs(xm, ws)
    mid = xm - (0.5 * (xs + x1) + hs / 8.0 * (f0 - f1))
    end = x1 - xs - hs / 6.0 * (f0 + 4 * fm + f1)
    quad = hs / 6.0 * (b.lag(xs, ws) + 4 * b.lag(xm, ws) + b.lag(x1, ws))
    hsf = ca.Function("HS", [xs, xm, x1, ws, hs, b.es], [mid, end, quad])
    mid_d, end_d, qd = hsf.map(big_n)(dv.X[:, :-1], Z, dv.X[:, 1:], dv.W, dv.hvec, b.eps)
    return Transcribed([ca.vec(mid_d), ca.vec(end_d)], ca.sum2(qd),
                       [(dv.X[:, :-1], dv.W), (dv.X[:, 1:], dv.W), (Z, dv.W)], dv.s_mid, z_idx, 1)
