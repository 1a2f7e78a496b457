"""Reading and checking URDF text before Pinocchio builds a model from it.

Pinocchio's parser (urdfdom) reports a malformed file with little context
and accepts physically impossible inertials (a negative mass loads, and
``M`` gets an eigenvalue of about −6e98).  :func:`read_urdf` reads the XML
itself, so that every refusal names the element: the link or joint, and the
tag or attribute at fault.  It also rewrites URDF ``continuous`` joints as
``revolute`` joints with a range of ±:data:`CONTINUOUS_JOINT_RANGE`: the
two have the same kinematics and dynamics, and the revolute form keeps one
angle per joint (``nq = nv``) where Pinocchio's continuous joint would store
``(cos q, sin q)``.

Nothing here imports Pinocchio.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from ..errors import ModelFileError

__all__ = ["CONTINUOUS_JOINT_RANGE", "INERTIA_TRIANGLE_RTOL", "UrdfJoint", "UrdfDescription", "read_urdf"]

#: rad.  A continuous joint has no range; cpptp's ``JointLimits`` hold one
#: range for every joint or none, so in a robot that also has bounded joints
#: a continuous joint gets ±1e6 rad (about 160,000 turns): a bound no motion
#: reaches, finite so that audits and optimisers can use it as they use any other.
CONTINUOUS_JOINT_RANGE = 1.0e6

#: The principal moments ``I1 <= I2 <= I3`` of a rigid body satisfy
#: ``I1 + I2 >= I3``; URDF files print rounded values, so a shortfall up to
#: this fraction of ``I1 + I2 + I3`` is forgiven (a flat disc is exactly on the bound).
INERTIA_TRIANGLE_RTOL = 1.0e-6

_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_MOVING = frozenset({"revolute", "continuous", "prismatic"})
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` of a URDF.

    Attributes
    ----------
    name, type : str
        As in the file (``type`` before the continuous → revolute rewrite).
    parent, child : str
        Link names.
    lower, upper : float or None
        ``<limit lower upper>`` of a revolute or prismatic joint (rad or m), else None.
    mimic : str or None
        The joint named by ``<mimic joint>``, if any.
    """

    name: str
    type: str
    parent: str
    child: str
    lower: float | None = None
    upper: float | None = None
    mimic: str | None = None


@dataclass(frozen=True)
class UrdfDescription:
    """What cpptp needs to know of a checked URDF.

    Attributes
    ----------
    name : str
        ``<robot name>``.
    links : tuple of str
        Link names in file order.
    joints : Mapping[str, UrdfJoint]
        Joints in file order.
    model_text : str
        The XML handed to Pinocchio: the file itself, or, if it has
        continuous joints, the file with those rewritten as revolute joints
        of range ±CONTINUOUS_JOINT_RANGE.
    """

    name: str
    links: tuple[str, ...]
    joints: Mapping[str, UrdfJoint]
    model_text: str

    @property
    def continuous_joints(self) -> frozenset[str]:
        """Names of the joints of type ``continuous`` (rewritten as revolute in ``model_text``)."""
        return frozenset(j.name for j in self.joints.values() if j.type == "continuous")

    @property
    def moving_joints(self) -> tuple[str, ...]:
        """Names of the revolute, continuous and prismatic joints, in file order."""
        return tuple(j.name for j in self.joints.values() if j.type in _MOVING)


