"""Pinocchio models from checked URDF text: locked joints, and a check that every joint moves mass.

Pinocchio is passed in by the caller (``cpptp.robots.urdf`` imports it lazily).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from types import ModuleType
from typing import Any, Mapping

import numpy as np

from ..errors import CpptpValueError, ModelFileError
from .urdf_xml import UrdfDescription

__all__ = ["MASSLESS_JOINT_RTOL", "build_model", "locked_values"]

#: A joint whose diagonal entry of ``M`` is below this fraction of the
#: largest one moves (next to) no mass: ``M`` would be singular, or so badly
#: conditioned that forward dynamics and the DP's projection mean nothing.
MASSLESS_JOINT_RTOL = 1.0e-12


def _listed(names: Iterable[object]) -> str:
    return ", ".join(repr(n) for n in names) or "none"


def locked_values(description: UrdfDescription, locked_joints: object, source: str) -> dict[str, float]:
    """Check ``locked_joints`` against the URDF; returns ``{joint name: float value}``.

    Raises
    ------
    cpptp.errors.CpptpValueError
        Not a mapping; a name that is not a moving joint (the message lists
        those that are); a value that is not a finite number or lies outside
        the joint's ``<limit lower upper>``; every joint locked.
    """
    if locked_joints is None:
        return {}
    if not isinstance(locked_joints, Mapping):
        raise CpptpValueError(
            f"locked_joints must be a dict {{joint name: value}}, got {locked_joints!r}")
    moving = description.moving_joints
    out = {}
    for name, value in locked_joints.items():
        joint = description.joints.get(name) if isinstance(name, str) else None
        if joint is None:
            raise CpptpValueError(f"locked_joints: {name!r} is not a joint of {source}; "
                                  f"its moving joints are {_listed(moving)}")
        if joint.type == "fixed":
            raise CpptpValueError(f"locked_joints: {name!r} is a fixed joint of {source}, there is "
                                  f"nothing to lock; its moving joints are {_listed(moving)}")
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise CpptpValueError(
                f"locked_joints[{name!r}] must be a number (rad, or m for a prismatic joint), got {value!r}")
        val = float(value)
        if not math.isfinite(val):
            raise CpptpValueError(f"locked_joints[{name!r}] = {val!r} is not finite")
        # a joint has both bounds (a <limit>) or neither
        if joint.lower is not None and joint.upper is not None and not joint.lower <= val <= joint.upper:
            raise CpptpValueError(
                f"locked_joints[{name!r}] = {val!r} is outside the joint's range "
                f"[{joint.lower!r}, {joint.upper!r}] (<limit lower upper> of {source})")
        out[name] = val
    if moving and len(out) == len(moving):
        raise CpptpValueError(f"locked_joints locks every moving joint of {source} ({_listed(moving)}): "
                              "nothing is left to move")
    return out


def _check_mimic(description: UrdfDescription, locked: Mapping[str, float], source: str) -> None:
    for joint in description.joints.values():
        # A <mimic> on a fixed joint couples nothing (Talos' grippers have one): it is ignored.
        if joint.mimic is not None and joint.type != "fixed" and joint.name not in locked:
            example = joint.lower if joint.lower is not None else 0.0
            raise CpptpValueError(
                f"{source}: joint {joint.name!r} mimics joint {joint.mimic!r} (<mimic>); cpptp has no "
                f"coupled joints: lock it, e.g. locked_joints={{{joint.name!r}: {example!r}}}")


def build_model(pin: ModuleType, description: UrdfDescription, source: str,
                locked_joints: Mapping[str, float] | None = None) -> Any:
    """The ``pinocchio.Model`` of a checked URDF, with ``locked_joints`` frozen.

    Locked joints are removed by ``pinocchio.buildReducedModel``: their
    child bodies become rigidly attached at the given values (inertias merged
    into the parent body, frames kept), so ``rnea``, ``M``, kinematics and
    Jacobians of the remaining joints are exactly those of the full model at
    zero speed and acceleration of the locked joints.

    Raises
    ------
    cpptp.errors.ModelFileError
        Pinocchio cannot build the model, or a joint moves no mass.
    cpptp.errors.CpptpValueError
        Bad ``locked_joints`` (see :func:`locked_values`), or an unlocked ``<mimic>`` joint.
    """
    locked = locked_values(description, locked_joints, source)
    _check_mimic(description, locked, source)
    try:
        model = pin.buildModelFromXML(description.model_text)
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError from C++
        raise ModelFileError(f"{source}: cannot read URDF: {exc}") from exc
    if locked:
        reference = pin.neutral(model)
        ids = []
        for name, value in locked.items():
            jid = int(model.getJointId(name))
            reference[model.joints[jid].idx_q] = value
            ids.append(jid)
        name = model.name
        model = pin.buildReducedModel(model, sorted(ids), reference)
        model.name = name
    if model.njoints > 1:
        _check_joints_move_mass(pin, model, source)
    return model


def _check_joints_move_mass(pin: ModuleType, model: Any, source: str) -> None:
    if model.nq != model.nv:  # not a URDF-born model of 1-dof joints; the robot refuses it with a reason
        return
    m = pin.crba(model, model.createData(), pin.neutral(model))
    diag = np.diag(m)
    floor = MASSLESS_JOINT_RTOL * max(float(diag.max()), 0.0)
    for j in range(1, model.njoints):
        k = model.joints[j].idx_v
        if not diag[k] > floor:
            raise ModelFileError(
                f"{source}: joint {model.names[j]!r} moves no mass: the links it carries have no "
                f"<inertial> with mass or inertia about its axis (M[{k}, {k}] = {float(diag[k])!r}), "
                "so the joint-space inertia M is singular; give them inertials or lock the joint")
