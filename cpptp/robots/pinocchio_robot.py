"""A robot backed by a ``pinocchio.Model``: fixed base, one-dof revolute and prismatic joints.

Pinocchio is imported when a :class:`PinocchioRobot` is built, so importing
this module stays cheap.  :func:`cpptp.robots.from_urdf` builds one from a
URDF file (:mod:`cpptp.robots.urdf`), :func:`cpptp.robots.load` from a
shipped model (:mod:`cpptp.robots.shipped`).

Units and shapes follow :mod:`cpptp.robots.base`: SI units, joint vectors of
shape ``(n_dof,)``.  Gravity is the model's, Pinocchio's default
``(0, 0, −9.81) m/s²`` in the URDF's root frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..validation import state
from ..errors import CpptpValueError, ModelFileError
from .base import Robot
from .limits import Friction, JointLimits
from .rigid_tree import RigidTree
from .urdf_limits import limits_from_model

#: Words in a joint's name that mark it as a gripper's (:meth:`PinocchioRobot.gripper_joints`).
GRIPPER_WORDS = ("finger", "gripper")

if TYPE_CHECKING:
    import casadi as ca

    from .symbolic import RigidTerms

__all__ = ["PinocchioRobot", "check_supported_joints", "frame_id"]

#: Pinocchio joint types accepted: one-dimensional revolute and prismatic joints.
#: Pinocchio's own form of a URDF "continuous" joint, ``JointModelRUB*``
#: (q = (cos, sin), nq = 2), is refused here; ``from_urdf`` and ``load``
#: build continuous joints as revolute ones instead (see ``urdf_xml``).
_SUPPORTED_JOINTS = frozenset({"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
                               "JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"})


def _pin() -> ModuleType:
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

    def __init__(self, model: Any, tool_frame: str, *, limits: JointLimits | None = None,
                 friction: Friction | None = None, name: str | None = None) -> None:
        pin = _pin()
        if not isinstance(model, pin.Model):
            raise CpptpValueError(f"model must be a pinocchio.Model, got {type(model).__name__}")
        model = pin.Model(model)
        check_supported_joints(model)
        joint_names = [model.names[j] for j in range(1, model.njoints)]
        self.model = model
        self.data = model.createData()
        self.tool_frame = str(tool_frame)
        self.tool_frame_id = frame_id(model, self.tool_frame, "tool_frame")
        limits, friction = _limits_and_friction(model, joint_names, limits, friction)
        self.name = str(name) if name is not None else (model.name or "urdf")
        super().__init__(joint_names, limits, friction)
        self._zero = np.zeros(model.nv)
        self._pin_mod = pin
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # The Pinocchio module and workspace (``Data``) do not pickle; the model, tool
        # frame, limits, friction and name are the whole robot and the constructor
        # rebuilds the rest, so a copy (pickle, deepcopy, a process pool) gets its own
        # workspace and can run in another thread.
        return (_rebuild, (type(self), self.model, self.tool_frame, self.limits, self.friction, self.name))

    # -- helpers -------------------------------------------------------------------
    def _vec(self, name: str, x: object) -> NDArray[np.float64]:
        return np.ascontiguousarray(state(name, x, self.model.nv, self.joint_names))

    @property
    def armature(self) -> NDArray[np.float64]:
        """Reflected rotor inertia per joint (``i_k² J_m,k``), kg m², shape ``(n_dof,)``."""
        return np.array(self.model.armature)

    # -- dynamics ------------------------------------------------------------------
    def rnea_rigid(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        return np.array(self._pin_mod.rnea(self.model, self.data, self._vec("q", q),
                                           self._vec("v", v), self._vec("a", a)))

    def rnea_batch(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """``rnea`` (friction included) for stacked states of shape ``(K, n_dof)``; returns ``(K, n_dof)``.

        One Pinocchio call per row with the shape checks done once for the stack.
        """
        q, v, a = self._stacked(("q", q), ("v", v), ("a", a))
        rnea, model, data = self._pin_mod.rnea, self.model, self.data
        out = np.empty_like(q)
        for k in range(q.shape[0]):
            out[k] = rnea(model, data, q[k], v[k], a[k])
        return out + self.friction.torque(v)

    @cached_property
    def rigid_tree(self) -> RigidTree:
        """The model's kinematic tree and inertias as arrays, read from ``model`` on first use."""
        return RigidTree.from_model(self.model)

    def rigid_path_terms(self, q: NDArray[np.float64], dq: NDArray[np.float64],
                         ddq: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``a = M q'``, ``b = M q'' + C(q, q') q'``, ``c = g`` at ``K`` points, shapes ``(K, n_dof)``, Nm.

        One compiled RNEA pass over all the points (:meth:`RigidTree.path_terms`),
        armature included, friction not; equal to Pinocchio's ``rnea`` to
        round-off (``tests/test_compiled_projection.py``).  The tree is read
        from ``model`` once: change the model, build a new robot.
        """
        # checked here: the compiled pass reads rows and columns without bounds checks
        return self.rigid_tree.path_terms(*self._stacked(("q", q), ("dq", dq), ("ddq", ddq)))

    def _stacked(self, *arrays: tuple[str, ArrayLike]) -> list[NDArray[np.float64]]:
        """The named arrays as contiguous floats, each of the first one's shape ``(K, n_dof)`` or refused."""
        out = [np.ascontiguousarray(x, dtype=float) for _, x in arrays]
        n, rows = self.model.nv, out[0].shape[0] if out[0].ndim else 0
        for (name, _), arr in zip(arrays, out):
            if arr.ndim != 2 or arr.shape[1] != n or arr.shape[0] != rows:
                raise CpptpValueError(f"{name} must have shape ({rows}, {n}), got shape {arr.shape}")
        return out

    def forward_dynamics_batch(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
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

    def symbolic_rigid_terms(self, q: ca.SX, v: ca.SX) -> RigidTerms:
        """CasADi RNEA, CRBA and ABA over this robot's Pinocchio model (see :meth:`Robot.symbolic_rigid_terms`)."""
        from .symbolic import pinocchio_rigid_terms

        return pinocchio_rigid_terms(self, q, v)

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        m = self._pin_mod.crba(self.model, self.data, self._vec("q", q))
        upper = np.triu(m)
        return upper + np.triu(m, 1).T

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        return np.array(self._pin_mod.computeCoriolisMatrix(
            self.model, self.data, self._vec("q", q), self._vec("v", v)))

    def gravity(self, q: ArrayLike) -> NDArray[np.float64]:
        return np.array(self._pin_mod.computeGeneralizedGravity(
            self.model, self.data, self._vec("q", q)))

    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> float:
        return float(self._pin_mod.computeKineticEnergy(
            self.model, self.data, self._vec("q", q), self._vec("v", v)))

    def potential_energy(self, q: ArrayLike) -> float:
        return float(self._pin_mod.computePotentialEnergy(self.model, self.data, self._vec("q", q)))

    # -- kinematics ----------------------------------------------------------------
    def forward_kinematics(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pin = self._pin_mod
        pin.forwardKinematics(self.model, self.data, self._vec("q", q))
        placement = pin.updateFramePlacement(self.model, self.data, self.tool_frame_id)
        return np.array(placement.translation), np.array(placement.rotation)

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        return np.array(self._pin_mod.computeFrameJacobian(
            self.model, self.data, self._vec("q", q), self.tool_frame_id, self._lwa))

    def drift(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        pin = self._pin_mod
        pin.forwardKinematics(self.model, self.data, self._vec("q", q), self._vec("v", v), self._zero)
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, self.tool_frame_id, self._lwa)
        return np.array(acc.vector)

    def gripper_joints(self) -> tuple[str, ...]:
        """The trailing joints of the model (none of them a parent of an arm joint) that are
        prismatic or named ``finger``/``gripper``: what a URDF's gripper usually is."""
        model = self.model
        found: list[str] = []
        for j in range(model.njoints - 1, 0, -1):
            name = str(model.names[j])
            looks = model.joints[j].shortname().startswith("JointModelP") or any(
                word in name.lower() for word in GRIPPER_WORDS)
            if not looks or any(int(model.parents[c]) == j and str(model.names[c]) not in found
                                for c in range(j + 1, model.njoints)):
                break
            found.append(name)
        return tuple(reversed(found))


def _rebuild(cls: type[PinocchioRobot], model: Any, tool_frame: str, limits: JointLimits, friction: Friction,
             name: str) -> PinocchioRobot:
    """The robot ``PinocchioRobot.__reduce__`` describes."""
    return cls(model, tool_frame, limits=limits, friction=friction, name=name)


def _limits_and_friction(model: Any, joint_names: Sequence[str], limits: object,
                         friction: object) -> tuple[JointLimits, Friction]:
    """The constructor's ``limits`` and ``friction`` (defaults from the model), one entry per joint."""
    n = model.nv
    if limits is None:
        limits = limits_from_model(model, joint_names)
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
    return limits, friction


def check_supported_joints(model: Any) -> None:
    """Refuse a ``pinocchio.Model`` with a joint other than a one-dof revolute or prismatic one.

    Parameters
    ----------
    model : pinocchio.Model
        The model to check.

    Raises
    ------
    cpptp.errors.CpptpValueError
        No joints, or a joint of another type (the message names it, and
        says what to do for a continuous joint or a floating base).
    """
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


def frame_id(model: Any, frame: str, argument: str) -> int:
    """The id of ``frame`` in ``model``.

    Parameters
    ----------
    model : pinocchio.Model
        The model.
    frame : str
        A frame name (a link or a fixed joint of the URDF).
    argument : str
        The argument ``frame`` came from, for the message (``"tool_frame"``).

    Raises
    ------
    cpptp.errors.ModelFileError
        ``frame`` is not a frame of the model (the message lists the last
        frames that are).
    """
    if not model.existFrame(frame):
        names = [f.name for f in model.frames if f.name != "universe"]
        shown = ", ".join(repr(n) for n in names[-8:])
        more = f" (and {len(names) - 8} more)" if len(names) > 8 else ""
        raise ModelFileError(
            f"{argument} {frame!r} is not a frame of model {model.name!r}; "
            f"available frames include {shown}{more}")
    return int(model.getFrameId(frame))
