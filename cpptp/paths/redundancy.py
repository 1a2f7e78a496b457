"""Redundancy resolution of a task path on an arm with one joint more than task dimensions.

A 7-joint arm reaches a 6-D tool pose along a one-parameter family of
configurations (its self-motion).  A :class:`Redundancy` picks one of them
at every ``s`` by one more equation ``r(q) = r*(s)``, so that the augmented
task ``[pose(q); r(q)]`` has a square Jacobian ``J_a = [J; ∇rᵀ]`` and
``q(s)`` is, as for a 6-joint arm, a smooth function of ``s`` on the branch
of ``q_start``, with exact derivatives (docs/theory.md eqs. (2)–(3) on the
augmented task, the extended Jacobian of Baillieul 1985):

    J_a q'  = [w; r*'],
    J_a q'' = [w'; r*''] − [J̇ q'; q'ᵀ ∇²r q'].

- :class:`NullSpace` (the default): ``r = n̂(q)ᵀ ∇h(q)``, ``r* = 0``, where
  ``n̂`` is the unit null vector of ``J`` (``J n̂ = 0``, signed so that
  ``det [J; n̂ᵀ] > 0``) and ``h`` a quadratic objective
  (:class:`JointLimitDistance`, :class:`ReferencePosture`): the
  gradient-projection condition, ``h`` stationary along the self-motion.
  ``det J_a = |n| d²h/dt²`` along the self-motion, so keeping the sign of
  ``det J_a`` (as the continuation does) keeps ``h`` at a minimum.
- :class:`HeldJoint`: ``r = q_k``, ``r*(s)`` a spline through given values.

The derivatives of ``n̂`` (for ``∇r`` and ``q'ᵀ ∇²r q'``) come in closed form
from the columns of ``J`` for a serial chain of revolute and prismatic joints (checked
against the robot's own drift ``J̇ v`` when the path is built).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..errors import CpptpValueError, PathError
from ..keywords import checked_keywords
from .ik import IKResult, Kinematics, newton_ik
from .chain_derivatives import (jacobian_rates, null_gradient_matrix, pinv_times, second_rate_times,
                                unit_null_vectors)
from .spline import InterpolatingSpline

__all__ = ["Redundancy", "NullSpace", "HeldJoint", "JointLimitDistance", "ReferencePosture",
           "RedundancyCoordinate", "AugmentedKinematics", "start_on_self_motion"]

#: Step, rad (along the unit null vector), of the walk along the self-motion of the first pose
#: that finds the minimum of a :class:`NullSpace` objective at ``s = 0``.
START_WALK_STEP = 0.05
#: Most steps of that walk (about 3 turns of a 2π self-motion loop).
START_WALK_STEPS = 400
#: Largest relative mismatch between the closed-form ``J̇ v`` of a serial chain and the
#: robot's own drift before :class:`NullSpace` refuses the robot (round-off is ~1e-15).
CHAIN_CHECK_RTOL = 1e-8


# -- the strategies ---------------------------------------------------------------------------------------

class Objective(ABC):
    """A quadratic secondary objective ``h(q) = ½ Σ_i w_i (q_i − c_i)²`` of :class:`NullSpace`."""

    @abstractmethod
    def center_weights(self, robot: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(c, w)``, each (n,), for ``robot``; ``w ≥ 0``, not all zero."""


@checked_keywords
@dataclass(frozen=True)
class JointLimitDistance(Objective):
    """Distance from the joint limits (Liégeois 1977): ``c`` the middle of each joint's range, ``w_i``
    proportional to ``1 / (upper_i − lower_i)²`` (a joint without finite limits weighs 0)."""

    def center_weights(self, robot: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        limits = getattr(robot, "limits", None)
        lo = getattr(limits, "lower_position", None)
        hi = getattr(limits, "upper_position", None)
        n = robot.n_dof
        if lo is None or hi is None:
            raise CpptpValueError(f"JointLimitDistance: robot {robot!r} has no joint position limits; use "
                                  "ReferencePosture(posture) instead")
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        finite = np.isfinite(lo) & np.isfinite(hi)
        if not finite.any():
            raise CpptpValueError(f"JointLimitDistance: no joint of robot {robot!r} has finite position "
                                  "limits; use ReferencePosture(posture) instead")
        center = np.where(finite, 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)), 0.0)
        weights = np.zeros(n)
        weights[finite] = 1.0 / (hi[finite] - lo[finite]) ** 2
        return center, weights


