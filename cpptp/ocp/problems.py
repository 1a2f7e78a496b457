"""Optimal control problems as objects (docs/theory.md section 7, seed 001 section 3).

Every problem moves the robot from ``start`` to ``goal``.  Each of them is a
joint vector of shape ``(n,)`` (then the robot is at rest there), a full
state ``(q, q̇)`` as one flat array of shape ``(2n,)``, or the pair
``(q, q̇)`` of two joint vectors (shape ``(2, n)``, kept flat as ``(2n,)``);
lengths are checked against the robot when the problem is solved.  The torque
``u`` in every cost is the joint torque, friction included (what the drive must
deliver), and is bounded by the robot's ``max_torque``; the joint speeds are
bounded by ``max_joint_speed``, accelerations by ``max_joint_acceleration`` and
positions by the joint range where the robot sets them.

===================  =========================================================  ==========
problem              cost                                                       ``t_e``
===================  =========================================================  ==========
MinimumEnergy        ``∫ uᵀ R u dt`` (OCP1)                                     fixed
Quadratic            ``∫ (x − x_r)ᵀ Q (x − x_r) + uᵀ R u dt`` (OCP2)            fixed
MinimumTime          ``t_e + effort ∫ Σ (u_k/τ_max,k)² dt`` (OCP3)              free
Compromise           ``w t_e + (x(t_e) − x_e)ᵀ G (…) + ∫ (x − x_e)ᵀ Q (…) + uᵀRu``  either
TimeEnergy           ``∫ k_T + k_E Σ (u_k/τ_max,k)² dt`` (DP's eq. 6)           free
===================  =========================================================  ==========
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..keywords import checked_keywords
from ..validation import finite_array
from ..errors import CpptpValueError
from ..robots.base import Robot
from .boundaries import BoundaryInfeasibility, boundary_infeasibility, boundary_state, boundary_vector

if TYPE_CHECKING:
    import casadi as ca

#: A cost term of the NLP: a function of two CasADi expressions (SX or MX; ``(x, u)`` for the
#: running cost, ``(x_e, t_e)`` for the terminal one) that gives an expression or a constant float.
CostTerm = Callable[[Any, Any], Any]


def _weight_entries(name: str, value: object) -> None:
    """Check a weight's type and entries now (its shape needs the robot: checked at solve time)."""
    if value is not None:
        finite_array(name, value)


def _number(name: str, value: object, strict: bool) -> float:
    """A finite float ``> 0`` (``strict``) or ``>= 0``; bools and non-numbers raise, naming ``name``."""
    return check.real(name, value, lower=0.0, lower_open=strict)


def _positive(name: str, value: object, allow_none: bool = False) -> float | None:
    return None if value is None and allow_none else _number(name, value, strict=True)


def _nonnegative(name: str, value: object) -> float:
    return _number(name, value, strict=False)


def _weight(name: str, value: object, size: int, default: ArrayLike) -> NDArray[np.float64]:
    """A symmetric PSD weight matrix (size, size); scalars and vectors become diagonals."""
    return check.weight_matrix(name, default if value is None else value, size)


@dataclass(frozen=True)
class Terms:
    """What a problem contributes to the NLP, resolved for one robot (internal).

    ``lagrange(x, u)`` and ``mayer(x_e, t_e)`` are functions of CasADi
    expressions; ``scale`` divides the objective inside the NLP only.
    """

    x0: NDArray[np.float64]
    xe: NDArray[np.float64]
    duration: float | None
    min_duration: float
    max_duration: float
    hard_goal: bool
    lagrange: CostTerm
    mayer: CostTerm
    scale: float


class Problem(Protocol):
    """What :func:`cpptp.ocp.solve` asks of an optimal control problem.

    :class:`MinimumEnergy`, :class:`Quadratic`, :class:`MinimumTime`,
    :class:`Compromise` and :class:`TimeEnergy` are the problems it solves.
    """

    def terms(self, robot: Robot) -> Terms:
        """The problem's contribution to the NLP, resolved for ``robot`` (shapes checked)."""
        ...

    def infeasibility(self, robot: Robot) -> BoundaryInfeasibility | None:
        """Why no motion of ``robot`` can start or end where the problem says, or None."""
        ...


