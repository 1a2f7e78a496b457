"""The robot interface shared by every model in cpptp.

All quantities are SI: joint angles in rad, speeds in rad/s, accelerations in
rad/s², torques in Nm, lengths in m.  A state is a single configuration
``q`` of shape ``(n_dof,)``; methods take and return plain float64 arrays.

Dynamics (docs/theory.md eq. 1)::

    tau = M(q) a + C(q, v) v + g(q) + tau_f(v),
    tau_f,k = d_k v_k + r_k sign(v_k).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, Protocol, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..validation import ErrorType, describe, finite_array, state
from ..errors import CpptpValueError
from ..rotations import cardan_from_matrix

from .limits import Friction, JointLimits

if TYPE_CHECKING:
    import casadi as ca

    from .symbolic import RigidTerms


class Robot(ABC):
    """A serial robot with rigid-body dynamics, friction, limits and a tool frame.

    Subclasses implement the rigid-body terms (without friction) and the tool
    frame kinematics; this base adds friction, forward dynamics and checks.

    This base class is the robot protocol of cpptp: the entry points that take
    a robot (``cp.solve``, ``ptp.solve``, the OCP solver, ``simulate``) check
    ``isinstance(robot, Robot)`` (:func:`check_robot`), so a model of one's own
    derives from it.  Paths and inverse kinematics need the tool kinematics
    only (:class:`ToolKinematics`).

    Methods that take a joint vector accept any array-like of shape
    ``(n_dof,)`` and return new float64 arrays.
    """

    #: Short name of the model, e.g. ``"planar2dof"`` or ``"ur5"``.
    name: str = "robot"
    #: Whether :meth:`symbolic_rigid_terms` is a short closed form (cheap exact
    #: Hessians in cpptp.ocp) rather than a rigid-body recursion.
    has_closed_form_dynamics: bool = False

    def __init__(self, joint_names: Iterable[object], limits: JointLimits, friction: Friction) -> None:
        self.joint_names = tuple(str(j) for j in joint_names)
        self.limits = limits
        self.friction = friction

    # -- sizes --------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        """Number of actuated joints."""
        return len(self.joint_names)

    @property
    def task_dim(self) -> int:
        """Length of a task-space pose: 6 (x, y, z, α, β, γ) or 2 for planar arms."""
        return 6

    # -- rigid body terms (subclasses) -----------------------------------------
    @abstractmethod
    def rnea_rigid(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """``M(q) a + C(q, v) v + g(q)`` without friction, shape ``(n_dof,)``, Nm."""

    @abstractmethod
    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """Joint-space inertia ``M(q)``, shape ``(n_dof, n_dof)``, kg m²."""

    @abstractmethod
    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """Christoffel Coriolis matrix ``C(q, v)`` with ``Ṁ − 2C`` skew, shape ``(n, n)``."""

    def gravity(self, q: ArrayLike) -> NDArray[np.float64]:
        """Gravity torque ``g(q)``, shape ``(n_dof,)``, Nm."""
        z = np.zeros(self.n_dof)
        return self.rnea_rigid(q, z, z)

    @abstractmethod
    def forward_kinematics(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Tool frame pose in the world: position ``(3,)`` in m, rotation ``(3, 3)``."""

    @abstractmethod
    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """World-aligned tool Jacobian, shape ``(6, n_dof)``: rows (v; ω)."""

    @abstractmethod
    def drift(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """``J̇(q, v) v``: tool (linear; angular) acceleration at ``q̈ = 0``, shape ``(6,)``.

        The linear part is the classical acceleration of the tool point.
        """

    # -- with friction ---------------------------------------------------------
    def friction_torque(self, v: ArrayLike) -> NDArray[np.float64]:
        """Friction torque ``d v + r sign(v)``, shape ``(n_dof,)``, Nm."""
        return self.friction.torque(np.asarray(v, dtype=float))

    def rnea(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """Inverse dynamics with friction, docs/theory.md eq. (1), shape ``(n_dof,)``, Nm."""
        return self.rnea_rigid(q, v, a) + self.friction_torque(v)

    def rnea_batch(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """``rnea`` row by row for stacked states of shape ``(K, n_dof)``; returns ``(K, n_dof)``.

        Subclasses with closed-form dynamics override this with a vectorised version.
        """
        q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
        return np.array([self.rnea(qi, vi, ai) for qi, vi, ai in zip(q, v, a)]).reshape(q.shape)

    def rigid_path_terms(self, q: NDArray[np.float64], dq: NDArray[np.float64],
                         ddq: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The rigid-body coefficients of the path projection (docs/theory.md eq. 4) at ``K`` points.

        Parameters
        ----------
        q, dq, ddq : ndarray, shape (K, n_dof)
            ``q(s)``, ``q'(s)``, ``q''(s)`` of a path at ``K`` parameters (rad, rad, rad).

        Returns
        -------
        a, b, c : ndarray, shape (K, n_dof)
            ``a = M(q) q'``, ``b = M(q) q'' + C(q, q') q'``, ``c = g(q)``, Nm; no friction.

        Notes
        -----
        Here from three :meth:`rnea_batch` calls, ``c = rnea(q, 0, 0)``,
        ``a = rnea(q, 0, q') − c`` and ``b = rnea(q, q', q'') − c`` less the
        friction at ``q'`` (friction is zero at rest; ``Planar2DoF``'s
        ``rnea_batch`` is its closed form on all rows).  ``PinocchioRobot``
        computes them in one compiled pass over the points.
        """
        zero = np.zeros_like(q)
        c = self.rnea_batch(q, zero, zero)
        a = self.rnea_batch(q, zero, dq) - c
        b = self.rnea_batch(q, dq, ddq) - c - self.friction.torque(dq)
        return a, b, c

    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """``C(q, v) v + g(q) + tau_f(v)``, shape ``(n_dof,)``, Nm."""
        return self.rnea(q, v, np.zeros(self.n_dof))

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """Joint accelerations ``M⁻¹ (tau − C v − g − tau_f)``, shape ``(n_dof,)``, rad/s²."""
        rhs = self.check_state("tau", tau) - self.nonlinear_effects(q, v)
        return cast("NDArray[np.float64]", np.linalg.solve(self.mass_matrix(q), rhs))

    def forward_dynamics_batch(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """``forward_dynamics`` row by row for stacked states of shape ``(K, n_dof)``; returns ``(K, n_dof)``, rad/s².

        Built on :meth:`rnea_batch`, so vectorised wherever that is: the bias
        ``rnea(q, v, 0)``, the mass matrix column by column ``M e_j =
        rnea(q, 0, e_j) − rnea(q, 0, 0)`` (friction is zero at rest), then one
        stacked solve.  No input checks (callers pass arrays they built).
        Subclasses with a faster forward dynamics override it.
        """
        q, v, tau = (np.asarray(x, dtype=float) for x in (q, v, tau))
        rows, n = q.shape
        zero = np.zeros_like(q)
        bias = self.rnea_batch(q, v, zero)
        gravity = self.rnea_batch(q, zero, zero)
        mass = np.empty((rows, n, n))
        for j in range(n):
            unit = np.zeros_like(q)
            unit[:, j] = 1.0
            mass[:, :, j] = self.rnea_batch(q, zero, unit) - gravity
        return np.linalg.solve(mass, (tau - bias)[..., None])[..., 0]

    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> float:
        """``½ vᵀ M(q) v``, J."""
        v = self.check_state("v", v)
        return 0.5 * float(v @ self.mass_matrix(q) @ v)

    def symbolic_rigid_terms(self, q: ca.SX, v: ca.SX) -> RigidTerms:
        """``M(q)`` and ``C(q, v) v + g(q)`` as CasADi expressions, for cpptp.ocp.

        Parameters
        ----------
        q, v : casadi.SX, shape (n_dof,)
            Symbolic joint positions (rad) and speeds (rad/s).

        Returns
        -------
        cpptp.robots.symbolic.RigidTerms
            Mass matrix and bias expressions (no friction), optionally a
            forward-dynamics function, and a name of the source.

        Robots with symbolic dynamics override this (``Planar2DoF``: its
        closed form; Pinocchio robots: a CasADi RNEA/CRBA/ABA over their model).
        """
        raise CpptpValueError(f"robot {self!r} has no symbolic dynamics: {type(self).__name__} does not "
                              "implement symbolic_rigid_terms (cpptp.ocp supports Planar2DoF and Pinocchio robots)")

    @abstractmethod
    def potential_energy(self, q: ArrayLike) -> float:
        """Gravitational potential energy, J (up to a constant)."""

    # -- task space --------------------------------------------------------------
    def pose(self, q: ArrayLike) -> NDArray[np.float64]:
        """Tool pose vector: ``(x, y, z, α, β, γ)`` with ``R = Rx(α) Ry(β) Rz(γ)``."""
        p, rot = self.forward_kinematics(q)
        return np.concatenate([p, cardan_from_matrix(rot)])

    def check_state(self, name: str, q: object) -> NDArray[np.float64]:
        """Validate a joint vector of shape ``(n_dof,)``."""
        return state(name, q, self.n_dof, self.joint_names)

    def gripper_joints(self) -> tuple[str, ...]:
        """The joints at the end of the chain that look like a gripper's: prismatic, or named
        ``finger`` or ``gripper`` (none here; :class:`~cpptp.robots.pinocchio_robot.PinocchioRobot`
        reads its model).  :func:`joint_count_hint` suggests locking them."""
        return ()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, n_dof={self.n_dof})"


class ToolKinematics(Protocol):
    """What paths and inverse kinematics use of a robot: its size and its tool frame kinematics.

    Every :class:`Robot` is one.  :class:`cpptp.paths.TaskPath` and the IK
    of :mod:`cpptp.paths.ik` ask no more of the robot they are given (a
    ``TaskPath`` checks these attributes, not the class).
    """

    @property
    def n_dof(self) -> int: ...

    @property
    def task_dim(self) -> int: ...

    def forward_kinematics(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]: ...

    def drift(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]: ...

    def check_state(self, name: str, q: object) -> NDArray[np.float64]: ...


class ForwardDynamics(Protocol):
    """A plant: anything with a robot's forward dynamics, as :func:`forward_dynamics_rows` integrates it.

    Every :class:`Robot` is one.
    """

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]: ...


class _BatchForwardDynamics(ForwardDynamics, Protocol):
    def forward_dynamics_batch(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]: ...


def _defining_class(cls: type, name: str) -> type | None:
    """The class of ``cls.__mro__`` whose own namespace defines attribute ``name`` (None if none)."""
    return next((c for c in cls.__mro__ if name in vars(c)), None)


def forward_dynamics_rows(robot: ForwardDynamics, q: NDArray[np.float64], v: NDArray[np.float64],
                          tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """``robot.forward_dynamics`` for stacked states ``(K, n_dof)``; returns ``(K, n_dof)``, rad/s².

    Through ``robot.forward_dynamics_batch`` where that is the batch of the
    robot's own ``forward_dynamics``: defined by the same class or by one
    derived from it.  A subclass that overrides only ``forward_dynamics`` (a
    plant with a disturbance, a saturation, a model of its own) or a plant
    object without a batch is integrated row by row through its
    ``forward_dynamics``, so that every replay follows the dynamics the robot
    declares, as :func:`cpptp.simulate` does.
    """
    return forward_dynamics_of(robot)(q, v, tau)


def forward_dynamics_of(robot: ForwardDynamics) -> Callable[[NDArray[np.float64], NDArray[np.float64],
                                                          NDArray[np.float64]], NDArray[np.float64]]:
    """The function :func:`forward_dynamics_rows` calls for ``robot``, chosen once (a replay calls it per stage)."""
    cls = type(robot)
    scalar_owner = _defining_class(cls, "forward_dynamics")
    batch_owner = _defining_class(cls, "forward_dynamics_batch")
    if batch_owner is not None and scalar_owner is not None and issubclass(batch_owner, scalar_owner):
        # the class defines forward_dynamics_batch (batch_owner is one of its bases)
        return cast("_BatchForwardDynamics", robot).forward_dynamics_batch

    def row_by_row(q: NDArray[np.float64], v: NDArray[np.float64], tau: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.array([robot.forward_dynamics(qi, vi, ti) for qi, vi, ti in zip(q, v, tau)]).reshape(np.shape(q))

    return row_by_row


def rigid_path_terms_rows(robot: Robot, q: NDArray[np.float64], dq: NDArray[np.float64],
                          ddq: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                             NDArray[np.float64]]:
    """``a = M q'``, ``b = M q'' + C q'``, ``c = g`` at ``K`` points, from the dynamics ``robot`` declares.

    Through ``robot.rigid_path_terms`` (compiled, closed form) where it is the
    projection of the robot's own inverse dynamics: defined by the class that
    defines ``rnea_batch``, ``rnea`` and ``rnea_rigid`` or by one derived from
    it.  A subclass that overrides one of those alone (a payload, a model of
    its own) is projected from three ``rnea_batch`` calls
    (:meth:`Robot.rigid_path_terms` of the base class), so that the DP's limits
    hold for the torques its ``rnea_batch``, and the audit, compute.
    """
    cls = type(robot)
    terms_owner = _defining_class(cls, "rigid_path_terms")
    owners = [_defining_class(cls, name) for name in ("rnea_batch", "rnea", "rnea_rigid")]
    if terms_owner is not None and all(owner is not None and issubclass(terms_owner, owner) for owner in owners):
        return robot.rigid_path_terms(q, dq, ddq)
    return Robot.rigid_path_terms(robot, q, dq, ddq)


def joint_count_hint(robot: object, count: int) -> str:
    """A hint for a path or motion of ``count`` joints given to ``robot`` with more: lock its gripper.

    Returns ``""`` unless the robot has more joints than ``count`` and some of
    them look like a gripper's (:meth:`Robot.gripper_joints`); else a clause
    starting with ``"; "`` naming them and the ``locked_joints`` to load with
    (each locked at 0, or at the nearest end of its range).
    """
    n_dof = getattr(robot, "n_dof", None)
    finder = getattr(robot, "gripper_joints", None)
    if not isinstance(n_dof, int) or count >= n_dof or finder is None:
        return ""
    gripper = tuple(finder())
    if not gripper:
        return ""
    names = list(getattr(robot, "joint_names", ()))
    limits = getattr(robot, "limits", None)
    lower, upper = getattr(limits, "lower_position", None), getattr(limits, "upper_position", None)
    extra = gripper[-(n_dof - count):]
    values = {}
    for joint in extra:
        k = names.index(joint)
        values[joint] = 0.0 if lower is None or upper is None else float(min(max(0.0, lower[k]), upper[k]))
    listed = ", ".join(f"{j!r}: {v!r}" for j, v in values.items())
    # fewer gripper-like joints than the path lacks: locking them is not the whole fix, say so
    short = ("" if len(extra) == n_dof - count else
             f" (that leaves {n_dof - len(extra)} joints, the path has {count}: other joints must be locked too)")
    return (f"; its joints {', '.join(map(repr, extra))} look like a gripper's (at the end of the chain): "
            f"load the robot with locked_joints={{{listed}}}{short}")


def check_robot(name: str, value: object, error: ErrorType = CpptpValueError) -> Robot:
    """``value`` if it is a :class:`Robot`.

    Parameters
    ----------
    name : str
        Argument name for the message.
    value
        The argument.
    error : type
        A subclass of :class:`~cpptp.errors.CpptpValueError` to raise.

    Raises
    ------
    cpptp.errors.CpptpValueError
        (or ``error``) ``value`` is not a Robot; a robot name such as
        ``"ur5"`` gets the hint to load it first (``cpptp.robots.load``).
    """
    hint = f" (load it first: cpptp.robots.load({value!r}))" if isinstance(value, str) else ""
    if not isinstance(value, Robot):
        raise error(f"{name} must be a cpptp Robot, got {describe(value)} (a {type(value).__name__}){hint}")
    return value


def check_boundary_state(name: str, value: object, n: int, error: ErrorType = CpptpValueError) -> NDArray[np.float64]:
    """A boundary state ``(q, q̇)`` of a robot with ``n`` joints.

    Parameters
    ----------
    name : str
        Argument name for the message.
    value : array, shape (n,) or (2n,)
        ``q`` at rest (rad), or ``(q, q̇)`` (rad, rad/s); finite.
    n : int
        Number of joints.
    error : type
        A subclass of :class:`~cpptp.errors.CpptpValueError` to raise.

    Returns
    -------
    ndarray, shape (2n,)
        ``(q, q̇)``, with ``q̇ = 0`` for a joint vector; always a new array.
    """
    arr = finite_array(name, value, error=error)
    if arr.shape == (n,):
        return np.concatenate([arr, np.zeros(n)])
    if arr.shape == (2 * n,):
        return arr.copy()
    raise error(f"{name} must have shape ({n},) (q at rest) or ({2 * n},) (q, qd) for a robot with "
                f"{n} joints, got shape {arr.shape}")
