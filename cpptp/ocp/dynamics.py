"""Symbolic (CasADi) robot dynamics for the direct transcriptions.

Each robot hands over its own rigid-body terms through
:meth:`cpptp.robots.Robot.symbolic_rigid_terms`; :func:`symbolic_dynamics`
adds the smoothed friction and builds the CasADi functions.  Two sources ship:

* :class:`cpptp.robots.Planar2DoF`: the closed form of docs/theory.md section 1,
  the very functions of ``planar.py`` evaluated with ``casadi`` as the math
  namespace (its Christoffel Coriolis matrix holds for any ``b2, b4``).
* Pinocchio robots (``cpptp.robots.load("ur5")``, :func:`pinocchio_rigid_terms`):
  a CasADi recursive Newton–Euler (inverse dynamics), composite-rigid-body
  (mass matrix) and articulated-body (forward dynamics) algorithm of our own,
  run over the Pinocchio model's data: joint placements, joint axes, link
  inertias, armature and ``model.gravity``.

Why our own recursion rather than adam-robotics: it reads the very
``pinocchio.Model`` the robot evaluates with (so the two cannot disagree on
the URDF parsing, armature or the gravity constant), it is fixed-base by
construction (no floating-base block to cut out), it needs no extra runtime
dependency (adam also needs liecasadi), and its forward dynamics is the O(n)
ABA instead of a symbolic solve with ``M``.  The tests compare ``M``, the bias
forces and the forward dynamics with Pinocchio's to 1e-9 on random states.

Friction: ``tau_f = d v + r tanh(v / eps)``.  The Coulomb ``sign(v)`` is not
differentiable, which IPOPT needs; ``tanh(v/eps)`` differs from ``sign(v)``
by at most ``2 exp(-2|v|/eps)``, i.e. only for ``|v|`` of a few ``eps``.  The
robot's own (numeric) dynamics keep the exact ``sign``, so replay and audit
measure what the smoothing costs.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import CpptpValueError

#: Default Coulomb smoothing width ``eps`` in ``tanh(v / eps)``, rad/s.
DEFAULT_COULOMB_EPSILON = 5e-2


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


@dataclass(frozen=True, eq=False)
class RigidTerms:
    """A robot's rigid-body dynamics as CasADi expressions in given ``q, v`` (SX).

    Attributes
    ----------
    mass : casadi.SX, shape (n, n)
        ``M(q)``, armature included, kg m².
    bias : casadi.SX, shape (n,)
        ``C(q, v) v + g(q)`` without friction, Nm.
    forward : callable or None
        ``(q, v, tau) -> M⁻¹ (tau − C v − g)`` for other ``q, v, tau`` (an O(n)
        recursion); ``None``: a symbolic solve with ``mass``.
    source : str
        Where they come from, e.g. ``"closed-form planar"``.
    """

    mass: object
    bias: object
    forward: object
    source: str


def pinocchio_rigid_terms(robot, q, v) -> RigidTerms:
    """:class:`RigidTerms` of a robot with a Pinocchio ``model``, by our own CasADi recursions."""
    model = _checked_model(robot)
    tree = (_joints_of(model), _gravity_acc(model))
    return RigidTerms(_crba(tree, q), _rnea(tree, q, v, ca.SX.zeros(robot.n_dof)),
                      lambda qq, vv, tt: _aba(tree, qq, vv, tt), "casadi rnea/aba over pinocchio model")


def symbolic_dynamics(robot, coulomb_epsilon: float = DEFAULT_COULOMB_EPSILON) -> SymbolicDynamics:
    """Build the CasADi dynamics of ``robot`` from its :meth:`~cpptp.robots.Robot.symbolic_rigid_terms`."""
    if not (np.isfinite(coulomb_epsilon) and coulomb_epsilon > 0):
        raise CpptpValueError(f"coulomb_epsilon = {coulomb_epsilon!r} must be a finite number > 0")
    if not (hasattr(robot, "n_dof") and hasattr(robot, "friction")):
        raise CpptpValueError(f"robot {robot!r} has no symbolic dynamics: it is not a cpptp Robot")
    terms_of = getattr(robot, "symbolic_rigid_terms", None)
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


# -- rigid-body recursions over a pinocchio.Model ------------------------------------------------------
# Spatial vectors in Pinocchio's order (linear; angular), expressed in each joint's local frame.

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class _Joint:
    parent: int          # index into the joint list, -1 for the world
    idx_v: int
    rotation: np.ndarray  # placement in the parent joint frame at q = 0 (3, 3)
    translation: np.ndarray  # (3,)
    axis: np.ndarray     # unit axis in the joint frame (3,)
    revolute: bool
    inertia6: np.ndarray  # (6, 6) spatial inertia in the joint frame
    armature: float


def _checked_model(robot):
    model = robot.model
    for name in ("joints", "parents", "jointPlacements", "inertias", "gravity", "nq", "nv"):
        if not hasattr(model, name):
            raise CpptpValueError(f"robot.model of {robot!r} is not a pinocchio.Model (no {name!r})")
    if model.nv != robot.n_dof or model.nq != model.nv:
        raise CpptpValueError(
            f"robot {robot!r}: pinocchio model has nq = {model.nq}, nv = {model.nv}, robot has "
            f"{robot.n_dof} joints; cpptp.ocp needs one bounded revolute or prismatic joint per dof")
    return model


def _joints_of(model) -> list[_Joint]:
    out = []
    armature = np.asarray(getattr(model, "armature", np.zeros(model.nv)), dtype=float)
    for i in range(1, model.njoints):
        jm = model.joints[i]
        short = jm.shortname()
        if short.startswith("JointModelR") and short[-1] in _AXES and len(short) == len("JointModelRX"):
            axis, revolute = np.array(_AXES[short[-1]]), True
        elif short.startswith("JointModelP") and short[-1] in _AXES and len(short) == len("JointModelPX"):
            axis, revolute = np.array(_AXES[short[-1]]), False
        elif short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
            axis = np.asarray(jm.extract().axis, dtype=float).ravel()
            axis = axis / np.linalg.norm(axis)
            revolute = short == "JointModelRevoluteUnaligned"
        else:
            raise CpptpValueError(
                f"joint {model.names[i]!r} of type {short} is not supported by cpptp.ocp "
                "(revolute or prismatic joints with one dof only)")
        placement = model.jointPlacements[i]
        inertia = model.inertias[i]
        m = float(inertia.mass)
        c = np.asarray(inertia.lever, dtype=float).ravel()
        ic = np.asarray(inertia.inertia, dtype=float)
        cx = _skew_np(c)
        i6 = np.zeros((6, 6))
        i6[:3, :3] = m * np.eye(3)
        i6[:3, 3:] = -m * cx
        i6[3:, :3] = m * cx
        i6[3:, 3:] = ic - m * cx @ cx
        parent = int(model.parents[i]) - 1
        out.append(_Joint(parent, int(jm.idx_v), np.asarray(placement.rotation, dtype=float).copy(),
                          np.asarray(placement.translation, dtype=float).ravel().copy(), axis, revolute,
                          i6, float(armature[jm.idx_v])))
    return out


def _skew_np(p):
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _skew(p):
    return ca.vertcat(ca.horzcat(0, -p[2], p[1]), ca.horzcat(p[2], 0, -p[0]), ca.horzcat(-p[1], p[0], 0))


def _axis_rotation(axis, angle):
    """Rodrigues: rotation by ``angle`` about the unit numeric ``axis`` (SX 3x3)."""
    k = ca.DM(_skew_np(axis))
    return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def _joint_transform(joint: _Joint, qi):
    """Placement of the joint frame in its parent frame at ``qi``: ``(R, p)`` (SX)."""
    r0, p0 = ca.DM(joint.rotation), ca.DM(joint.translation)
    if joint.revolute:
        return r0 @ _axis_rotation(joint.axis, qi), p0
    return r0, p0 + r0 @ (ca.DM(joint.axis) * qi)


def _motion_x(rot, p):
    """6x6 transform of motion vectors from parent to child frame (``liMi.actInv``)."""
    rt = rot.T
    return ca.vertcat(ca.horzcat(rt, -rt @ _skew(p)), ca.horzcat(ca.SX.zeros(3, 3), rt))


def _crm(m):
    """Motion cross product matrix ``m ×`` for m = (v; w)."""
    vx, wx = _skew(m[:3]), _skew(m[3:])
    return ca.vertcat(ca.horzcat(wx, vx), ca.horzcat(ca.SX.zeros(3, 3), wx))


def _crf(m):
    """Force cross product matrix ``m ×*`` = −crm(m)ᵀ."""
    return -_crm(m).T


def _subspace(joint: _Joint):
    s = np.zeros(6)
    if joint.revolute:
        s[3:] = joint.axis
    else:
        s[:3] = joint.axis
    return ca.DM(s)


def _kinematics(tree, q, v):
    joints = tree[0]
    xs, vs, ss, cs = [], [], [], []
    for j in joints:
        rot, p = _joint_transform(j, q[j.idx_v])
        x = _motion_x(rot, p)
        s = _subspace(j)
        vj = s * v[j.idx_v]
        vi = vj if j.parent < 0 else x @ vs[j.parent] + vj
        xs.append(x)
        vs.append(vi)
        ss.append(s)
        cs.append(_crm(vi) @ vj)
    return joints, xs, vs, ss, cs


def _gravity_acc(model):
    g = np.asarray(model.gravity.linear, dtype=float).ravel()
    return ca.DM(np.concatenate([-g, np.zeros(3)]))


def _rnea(tree, q, v, a):
    """``M a + C v + g`` (armature included), as Pinocchio's ``rnea``."""
    joints, xs, vs, ss, _ = _kinematics(tree, q, v)
    a0 = tree[1]
    accs, forces = [], []
    for k, j in enumerate(joints):
        ap = a0 if j.parent < 0 else accs[j.parent]
        ai = xs[k] @ ap + ss[k] * a[j.idx_v] + _crm(vs[k]) @ (ss[k] * v[j.idx_v])
        accs.append(ai)
        inertia = ca.DM(j.inertia6)
        forces.append(inertia @ ai + _crf(vs[k]) @ (inertia @ vs[k]))
    tau = [None] * len(joints)
    for k in reversed(range(len(joints))):
        j = joints[k]
        tau[j.idx_v] = ss[k].T @ forces[k] + j.armature * a[j.idx_v]
        if j.parent >= 0:
            forces[j.parent] = forces[j.parent] + xs[k].T @ forces[k]
    return ca.vertcat(*tau)


