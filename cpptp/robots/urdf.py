"""URDF robots through Pinocchio, and the models that ship with cpptp.

Pinocchio is imported inside the functions that need it, so importing this
module (``cpptp.robots.available()`` does) stays cheap.

Units and shapes follow :mod:`cpptp.robots.base`: SI units, joint vectors of
shape ``(n_dof,)``.  Gravity is Pinocchio's default, ``(0, 0, −9.81) m/s²`` in
the URDF's root frame.

The URDF text is read and checked by :mod:`cpptp.robots.urdf_xml` (parse
errors naming the element, physical inertials, continuous joints as one
angle) and built, with locked joints removed, by :mod:`cpptp.robots.urdf_model`;
the shipped models' table is :mod:`cpptp.robots.shipped`.

Examples
--------
>>> from cpptp.robots import load, from_urdf
>>> ur5 = load("ur5")                                # shipped, with friction
>>> ur5_nf = load("ur5", friction=None)              # rigid body only
>>> panda = load("panda")                            # fingers locked
>>> arm = from_urdf("arm.urdf", "tool0", gear_ratio=101, max_motor_torque=1.2,
...                 rotor_inertia=3e-5, locked_joints={"finger": 0.01})  # doctest: +SKIP
"""

from __future__ import annotations

import os
from importlib import resources
from typing import Mapping

import numpy as np

from .._validation import describe, per_joint, state
from ..errors import CpptpValueError, ModelFileError, UnknownRobotError
from .base import Friction, JointLimits, Robot
from .shipped import (SHIPPED_MODELS, UR5_ASSUMED_FRICTION,  # noqa: F401  (re-exported)
                      UR5_ASSUMED_MAX_JOINT_ACCELERATION, ShippedModel)
from .urdf_model import build_model
from .urdf_xml import CONTINUOUS_JOINT_RANGE, read_urdf  # noqa: F401  (re-exported)

__all__ = ["PinocchioRobot", "from_urdf", "load", "SHIPPED_MODELS", "ShippedModel", "CONTINUOUS_JOINT_RANGE"]

#: Pinocchio joint types accepted: one-dimensional revolute and prismatic joints.
#: Pinocchio's own form of a URDF "continuous" joint, ``JointModelRUB*``
#: (q = (cos, sin), nq = 2), is refused here; ``from_urdf`` and ``load``
#: build continuous joints as revolute ones instead (see ``urdf_xml``).
_SUPPORTED_JOINTS = frozenset({"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
                               "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"})


def _pin():
    import pinocchio  # heavy: only when a URDF robot is built

    return pinocchio