def read_urdf(text: str, source: str) -> UrdfDescription:
    """Parse and check URDF text.

    Parameters
    ----------
    text : str
        The URDF document.
    source : str
        Where it came from, for messages, e.g. ``"path 'arm.urdf'"``.

    Raises
    ------
    cpptp.errors.ModelFileError
        The XML is malformed, or an element is missing, duplicated, refers to
        a link that does not exist, has an attribute that is not a number, or
        a link's inertial is not physical.  The message names the file, the
        link or joint and the tag or attribute.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelFileError(f"{source}: not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise ModelFileError(f"{source}: the root element is <{root.tag}>, a URDF's is <robot>")
    links = _read_links(root, source)
    joints = _read_joints(root, source, links)
    _check_tree(source, links, joints)
    model_text = text
    continuous = [el for el in root.findall("joint") if el.get("type") == "continuous"]
    if continuous:
        for el in continuous:
            el.set("type", "revolute")
            limit = el.find("limit")
            if limit is None:  # the URDF spec allows a continuous joint without <limit>
                limit = ET.SubElement(el, "limit", {"effort": "0", "velocity": "0"})
            for attribute in ("effort", "velocity"):  # optional for continuous, required for revolute
                limit.set(attribute, limit.get(attribute, "0"))
            limit.set("lower", repr(-CONTINUOUS_JOINT_RANGE))
            limit.set("upper", repr(CONTINUOUS_JOINT_RANGE))
        model_text = ET.tostring(root, encoding="unicode")
    return UrdfDescription(str(root.get("name", "")), tuple(links), MappingProxyType(joints), model_text)


# -- elements ------------------------------------------------------------------------------

def _floats(el: ET.Element, attribute: str, count: int, where: str,
            default: float | list[float] | None = None) -> Any:
    """``count`` numbers from ``el``'s attribute (``default`` if it is absent)."""
    raw = el.get(attribute)
    if raw is None:
        if default is None:
            raise ModelFileError(f"{where}: <{el.tag}> has no {attribute!r} attribute")
        return default
    parts = raw.split()
    # Pinocchio's URDF parser reads each number whole (boost::lexical_cast): it refuses what
    # Python's float() takes beside the number, the underscores of "1_0" and, in a one-number
    # attribute, surrounding blanks, and then builds the link without it (massless).
    try:
        values = [float(p) for p in parts if "_" not in p]
    except ValueError:
        values = []
    if len(values) != len(parts) or len(values) != count or (count == 1 and raw != raw.strip()):
        what = "a number" if count == 1 else f"{count} numbers"
        raise ModelFileError(f"{where}: <{el.tag} {attribute}={raw!r}> must be {what}")
    for v in values:
        if not math.isfinite(v):
            raise ModelFileError(f"{where}: <{el.tag} {attribute}={raw!r}> is not finite")
    return values[0] if count == 1 else values


def _nonnegative(el: ET.Element, attribute: str, value: float, where: str) -> None:
    """A joint's ``<limit effort|velocity>``: the URDF gives magnitudes, so at least 0."""
    if value < 0.0:
        unit = "N m (N for a prismatic joint)" if attribute == "effort" else "rad/s (m/s for a prismatic joint)"
        raise ModelFileError(f"{where}: <{el.tag} {attribute}={el.get(attribute)!r}> must be >= 0 {unit}")


def _check_origin(parent: ET.Element, where: str) -> None:
    origin = parent.find("origin")
    if origin is not None:
        _floats(origin, "xyz", 3, where, default=[0.0] * 3)
        _floats(origin, "rpy", 3, where, default=[0.0] * 3)


def _named(el: ET.Element, kind: str, index: int, source: str) -> str:
    name = el.get("name")
    if not name:
        raise ModelFileError(f"{source}: {kind} number {index} (counting from 0) has no 'name' attribute")
    return name


def _read_links(root: ET.Element, source: str) -> list[str]:
    names: list[str] = []
    for index, el in enumerate(root.findall("link")):
        name = _named(el, "<link>", index, source)
        if name in names:
            raise ModelFileError(f"{source}: link {name!r} is defined twice")
        names.append(name)
        inertial = el.find("inertial")
        if inertial is not None:
            _check_inertial(inertial, f"{source}: link {name!r}")
    if not names:
        raise ModelFileError(f"{source}: the URDF has no <link>")
    return names


def _check_inertial(inertial: ET.Element, where: str) -> None:
    """Mass > 0 and a physical inertia tensor, or a massless placeholder (mass 0, inertia 0)."""
    _check_origin(inertial, f"{where} <inertial>")
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise ModelFileError(f"{where}: <inertial> has no <mass>")
    mass = _floats(mass_el, "value", 1, f"{where} <inertial>")
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise ModelFileError(f"{where}: <inertial> has no <inertia>")
    xx, xy, xz, yy, yz, zz = (_floats(inertia_el, key, 1, f"{where} <inertial>") for key in _INERTIA_KEYS)
    tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    zero_tensor = not tensor.any()
    if mass < 0.0 or (mass == 0.0 and not zero_tensor):
        hint = " (a massless link has mass 0 and a zero <inertia>, or no <inertial>)" if mass == 0.0 else ""
        raise ModelFileError(f"{where}: <mass value={mass!r}> must be > 0{hint}")
    if zero_tensor:  # massless placeholder (mass 0), or a point mass: both physical
        return
    moments = np.linalg.eigvalsh(tensor)
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] <= 0.0:
        raise ModelFileError(
            f"{where}: <inertia> (kg m²) is not positive definite: its principal moments are {shown}")
    shortfall = moments[2] - moments[0] - moments[1]
    if shortfall > INERTIA_TRIANGLE_RTOL * moments.sum():
        raise ModelFileError(
            f"{where}: <inertia> (kg m²) is not that of a rigid body: its principal moments {shown} "
            f"break the triangle inequality I1 + I2 >= I3 by {shortfall:.3g}")


