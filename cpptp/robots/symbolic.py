"""A robot's rigid-body dynamics as CasADi expressions (symbolic ``M(q)``, ``C v + g``, forward dynamics).

Each robot hands over its own rigid-body terms, without friction, through
:meth:`cpptp.robots.Robot.symbolic_rigid_terms` as a :class:`RigidTerms`.
Two sources ship:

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

:func:`cpptp.ocp.symbolic_dynamics` adds the smoothed friction and builds
the CasADi functions the transcriptions and the NMPC use.  Importing this
module imports CasADi; the robots import it only when asked for their terms.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..errors import CpptpValueError

__all__ = ["RigidTerms", "PinocchioModelRobot", "pinocchio_rigid_terms", "joint_placements"]

#: A CasADi expression: the recursions below run on SX and numeric DM alike.
Expression = ca.SX | ca.DM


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

    mass: ca.SX
    bias: ca.SX
    forward: Callable[[ca.SX, ca.SX, ca.SX], ca.SX] | None
    source: str


class PinocchioModelRobot(Protocol):
    """What :func:`pinocchio_rigid_terms` reads of a robot: its ``pinocchio.Model`` and its size.

    A :class:`~cpptp.robots.pinocchio_robot.PinocchioRobot` is one; so is any
    object that wraps a ``pinocchio.Model`` of one-dof joints (``nq = nv =
    n_dof``), which :func:`cpptp.ocp.symbolic_dynamics` accepts as well.
    """

    @property
    def model(self) -> Any: ...

    @property
    def n_dof(self) -> int: ...


def pinocchio_rigid_terms(robot: PinocchioModelRobot, q: ca.SX, v: ca.SX) -> RigidTerms:
    """:class:`RigidTerms` of a robot with a Pinocchio ``model``, by our own CasADi recursions."""
    model = _checked_model(robot)
    tree = (_joints_of(model), _gravity_acc(model))
    return RigidTerms(_crba(tree, q), _rnea(tree, q, v, ca.SX.zeros(robot.n_dof)),
                      lambda qq, vv, tt: _aba(tree, qq, vv, tt), "casadi rnea/aba over pinocchio model")


def joint_placements(robot: PinocchioModelRobot, q: ca.SX) -> list[tuple[ca.SX, ca.SX]]:
    """Each joint frame's placement in the base frame at ``q`` (SX): ``[(R (3, 3), p (3,)), ...]``.

    Item ``j - 1`` is Pinocchio's joint ``j`` (``oMi[j]`` of ``forwardKinematics``),
    built from the same joint placements and axes as the dynamics below.
    """
    joints = _joints_of(_checked_model(robot))
    out: list[tuple[ca.SX, ca.SX]] = []
    for j in joints:
        rot, p = _joint_transform(j, q[j.idx_v])
        if j.parent >= 0:
            r_parent, p_parent = out[j.parent]
            rot, p = r_parent @ rot, p_parent + r_parent @ p
        out.append((ca.SX(rot), ca.SX(p)))
    return out


# -- rigid-body recursions over a pinocchio.Model ------------------------------------------------------
# Spatial vectors in Pinocchio's order (linear; angular), expressed in each joint's local frame.

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class _Joint:
    parent: int          # index into the joint list, -1 for the world
    idx_v: int
    rotation: NDArray[np.float64]  # placement in the parent joint frame at q = 0 (3, 3)
    translation: NDArray[np.float64]  # (3,)
    axis: NDArray[np.float64]     # unit axis in the joint frame (3,)
    revolute: bool
    inertia6: NDArray[np.float64]  # (6, 6) spatial inertia in the joint frame
    armature: float


#: The joints of a model and the base's spatial acceleration (gravity), as the recursions take them.
_Tree = tuple[list[_Joint], ca.DM]


def _checked_model(robot: PinocchioModelRobot) -> Any:
    model = robot.model
    for name in ("joints", "parents", "jointPlacements", "inertias", "gravity", "nq", "nv"):
        if not hasattr(model, name):
            raise CpptpValueError(f"robot.model of {robot!r} is not a pinocchio.Model (no {name!r})")
    if model.nv != robot.n_dof or model.nq != model.nv:
        raise CpptpValueError(
            f"robot {robot!r}: pinocchio model has nq = {model.nq}, nv = {model.nv}, robot has "
            f"{robot.n_dof} joints; cpptp.ocp needs one bounded revolute or prismatic joint per dof")
    return model


def _joints_of(model: Any) -> list[_Joint]:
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


def _skew_np(p: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def _skew(p: Expression) -> ca.SX:
    return ca.vertcat(ca.horzcat(0, -p[2], p[1]), ca.horzcat(p[2], 0, -p[0]), ca.horzcat(-p[1], p[0], 0))


def _axis_rotation(axis: NDArray[np.float64], angle: ca.SX) -> ca.SX:
    """Rodrigues: rotation by ``angle`` about the unit numeric ``axis`` (SX 3x3)."""
    k = ca.DM(_skew_np(axis))
    return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def _joint_transform(joint: _Joint, qi: ca.SX) -> tuple[Expression, Expression]:
    """Placement of the joint frame in its parent frame at ``qi``: ``(R, p)`` (SX)."""
    r0, p0 = ca.DM(joint.rotation), ca.DM(joint.translation)
    if joint.revolute:
        return r0 @ _axis_rotation(joint.axis, qi), p0
    return r0, p0 + r0 @ (ca.DM(joint.axis) * qi)


def _motion_x(rot: Expression, p: Expression) -> ca.SX:
    """6x6 transform of motion vectors from parent to child frame (``liMi.actInv``)."""
    rt = rot.T
    return ca.vertcat(ca.horzcat(rt, -rt @ _skew(p)), ca.horzcat(ca.SX.zeros(3, 3), rt))


def _crm(m: ca.SX) -> ca.SX:
    """Motion cross product matrix ``m ×`` for m = (v; w)."""
    vx, wx = _skew(m[:3]), _skew(m[3:])
    return ca.vertcat(ca.horzcat(wx, vx), ca.horzcat(ca.SX.zeros(3, 3), wx))


def _crf(m: ca.SX) -> ca.SX:
    """Force cross product matrix ``m ×*`` = −crm(m)ᵀ."""
    return -_crm(m).T


def _subspace(joint: _Joint) -> ca.DM:
    s = np.zeros(6)
    if joint.revolute:
        s[3:] = joint.axis
    else:
        s[:3] = joint.axis
    return ca.DM(s)


def _kinematics(tree: _Tree, q: ca.SX, v: ca.SX) -> tuple[list[_Joint], list[ca.SX], list[ca.SX], list[ca.DM],
                                                         list[ca.SX]]:
    """Per joint: the joint list, the motion transforms, velocities, motion subspaces and ``v × v_j`` terms."""
    joints = tree[0]
    xs: list[ca.SX] = []
    vs: list[ca.SX] = []
    ss: list[ca.DM] = []
    cs: list[ca.SX] = []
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


def _gravity_acc(model: Any) -> ca.DM:
    g = np.asarray(model.gravity.linear, dtype=float).ravel()
    return ca.DM(np.concatenate([-g, np.zeros(3)]))


def _rnea(tree: _Tree, q: ca.SX, v: ca.SX, a: ca.SX) -> ca.SX:
    """``M a + C v + g`` (armature included), as Pinocchio's ``rnea``."""
    joints, xs, vs, ss, _ = _kinematics(tree, q, v)
    a0 = tree[1]
    accs: list[ca.SX] = []
    forces: list[ca.SX] = []
    for k, j in enumerate(joints):
        ap = a0 if j.parent < 0 else accs[j.parent]
        ai = xs[k] @ ap + ss[k] * a[j.idx_v] + _crm(vs[k]) @ (ss[k] * v[j.idx_v])
        accs.append(ai)
        inertia = ca.DM(j.inertia6)
        forces.append(inertia @ ai + _crf(vs[k]) @ (inertia @ vs[k]))
    tau: list[Any] = [None] * len(joints)   # one entry per joint, each set below
    for k in reversed(range(len(joints))):
        j = joints[k]
        tau[j.idx_v] = ss[k].T @ forces[k] + j.armature * a[j.idx_v]
        if j.parent >= 0:
            forces[j.parent] = forces[j.parent] + xs[k].T @ forces[k]
    return ca.vertcat(*tau)


def _crba(tree: _Tree, q: ca.SX) -> ca.SX:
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


def _aba(tree: _Tree, q: ca.SX, v: ca.SX, tau: ca.SX) -> ca.SX:
    """Forward dynamics ``M⁻¹ (tau − C v − g)`` by the articulated body algorithm."""
    joints, xs, vs, ss, cs = _kinematics(tree, q, v)
    n = len(joints)
    ia = [ca.SX(ca.DM(j.inertia6)) for j in joints]
    pa = [_crf(vs[k]) @ (ca.DM(joints[k].inertia6) @ vs[k]) for k in range(n)]
    us: list[Any] = [None] * n   # each entry set below
    ds: list[Any] = [None] * n
    uu: list[Any] = [None] * n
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
    accs: list[Any] = [None] * n
    qdd: list[Any] = [None] * n
    for k in range(n):
        j = joints[k]
        ap = a0 if j.parent < 0 else accs[j.parent]
        a_pre = xs[k] @ ap + cs[k]
        qdd[j.idx_v] = (uu[k] - us[k].T @ a_pre) / ds[k]
        accs[k] = a_pre + ss[k] * qdd[j.idx_v]
    return ca.vertcat(*qdd)
