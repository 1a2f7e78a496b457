"""The robots that ship with cpptp: the descriptions in ``cpptp/robots/models``, their defaults, and :func:`load`.

Every published value here is sourced in ``cpptp/robots/models/README.md``;
every assumed one is marked as such there and in ``docs/robots.md``.

Examples
--------
>>> from cpptp.robots import load
>>> ur5 = load("ur5")                                # shipped: friction, rotor inertia
>>> ur5_nf = load("ur5", friction=None)              # without friction
>>> ur5_bare = load("ur5", rotor_inertia=None)       # without the rotors' armature
>>> panda = load("panda")                            # fingers locked, FCI jerk and torque-rate limits
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from importlib import resources
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Mapping

from ..validation import describe
from ..errors import CpptpValueError, UnknownRobotError
from .base import Robot
from .planar import Planar2DoF
from .urdf import from_urdf, robot_from_text

if TYPE_CHECKING:
    from importlib.abc import Traversable

__all__ = ["ShippedModel", "SHIPPED_MODELS", "UR5_ASSUMED_FRICTION", "UR5_ASSUMED_MAX_JOINT_ACCELERATION",
           "UR5_ASSUMED_DRIVE", "PANDA_LIMITS", "load", "model_path"]


@dataclass(frozen=True)
class ShippedModel:
    """A URDF inside ``cpptp/robots/models`` with the defaults :func:`cpptp.robots.load` applies.

    Attributes
    ----------
    filename : str
        File name inside ``cpptp/robots/models``.
    tool_frame : str
        Default tool frame.
    defaults : Mapping
        Default keyword arguments of :func:`cpptp.robots.from_urdf` (overridable in ``load``).
    description : str
        One line for listings.
    """

    filename: str
    tool_frame: str
    defaults: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""


#: Assumed UR5 values (not published by UR); reasoning in docs/robots.md and
#: cpptp/robots/models/README.md.
UR5_ASSUMED_FRICTION = MappingProxyType({
    "viscous": (2.5, 2.5, 2.5, 0.5, 0.5, 0.5),   # Nm s/rad
    "coulomb": (7.5, 7.5, 7.5, 1.4, 1.4, 1.4),   # Nm, 5 % of the torque limit
})
UR5_ASSUMED_MAX_JOINT_ACCELERATION = (40.0, 40.0, 40.0, 60.0, 60.0, 60.0)  # rad/s²
#: The reflected rotor inertia of a 101:1 strain-wave gear on every joint
#: (typical values): armature = gear_ratio² × rotor_inertia = 0.306 kg m² on
#: joints 1-3 and 0.102 kg m² on the wrists.  Without it wrist 3 moves 1.5e-4
#: kg m² of link inertia, which no held-torque OCP and no 1 ms replay handle.
UR5_ASSUMED_DRIVE = MappingProxyType({
    "gear_ratio": 101.0,
    "rotor_inertia": (3e-5, 3e-5, 3e-5, 1e-5, 1e-5, 1e-5),   # kg m², at the motor
})

#: Franka Emika Panda (FER) joint limits, joints 1–7: the "Limits for Panda"
#: table of Franka's FCI documentation, "Robot and interface
#: specifications" (the same numbers as libfranka 0.9's rate_limiting.h).
PANDA_LIMITS = MappingProxyType({
    "lower_position": (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973),  # rad
    "upper_position": (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973),        # rad
    "max_joint_speed": (2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100),      # rad/s
    "max_joint_acceleration": (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),               # rad/s²
    "max_joint_jerk": (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),     # rad/s³
    "max_torque": (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0),                          # Nm
    "max_torque_rate": (1000.0,) * 7,                                                  # Nm/s
})

#: The Panda's gripper fingers (prismatic, the second mimics the first),
#: locked closed by default.
PANDA_FINGERS_CLOSED = MappingProxyType({"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})

SHIPPED_MODELS: Mapping[str, ShippedModel] = MappingProxyType({
    "ur5": ShippedModel(
        filename="ur5.urdf",
        tool_frame="tool0",
        defaults=MappingProxyType({
            "friction": UR5_ASSUMED_FRICTION,
            "max_joint_acceleration": UR5_ASSUMED_MAX_JOINT_ACCELERATION,
            **UR5_ASSUMED_DRIVE,
        }),
        description="Universal Robots UR5 (CB3): UR's DH table, masses and centres of mass",
    ),
    "panda": ShippedModel(
        filename="panda.urdf",
        tool_frame="panda_hand_tcp",
        defaults=MappingProxyType({
            # torque, speed and position limits come from the URDF's <limit> tags,
            # which hold the same FCI values (tests/test_urdf_joints.py checks it)
            "locked_joints": PANDA_FINGERS_CLOSED,
            "max_joint_acceleration": PANDA_LIMITS["max_joint_acceleration"],
            # the FCI aborts a motion past these (libfranka's rate limiter): load("panda",
            # max_joint_jerk=None, max_torque_rate=None) is the model without them
            "max_joint_jerk": PANDA_LIMITS["max_joint_jerk"],
            "max_torque_rate": PANDA_LIMITS["max_torque_rate"],
        }),
        description="Franka Emika Panda with hand (fingers locked): franka_description, FCI limits",
    ),
})


def model_path(name: str) -> Traversable:
    """The shipped URDF of ``name`` as an ``importlib.resources`` Traversable."""
    spec = _spec(name)
    # one name per joinpath: Python 3.10's Traversable takes one
    return resources.files("cpptp.robots").joinpath("models").joinpath(spec.filename)


def _spec(name: object) -> ShippedModel:
    names = ", ".join(("planar2dof",) + tuple(SHIPPED_MODELS))
    if not isinstance(name, str):
        raise UnknownRobotError(f"name = {describe(name)} must be a robot name (a str); available: {names}")
    key = name.lower()
    if key not in SHIPPED_MODELS:
        raise UnknownRobotError(f"unknown robot name {name!r}; available: {names}")
    return SHIPPED_MODELS[key]


def load(name: str, /, **overrides: Any) -> Robot:
    """A robot shipped with cpptp: ``"planar2dof"`` or a key of :data:`SHIPPED_MODELS`.

    Parameters
    ----------
    name : str
        The robot's name, any case (:func:`cpptp.robots.available` lists them).
    **overrides
        ``load("planar2dof", **kw)`` is ``Planar2DoF(**kw)``.  ``name`` is
        positional only, so that ``load("ur5", name="my_arm")`` names the
        robot it builds.  For a URDF
        model, keyword arguments of :func:`~cpptp.robots.urdf.from_urdf`
        (including ``tool_frame`` and ``locked_joints``) that replace the
        model's defaults; ``friction=None`` gives the rigid-body model
        without friction, and for the UR5 ``rotor_inertia=None`` the model
        without the assumed rotor inertia (:data:`UR5_ASSUMED_DRIVE`; its
        ``gear_ratio`` stays, so ``max_motor_torque=`` goes through it).

    Raises
    ------
    cpptp.errors.UnknownRobotError
        ``name`` is not shipped (the message lists the available names).
    """
    if isinstance(name, str) and name.lower() == "planar2dof":
        try:
            return Planar2DoF(**overrides)
        except CpptpValueError as exc:      # an unknown keyword, or a value Planar2DoF refuses
            raise type(exc)(f"load('planar2dof'): {exc}") from None
    spec = _spec(name)
    allowed = [p for p in inspect.signature(from_urdf).parameters if p != "path"]
    unknown = [key for key in overrides if key not in allowed]
    if unknown:
        raise CpptpValueError(f"load({name!r}): {unknown[0]} = {describe(overrides[unknown[0]])} is not a keyword "
                              f"it takes; it takes {', '.join(allowed)}")
    kwargs = dict(spec.defaults)
    kwargs.setdefault("name", name.lower())
    kwargs.update(overrides)
    tool_frame = kwargs.pop("tool_frame", spec.tool_frame)
    locked_joints = kwargs.pop("locked_joints", None)
    if isinstance(kwargs.get("friction"), Mapping):
        kwargs["friction"] = dict(kwargs["friction"])
    text = model_path(name).read_text(encoding="utf-8")
    return robot_from_text(text, f"shipped model {name.lower()!r}", tool_frame, locked_joints, **kwargs)