def _read_joints(root: ET.Element, source: str, links: list[str]) -> dict[str, UrdfJoint]:
    joints: dict[str, UrdfJoint] = {}
    link_set = set(links)
    for index, el in enumerate(root.findall("joint")):
        name = _named(el, "<joint>", index, source)
        where = f"{source}: joint {name!r}"
        if name in joints:
            raise ModelFileError(f"{where} is defined twice")
        kind = el.get("type")
        if kind is None:
            raise ModelFileError(f"{where}: <joint> has no 'type' attribute")
        if kind not in _JOINT_TYPES:
            raise ModelFileError(f"{where}: type {kind!r} is not a URDF joint type "
                                 f"({', '.join(_JOINT_TYPES)})")
        if kind in ("floating", "planar"):
            raise ModelFileError(f"{where}: type {kind!r} is not supported: cpptp robots are serial "
                                 "chains of revolute, continuous, prismatic and fixed joints")
        ends: list[str] = []
        for tag in ("parent", "child"):
            end = el.find(tag)
            link = None if end is None else end.get("link")
            if not link:
                raise ModelFileError(f"{where}: <{tag} link=...> is missing")
            if link not in link_set:
                raise ModelFileError(f"{where}: <{tag} link={link!r}> is not a link of the URDF")
            ends.append(link)
        _check_origin(el, where)
        lower = upper = None
        if kind in _MOVING:
            axis_el = el.find("axis")
            if axis_el is not None:
                axis = _floats(axis_el, "xyz", 3, where, default=[1.0, 0.0, 0.0])
                if not any(axis):
                    raise ModelFileError(f"{where}: <axis xyz={axis_el.get('xyz')!r}> must not be zero")
            limit = el.find("limit")
            if limit is None and kind != "continuous":
                raise ModelFileError(f"{where}: a {kind} joint needs <limit lower upper effort velocity>")
            if limit is not None:
                if kind != "continuous":
                    # urdfdom requires effort and velocity; lower and upper default to 0
                    for attribute in ("effort", "velocity"):
                        _nonnegative(limit, attribute, _floats(limit, attribute, 1, where), where)
                    lower = _floats(limit, "lower", 1, where, default=0.0)
                    upper = _floats(limit, "upper", 1, where, default=0.0)
                else:
                    for attribute in ("effort", "velocity"):
                        _nonnegative(limit, attribute, _floats(limit, attribute, 1, where, default=0.0), where)
        mimic_el = el.find("mimic")
        mimic = None
        if mimic_el is not None:
            mimic = mimic_el.get("joint")
            if not mimic:
                raise ModelFileError(f"{where}: <mimic> has no 'joint' attribute")
        joints[name] = UrdfJoint(name, kind, ends[0], ends[1], lower, upper, mimic)
    for j in joints.values():
        if j.mimic is not None and j.mimic not in joints:
            raise ModelFileError(f"{source}: joint {j.name!r}: <mimic joint={j.mimic!r}> is not a joint of the URDF")
    return joints


def _check_tree(source: str, links: list[str], joints: Mapping[str, UrdfJoint]) -> None:
    parent_of: dict[str, str] = {}
    for j in joints.values():
        if j.child in parent_of:
            raise ModelFileError(f"{source}: link {j.child!r} is the child of two joints, "
                                 f"{parent_of[j.child]!r} and {j.name!r}")
        parent_of[j.child] = j.name
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        shown = ", ".join(repr(r) for r in roots[:8]) or "none (a loop)"
        raise ModelFileError(f"{source}: a URDF has one root link (child of no joint), this one has {shown}")