@checked_keywords
@dataclass(frozen=True, eq=False)   # its values may be an array: compared by identity
class ReferencePosture(Objective):
    """Closeness to a posture ``q_ref`` (rad, shape (n,)), with weights (default 1 for every joint)."""

    posture: ArrayLike
    weights: ArrayLike | None = None

    def center_weights(self, robot: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        n = robot.n_dof
        center = check.finite_array("ReferencePosture.posture", self.posture, (n,))
        if self.weights is None:
            return center, np.ones(n)
        weights = check.finite_array("ReferencePosture.weights", self.weights, (n,))
        if (weights < 0).any() or not (weights > 0).any():
            raise CpptpValueError(f"ReferencePosture.weights = {weights.tolist()} must be >= 0 and not all 0")
        return center, weights


class Redundancy(ABC):
    """How a :class:`~cpptp.paths.TaskPath` picks ``q(s)`` on an arm with ``n_dof = task_dim + 1``."""

    @abstractmethod
    def bind(self, robot: Any, q_start: NDArray[np.float64], s_points: NDArray[np.float64], degree: int
             ) -> RedundancyCoordinate:
        """The coordinate ``r(q)`` and its target ``r*(s)`` for this robot and path (poses at ``s_points``)."""


@checked_keywords
@dataclass(frozen=True)
class NullSpace(Redundancy):
    """The self-motion that keeps ``objective`` at a minimum along the path (gradient projection).

    ``q(s)`` minimises ``h`` over the configurations reaching the pose ``w(s)``
    (locally: on the branch followed).  At ``s = 0`` the minimum is found by
    walking the self-motion of the first pose downhill from the IK solution
    nearest ``q_start``.  Needs a 6-D task and a serial chain of revolute and prismatic joints.

    Parameters
    ----------
    objective : Objective, default JointLimitDistance()
        :class:`JointLimitDistance` or :class:`ReferencePosture`.
    """

    objective: Objective = JointLimitDistance()

    def __post_init__(self) -> None:
        check.instance("objective", self.objective, Objective,
                       "an Objective (JointLimitDistance() or ReferencePosture(posture))")

    def bind(self, robot: Any, q_start: NDArray[np.float64], s_points: NDArray[np.float64], degree: int
             ) -> RedundancyCoordinate:
        if robot.task_dim != 6:
            raise CpptpValueError(f"NullSpace needs a robot with task_dim 6, got task_dim {robot.task_dim}; "
                                  "use HeldJoint")
        center, weights = self.objective.center_weights(robot)
        coordinate = NullSpaceCoordinate(center, weights / weights.max())
        coordinate.check_chain(robot, q_start)
        return coordinate


@checked_keywords
@dataclass(frozen=True, eq=False)   # its values may be an array: compared by identity
class HeldJoint(Redundancy):
    """One joint held on given values: ``q_k(s) = c(s)``.

    Parameters
    ----------
    joint : str
        The joint's name (``robot.joint_names``).
    values : float or array, shape (m+1,)
        rad: one value held all along, or one per pose, interpolated at the
        poses' ``s`` by a spline of the path's degree.
    """

    joint: str
    values: float | ArrayLike

    def bind(self, robot: Any, q_start: NDArray[np.float64], s_points: NDArray[np.float64], degree: int
             ) -> RedundancyCoordinate:
        names = tuple(getattr(robot, "joint_names", ()))
        if not isinstance(self.joint, str) or self.joint not in names:
            raise CpptpValueError(f"HeldJoint.joint = {self.joint!r} is not a joint of {robot!r}; its joints "
                                  f"are {', '.join(map(repr, names))}")
        return HeldJointCoordinate(names.index(self.joint), values_spline("HeldJoint.values", self.values,
                                                                          s_points, degree))


def values_spline(name: str, values: object, s_points: NDArray[np.float64], degree: int) -> InterpolatingSpline:
    """The spline of a held value: one number all along, or one per pose at the poses' ``s``."""
    if np.asarray(values, dtype=object).ndim == 0:
        points = np.full(len(s_points), check.real(name, values))
    else:
        points = check.finite_array(name, values)
        if points.shape != (len(s_points),):
            raise CpptpValueError(f"{name} has shape {points.shape}: give one value, or one per pose, shape "
                                  f"({len(s_points)},)")
    return InterpolatingSpline(s_points, points[:, None], degree, name=name)


# -- the bound coordinates --------------------------------------------------------------------------------

class RedundancyCoordinate(ABC):
    """The extra equation ``r(q) = r*(s)`` of one robot and path (:meth:`Redundancy.bind`)."""

    #: Whether ``det J_a`` must be positive at ``s = 0`` (a minimum of the objective).
    needs_positive_det = False

    @abstractmethod
    def values_gradients(self, q: NDArray[np.float64], jac: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``r(q)`` (K,) and ``∇r`` (K, n) at ``q`` (K, n) with task Jacobians ``jac`` (K, 6, n)."""

    @abstractmethod
    def curvatures(self, q: NDArray[np.float64], jac: NDArray[np.float64], v: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
        """``vᵀ ∇²r v`` (K,) at ``q`` (K, n) along ``v`` (K, n)."""

    @abstractmethod
    def targets(self, s: NDArray[np.float64], nu: int) -> NDArray[np.float64]:
        """``d^ν r*/ds^ν`` at ``s`` (K,), shape (K,)."""

    def residuals(self, target: NDArray[np.float64], value: NDArray[np.float64]) -> NDArray[np.float64]:
        """``r* − r`` (an angle's wrapped onto ``(−π, π]``), any shape."""
        return target - value

    def start_guess(self, q: NDArray[np.float64], jacobian: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                    project: Callable[[NDArray[np.float64]], NDArray[np.float64]]) -> NDArray[np.float64]:
        """Where Newton on the augmented task starts at ``s = 0``, from the IK solution ``q`` of the first pose.

        ``jacobian(q)`` is the task Jacobian, ``project(q)`` the IK solution of
        the first pose nearest ``q``.
        """
        return q


class NullSpaceCoordinate(RedundancyCoordinate):
    """``r = n̂ᵀ W (q − c)``: the derivative of ``h`` along the unit self-motion (``W`` scaled to max 1)."""

    needs_positive_det = True

    def __init__(self, center: NDArray[np.float64], weights: NDArray[np.float64]) -> None:
        self.center = center
        self.weights = weights

    def check_chain(self, robot: Any, q: NDArray[np.float64]) -> None:
        """Refuse a robot whose drift is not the closed form's (a joint of another kind, a tool whose
        Jacobian is not that of a chain): the derivatives of ``n̂`` would be wrong."""
        v = np.linspace(0.3, -0.4, robot.n_dof) + 0.1 * np.cos(np.arange(robot.n_dof))
        jac = np.asarray(robot.jacobian(q), dtype=float)[:6][None]
        lin, ang = jacobian_rates(jac, v[None])[:2]
        mine = np.concatenate([lin[0] @ v, ang[0] @ v])
        theirs = np.asarray(robot.drift(q, v), dtype=float)[:6]
        if not np.abs(mine - theirs).max() <= CHAIN_CHECK_RTOL * max(1.0, float(np.abs(theirs).max())):
            raise CpptpValueError(f"NullSpace needs a serial chain of revolute and prismatic joints; robot {robot!r} is not "
                                  "one (its drift is not that of such a chain): use HeldJoint")

    def _gradient_h(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.weights * (q - self.center)

    def values_gradients(self, q: NDArray[np.float64], jac: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        null, _ = unit_null_vectors(jac)
        grad_h = self._gradient_h(q)
        value = np.einsum("ki,ki->k", null, grad_h)
        # ∂n̂/∂q_k = −J⁺ (∂J/∂q_k) n̂, so ∂(n̂ · ∇h)/∂q_k = −yᵀ (∂J/∂q_k) n̂ + (W n̂)_k, y = J⁺ᵀ ∇h
        gram = jac @ jac.transpose(0, 2, 1)
        y = np.linalg.solve(gram, np.einsum("kij,kj->ki", jac, grad_h)[..., None])[..., 0]
        grad = -np.einsum("kij,ki->kj", null_gradient_matrix(jac, null), y) + self.weights * null
        return value, grad

    def curvatures(self, q: NDArray[np.float64], jac: NDArray[np.float64], v: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
        null, _ = unit_null_vectors(jac)
        rates = jacobian_rates(jac, v)
        rate = np.concatenate(rates[:2], axis=1)                                  # J̇_v (K, 6, n)
        # J n̂ = 0 and |n̂| = 1 along q + εv, differentiated once and twice
        null_rate = -pinv_times(jac, np.einsum("kij,kj->ki", rate, null))
        null_acc = (-pinv_times(jac, 2.0 * np.einsum("kij,kj->ki", rate, null_rate)
                                 + second_rate_times(jac, v, null, rates))
                    - np.einsum("ki,ki->k", null_rate, null_rate)[:, None] * null)
        grad_h = self._gradient_h(q)
        return cast("NDArray[np.float64]", np.einsum("ki,ki->k", null_acc, grad_h)
                    + 2.0 * np.einsum("ki,ki->k", null_rate, self.weights * v))

    def targets(self, s: NDArray[np.float64], nu: int) -> NDArray[np.float64]:
        return np.zeros(len(s))

    def start_guess(self, q: NDArray[np.float64], jacobian: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                    project: Callable[[NDArray[np.float64]], NDArray[np.float64]]) -> NDArray[np.float64]:
        """Walk the self-motion downhill (``−sign(r) n̂``, steps of :data:`START_WALK_STEP` rad) until
        ``r = dh/dt`` changes sign: a minimum lies within the last step."""
        slope_before = 0.0
        for _ in range(START_WALK_STEPS):
            null = unit_null_vectors(jacobian(q)[None])[0][0]
            slope = float(null @ self._gradient_h(q))
            if slope == 0.0 or slope * slope_before < 0.0:
                return q
            q = project(q - START_WALK_STEP * np.sign(slope) * null)
            slope_before = slope
        raise PathError(f"TaskPath: no minimum of the NullSpace objective found along the self-motion of the "
                        f"first pose within {START_WALK_STEPS * START_WALK_STEP:g} rad of q_start")


class HeldJointCoordinate(RedundancyCoordinate):
    """``r = q_k`` held on a spline ``c(s)``."""

    def __init__(self, index: int, spline: InterpolatingSpline) -> None:
        self.index = index
        self.spline = spline

    def values_gradients(self, q: NDArray[np.float64], jac: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        grad = np.zeros_like(q)
        grad[:, self.index] = 1.0
        return q[:, self.index].copy(), grad

    def curvatures(self, q: NDArray[np.float64], jac: NDArray[np.float64], v: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
        return np.zeros(len(q))

    def targets(self, s: NDArray[np.float64], nu: int) -> NDArray[np.float64]:
        return self.spline(s, nu)[:, 0]


# -- the augmented task's kinematics ----------------------------------------------------------------------

class AugmentedKinematics(Kinematics):
    """:class:`~cpptp.paths.ik.Kinematics` of the augmented task ``[pose(q); r(q)]``.

    Its targets' positions carry the redundancy target ``r*`` as a last
    column (``(x, y, z, r*)``); its pose is ``(p(q), r(q))``, its Jacobian
    ``J_a = [J; ∇rᵀ]`` (square), its error ``[pose error; r* − r(q)]`` and its
    drift ``[J̇ v; vᵀ ∇²r v]``.  Newton's method and the continuation then run
    on it unchanged.
    """

    def __init__(self, base: Kinematics, coordinate: RedundancyCoordinate) -> None:
        super().__init__(base.robot)
        self.base = base
        self.coordinate = coordinate

    def pose_jacobian(self, q: NDArray[np.float64]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        p, rot, jac = self.base.pose_jacobian(q)
        r, grad = self.coordinate.values_gradients(q[None], jac[None])
        return np.concatenate([p, r]), rot, np.vstack([jac, grad])

    def error(self, p: NDArray[np.float64], rot: NDArray[np.float64], position: NDArray[np.float64],
              rotation: NDArray[np.float64] | None) -> NDArray[np.float64]:
        err = self.base.error(p[:3], rot, position[:-1], rotation)
        return np.concatenate([err, self.coordinate.residuals(position[-1:], p[3:])])

    def errors_jacobians(self, q: NDArray[np.float64], positions: NDArray[np.float64],
                         rotations: NDArray[np.float64] | None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        err, jac = self.base.errors_jacobians(q, positions[:, :-1], rotations)
        r, grad = self.coordinate.values_gradients(q, jac)
        return (np.concatenate([err, self.coordinate.residuals(positions[:, -1], r)[:, None]], axis=1),
                np.concatenate([jac, grad[:, None, :]], axis=1))

    def drift(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        return cast("NDArray[np.float64]", self.drifts(q[None], v[None])[0])

    def drifts(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        task = self.base.drifts(q, v)
        jac = np.array([self.base.pose_jacobian(qk)[2] for qk in q]).reshape(len(q), task.shape[1], -1)
        return np.concatenate([task, self.coordinate.curvatures(q, jac, v)[:, None]], axis=1)


def start_on_self_motion(robot: Any, base: Kinematics, kin: AugmentedKinematics, target: tuple[Any, ...],
                         q_start: NDArray[np.float64], tolerance: float, start_tolerance: float) -> IKResult:
    """The augmented IK solution at ``s = 0``: the first pose reached from ``q_start`` (within
    ``start_tolerance``), then the redundancy resolved from there (:meth:`RedundancyCoordinate.start_guess`).

    ``target`` is the augmented path point at ``s = 0`` (position with ``r*`` last, rotation, …).
    """
    position, rotation = target[0], target[1]
    pose_position = position[:-1]
    first = newton_ik(robot, pose_position, rotation, q_start, tolerance=tolerance, kin=base)
    if not first.ok:
        raise PathError(
            f"TaskPath: inverse kinematics fails at s = 0: the first pose is not reached from q_start "
            f"{q_start.tolist()} (pose error {first.residual:.3g}; unreachable pose or q_start too far)")
    offset = float(np.max(np.abs(first.q - q_start)))
    if offset > start_tolerance:
        raise PathError(
            f"TaskPath: the IK solution at s = 0 is {offset:.3g} rad from q_start (start_tolerance "
            f"{start_tolerance:g} rad): q = {first.q.tolist()}, q_start = {q_start.tolist()}; "
            f"give a q_start near the first pose on the branch wanted")

    def project(q: NDArray[np.float64]) -> NDArray[np.float64]:
        res = newton_ik(robot, pose_position, rotation, q, tolerance=tolerance, kin=base)
        if not res.ok:
            raise PathError(f"TaskPath: the self-motion of the first pose is lost at q = {q.tolist()} "
                            f"(pose error {res.residual:.3g})")
        return res.q

    guess = kin.coordinate.start_guess(first.q, lambda q: base.pose_jacobian(q)[2], project)
    res = newton_ik(robot, position, rotation, guess, tolerance=tolerance, kin=kin)
    if not res.ok:
        raise PathError(f"TaskPath: the redundancy cannot be resolved at s = 0 from q = {guess.tolist()} "
                        f"(augmented pose error {res.residual:.3g})")
    if kin.coordinate.needs_positive_det and not np.linalg.det(cast("NDArray[np.float64]", res.jacobian)) > 0.0:
        raise PathError(f"TaskPath: the NullSpace objective is not at a minimum at s = 0 (q = {res.q.tolist()})")
    return res
