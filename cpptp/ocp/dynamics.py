"""Symbolic (CasADi) robot dynamics for the direct transcriptions, with smoothed friction.

Each robot hands over its own rigid-body terms through
:meth:`cpptp.robots.Robot.symbolic_rigid_terms` (:mod:`cpptp.robots.symbolic`:
the planar arm's closed form, or a CasADi RNEA/CRBA/ABA over a Pinocchio
model); :func:`symbolic_dynamics` adds the smoothed friction and builds the
CasADi functions.

Friction: ``tau_f = d v + r tanh(v / eps)``.  The Coulomb ``sign(v)`` is not
differentiable, which IPOPT needs; ``tanh(v/eps)`` differs from ``sign(v)``
by at most ``2 exp(-2|v|/eps)``, i.e. only for ``|v|`` of a few ``eps``.  The
robot's own (numeric) dynamics keep the exact ``sign``, so replay and audit
measure what the smoothing costs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import casadi as ca
import numpy as np

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..robots.base import Robot
from ..robots.limits import Friction
from ..robots.symbolic import PinocchioModelRobot, RigidTerms, pinocchio_rigid_terms

#: Default Coulomb smoothing width ``eps`` in ``tanh(v / eps)``, rad/s.
DEFAULT_COULOMB_EPSILON = 5e-2


@checked_keywords
@dataclass(frozen=True, eq=False)
class SymbolicDynamics:
    """CasADi functions of one robot's dynamics (all SX, dense).

    Attributes
    ----------
    n_dof : int
        Number of joints ``n``.
    mass_matrix : casadi.Function
        ``M(q)``: ``(n,) -> (n, n)``, armature included.
    bias : casadi.Function
        ``C(q, v) v + g(q)`` without friction: ``(n,), (n,) -> (n,)``.
    friction : casadi.Function
        Smoothed friction ``d v + r tanh(v/eps)``: ``(n,) -> (n,)``.
    inverse_dynamics : casadi.Function
        ``M a + C v + g + tau_f``: ``q, v, a -> tau``.
    forward_dynamics : casadi.Function
        ``M⁻¹ (tau − C v − g − tau_f)``: ``q, v, tau -> a``.
    ode : casadi.Function
        ``x = (q, v), u -> ẋ = (v, a)``, shapes ``(2n,), (n,) -> (2n,)``.
    coulomb_epsilon : float
        The smoothing width used, rad/s.
    source : str
        ``"closed-form planar"`` or ``"casadi rnea/aba over pinocchio model"``.
    inverse_dynamics_eps, forward_dynamics_eps, ode_eps : casadi.Function
        The same with the smoothing width as a last input ``eps`` (the NLP's
        parameter, for the continuation in ``eps``).
    has_coulomb : bool
        Whether any Coulomb coefficient is > 0.
    """

    n_dof: int
    mass_matrix: ca.Function
    bias: ca.Function
    friction: ca.Function
    inverse_dynamics: ca.Function
    forward_dynamics: ca.Function
    ode: ca.Function
    coulomb_epsilon: float
    source: str
    inverse_dynamics_eps: ca.Function
    forward_dynamics_eps: ca.Function
    ode_eps: ca.Function
    has_coulomb: bool


class PinocchioFrictionRobot(PinocchioModelRobot, Protocol):
    """An object that is no :class:`cpptp.robots.Robot` but wraps a ``pinocchio.Model``.

    :func:`symbolic_dynamics` reads its ``model`` and ``n_dof``
    (:class:`cpptp.robots.symbolic.PinocchioModelRobot`) and its ``friction``.
    """

    @property
    def friction(self) -> Friction: ...


@checked_keywords
def symbolic_dynamics(robot: Robot | PinocchioFrictionRobot,
                      coulomb_epsilon: float = DEFAULT_COULOMB_EPSILON) -> SymbolicDynamics:
    """Build the CasADi dynamics of ``robot`` from its :meth:`~cpptp.robots.Robot.symbolic_rigid_terms`."""
    if not (np.isfinite(coulomb_epsilon) and coulomb_epsilon > 0):
        raise CpptpValueError(f"coulomb_epsilon = {coulomb_epsilon!r} must be a finite number > 0")
    if not (hasattr(robot, "n_dof") and hasattr(robot, "friction")):
        raise CpptpValueError(f"robot {robot!r} has no symbolic dynamics: it is not a cpptp Robot")
    terms_of: Callable[[ca.SX, ca.SX], RigidTerms] | None = getattr(robot, "symbolic_rigid_terms", None)
    if terms_of is None:
        if not hasattr(robot, "model"):
            raise CpptpValueError(
                f"robot {robot!r} has no symbolic dynamics: cpptp.ocp supports cpptp Robots "
                "(symbolic_rigid_terms) and robots with a Pinocchio 'model' attribute")
        # a duck-typed robot around a pinocchio.Model gets the recursions Pinocchio robots use
        terms_of = lambda qq, vv: pinocchio_rigid_terms(robot, qq, vv)  # noqa: E731
    n = robot.n_dof
    q, v, a, tau = (ca.SX.sym(name, n) for name in ("q", "v", "a", "tau"))
    rigid = terms_of(q, v)
    m_expr, bias_expr, fd_rigid, source = rigid.mass, rigid.bias, rigid.forward, rigid.source
    d = ca.DM(np.asarray(robot.friction.viscous, dtype=float))
    r = ca.DM(np.asarray(robot.friction.coulomb, dtype=float))
    eps = ca.SX.sym("eps")
    fric_p = d * v + r * ca.tanh(v / eps)
    if fd_rigid is None:
        acc_p = ca.solve(m_expr, tau - bias_expr - fric_p)
    else:
        acc_p = fd_rigid(q, v, tau - fric_p)
    x = ca.SX.sym("x", 2 * n)
    fric_eps = ca.Function("friction_eps", [v, eps], [fric_p], ["v", "eps"], ["tau_f"])
    inv_eps = ca.Function("inverse_dynamics_eps", [q, v, a, eps], [m_expr @ a + bias_expr + fric_p],
                          ["q", "v", "a", "eps"], ["tau"])
    fwd_eps = ca.Function("forward_dynamics_eps", [q, v, tau, eps], [acc_p], ["q", "v", "tau", "eps"], ["a"])
    ode_eps = ca.Function("ode_eps", [x, tau, eps], [ca.vertcat(x[n:], fwd_eps(x[:n], x[n:], tau, eps))],
                          ["x", "u", "eps"], ["xdot"])
    e0 = float(coulomb_epsilon)
    mass = ca.Function("mass_matrix", [q], [m_expr], ["q"], ["M"])
    bias = ca.Function("bias", [q, v], [bias_expr], ["q", "v"], ["h"])
    friction = ca.Function("friction", [v], [fric_eps(v, e0)], ["v"], ["tau_f"])
    inv = ca.Function("inverse_dynamics", [q, v, a], [inv_eps(q, v, a, e0)], ["q", "v", "a"], ["tau"])
    fwd = ca.Function("forward_dynamics", [q, v, tau], [fwd_eps(q, v, tau, e0)], ["q", "v", "tau"], ["a"])
    ode = ca.Function("ode", [x, tau], [ode_eps(x, tau, e0)], ["x", "u"], ["xdot"])
    return SymbolicDynamics(n, mass, bias, friction, inv, fwd, ode, e0, source,
                            inv_eps, fwd_eps, ode_eps, bool(np.any(robot.friction.coulomb > 0)))