class PinocchioRobot(Robot):
    """A fixed-base robot with revolute and prismatic joints, backed by a ``pinocchio.Model``.

    Parameters
    ----------
    model : pinocchio.Model
        Fixed base (no root joint), one-dof revolute or prismatic joints only
        (``nq = nv = n_dof``).  A prismatic joint's ``q`` is in m, its speed
        in m/s and its "torque" a force in N.
        The robot keeps its own copy; armature (reflected rotor inertia,
        kg m²) is taken from ``model.armature`` and so is part of ``M`` and
        ``rnea``.
    tool_frame : str
        Name of a frame of ``model`` (a link or fixed-joint frame): the pose,
        Jacobian and drift refer to it.
    limits : JointLimits, optional
        Default: Pinocchio's ``effortLimit``, ``velocityLimit`` and position
        limits of the model (from the URDF ``<limit>`` tags).
    friction : Friction, optional
        Joint friction (default none).
    name : str, optional
        Default: ``model.name``.

    Notes
    -----
    One ``pinocchio.Data`` is allocated here and reused by every call, so a
    single instance must not be used from several threads at once.  Every
    method returns a fresh array, never a view into that workspace.
    """

    def __init__(self, model, tool_frame: str, *, limits: JointLimits | None = None,
                 friction: Friction | None = None, name: str | None = None):
        pin = _pin()
        if not isinstance(model, pin.Model):
            raise CpptpValueError(f"model must be a pinocchio.Model, got {type(model).__name__}")
        model = pin.Model(model)
        _check_supported_joints(model)
        n = model.nv
        joint_names = [model.names[j] for j in range(1, model.njoints)]
        self.model = model
        self.data = model.createData()
        self.tool_frame = str(tool_frame)
        self.tool_frame_id = _frame_id(model, self.tool_frame, "tool_frame")
        if limits is None:
            limits = _limits_from_model(model, joint_names)
        elif not isinstance(limits, JointLimits):
            raise CpptpValueError(f"limits must be a JointLimits, got {type(limits).__name__}")
        if friction is None:
            friction = Friction.create(n)
        elif not isinstance(friction, Friction):
            raise CpptpValueError(f"friction must be a Friction, got {type(friction).__name__}")
        for label, arr in (("limits.max_torque", limits.max_torque),
                           ("limits.max_joint_speed", limits.max_joint_speed),
                           ("friction.viscous", friction.viscous),
                           ("friction.coulomb", friction.coulomb)):
            if np.shape(arr) != (n,):
                raise CpptpValueError(f"{label} must have shape ({n},), got shape {np.shape(arr)}")
        self.name = str(name) if name is not None else (model.name or "urdf")
        super().__init__(joint_names, limits, friction)
        self._zero = np.zeros(n)
        self._pin_mod = pin
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def __reduce__(self):
        # The Pinocchio module and workspace (``Data``) do not pickle; the model, tool
        # frame, limits, friction and name are the whole robot and the constructor
        # rebuilds the rest, so a copy (pickle, deepcopy, a process pool) gets its own
        # workspace and can run in another thread.
        return (_rebuild, (type(self), self.model, self.tool_frame, self.limits, self.friction, self.name))

    # -- helpers -------------------------------------------------------------------
    def _vec(self, name: str, x) -> np.ndarray:
        return np.ascontiguousarray(state(name, x, self.model.nv, self.joint_names))

    @property
    def armature(self) -> np.ndarray:
        """Reflected rotor inertia per joint (``i_k² J_m,k``), kg m², shape ``(n_dof,)``."""
        return np.array(self.model.armature)

    # -- dynamics ------------------------------------------------------------------
    def rnea_rigid(self, q, v, a) -> np.ndarray:
        return np.array(self._pin_mod.rnea(self.model, self.data, self._vec("q", q),
                                           self._vec("v", v), self._vec("a", a)))

    def rnea_batch(self, q, v, a) -> np.ndarray:
        """``rnea`` (friction included) for stacked states of shape ``(K, n_dof)``; returns ``(K, n_dof)``.

        One Pinocchio call per row with the shape checks done once for the stack.
        """
        q, v, a = (np.ascontiguousarray(x, dtype=float) for x in (q, v, a))
        n = self.model.nv
        for name, arr in (("q", q), ("v", v), ("a", a)):
            if arr.ndim != 2 or arr.shape[1] != n or arr.shape[0] != q.shape[0]:
                raise CpptpValueError(f"{name} must have shape ({q.shape[0]}, {n}), got shape {arr.shape}")
        rnea, model, data = self._pin_mod.rnea, self.model, self.data
        out = np.empty_like(q)
        for k in range(q.shape[0]):
            out[k] = rnea(model, data, q[k], v[k], a[k])
        return out + self.friction.torque(v)

    def forward_dynamics_batch(self, q, v, tau) -> np.ndarray:
        """``forward_dynamics`` for stacked states of shape ``(K, n_dof)`` by Pinocchio's ABA; returns ``(K, n_dof)``.

        One ``aba`` call per row (armature included, as in ``mass_matrix``), on
        the torque less friction; no input checks.
        """
        q, v = (np.ascontiguousarray(x, dtype=float) for x in (q, v))
        rhs = np.ascontiguousarray(np.asarray(tau, dtype=float) - self.friction.torque(v))
        aba, model, data = self._pin_mod.aba, self.model, self.data
        out = np.empty_like(q)
        for k in range(q.shape[0]):
            out[k] = aba(model, data, q[k], v[k], rhs[k])
        return out

    def symbolic_rigid_terms(self, q, v):
        """CasADi RNEA, CRBA and ABA over this robot's Pinocchio model (see :meth:`Robot.symbolic_rigid_terms`)."""
        from .symbolic import pinocchio_rigid_terms

        return pinocchio_rigid_terms(self, q, v)

    def mass_matrix(self, q) -> np.ndarray:
        m = self._pin_mod.crba(self.model, self.data, self._vec("q", q))
        upper = np.triu(m)
        return upper + np.triu(m, 1).T

    def coriolis_matrix(self, q, v) -> np.ndarray:
        return np.array(self._pin_mod.computeCoriolisMatrix(
            self.model, self.data, self._vec("q", q), self._vec("v", v)))

    def gravity(self, q) -> np.ndarray:
        return np.array(self._pin_mod.computeGeneralizedGravity(
            self.model, self.data, self._vec("q", q)))

    def kinetic_energy(self, q, v) -> float:
        return float(self._pin_mod.computeKineticEnergy(
            self.model, self.data, self._vec("q", q), self._vec("v", v)))

    def potential_energy(self, q) -> float:
        return float(self._pin_mod.computePotentialEnergy(self.model, self.data, self._vec("q", q)))

    # -- kinematics ----------------------------------------------------------------
    def forward_kinematics(self, q):
        pin = self._pin_mod
        pin.forwardKinematics(self.model, self.data, self._vec("q", q))
        placement = pin.updateFramePlacement(self.model, self.data, self.tool_frame_id)
        return np.array(placement.translation), np.array(placement.rotation)

    def jacobian(self, q) -> np.ndarray:
        return np.array(self._pin_mod.computeFrameJacobian(
            self.model, self.data, self._vec("q", q), self.tool_frame_id, self._lwa))

    def drift(self, q, v) -> np.ndarray:
        pin = self._pin_mod
        pin.forwardKinematics(self.model, self.data, self._vec("q", q), self._vec("v", v), self._zero)
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, self.tool_frame_id, self._lwa)
        return np.array(acc.vector)