class _Problem:
    """Shared checks of start, goal and duration bounds."""

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    #: The shapes of ``start`` and ``goal`` as given, for the messages (not a field).
    _given_shapes: dict[str, tuple[int, ...]]

    def _validate_common(self) -> None:
        shapes = {}
        for name in ("start", "goal"):
            arr, shapes[name] = boundary_vector(name, getattr(self, name))
            object.__setattr__(self, name, arr)
        # the shapes as given, for the message where they do not fit the robot (not a field)
        object.__setattr__(self, "_given_shapes", shapes)
        for name in ("R", "Q", "G"):
            _weight_entries(name, getattr(self, name, None))
        for name in ("about_goal", "hard_goal"):
            if hasattr(self, name):
                object.__setattr__(self, name, check.boolean(name, getattr(self, name)))
        if hasattr(self, "max_duration") and hasattr(self, "min_duration"):
            object.__setattr__(self, "max_duration", _positive("max_duration", self.max_duration))
            object.__setattr__(self, "min_duration", _positive("min_duration", self.min_duration))
            if not self.min_duration < self.max_duration:
                raise CpptpValueError(f"min_duration = {self.min_duration!r} must be < "
                                      f"max_duration = {self.max_duration!r}")

    def _boundary(self, robot: Robot) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Start and goal states ``(2n,)`` for ``robot``; a shape that does not fit it raises."""
        shapes = self._given_shapes
        x0 = boundary_state(robot, "start", self.start, shapes["start"])
        xe = boundary_state(robot, "goal", self.goal, shapes["goal"])
        return x0, xe

    def infeasibility(self, robot: Robot) -> BoundaryInfeasibility | None:
        """Why no motion of ``robot`` can start or end where this problem says, or None.

        A start or goal position outside the joint range, or a boundary speed
        above ``max_joint_speed``: each value is valid on its own, the task
        they make with the robot has no solution (docs/errors.md), so the
        solver answers with a status.  A soft goal (``Compromise`` without
        ``hard_goal``) is only a target of the cost, which a motion can
        approach from inside the range: not checked.  Shapes are checked
        first (they raise).
        """
        x0, xe = self._boundary(robot)
        found = boundary_infeasibility(robot, "start", x0)
        if found is None and getattr(self, "hard_goal", True):
            found = boundary_infeasibility(robot, "goal", xe)
        return found


@overload
def _quad(m: NDArray[np.float64], z: NDArray[np.float64]) -> float: ...
@overload
def _quad(m: NDArray[np.float64], z: ca.SX) -> float | ca.SX: ...
@overload
def _quad(m: NDArray[np.float64], z: ca.MX) -> float | ca.MX: ...
def _quad(m: NDArray[np.float64], z: NDArray[np.float64] | ca.SX | ca.MX) -> float | ca.SX | ca.MX:
    """``zᵀ m z`` for a numeric (numpy) or symbolic (CasADi) column ``z``."""
    if not m.any():
        return 0.0
    if isinstance(z, np.ndarray):
        return float(z @ m @ z)
    import casadi as ca

    if isinstance(z, ca.MX):      # CasADi types bilin per kind of expression
        return ca.bilin(ca.DM(m), z, z)
    return ca.bilin(ca.DM(m), z, z)


@checked_keywords
@dataclass(frozen=True)
class MinimumEnergy(_Problem):
    """OCP1: minimum control energy ``∫ uᵀ R u dt`` at a fixed ``t_e``.

    Attributes
    ----------
    start, goal : array (n,), (2n,) or (2, n)
        Boundary states (positions at rest, or ``(q, q̇)``).
    duration : float
        ``t_e``, s (seed: 3).
    R : array (n, n), (n,) or scalar, optional
        Control weight (default identity).
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    duration: float = 3.0
    R: ArrayLike | None = None

    def __post_init__(self) -> None:
        self._validate_common()
        object.__setattr__(self, "duration", _positive("duration", self.duration))

    def terms(self, robot: Robot) -> Terms:
        x0, xe = self._boundary(robot)
        r = _weight("R", self.R, robot.n_dof, 1.0)
        scale = self.duration * max(float(np.sum(np.diag(r) * robot.limits.max_torque ** 2)), 1e-12)
        return Terms(x0, xe, self.duration, self.duration, self.duration, True,
                     lambda x, u: _quad(r, u), lambda x, t: 0.0, scale)


