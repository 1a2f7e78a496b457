"""A robot's joint limits and friction model (:class:`JointLimits`, :class:`Friction`).

SI units: torques in Nm, speeds in rad/s, accelerations in rad/s², jerks in
rad/s³, torque rates in Nm/s.  The friction torque of joint ``k`` is
``tau_f,k = d_k v_k + r_k sign(v_k)`` (docs/theory.md eq. 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..keywords import checked_keywords
from ..validation import nonnegative_vector, per_joint
from ..errors import CpptpValueError


#: Largest torque, speed or acceleration limit: the DP squares limits and divides them
#: by path derivatives, so a larger one (1e154 squares beyond float64) is refused; it
#: would bind nowhere anyway.
MAX_LIMIT = 1e100
#: A joint position this far (rad) past its limit is outside the range (a start, a goal,
#: a path point); the audit's relative tolerance on a range of a few rad is of the same
#: size.  The DP (cpptp.cp.positions) and the OCP's boundaries answer alike by it.
POSITION_ATOL = 1e-9


@checked_keywords
@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, each of shape ``(n_dof,)``.

    Attributes
    ----------
    max_torque : ndarray
        Joint torque limit, Nm (symmetric, ``|tau_k| <= max_torque[k]``).
        With gears this is ``gear_ratio * max_motor_torque``.
    max_joint_speed : ndarray
        ``|q̇_k| <= max_joint_speed[k]``, rad/s.
    max_joint_acceleration : ndarray or None
        ``|q̈_k| <= max_joint_acceleration[k]``, rad/s²; ``None`` for no limit.
    lower_position, upper_position : ndarray or None
        Joint range, rad; ``None`` for unbounded.
    max_joint_jerk : ndarray or None
        ``|d q̈_k / dt| <= max_joint_jerk[k]``, rad/s³; ``None`` for no limit.
        A jump of ``q̈`` counts as ``Δq̈ / T`` at a controller period ``T``
        (:meth:`cpptp.Trajectory.audit`'s ``period``).
    max_torque_rate : ndarray or None
        ``|d tau_k / dt| <= max_torque_rate[k]``, Nm/s; ``None`` for no limit
        (a robot commanded by positions needs the jerk limit, not this one).
    """

    max_torque: NDArray[np.float64]
    max_joint_speed: NDArray[np.float64]
    max_joint_acceleration: NDArray[np.float64] | None = None
    lower_position: NDArray[np.float64] | None = None
    upper_position: NDArray[np.float64] | None = None
    max_joint_jerk: NDArray[np.float64] | None = None
    max_torque_rate: NDArray[np.float64] | None = None

    @classmethod
    def create(cls, n_dof: int, max_torque: ArrayLike, max_joint_speed: ArrayLike,
               max_joint_acceleration: ArrayLike | None = None, lower_position: ArrayLike | None = None,
               upper_position: ArrayLike | None = None, max_joint_jerk: ArrayLike | None = None,
               max_torque_rate: ArrayLike | None = None) -> JointLimits:
        """Validate and broadcast limits (scalars apply to every joint).

        Parameters
        ----------
        n_dof : int
            Number of joints.
        max_torque, max_joint_speed : float or array (n_dof,)
            Nm and rad/s, each > 0.
        max_joint_acceleration : float or array (n_dof,), optional
            rad/s², > 0; None for no limit.
        lower_position, upper_position : float or array (n_dof,), optional
            Joint range, rad; both or neither, ``lower < upper`` per joint.
        max_joint_jerk : float or array (n_dof,), optional
            rad/s³, > 0; None for no limit.
        max_torque_rate : float or array (n_dof,), optional
            Nm/s, > 0; None for no limit.
        """
        lo = hi = None
        if lower_position is not None or upper_position is not None:
            if lower_position is None or upper_position is None:
                raise CpptpValueError(
                    f"lower_position and upper_position must be given together, got lower_position = "
                    f"{lower_position!r} and upper_position = {upper_position!r}")
            lo = per_joint("lower_position", lower_position, n_dof, sign="any")
            hi = per_joint("upper_position", upper_position, n_dof, sign="any")
            for k in range(n_dof):
                if not lo[k] < hi[k]:
                    raise CpptpValueError(
                        f"joint {k}: lower_position[{k}] = {float(lo[k])!r} must be < "
                        f"upper_position[{k}] = {float(hi[k])!r}")
        return cls(
            max_torque=per_joint("max_torque", max_torque, n_dof, upper=MAX_LIMIT),
            max_joint_speed=per_joint("max_joint_speed", max_joint_speed, n_dof, upper=MAX_LIMIT),
            max_joint_acceleration=per_joint("max_joint_acceleration", max_joint_acceleration, n_dof,
                                             allow_none=True, upper=MAX_LIMIT),
            lower_position=lo, upper_position=hi,
            max_joint_jerk=per_joint("max_joint_jerk", max_joint_jerk, n_dof, allow_none=True, upper=MAX_LIMIT),
            max_torque_rate=per_joint("max_torque_rate", max_torque_rate, n_dof, allow_none=True,
                                      upper=MAX_LIMIT),
        )


@checked_keywords
@dataclass(frozen=True)
class Friction:
    """Joint friction ``tau_f,k = viscous[k] v_k + coulomb[k] sign(v_k)``.

    Attributes
    ----------
    viscous : ndarray, shape (n_dof,)
        Viscous coefficients ``d_k``, Nm s/rad.
    coulomb : ndarray, shape (n_dof,)
        Coulomb magnitudes ``r_k``, Nm.
    """

    viscous: NDArray[np.float64]
    coulomb: NDArray[np.float64]

    @classmethod
    def create(cls, n_dof: int, viscous: ArrayLike = 0.0, coulomb: ArrayLike = 0.0) -> Friction:
        """Validate and broadcast the coefficients (a scalar applies to every joint), each >= 0."""
        return cls(nonnegative_vector("viscous", viscous, n_dof),
                   nonnegative_vector("coulomb", coulomb, n_dof))

    @property
    def is_zero(self) -> bool:
        return not (self.viscous.any() or self.coulomb.any())

    def torque(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        """Friction torque for joint speeds ``v`` of shape ``(..., n_dof)``, Nm."""
        return self.viscous * v + self.coulomb * np.sign(v)