# -- construction helpers ------------------------------------------------------------

def _rebuild(cls, model, tool_frame, limits, friction, name):
    """The robot ``PinocchioRobot.__reduce__`` describes."""
    return cls(model, tool_frame, limits=limits, friction=friction, name=name)


def _check_supported_joints(model) -> None:
    if model.njoints < 2:
        raise CpptpValueError(f"model {model.name!r} has no joints")
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind not in _SUPPORTED_JOINTS or model.joints[j].nq != 1 or model.joints[j].nv != 1:
            hint = ""
            if kind.startswith("JointModelRUB") or kind == "JointModelRevoluteUnboundedUnaligned":
                hint = (" (Pinocchio's continuous joint, q = (cos, sin); cpptp.robots.from_urdf "
                        "builds a URDF 'continuous' joint as one angle)")
            elif j == 1 and kind in ("JointModelFreeFlyer", "JointModelPlanar"):
                hint = " (cpptp robots have a fixed base: build the model without a root joint)"
            raise CpptpValueError(
                f"joint {j - 1} {model.names[j]!r} is a {kind}: only one-dof revolute and "
                f"prismatic joints are supported{hint}")
    if model.nq != model.nv:
        raise CpptpValueError(f"model {model.name!r} has nq = {model.nq} != nv = {model.nv}")


def _frame_id(model, frame: str, argument: str) -> int:
    if not model.existFrame(frame):
        names = [f.name for f in model.frames if f.name != "universe"]
        shown = ", ".join(repr(n) for n in names[-8:])
        more = f" (and {len(names) - 8} more)" if len(names) > 8 else ""
        raise ModelFileError(
            f"{argument} {frame!r} is not a frame of model {model.name!r}; "
            f"available frames include {shown}{more}")
    return int(model.getFrameId(frame))


