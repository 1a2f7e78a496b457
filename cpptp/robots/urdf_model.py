"""Pinocchio models from checked URDF text: a size guard, locked joints, and checks of the model built.

Two checks follow the build: that the model carries what the file says (its
moving joints, their tree, and the mass each body carries: a number the two
parsers read differently would show here), and that every joint moves mass.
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
from ..memory import memory_guard
from .urdf_xml import UrdfDescription

__all__ = ["MASSLESS_JOINT_RTOL", "MODEL_MASS_RTOL", "PINOCCHIO_BYTES_PER_JOINT_CUBED", "build_model",
           "check_model_matches_file", "locked_values"]

#: A joint whose diagonal entry of ``M`` is below this fraction of the
#: largest one moves (next to) no mass: ``M`` would be singular, or so badly
#: conditioned that forward dynamics and the DP's projection mean nothing.
MASSLESS_JOINT_RTOL = 1.0e-12

#: Relative difference allowed between a body's mass in the model and the sum
#: of the file's masses it carries (the sums are added in another order).
MODEL_MASS_RTOL = 1.0e-9

#: Peak memory of ``from_urdf`` and a first ``mass_matrix``/``rnea``, bytes per
#: (moving joint)³: Pinocchio's ``Data`` grows with the cube of the joint count.
#: Measured 76 on a chain of 100 joints and 68 on one of 200 (519 MiB) by
#: benchmarks/memory_estimates.py; with a margin.  (An n² term shows below
#: 100 joints, 114 per n³ at 50, where the whole is a few MiB.)
PINOCCHIO_BYTES_PER_JOINT_CUBED = 100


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
        So many joints that Pinocchio's workspace cannot fit in memory
        (refused before anything is built); Pinocchio cannot build the model;
        the model differs from the file (see :func:`check_model_matches_file`);
        a joint moves no mass.
    cpptp.errors.CpptpValueError
        Bad ``locked_joints`` (see :func:`locked_values`), or an unlocked ``<mimic>`` joint.
    """
    locked = locked_values(description, locked_joints, source)
    _check_mimic(description, locked, source)
    # Before the build: the model itself is small, the Data made from it (by the checks below
    # and by the robot) grows with the cube of the joints left after locking.
    moving = len(description.moving_joints) - len(locked)
    memory_guard(f"{source}: moving joints", moving, moving,
                 PINOCCHIO_BYTES_PER_JOINT_CUBED * float(moving) ** 2,
                 "joints (Pinocchio's workspace grows with the cube of their number)", ModelFileError)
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
    check_model_matches_file(model, description, locked, source)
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


def _bodies(description: UrdfDescription, locked: Mapping[str, float]
            ) -> tuple[dict[str, str | None], dict[str, str | None]]:
    """Which rigid body each link belongs to, and the body each kept moving joint hangs from.

    A body is named by the moving joint that carries it, or None for the root
    (the links fixed to the world); fixed and locked joints join their child
    link to their parent's body.  Returns ``(body of each link, parent body of
    each moving joint)``.
    """
    kept = set(description.moving_joints) - set(locked)
    joint_of_child = {j.child: j for j in description.joints.values()}
    body_of: dict[str, str | None] = {}
    for start in description.links:
        rigid: list[str] = []
        link = start
        # walk up through fixed and locked joints to a link already placed, the root or a moving
        # joint (read_urdf refused loops, so every walk ends)
        while link not in body_of:
            joint = joint_of_child.get(link)
            if joint is None or joint.name in kept:
                body_of[link] = None if joint is None else joint.name
                break
            rigid.append(link)
            link = joint.parent
        for attached in rigid:
            body_of[attached] = body_of[link]
    parent_of = {name: body_of[description.joints[name].parent] for name in kept}
    return body_of, parent_of


def _body_label(body: str | None) -> str:
    return "the root (the links fixed to the world)" if body is None else f"joint {body!r}"


def check_model_matches_file(model: Any, description: UrdfDescription, locked: Mapping[str, float],
                             source: str) -> None:
    """Check that the Pinocchio model carries the joints and masses of the checked URDF.

    The model's joints must be the file's moving joints less the ``locked``
    ones, each hanging from the same joint as in the file; each body's mass
    (kg) must be the sum of the ``<mass>`` of the links rigidly attached to it
    (through fixed and locked joints), and the total mass the file's total,
    within :data:`MODEL_MASS_RTOL`.

    Parameters
    ----------
    model : pinocchio.Model
        Built from ``description.model_text``, with ``locked`` joints removed.
    description : UrdfDescription
        The checked file.
    locked : Mapping[str, float]
        The locked joints (their values do not matter here).
    source : str
        How messages name the file.

    Raises
    ------
    cpptp.errors.ModelFileError
        The joints or a mass differ; the message lists each joint or body,
        the file's value and the model's.
    """
    body_of, parent_of = _bodies(description, locked)
    names = [str(n) for n in list(model.names)[1:]]
    if sorted(names) != sorted(parent_of):
        expected = [n for n in description.moving_joints if n in parent_of]
        raise ModelFileError(f"{source}: the model Pinocchio built is not the file's: the file's moving "
                             f"joints are {_listed(expected)}, the model's are {_listed(names)}")
    problems = []
    index = {name: j for j, name in enumerate(names, start=1)}
    for name, parent in parent_of.items():
        got = int(model.parents[index[name]])
        if got != (0 if parent is None else index[parent]):
            problems.append(f"joint {name!r} hangs from {_body_label(parent)} in the file, from "
                            f"{_body_label(None if got == 0 else names[got - 1])} in the model")
    carried: dict[str | None, list[str]] = {None: [], **{name: [] for name in names}}
    for link, body in body_of.items():
        carried[body].append(link)
    file_total = model_total = 0.0
    for body, links in carried.items():
        want = math.fsum(description.link_masses[link] for link in links)
        got_mass = float(model.inertias[0 if body is None else index[body]].mass)
        file_total, model_total = file_total + want, model_total + got_mass
        if not math.isclose(got_mass, want, rel_tol=MODEL_MASS_RTOL, abs_tol=0.0):
            problems.append(f"{_body_label(body)} carries links {_listed(links)} of {want!r} kg in the file, "
                            f"{got_mass!r} kg in the model")
    if not problems and not math.isclose(model_total, file_total, rel_tol=MODEL_MASS_RTOL, abs_tol=0.0):
        problems.append(f"the total mass is {file_total!r} kg in the file, {model_total!r} kg in the model")
    if problems:
        shown = "; ".join(problems[:8]) + (f"; and {len(problems) - 8} more" if len(problems) > 8 else "")
        raise ModelFileError(f"{source}: the model Pinocchio built is not the file's: {shown}")
