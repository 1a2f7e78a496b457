"""The arm angle (elbow swivel) of a 7-joint arm as its redundancy: :class:`ArmAngle`.

The shoulder ``S``, elbow ``E`` and wrist ``W`` are joint origins.  The arm
angle ``ψ`` is the angle of the elbow about the shoulder–wrist line, from
the plane through that line and a reference direction ``z_ref`` (world z):
with ``u = (W − S)/|W − S|``, ``e⊥ = (E − S) − ((E − S)·u) u`` and
``z⊥ = z_ref − (z_ref·u) u``,

    ψ = atan2(u · (z⊥ × e⊥), z⊥ · e⊥).

``ψ`` is a smooth function ``f`` of the three points; its gradient and its
second derivative along a point velocity come from CasADi (exact
arithmetic derivatives of ``f``, built once per path), the points' Jacobians
and drifts from Pinocchio, so ``∇ψ = ∇f · J_x`` and
``q'ᵀ ∇²ψ q' = ∇f · a_x + ẋᵀ ∇²f ẋ`` are exact (``x = (S, E, W)``,
``ẋ = J_x q'``, ``a_x = J̇_x q'``).  ``ψ`` is undefined where the elbow lies
on the shoulder–wrist line (the arm stretched) or that line is parallel to
``z_ref``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from .redundancy import Redundancy, RedundancyCoordinate, values_spline
from .spline import InterpolatingSpline

__all__ = ["ArmAngle", "ArmAngleCoordinate"]


@checked_keywords
@dataclass(frozen=True, eq=False)   # its values may be an array: compared by identity
class ArmAngle(Redundancy):
    """The elbow's swivel about the shoulder–wrist line held on given values: ``ψ(s) = c(s)``.

    Parameters
    ----------
    values : float or array, shape (m+1,)
        rad: one arm angle held all along, or one per pose (a spline of the
        path's degree through them at the poses' ``s``).
    shoulder, elbow, wrist : str
        The joints whose origins are ``S``, ``E``, ``W`` (default: the Panda's
        joints 2, 4 and 6).
    reference : (float, float, float)
        ``z_ref``, the direction from which ``ψ`` is measured (world z).
    """

    values: float | ArrayLike
    shoulder: str = "panda_joint2"
    elbow: str = "panda_joint4"
    wrist: str = "panda_joint6"
    reference: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def bind(self, robot: Any, q_start: NDArray[np.float64], s_points: NDArray[np.float64], degree: int
             ) -> RedundancyCoordinate:
        model = getattr(robot, "model", None)
        if model is None or not hasattr(model, "getJointId"):
            raise CpptpValueError(f"ArmAngle needs a Pinocchio robot (cpptp.robots.load or from_urdf), got "
                                  f"{robot!r}")
        names = tuple(getattr(robot, "joint_names", ()))
        ids = []
        for role in ("shoulder", "elbow", "wrist"):
            joint = getattr(self, role)
            if not isinstance(joint, str) or joint not in names:
                raise CpptpValueError(f"ArmAngle.{role} = {joint!r} is not a joint of {robot!r}; its joints "
                                      f"are {', '.join(map(repr, names))}")
            ids.append(int(model.getJointId(joint)))
        reference = np.asarray(self.reference, dtype=float)
        if reference.shape != (3,) or not np.isfinite(reference).all() or not np.linalg.norm(reference) > 0:
            raise CpptpValueError(f"ArmAngle.reference = {self.reference!r} must be a finite nonzero 3-vector")
        spline = values_spline("ArmAngle.values", self.values, s_points, degree)
        return ArmAngleCoordinate(robot, ids, reference / np.linalg.norm(reference), spline)


def _angle_function(reference: NDArray[np.float64]) -> Any:
    """CasADi ``(x, ẋ) -> (ψ, ∇ψ, ẋᵀ ∇²ψ ẋ)`` of the three points ``x = (S, E, W)`` (9,)."""
    import casadi as ca

    x = ca.SX.sym("x", 9)
    xdot = ca.SX.sym("xdot", 9)
    s, e, w = x[0:3], x[3:6], x[6:9]
    d = w - s
    u = d / ca.norm_2(d)
    arm = e - s
    e_perp = arm - ca.dot(arm, u) * u
    z = ca.DM(reference)
    z_perp = z - ca.dot(z, u) * u
    psi = ca.atan2(ca.dot(u, ca.cross(z_perp, e_perp)), ca.dot(z_perp, e_perp))
    grad = ca.gradient(psi, x)
    curvature = ca.dot(xdot, ca.jtimes(grad, x, xdot))
    return ca.Function("arm_angle", [x, xdot], [psi, grad, curvature])


class ArmAngleCoordinate(RedundancyCoordinate):
    """``r = ψ(q)`` held on a spline ``c(s)``; residuals wrapped onto ``(−π, π]``."""

    def __init__(self, robot: Any, joint_ids: list[int], reference: NDArray[np.float64],
                 spline: InterpolatingSpline) -> None:
        import pinocchio as pin

        self._pin = pin
        self._model = robot.model
        self._data = robot.model.createData()
        self._ids = joint_ids
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self._zero = np.zeros(robot.model.nv)
        self._angle = _angle_function(reference)
        self.spline = spline

    def _points(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``x`` (K, 9) and ``J_x`` (K, 9, n) at ``q`` (K, n)."""
        pin, model, data = self._pin, self._model, self._data
        x = np.empty((len(q), 9))
        jac = np.empty((len(q), 9, model.nv))
        for k in range(len(q)):
            pin.computeJointJacobians(model, data, q[k])
            for i, jid in enumerate(self._ids):
                x[k, 3 * i:3 * i + 3] = data.oMi[jid].translation
                jac[k, 3 * i:3 * i + 3] = pin.getJointJacobian(model, data, jid, self._lwa)[:3]
        return x, jac

    def _evaluate(self, x: NDArray[np.float64], xdot: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        psi, grad, curvature = self._angle(x.T, xdot.T)
        return (np.asarray(psi, dtype=float).reshape(-1), np.asarray(grad, dtype=float).T,
                np.asarray(curvature, dtype=float).reshape(-1))

    def values_gradients(self, q: NDArray[np.float64], jac: NDArray[np.float64]
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        x, jx = self._points(q)
        psi, grad, _ = self._evaluate(x, np.zeros_like(x))
        return psi, np.einsum("ki,kij->kj", grad, jx)

    def curvatures(self, q: NDArray[np.float64], jac: NDArray[np.float64], v: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
        x, jx = self._points(q)
        xdot = np.einsum("kij,kj->ki", jx, v)
        drift = np.empty_like(x)
        pin, model, data = self._pin, self._model, self._data
        for k in range(len(q)):
            pin.forwardKinematics(model, data, q[k], v[k], self._zero)
            for i, jid in enumerate(self._ids):
                drift[k, 3 * i:3 * i + 3] = pin.getClassicalAcceleration(model, data, jid, self._lwa).linear
        _, grad, curvature = self._evaluate(x, xdot)
        return cast("NDArray[np.float64]", np.einsum("ki,ki->k", grad, drift) + curvature)

    def targets(self, s: NDArray[np.float64], nu: int) -> NDArray[np.float64]:
        return self.spline(s, nu)[:, 0]

    def residuals(self, target: NDArray[np.float64], value: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.remainder(target - value + math.pi, 2.0 * math.pi) - math.pi