@checked_keywords
@dataclass(frozen=True)
class Quadratic(_Problem):
    """OCP2: ``∫ (x − x_r)ᵀ Q (x − x_r) + uᵀ R u dt`` at a fixed ``t_e``, goal reached exactly.

    Attributes
    ----------
    start, goal : array (n,), (2n,) or (2, n)
    duration : float
        ``t_e``, s.
    Q : array (2n, 2n), (2n,) or scalar, optional
        State weight; default ``1`` on positions and ``0.01`` on speeds (the
        seed weights the speeds much less, since they must leave 0).
    R : array (n, n), (n,) or scalar, optional
        Control weight, default ``1e-5`` (Nm)⁻² s⁻¹.
    about_goal : bool
        Penalise ``x − x_e`` (default) or ``x`` itself (seed's literal form).
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    duration: float = 3.0
    Q: ArrayLike | None = None
    R: ArrayLike | None = None
    about_goal: bool = True

    def __post_init__(self) -> None:
        self._validate_common()
        object.__setattr__(self, "duration", _positive("duration", self.duration))

    def terms(self, robot: Robot) -> Terms:
        n = robot.n_dof
        x0, xe = self._boundary(robot)
        q = _weight("Q", self.Q, 2 * n, np.r_[np.ones(n), 0.01 * np.ones(n)])
        r = _weight("R", self.R, n, 1e-5)
        ref = xe if self.about_goal else np.zeros(2 * n)
        torque_scale = float(np.sum(np.diag(r) * robot.limits.max_torque ** 2))
        scale = self.duration * max(float(_quad(q, x0 - ref)), torque_scale, 1e-12)
        return Terms(x0, xe, self.duration, self.duration, self.duration, True,
                     lambda x, u: _quad(q, x - ref) + _quad(r, u), lambda x, t: 0.0, scale)


@checked_keywords
@dataclass(frozen=True)
class MinimumTime(_Problem):
    """OCP3: minimum time ``t_e`` with a small effort term.

    The cost is ``t_e + effort ∫ Σ_k (u_k / τ_max,k)² dt``.  The effort term
    (default ``1e-3``; at most ``effort · n · t_e``, i.e. 0.2 % of ``t_e``
    for 2 joints, 0.6 % for 6) picks one torque where
    time alone does not determine it (speed-limited and singular arcs): on
    the seed task with RK4 shooting it lowers the total variation of joint
    2's torque from 10.0 to 8.0 ``τ_max`` at 0.007 % longer ``t_e``.  With
    ``effort = 0`` IPOPT converges too on the seed task and the UR5 case of
    the tests (docs/ocp.md).  ``effort`` changes ``t_e`` by about
    ``effort · n · t_e`` at most.

    Attributes
    ----------
    start, goal : array (n,), (2n,) or (2, n)
    effort : float
        Weight of the normalised torque term, >= 0.
    min_duration, max_duration : float
        Bounds on ``t_e``, s.
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    effort: float = 1e-3
    min_duration: float = 1e-2
    max_duration: float = 60.0

    def __post_init__(self) -> None:
        self._validate_common()
        object.__setattr__(self, "effort", _nonnegative("effort", self.effort))

    def terms(self, robot: Robot) -> Terms:
        x0, xe = self._boundary(robot)
        w = 1.0 / robot.limits.max_torque ** 2
        eff = self.effort
        return Terms(x0, xe, None, self.min_duration, self.max_duration, True,
                     (lambda x, u: eff * _quad(np.diag(w), u)) if eff > 0 else (lambda x, u: 0.0),
                     lambda x, t: t, 1.0)