def _check_per_joint(argument: str, values, joint_names, source: str = "", *,
                     sign: str = "positive") -> np.ndarray:
    """A per-joint vector (a scalar is broadcast), finite and > 0, >= 0 or any sign.

    The message names the joint and, through ``source``, where the value came from.
    """
    return per_joint(argument, values, len(joint_names), sign=sign, joint_names=joint_names,
                     source=source)


def _limits_from_model(model, joint_names, max_torque=None, max_joint_speed=None,
                       max_joint_acceleration=None, position_limits=True,
                       unbounded=frozenset()) -> JointLimits:
    if max_torque is None:
        tau = _check_per_joint("max_torque", np.array(model.effortLimit), joint_names,
                               " (taken from the URDF <limit effort>; pass max_torque=...)")
    else:
        tau = _check_per_joint("max_torque", max_torque, joint_names, "")
    if max_joint_speed is None:
        vel = _check_per_joint("max_joint_speed", np.array(model.velocityLimit), joint_names,
                               " (taken from the URDF <limit velocity>; pass max_joint_speed=...)")
    else:
        vel = _check_per_joint("max_joint_speed", max_joint_speed, joint_names, "")
    acc = None
    if max_joint_acceleration is not None:
        acc = _check_per_joint("max_joint_acceleration", max_joint_acceleration, joint_names, "")
    lo = hi = None
    if position_limits is True and not set(joint_names) <= set(unbounded):
        # continuous joints (in ``unbounded``) carry ±CONTINUOUS_JOINT_RANGE from the rewrite
        lo, hi = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
        source = " (taken from the URDF <limit lower upper>; pass position_limits=False to drop them)"
    elif position_limits is not False and position_limits is not None and position_limits is not True:
        try:
            lo, hi = position_limits
        except (TypeError, ValueError) as exc:
            raise CpptpValueError(
                "position_limits must be True, False or a pair (lower, upper), "
                f"got {position_limits!r}") from exc
        lo = _check_per_joint("position_limits lower", lo, joint_names, sign="any")
        hi = _check_per_joint("position_limits upper", hi, joint_names, sign="any")
        source = ""
    if lo is not None:
        for k in range(len(joint_names)):
            if not (np.isfinite(lo[k]) and np.isfinite(hi[k]) and lo[k] < hi[k]):
                raise CpptpValueError(
                    f"joint {k} {joint_names[k]!r}: lower position limit {float(lo[k])!r} must be "
                    f"finite and < upper position limit {float(hi[k])!r}{source}")
    return JointLimits.create(len(joint_names), tau, vel, acc, lo, hi)


def _friction_from(friction, joint_names) -> Friction:
    n = len(joint_names)
    if friction is None:
        return Friction.create(n)
    if isinstance(friction, Friction):
        return Friction(*(_check_per_joint(f"friction.{key}", getattr(friction, key), joint_names,
                                           sign="nonnegative") for key in ("viscous", "coulomb")))
    if isinstance(friction, Mapping):
        unknown = set(friction) - {"viscous", "coulomb"}
        if unknown:
            raise CpptpValueError(
                f"friction has unknown keys {sorted(unknown)}; expected 'viscous' and/or 'coulomb'")
        return Friction(*(_check_per_joint(f"friction {key}", friction.get(key, 0.0), joint_names,
                                           sign="nonnegative") for key in ("viscous", "coulomb")))
    raise CpptpValueError(
        f"friction must be None, a Friction or a dict with 'viscous' and 'coulomb', got {friction!r}")


