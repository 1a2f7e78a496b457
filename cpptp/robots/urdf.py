"""URDF robots through Pinocchio: :func:`from_urdf`.

Pinocchio is imported inside the functions that need it, so importing this
module stays cheap.

The URDF text is read and checked by :mod:`cpptp.robots.urdf_xml` (parse
errors naming the element, physical inertials, continuous joints as one
angle) and built, with locked joints removed and compared with the file, by
:mod:`cpptp.robots.urdf_model`;
:mod:`cpptp.robots.urdf_limits` turns the model's ``<limit>`` tags and the
arguments below into limits, friction and armature, and the result is a
:class:`~cpptp.robots.pinocchio_robot.PinocchioRobot`.  The models that ship
with cpptp are loaded by :func:`cpptp.robots.load` (:mod:`cpptp.robots.shipped`).

Examples
--------
>>> from cpptp.robots import from_urdf
>>> arm = from_urdf("arm.urdf", "tool0", gear_ratio=101, max_motor_torque=1.2,
...                 rotor_inertia=3e-5, locked_joints={"finger": 0.01})  # doctest: +SKIP
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Set
from typing import Any

from numpy.typing import ArrayLike

from ..errors import ModelFileError
from ..keywords import checked_keywords
from .limits import Friction
from .pinocchio_robot import PinocchioRobot, check_supported_joints, frame_id
from .urdf_limits import apply_drive, friction_from, limits_from_model
from .urdf_model import build_model
from .urdf_xml import read_urdf

__all__ = ["from_urdf", "robot_from_text"]


@checked_keywords
def from_urdf(path: str | os.PathLike[str], tool_frame: str, *,
              friction: Friction | Mapping[str, ArrayLike] | None = None, gear_ratio: ArrayLike | None = None,
              max_motor_torque: ArrayLike | None = None, rotor_inertia: ArrayLike | None = None,
              max_torque: ArrayLike | None = None, max_joint_speed: ArrayLike | None = None,
              max_joint_acceleration: ArrayLike | None = None,
              position_limits: bool | tuple[ArrayLike, ArrayLike] = True, name: str | None = None,
              locked_joints: Mapping[str, float] | None = None, max_joint_jerk: ArrayLike | None = None,
              max_torque_rate: ArrayLike | None = None) -> PinocchioRobot:
    """Build a :class:`~cpptp.robots.pinocchio_robot.PinocchioRobot` from a URDF file (fixed base).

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
        arguments count the remaining joints only.
    max_joint_jerk : float or array (n_dof,), optional
        rad/s³; URDF has no such field, default none (no limit).
    max_torque_rate : float or array (n_dof,), optional
        Nm/s; URDF has no such field, default none (no limit).

    Raises
    ------
    cpptp.errors.ModelFileError
        Missing or unreadable file, malformed URDF (the message names the
        link or joint and the tag or attribute), an inertial that is not
        physical, a DTD, a model that differs from the file (joints or
        masses), more joints than Pinocchio's workspace can hold in memory, a
        joint that moves no mass, tool frame not in the model.
    cpptp.errors.CpptpValueError
        Unsupported joints, a limit that is not > 0 (names argument, joint and
        value), bad friction, gear ratio or inertia, bad ``locked_joints``.
    """
    text, source = _read_file(path)
    return robot_from_text(text, source, tool_frame, locked_joints, friction=friction,
                           gear_ratio=gear_ratio, max_motor_torque=max_motor_torque,
                           rotor_inertia=rotor_inertia, max_torque=max_torque,
                           max_joint_speed=max_joint_speed,
                           max_joint_acceleration=max_joint_acceleration,
                           position_limits=position_limits, name=name, max_joint_jerk=max_joint_jerk,
                           max_torque_rate=max_torque_rate)


def _read_file(path: str | os.PathLike[str]) -> tuple[str, str]:
    """The text of the URDF file ``path`` and how messages name it (``"path '…'"``)."""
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
    return text, source


def robot_from_text(text: str, source: str, tool_frame: str, locked_joints: Mapping[str, float] | None = None,
                    **kwargs: Any) -> PinocchioRobot:
    """Check the URDF ``text``, build the (reduced) Pinocchio model, wrap it.

    Parameters
    ----------
    text : str
        The URDF document.
    source : str
        How messages name it (``"path 'arm.urdf'"``, ``"shipped model 'ur5'"``).
    tool_frame, locked_joints
        As in :func:`from_urdf`.
    **kwargs
        The other keyword arguments of :func:`from_urdf`.

    Raises
    ------
    cpptp.errors.ModelFileError, cpptp.errors.CpptpValueError
        As :func:`from_urdf`.
    """
    import pinocchio  # heavy: only when a URDF robot is built

    description = read_urdf(text, source)
    model = build_model(pinocchio, description, source, locked_joints)
    unbounded = description.continuous_joints - set(locked_joints or ())
    return _robot_from_model(model, tool_frame, unbounded=unbounded, **kwargs)


def _robot_from_model(model: Any, tool_frame: str, *,
                      friction: Friction | Mapping[str, ArrayLike] | None = None,
                      gear_ratio: ArrayLike | None = None, max_motor_torque: ArrayLike | None = None,
                      rotor_inertia: ArrayLike | None = None, max_torque: ArrayLike | None = None,
                      max_joint_speed: ArrayLike | None = None, max_joint_acceleration: ArrayLike | None = None,
                      position_limits: bool | tuple[ArrayLike, ArrayLike] = True, name: str | None = None,
                      unbounded: Set[str] = frozenset(), max_joint_jerk: ArrayLike | None = None,
                      max_torque_rate: ArrayLike | None = None) -> PinocchioRobot:
    check_supported_joints(model)
    joint_names = [model.names[j] for j in range(1, model.njoints)]
    frame_id(model, str(tool_frame), "tool_frame")
    max_torque = apply_drive(model, joint_names, gear_ratio, max_motor_torque, rotor_inertia, max_torque)
    limits = limits_from_model(model, joint_names, max_torque, max_joint_speed,
                               max_joint_acceleration, position_limits, unbounded,
                               max_joint_jerk=max_joint_jerk, max_torque_rate=max_torque_rate)
    return PinocchioRobot(model, str(tool_frame), limits=limits,
                          friction=friction_from(friction, joint_names), name=name)