@checked_keywords
@dataclass(frozen=True)
class Compromise(_Problem):
    """Seed 001's compromise (eq. 3.1) between time, path and control energy.

    ``J = time_weight t_e + (x(t_e) − x_e)ᵀ G (x(t_e) − x_e)
    + ∫ (x − x_e)ᵀ Q (x − x_e) + uᵀ R u dt``.  The goal is soft (weighted by
    ``G``) unless ``hard_goal``.  The state integral makes a fast arrival
    cheap, the ``R`` term a gentle one.

    Attributes
    ----------
    start, goal : array (n,), (2n,) or (2, n)
    duration : float or None
        Fixed ``t_e`` (default 3 s as in the seed), or None for a free ``t_e``;
        a free ``t_e`` needs ``time_weight > 0`` (once at rest at the goal the
        integrand is 0, so without it ``t_e`` is not determined).
    G : array (2n, 2n), (2n,) or scalar, optional
        Terminal weight, default ``1e4``.
    Q : array (2n, 2n), (2n,) or scalar, optional
        State weight, default ``1`` (seed's ``Q = 1``).
    R : array (n, n), (n,) or scalar, optional
        Control weight, default ``1e-4`` (Nm)⁻² s⁻¹.
    time_weight : float
        Weight of ``t_e`` (1/s), >= 0.
    hard_goal : bool
        Also impose ``x(t_e) = x_e`` exactly.
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    duration: float | None = 3.0
    G: ArrayLike | None = None
    Q: ArrayLike | None = None
    R: ArrayLike | None = None
    time_weight: float = 0.0
    hard_goal: bool = False
    min_duration: float = 1e-2
    max_duration: float = 60.0

    def __post_init__(self) -> None:
        self._validate_common()
        object.__setattr__(self, "duration", _positive("duration", self.duration, allow_none=True))
        object.__setattr__(self, "time_weight", _nonnegative("time_weight", self.time_weight))
        if self.duration is None and self.time_weight == 0:
            raise CpptpValueError("Compromise with a free duration (duration=None) needs time_weight > 0, "
                                  f"got time_weight = {self.time_weight!r}")

    def terms(self, robot: Robot) -> Terms:
        n = robot.n_dof
        x0, xe = self._boundary(robot)
        g = _weight("G", self.G, 2 * n, 1e4)
        q = _weight("Q", self.Q, 2 * n, 1.0)
        r = _weight("R", self.R, n, 1e-4)
        tw = self.time_weight
        fixed = self.duration
        lo, hi = (fixed, fixed) if fixed is not None else (self.min_duration, self.max_duration)
        t_ref = fixed if fixed is not None else 1.0
        scale = t_ref * float(_quad(q, x0 - xe))
        if scale <= 1e-12:
            # no state cost to scale by (Q = 0, or start = goal): the control or time terms
            scale = max(t_ref * float(np.sum(np.diag(r) * robot.limits.max_torque ** 2)), tw * t_ref, 1e-12)
        return Terms(x0, xe, fixed, lo, hi, bool(self.hard_goal),
                     lambda x, u: _quad(q, x - xe) + _quad(r, u),
                     lambda x, t: tw * t + _quad(g, x - xe), scale)


@checked_keywords
@dataclass(frozen=True)
class TimeEnergy(_Problem):
    """Time plus normalised torque, the DP's cost (docs/theory.md eq. 6), free ``t_e``.

    ``J = ∫ (k_T + k_E Σ_k (u_k / τ_max,k)²) dt`` with ``k_T = time_weight``
    and ``k_E = energy_weight``: the names :class:`cpptp.cp.DPOptions` gives
    ``k_E`` (there ``k_T = 1``) and :class:`Compromise` gives the weight of
    ``t_e``.

    Attributes
    ----------
    start, goal : array (n,), (2n,) or (2, n)
    time_weight : float
        ``k_T``, weight of the time, > 0 (dimensionless: ``J`` is in s).
    energy_weight : float
        ``k_E``, weight of the normalised squared torque, >= 0.
    """

    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    time_weight: float = 1.0
    energy_weight: float = 1.0
    min_duration: float = 1e-2
    max_duration: float = 60.0

    def __post_init__(self) -> None:
        self._validate_common()
        object.__setattr__(self, "time_weight", _positive("time_weight", self.time_weight))
        object.__setattr__(self, "energy_weight", _nonnegative("energy_weight", self.energy_weight))

    def terms(self, robot: Robot) -> Terms:
        x0, xe = self._boundary(robot)
        w = np.diag(1.0 / robot.limits.max_torque ** 2)
        kt, ke = self.time_weight, self.energy_weight
        return Terms(x0, xe, None, self.min_duration, self.max_duration, True,
                     lambda x, u: kt + ke * _quad(w, u), lambda x, t: 0.0, kt)


def check_problem(problem: object) -> Problem:
    """``problem`` if it is one of the five problems, else :class:`cpptp.errors.CpptpValueError`."""
    if not isinstance(problem, (MinimumEnergy, Quadratic, MinimumTime, Compromise, TimeEnergy)):
        raise CpptpValueError(f"problem = {problem!r} must be MinimumEnergy, Quadratic, MinimumTime, "
                              "Compromise or TimeEnergy")
    return problem