def _robot_from_model(model, tool_frame, *, friction=None, gear_ratio=None, max_motor_torque=None,
                      rotor_inertia=None, max_torque=None, max_joint_speed=None,
                      max_joint_acceleration=None, position_limits=True, name=None,
                      unbounded=frozenset()) -> PinocchioRobot:
    _check_supported_joints(model)
    n = model.nv
    joint_names = [model.names[j] for j in range(1, model.njoints)]
    _frame_id(model, str(tool_frame), "tool_frame")
    gear = None
    if gear_ratio is not None:
        gear = _check_per_joint("gear_ratio", gear_ratio, joint_names)
    if max_motor_torque is not None:
        if gear is None:
            raise CpptpValueError("max_motor_torque needs gear_ratio (max_torque = gear_ratio * max_motor_torque)")
        if max_torque is not None:
            raise CpptpValueError("give either max_torque or gear_ratio with max_motor_torque, not both")
        motor = _check_per_joint("max_motor_torque", max_motor_torque, joint_names, "")
        max_torque = gear * motor
    if rotor_inertia is not None:
        if gear is None:
            raise CpptpValueError("rotor_inertia needs gear_ratio (armature = gear_ratio**2 * rotor_inertia)")
        rotor = _check_per_joint("rotor_inertia", rotor_inertia, joint_names, sign="nonnegative")
        model.armature = np.array(model.armature) + gear ** 2 * rotor
    limits = _limits_from_model(model, joint_names, max_torque, max_joint_speed,
                                max_joint_acceleration, position_limits, unbounded)
    return PinocchioRobot(model, str(tool_frame), limits=limits,
                          friction=_friction_from(friction, joint_names), name=name)


def from_urdf(path, tool_frame: str, *, friction=None, gear_ratio=None, max_motor_torque=None,
              rotor_inertia=None, max_torque=None, max_joint_speed=None,
              max_joint_acceleration=None, position_limits=True, name=None,
              locked_joints=None) -> PinocchioRobot:
    """Build a :class:`PinocchioRobot` from a URDF file (fixed base).

    Parameters
    ----------
    path : str or os.PathLike
        The URDF file.  Meshes are not read (only the kinematic tree and inertials).
        Joints may be ``revolute``, ``continuous`` (one angle, unbounded),
        ``prismatic`` (m, m/s, force in N) and ``fixed``.
    tool_frame : str
        A link or fixed-joint name of the URDF, e.g. ``"tool0"``.
    friction : None, Friction or dict
        ``{"viscous": d, "coulomb": r}``, each a scalar or shape ``(n_dof,)``,
        Nm s/rad and Nm.  Default: none (a URDF's ``<dynamics>`` is ignored).
    gear_ratio : float or array (n_dof,), optional
        Gear ratios ``i_k`` (> 0).  Needed by ``max_motor_torque`` and ``rotor_inertia``.
    max_motor_torque : float or array (n_dof,), optional
        Motor torque limits, Nm; then ``max_torque = gear_ratio * max_motor_torque``.
    rotor_inertia : float or array (n_dof,), optional
        Rotor inertias ``J_m,k``, kg m²; ``gear_ratio² * rotor_inertia`` is added
        to ``model.armature`` (so to ``M`` and ``rnea``).
    max_torque, max_joint_speed : float or array (n_dof,), optional
        Joint limits, Nm and rad/s.  Default: the URDF's ``<limit effort velocity>``.
    max_joint_acceleration : float or array (n_dof,), optional
        rad/s²; URDF has no such field, default none.
    position_limits : bool or (lower, upper)
        ``True``: the URDF's ``<limit lower upper>`` (a continuous joint gets
        ±``CONTINUOUS_JOINT_RANGE``; none at all if every joint is
        continuous); ``False``: unbounded.
    name : str, optional
        Default: the URDF's ``<robot name>``.
    locked_joints : dict {str: float}, optional
        Joints frozen at a value (rad, or m for a prismatic joint), e.g. a
        gripper: they leave the model (``pinocchio.buildReducedModel``) and
        their links ride rigidly on their parent.  ``n_dof`` and the per-joint
        arguments above count the remaining joints only.

    Raises
    ------
    cpptp.errors.ModelFileError
        Missing or unreadable file, malformed URDF (the message names the
        link or joint and the tag or attribute), an inertial that is not
        physical, a joint that moves no mass, tool frame not in the model.
    cpptp.errors.CpptpValueError
        Unsupported joints, a limit that is not > 0 (names argument, joint and
        value), bad friction, gear ratio or inertia, bad ``locked_joints``.
    """
    try:
        fspath = os.fspath(path)
    except TypeError as exc:
        raise ModelFileError(f"path must be a file path, got {path!r}") from exc
    source = f"path {fspath!r}"
    if not os.path.isfile(fspath):
        raise ModelFileError(f"{source}: URDF file not found")
    try:
        with open(fspath, encoding="utf-8") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{source}: cannot read URDF: {exc}") from exc
    return _robot_from_text(text, source, tool_frame, locked_joints, friction=friction,
                            gear_ratio=gear_ratio, max_motor_torque=max_motor_torque,
                            rotor_inertia=rotor_inertia, max_torque=max_torque,
                            max_joint_speed=max_joint_speed,
                            max_joint_acceleration=max_joint_acceleration,
                            position_limits=position_limits, name=name)