def _crba(tree, q):
    """Joint-space inertia ``M(q)`` by the composite rigid body algorithm."""
    joints = tree[0]
    n = len(joints)
    xs = [_motion_x(*_joint_transform(j, q[j.idx_v])) for j in joints]
    ss = [_subspace(j) for j in joints]
    ic = [ca.SX(ca.DM(j.inertia6)) for j in joints]
    for k in reversed(range(n)):
        if joints[k].parent >= 0:
            ic[joints[k].parent] = ic[joints[k].parent] + xs[k].T @ ic[k] @ xs[k]
    m = ca.SX.zeros(n, n)
    for k in range(n):
        jk = joints[k]
        f = ic[k] @ ss[k]
        m[jk.idx_v, jk.idx_v] = ss[k].T @ f + jk.armature
        i = k
        while joints[i].parent >= 0:
            f = xs[i].T @ f
            i = joints[i].parent
            val = ss[i].T @ f
            m[jk.idx_v, joints[i].idx_v] = val
            m[joints[i].idx_v, jk.idx_v] = val
    return m


def _aba(tree, q, v, tau):
    """Forward dynamics ``M⁻¹ (tau − C v − g)`` by the articulated body algorithm."""
    joints, xs, vs, ss, cs = _kinematics(tree, q, v)
    n = len(joints)
    ia = [ca.SX(ca.DM(j.inertia6)) for j in joints]
    pa = [_crf(vs[k]) @ (ca.DM(joints[k].inertia6) @ vs[k]) for k in range(n)]
    us, ds, uu = [None] * n, [None] * n, [None] * n
    for k in reversed(range(n)):
        j = joints[k]
        us[k] = ia[k] @ ss[k]
        ds[k] = ss[k].T @ us[k] + j.armature
        uu[k] = tau[j.idx_v] - ss[k].T @ pa[k]
        if j.parent >= 0:
            i_art = ia[k] - (us[k] @ us[k].T) / ds[k]
            p_art = pa[k] + i_art @ cs[k] + us[k] * (uu[k] / ds[k])
            ia[j.parent] = ia[j.parent] + xs[k].T @ i_art @ xs[k]
            pa[j.parent] = pa[j.parent] + xs[k].T @ p_art
    a0 = tree[1]
    accs = [None] * n
    qdd = [None] * n
    for k in range(n):
        j = joints[k]
        ap = a0 if j.parent < 0 else accs[j.parent]
        a_pre = xs[k] @ ap + cs[k]
        qdd[j.idx_v] = (uu[k] - us[k].T @ a_pre) / ds[k]
        accs[k] = a_pre + ss[k] * qdd[j.idx_v]
    return ca.vertcat(*qdd)
