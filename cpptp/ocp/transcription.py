"""Transcription methods: objects that say how the OCP becomes an NLP.

Pass one of them to :func:`cpptp.ocp.solve`; switching method is one line::

    MultipleShooting(N=100, integrator=Integrator.RK4)
    MultipleShooting(N=100, integrator="euler", steps=2)
    Collocation(N=50, degree=3, scheme=CollocationScheme.RADAU)
    HermiteSimpson(N=100)

All methods use ``N`` intervals of equal length ``h = t_e / N`` on the scaled
time ``[0, 1]`` (``t_e`` is a decision variable in free-time problems) and a
control held constant on each interval (zero-order hold, as a digital drive
applies it).  For collocation this means the state polynomial of each
interval approximates the exact solution under a constant torque, so the
replay of the controls through the robot's dynamics is as accurate as the
collocation order allows.  On a robot with jerk or torque-rate limits
(``SolverOptions.torque_state``) the torque is a state and its rate is the
control held on each interval, with every method alike (docs/ocp.md, "Jerk
and torque-rate limits").
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from .. import validation as check
from ..errors import CpptpValueError
from ..keywords import checked_keywords


class Integrator(Enum):
    """Explicit one-step integrators for multiple shooting (seed 001, section 3.2)."""

    EULER = "euler"
    MIDPOINT = "midpoint"
    HEUN = "heun"
    RK4 = "rk4"

    @property
    def order(self) -> int:
        """Global order of accuracy."""
        return {"euler": 1, "midpoint": 2, "heun": 2, "rk4": 4}[self.value]


class CollocationScheme(Enum):
    """Collocation points inside each interval."""

    LEGENDRE = "legendre"
    RADAU = "radau"


_E = TypeVar("_E", bound=Enum)


def _enum(cls: type[_E], name: str, value: object) -> _E:
    return check.member(name, value, cls, by_value=True)


def _count(name: str, value: object, minimum: int = 1) -> int:
    return check.integer(name, value, lower=minimum)


@checked_keywords
@dataclass(frozen=True)
class MultipleShooting:
    """Direct multiple shooting: node states and controls, one integrator step chain per interval.

    Attributes
    ----------
    N : int
        Number of intervals (>= 1).
    integrator : Integrator or str
        ``"euler"``, ``"midpoint"``, ``"heun"`` or ``"rk4"``.
    steps : int
        Integrator steps per interval (>= 1).
    """

    N: int
    integrator: Integrator = Integrator.RK4
    steps: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "N", _count("N", self.N))
        object.__setattr__(self, "integrator", _enum(Integrator, "integrator", self.integrator))
        object.__setattr__(self, "steps", _count("steps", self.steps))

    @property
    def label(self) -> str:
        steps = f"x{self.steps}" if self.steps > 1 else ""
        return f"shooting-{self.integrator.value}{steps}"


@checked_keywords
@dataclass(frozen=True)
class Collocation:
    """Direct collocation with Lagrange polynomials of ``degree`` on Legendre or Radau points.

    Attributes
    ----------
    N : int
        Number of intervals (>= 1).
    degree : int
        Collocation points per interval, 1 … 9.
    scheme : CollocationScheme or str
        ``"legendre"`` (Gauss: order 2d at the interval ends) or ``"radau"``
        (order 2d − 1, last point at the interval end).
    implicit : bool or None
        Impose the dynamics as inverse dynamics ``rnea(q, q̇, q̈) = u`` with
        the accelerations at the collocation points as variables (True), or
        as ``q̈ = M⁻¹(…)`` (False).  None (default): implicit for robots with
        more than 2 joints, where the symbolic forward dynamics (ABA) make
        IPOPT's exact Hessian far slower than the RNEA residual does.
    """

    N: int
    degree: int = 3
    scheme: CollocationScheme = CollocationScheme.LEGENDRE
    implicit: bool | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "N", _count("N", self.N))
        degree = _count("degree", self.degree)
        if degree > 9:
            raise CpptpValueError(f"degree = {degree!r} must be <= 9")
        object.__setattr__(self, "degree", degree)
        object.__setattr__(self, "scheme", _enum(CollocationScheme, "scheme", self.scheme))
        if self.implicit is not None:
            check.boolean("implicit", self.implicit)

    @property
    def label(self) -> str:
        return f"collocation-{self.scheme.value}{self.degree}" + ("-implicit" if self.implicit else "")

    def coefficients(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                    NDArray[np.float64]]:
        """``tau (d+1,), C (d+1, d+1), D (d+1,), B (d+1,)`` of the Lagrange basis on [0, 1].

        ``C[r, j]``: derivative of basis ``r`` at point ``j``; ``D[r]``: basis
        ``r`` at 1; ``B[j]``: quadrature weight of point ``j`` (``B[0] = 0``).
        """
        import casadi as ca

        d = self.degree
        tau = np.append(0.0, ca.collocation_points(d, self.scheme.value))
        c = np.zeros((d + 1, d + 1))
        dd = np.zeros(d + 1)
        b = np.zeros(d + 1)
        for r in range(d + 1):
            basis = np.poly1d([1.0])
            for k in range(d + 1):
                if k != r:
                    basis *= np.poly1d([1.0, -tau[k]]) / (tau[r] - tau[k])
            dd[r] = basis(1.0)
            deriv = np.polyder(basis)
            for j in range(d + 1):
                c[r, j] = deriv(tau[j])
        # quadrature on the collocation points alone (interpolatory: Gauss for Legendre,
        # Radau IIA for Radau); the basis through tau_0 would give Radau d = 1 wrong weights
        for j in range(1, d + 1):
            basis = np.poly1d([1.0])
            for k in range(1, d + 1):
                if k != j:
                    basis *= np.poly1d([1.0, -tau[k]]) / (tau[j] - tau[k])
            b[j] = np.polyint(basis)(1.0)
        return tau, c, dd, b


@checked_keywords
@dataclass(frozen=True)
class HermiteSimpson:
    """Separated Hermite–Simpson collocation (midpoint states as variables).

    Attributes
    ----------
    N : int
        Number of intervals (>= 1).
    """

    N: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "N", _count("N", self.N))

    @property
    def label(self) -> str:
        return "hermite-simpson"


#: What :func:`cpptp.ocp.solve` takes as ``method``: one of the three transcriptions.
Method = MultipleShooting | Collocation | HermiteSimpson


#: Peak memory per interval and cubed joint count of ``solve`` (the CasADi graph, IPOPT's
#: matrices, two iterations), bytes, per transcription, measured as the growth of the process's
#: peak RSS between N = 100 and 400 (seed arm) and N = 25 and 100 (UR5) by
#: benchmarks/memory_estimates.py: collocation (degree 3) 33 k and 37 k, Hermite-Simpson 29 k and
#: 58 k, shooting (RK4, one step) 100 k and 125 k; with a margin.  The memory grows about as the
#: cube of the joint count on these two robots (266 kB and 8.1 MB per collocation interval).
COLLOCATION_BYTES_PER_POINT = 15_000
HERMITE_SIMPSON_BYTES = 70_000
SHOOTING_BYTES_PER_EVALUATION = 35_000
#: Evaluations of the dynamics per step of each integrator.
INTEGRATOR_EVALUATIONS = {Integrator.EULER: 1, Integrator.MIDPOINT: 2, Integrator.HEUN: 2, Integrator.RK4: 4}


def interval_bytes(method: Method, n_dof: int) -> float:
    """Estimated peak memory per interval of ``solve`` with ``method`` on a robot of ``n_dof`` joints, bytes."""
    if isinstance(method, Collocation):
        per_joint3 = COLLOCATION_BYTES_PER_POINT * method.degree
    elif isinstance(method, HermiteSimpson):
        per_joint3 = HERMITE_SIMPSON_BYTES
    else:
        per_joint3 = SHOOTING_BYTES_PER_EVALUATION * INTEGRATOR_EVALUATIONS[method.integrator] * method.steps
    return float(per_joint3) * float(n_dof) ** 3


def check_method(method: object) -> Method:
    """``method`` if it is one of the transcriptions, else :class:`cpptp.errors.CpptpValueError`."""
    if not isinstance(method, (MultipleShooting, Collocation, HermiteSimpson)):
        raise CpptpValueError(
            f"method = {method!r} must be MultipleShooting(...), Collocation(...) or HermiteSimpson(...)")
    return method
