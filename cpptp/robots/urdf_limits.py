"""Joint limits, friction and drive train of a URDF robot, from its model or from ``from_urdf``'s arguments.

The defaults are the model's: ``effortLimit``, ``velocityLimit`` and the
position range, which Pinocchio reads from the URDF ``<limit>`` tags.  A
gear ratio turns motor torques into joint torques and rotor inertias into
armature.  Every refusal names the argument, the joint and, for a default,
the URDF tag it came from.

Nothing here imports Pinocchio (the model is handed in).
"""

from __future__ import annotations

from collections.abc import Sequence, Set
from typing import Any, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..validation import per_joint
from ..errors import CpptpValueError
from .limits import Friction, JointLimits

__all__ = ["limits_from_model", "friction_from", "apply_drive"]


def _check_per_joint(argument: str, values: object, joint_names: Sequence[str], source: str = "", *,
                     sign: str = "positive") -> NDArray[np.float64]:
    """A per-joint vector (a scalar is broadcast), finite and > 0, >= 0 or any sign.

    The message names the joint and, through ``source``, where the value came from.
    """
    return per_joint(argument, values, len(joint_names), sign=sign, joint_names=joint_names,
                     source=source)


def limits_from_model(model: Any, joint_names: Sequence[str], max_torque: ArrayLike | None = None,
                      max_joint_speed: ArrayLike | None = None, max_joint_acceleration: ArrayLike | None = None,
                      position_limits: bool | tuple[ArrayLike, ArrayLike] | None = True,
                      unbounded: Set[str] = frozenset(), max_joint_jerk: ArrayLike | None = None,
                      max_torque_rate: ArrayLike | None = None) -> JointLimits:
    """The :class:`JointLimits` of a ``pinocchio.Model``: the given values, else the model's.

    Parameters
    ----------
    model : pinocchio.Model
        One-dof joints named ``joint_names`` (``n`` of them).
    max_torque, max_joint_speed : float or array (n,), optional
        Nm and rad/s; default the model's ``effortLimit`` and ``velocityLimit``.
    max_joint_acceleration : float or array (n,), optional
        rad/s²; default none.
    position_limits : bool or (lower, upper)
        ``True``: the model's range, unless every joint is in ``unbounded``;
        ``False`` or ``None``: none; a pair: these, rad (m for a prismatic joint).
    unbounded : set of str
        Continuous joints (their model range is ±``CONTINUOUS_JOINT_RANGE``).
    max_joint_jerk, max_torque_rate : float or array (n,), optional
        rad/s³ and Nm/s; default none (URDF has no such fields).

    Raises
    ------
    cpptp.errors.CpptpValueError
        A limit that is not finite and > 0, a range that is not finite with
        ``lower < upper`` (naming the joint and the URDF tag of a default).
    """
    tau, vel, acc = _rate_limits(model, joint_names, max_torque, max_joint_speed, max_joint_acceleration)
    lo, hi = _position_limits(model, joint_names, position_limits, unbounded)
    jerk = None if max_joint_jerk is None else _check_per_joint("max_joint_jerk", max_joint_jerk, joint_names)
    torque_rate = (None if max_torque_rate is None
                   else _check_per_joint("max_torque_rate", max_torque_rate, joint_names))
    return JointLimits.create(len(joint_names), tau, vel, acc, lo, hi, max_joint_jerk=jerk,
                              max_torque_rate=torque_rate)


def _rate_limits(model: Any, joint_names: Sequence[str], max_torque: ArrayLike | None,
                 max_joint_speed: ArrayLike | None, max_joint_acceleration: ArrayLike | None
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    """Torque (Nm), speed (rad/s) and acceleration (rad/s², or None) limits, each of shape ``(n,)``."""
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
    return tau, vel, acc


def _position_limits(model: Any, joint_names: Sequence[str],
                     position_limits: bool | tuple[ArrayLike, ArrayLike] | None, unbounded: Set[str]
                     ) -> tuple[NDArray[np.float64] | None, NDArray[np.float64] | None]:
    """The joint range ``(lower, upper)``, each of shape ``(n,)``, or ``(None, None)``."""
    lo = hi = None
    if position_limits is True and not set(joint_names) <= set(unbounded):
        # continuous joints (in ``unbounded``) carry ±CONTINUOUS_JOINT_RANGE from the rewrite
        lo, hi = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
        source = " (taken from the URDF <limit lower upper>; pass position_limits=False to drop them)"
    elif position_limits is not False and position_limits is not None and position_limits is not True:
        try:
            lower, upper = position_limits
        except (TypeError, ValueError) as exc:
            raise CpptpValueError(
                "position_limits must be True, False or a pair (lower, upper), "
                f"got {position_limits!r}") from exc
        lo = _check_per_joint("position_limits lower", lower, joint_names, sign="any")
        hi = _check_per_joint("position_limits upper", upper, joint_names, sign="any")
        source = ""
    if lo is not None and hi is not None:   # both set, or neither
        for k in range(len(joint_names)):
            if not (np.isfinite(lo[k]) and np.isfinite(hi[k]) and lo[k] < hi[k]):
                raise CpptpValueError(
                    f"joint {k} {joint_names[k]!r}: lower position limit {float(lo[k])!r} must be "
                    f"finite and < upper position limit {float(hi[k])!r}{source}")
    return lo, hi


def friction_from(friction: Friction | Mapping[str, ArrayLike] | None, joint_names: Sequence[str]) -> Friction:
    """``from_urdf``'s ``friction`` as a checked :class:`Friction`.

    Parameters
    ----------
    friction : None, Friction or dict
        None: no friction; a dict has the keys ``"viscous"`` (Nm s/rad) and/or
        ``"coulomb"`` (Nm), each a scalar or one value per joint, >= 0.
    joint_names : sequence of str
        The model's joints (``n`` of them), named in messages.

    Returns
    -------
    Friction
        Coefficients of shape ``(n,)``.
    """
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


def apply_drive(model: Any, joint_names: Sequence[str], gear_ratio: ArrayLike | None = None,
                max_motor_torque: ArrayLike | None = None, rotor_inertia: ArrayLike | None = None,
                max_torque: ArrayLike | None = None) -> ArrayLike | None:
    """The joint torque limit through the gears, and the rotors' armature added to ``model`` (in place).

    Parameters
    ----------
    model : pinocchio.Model
        Its ``armature`` gains ``gear_ratio² * rotor_inertia``, kg m².
    gear_ratio : float or array (n,), optional
        Gear ratios ``i_k`` (> 0); needed by the two below.
    max_motor_torque : float or array (n,), optional
        Motor torque limits, Nm: the joint limit becomes ``gear_ratio * max_motor_torque``.
    rotor_inertia : float or array (n,), optional
        Rotor inertias ``J_m,k``, kg m² (>= 0).
    max_torque : float or array (n,), optional
        A joint torque limit given directly (not together with ``max_motor_torque``).

    Returns
    -------
    float, ndarray (n,) or None
        The joint torque limit to use, Nm: ``max_torque`` unless the motor
        torques set it.
    """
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
    return max_torque
