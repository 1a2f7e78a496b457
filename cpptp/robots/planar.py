"""The seed's planar 2-DoF arm in closed form (docs/theory.md section 1).

Joint 1 turns about the world z axis at the origin, joint 2 at the end of
link 1; angles are measured from the horizontal x axis, gravity points along
−y.  The dynamic parameters ``b1 … b5, g1, g2`` are those of seed 001's
exercise; they belong to a first link of about 1 m (``l1 = b4 g / g2``), while
the exercise draws the hand with ``l1 = l2 = 0.5 m``.  The kinematic lengths
used here (tool position, Jacobian, IK) are ``l1, l2`` (default 0.5 m) and are
independent of the dynamics, exactly as in the seed.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..keywords import checked_keywords
from ..validation import boolean, finite_array, positive, real, state
from ..errors import CpptpValueError, PathError
from .base import Robot
from .limits import Friction, JointLimits

if TYPE_CHECKING:
    import casadi as ca

    from .symbolic import RigidTerms

#: Seed 001's exercise values, SI units.
SEED_PARAMETERS = dict(b1=200.0, b2=50.0, b3=23.5, b4=25.0, b5=122.5,
                       g1=784.8, g2=245.3, l1=0.5, l2=0.5)


#: Round-off allowed in ``cos q2`` of the IK (a hand exactly at full reach or fold).
REACH_TOL = 1e-12


# -- the closed form, written once -------------------------------------------------------------
# Each formula takes the math namespace ``xp`` (math, numpy or casadi) for its
# cos/sin and returns the matrix entries, so that the scalar methods, the
# vectorised rnea_batch and the CasADi model of cpptp.ocp share one copy.  Angles and
# speeds are floats, arrays or CasADi expressions, and the entries are of the same kind.

def mass_entries(arm: Planar2DoF, q2: Any, xp: ModuleType) -> tuple[Any, Any, Any]:
    """``(M11, M12, M22)`` of ``M(q)`` at joint-2 angle(s) ``q2``, kg m²."""
    c2 = xp.cos(q2)
    return arm.b1 + arm.b2 * c2, arm.b3 + arm.b4 * c2, arm.b5


def coriolis_entries(arm: Planar2DoF, q2: Any, v1: Any, v2: Any, xp: ModuleType) -> tuple[Any, Any, Any]:
    """``(C11, C12, C21)`` of the Christoffel ``C(q, v)`` (``C22 = 0``), kg m²/s.

    Christoffel symbols of ``M`` (only M11 and M12 depend on q2); they reduce
    to docs/theory.md's ``c1 sin q2 [[v2, v1+v2], [-v1, 0]]`` when ``b2 = 2 b4``.
    """
    s2 = xp.sin(q2)
    h = 0.5 * arm.b2
    return s2 * (-h * v2), s2 * (-h * v1 - arm.b4 * v2), s2 * (h * v1)


def gravity_entries(arm: Planar2DoF, q1: Any, q2: Any, xp: ModuleType) -> tuple[Any, Any]:
    """``(g1 cos q1 + g2 cos(q1+q2), g2 cos(q1+q2))``, Nm."""
    c12 = xp.cos(q1 + q2)
    return arm.g1 * xp.cos(q1) + arm.g2 * c12, arm.g2 * c12


@checked_keywords
class Planar2DoF(Robot):
    """Seed 001's planar arm: ``M = [[b1 + b2 c2, b3 + b4 c2], [b3 + b4 c2, b5]]``.

    Parameters
    ----------
    b1, b2, b3, b4, b5 : float
        Inertia parameters, kg m² (``b5 − b3`` is reflected rotor inertia of joint 2).
    g1, g2 : float
        Gravity parameters, Nm: ``g = (g1 cos q1 + g2 cos(q1+q2), g2 cos(q1+q2))``.
    l1, l2 : float
        Link lengths for the hand position, m.
    max_torque : float or array (2,)
        Torque limit, Nm (seed: 1000).
    max_joint_speed : float or array (2,)
        Speed limit, rad/s (seed: 1.5π).
    max_joint_acceleration : float or array (2,), optional
        Acceleration limit, rad/s² (seed: none).
    viscous, coulomb : float or array (2,)
        Friction coefficients, Nm s/rad and Nm (seed: none).
    max_joint_jerk : float or array (2,), optional
        Jerk limit, rad/s³ (seed: none).
    max_torque_rate : float or array (2,), optional
        Torque-rate limit, Nm/s (seed: none).

    Examples
    --------
    >>> plant = Planar2DoF(b1=180, b2=45)   # seed 001's model-error plant
    """

    name = "planar2dof"
    has_closed_form_dynamics = True

    def __init__(self, *, b1: float = 200.0, b2: float = 50.0, b3: float = 23.5, b4: float = 25.0,
                 b5: float = 122.5, g1: float = 784.8, g2: float = 245.3, l1: float = 0.5, l2: float = 0.5,
                 max_torque: ArrayLike = 1000.0, max_joint_speed: ArrayLike = 1.5 * math.pi,
                 max_joint_acceleration: ArrayLike | None = None, lower_position: ArrayLike | None = None,
                 upper_position: ArrayLike | None = None, viscous: ArrayLike = 0.0,
                 coulomb: ArrayLike = 0.0, max_joint_jerk: ArrayLike | None = None,
                 max_torque_rate: ArrayLike | None = None) -> None:
        params = dict(b1=b1, b2=b2, b3=b3, b4=b4, b5=b5, g1=g1, g2=g2, l1=l1, l2=l2)
        params = {key: real(key, val) for key, val in params.items()}
        for key in ("l1", "l2"):
            positive(key, params[key], unit="m")
        self.params = {k: float(v) for k, v in params.items()}
        self.b1, self.b2, self.b3, self.b4, self.b5 = (self.params[k] for k in ("b1", "b2", "b3", "b4", "b5"))
        self.g1, self.g2, self.l1, self.l2 = (self.params[k] for k in ("g1", "g2", "l1", "l2"))
        # M must be positive definite for every q2: both b1 ± b2 > 0 and det > 0.
        for c2 in (-1.0, 1.0):
            m11, m12 = self.b1 + self.b2 * c2, self.b3 + self.b4 * c2
            if m11 <= 0 or m11 * self.b5 - m12 * m12 <= 0:
                raise CpptpValueError(
                    f"Planar2DoF parameters give a mass matrix that is not positive definite "
                    f"at cos q2 = {c2:+.0f}: {self.params}")
        limits = JointLimits.create(2, max_torque, max_joint_speed, max_joint_acceleration,
                                    lower_position, upper_position, max_joint_jerk=max_joint_jerk,
                                    max_torque_rate=max_torque_rate)
        super().__init__(("joint1", "joint2"), limits, Friction.create(2, viscous, coulomb))

    @property
    def task_dim(self) -> int:
        return 2

    @staticmethod
    def _state(name: str, x: object) -> NDArray[np.float64]:
        return state(name, x, 2)

    # -- dynamics ----------------------------------------------------------------
    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        q = self._state("q", q)
        m11, m12, m22 = mass_entries(self, q[1], math)
        return np.array([[m11, m12], [m12, m22]])

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        q, v = self._state("q", q), self._state("v", v)
        c11, c12, c21 = coriolis_entries(self, q[1], v[0], v[1], math)
        return np.array([[c11, c12], [c21, 0.0]])

    def gravity(self, q: ArrayLike) -> NDArray[np.float64]:
        q = self._state("q", q)
        return np.array(gravity_entries(self, q[0], q[1], math))

    def rnea_rigid(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        q, v, a = self._state("q", q), self._state("v", v), self._state("a", a)
        return self.mass_matrix(q) @ a + self.coriolis_matrix(q, v) @ v + self.gravity(q)

    def rnea_batch(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
        """Vectorised ``rnea`` for states of shape ``(K, 2)``; returns ``(K, 2)``, Nm."""
        q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
        v1, v2 = v[:, 0], v[:, 1]
        m11, m12, m22 = mass_entries(self, q[:, 1], np)
        c11, c12, c21 = coriolis_entries(self, q[:, 1], v1, v2, np)
        g1, g2 = gravity_entries(self, q[:, 0], q[:, 1], np)
        out = np.empty_like(q)
        out[:, 0] = m11 * a[:, 0] + m12 * a[:, 1] + c11 * v1 + c12 * v2 + g1
        out[:, 1] = m12 * a[:, 0] + m22 * a[:, 1] + c21 * v1 + g2
        return out + self.friction.torque(v)

    def forward_dynamics_batch(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """Vectorised ``forward_dynamics`` for states of shape ``(K, 2)``: ``M`` inverted in closed form, rad/s²."""
        q, v, tau = (np.asarray(x, dtype=float) for x in (q, v, tau))
        # one state, as each RK4 stage of a replay asks: floats, not arrays of one; only where the
        # bias below is this class's own (a subclass that adds to rnea_batch, a payload, keeps it)
        # and finite (math.cos of inf raises where the arrays give nan, which a replay detects)
        if (q.shape[0] == 1 and type(self).rnea_batch is Planar2DoF.rnea_batch
                and np.isfinite(q).all() and np.isfinite(v).all()):
            return self._forward_dynamics_one(q[0], v[0], tau[0] - self.friction.torque(v[0]))[None]
        rhs = tau - self.rnea_batch(q, v, np.zeros_like(q))
        m11, m12, m22 = mass_entries(self, q[:, 1], np)
        det = m11 * m22 - m12 * m12
        return np.column_stack([(m22 * rhs[:, 0] - m12 * rhs[:, 1]) / det,
                                (m11 * rhs[:, 1] - m12 * rhs[:, 0]) / det])

    def _forward_dynamics_one(self, q: NDArray[np.float64], v: NDArray[np.float64],
                              rigid_torque: NDArray[np.float64]) -> NDArray[np.float64]:
        """``M⁻¹ (rigid_torque − C v − g)`` at one state (2,) each, by ``math`` on floats, rad/s²."""
        q1, q2, v1, v2 = float(q[0]), float(q[1]), float(v[0]), float(v[1])
        m11, m12, m22 = mass_entries(self, q2, math)
        c11, c12, c21 = coriolis_entries(self, q2, v1, v2, math)
        g1, g2 = gravity_entries(self, q1, q2, math)
        r1 = float(rigid_torque[0]) - (c11 * v1 + c12 * v2 + g1)
        r2 = float(rigid_torque[1]) - (c21 * v1 + g2)
        det = m11 * m22 - m12 * m12
        return np.array([(m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det])

    def symbolic_rigid_terms(self, q: ca.SX, v: ca.SX) -> RigidTerms:
        """The closed form above as CasADi expressions (see :meth:`Robot.symbolic_rigid_terms`)."""
        import casadi as ca

        from .symbolic import RigidTerms

        m11, m12, m22 = mass_entries(self, q[1], ca)
        c11, c12, c21 = coriolis_entries(self, q[1], v[0], v[1], ca)
        g1, g2 = gravity_entries(self, q[0], q[1], ca)
        mass = ca.vertcat(ca.horzcat(m11, m12), ca.horzcat(m12, m22))
        coriolis = ca.vertcat(ca.horzcat(c11, c12), ca.horzcat(c21, 0.0))
        return RigidTerms(mass, coriolis @ v + ca.vertcat(g1, g2), None, "closed-form planar")

    def potential_energy(self, q: ArrayLike) -> float:
        q = self._state("q", q)
        return self.g1 * math.sin(q[0]) + self.g2 * math.sin(q[0] + q[1])

    # -- kinematics ----------------------------------------------------------------
    def hand_position(self, q: ArrayLike) -> NDArray[np.float64]:
        """Planar hand position ``(x, y)``, m."""
        q = self._state("q", q)
        q1, q12 = q[0], q[0] + q[1]
        return np.array([self.l1 * math.cos(q1) + self.l2 * math.cos(q12),
                         self.l1 * math.sin(q1) + self.l2 * math.sin(q12)])

    def forward_kinematics(self, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        q = self._state("q", q)
        x, y = self.hand_position(q)
        c, s = math.cos(q[0] + q[1]), math.sin(q[0] + q[1])
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return np.array([x, y, 0.0]), rot

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        q = self._state("q", q)
        s1, c1 = math.sin(q[0]), math.cos(q[0])
        s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
        jac = np.zeros((6, 2))
        jac[0] = [-self.l1 * s1 - self.l2 * s12, -self.l2 * s12]
        jac[1] = [self.l1 * c1 + self.l2 * c12, self.l2 * c12]
        jac[5] = [1.0, 1.0]
        return jac

    def drift(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        q, v = self._state("q", q), self._state("v", v)
        w1, w12 = v[0], v[0] + v[1]
        s1, c1 = math.sin(q[0]), math.cos(q[0])
        s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
        out = np.zeros(6)
        out[0] = -self.l1 * c1 * w1 ** 2 - self.l2 * c12 * w12 ** 2
        out[1] = -self.l1 * s1 * w1 ** 2 - self.l2 * s12 * w12 ** 2
        return out

    def pose(self, q: ArrayLike) -> NDArray[np.float64]:
        """Planar task pose ``(x, y)``, m."""
        return self.hand_position(q)

    def inverse_kinematics(self, position: ArrayLike, elbow_up: bool = True) -> NDArray[np.float64]:
        """Joint angles reaching the hand ``position = (x, y)`` on one elbow branch.

        ``elbow_up=True`` puts the elbow to the left of the directed line from
        the shoulder to the hand (above it when the hand is to the right of the
        shoulder; gravity points along −y), which is ``sin q2 <= 0``;
        ``elbow_up=False`` gives ``sin q2 >= 0``.
        Raises :class:`cpptp.errors.PathError` if the point is out of reach.
        """
        x, y = finite_array("position", position, (2,))
        elbow_up = boolean("elbow_up", elbow_up)
        r2 = x * x + y * y
        c2 = (r2 - self.l1 ** 2 - self.l2 ** 2) / (2.0 * self.l1 * self.l2)
        if c2 > 1.0 + REACH_TOL or c2 < -1.0 - REACH_TOL:
            raise PathError(
                f"hand position ({x:.6g}, {y:.6g}) is out of reach: distance {math.sqrt(r2):.6g} m, "
                f"reach [{abs(self.l1 - self.l2):.6g}, {self.l1 + self.l2:.6g}] m")
        c2 = min(1.0, max(-1.0, c2))
        s2 = math.sqrt(1.0 - c2 * c2) * (-1.0 if elbow_up else 1.0)
        q2 = math.atan2(s2, c2)
        q1 = math.atan2(y, x) - math.atan2(self.l2 * s2, self.l1 + self.l2 * c2)
        return np.array([q1, q2])