def _robot_from_text(text, source, tool_frame, locked_joints, **kwargs) -> PinocchioRobot:
    """Check the URDF, build the (reduced) Pinocchio model, wrap it."""
    description = read_urdf(text, source)
    model = build_model(_pin(), description, source, locked_joints)
    unbounded = description.continuous_joints - set(locked_joints or ())
    return _robot_from_model(model, tool_frame, unbounded=unbounded, **kwargs)


# -- shipped models -----------------------------------------------------------------

def model_path(name: str):
    """The shipped URDF of ``name`` as an ``importlib.resources`` Traversable."""
    spec = _spec(name)
    return resources.files("cpptp.robots").joinpath("models", spec.filename)


def _spec(name) -> ShippedModel:
    names = ", ".join(("planar2dof",) + tuple(SHIPPED_MODELS))
    if not isinstance(name, str):
        raise UnknownRobotError(f"name = {describe(name)} must be a robot name (a str); available: {names}")
    key = name.lower()
    if key not in SHIPPED_MODELS:
        raise UnknownRobotError(f"unknown robot name {name!r}; available: {names}")
    return SHIPPED_MODELS[key]


def load(name: str, **overrides) -> Robot:
    """A robot shipped with cpptp: ``"planar2dof"`` or a key of :data:`SHIPPED_MODELS`.

    ``load("planar2dof", **kw)`` is ``Planar2DoF(**kw)``.  For a URDF model
    the ``overrides`` are keyword arguments of :func:`from_urdf` (including
    ``tool_frame`` and ``locked_joints``) and replace the model's defaults;
    ``friction=None`` gives the rigid-body model without friction.

    Raises
    ------
    cpptp.errors.UnknownRobotError
        ``name`` is not shipped (the message lists the available names).
    """
    if isinstance(name, str) and name.lower() == "planar2dof":
        from .planar import Planar2DoF

        try:
            return Planar2DoF(**overrides)
        except TypeError as exc:
            raise CpptpValueError(f"load('planar2dof'): {exc}; see Planar2DoF for its parameters") from None
    spec = _spec(name)
    import inspect

    allowed = set(inspect.signature(from_urdf).parameters) - {"path"}
    unknown = sorted(set(overrides) - allowed)
    if unknown:
        raise CpptpValueError(f"load({name!r}) got unknown overrides {unknown}; allowed: {sorted(allowed)}")
    kwargs = dict(spec.defaults)
    kwargs.setdefault("name", name.lower())
    kwargs.update(overrides)
    tool_frame = kwargs.pop("tool_frame", spec.tool_frame)
    locked_joints = kwargs.pop("locked_joints", None)
    if isinstance(kwargs.get("friction"), Mapping):
        kwargs["friction"] = dict(kwargs["friction"])
    text = model_path(name).read_text(encoding="utf-8")
    return _robot_from_text(text, f"shipped model {name.lower()!r}", tool_frame, locked_joints, **kwargs)
