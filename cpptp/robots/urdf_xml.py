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

The file is parsed once: Pinocchio is handed the serialisation of the very
tree checked here (``UrdfDescription.model_text``), not the file's text, so
that the two parsers cannot read a name differently (Python's XML parser
turns a tab or a line break inside an attribute into a blank, Pinocchio's
keeps it).  A file that declares a DTD is refused: Pinocchio's parser does
not expand entities, so ``name="&jn;"`` would name one joint here and
another in the model.

Nothing here imports Pinocchio.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from xml.parsers import expat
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
        The XML handed to Pinocchio: the tree checked here, serialised, with
        continuous joints rewritten as revolute joints of range
        ±CONTINUOUS_JOINT_RANGE.
    link_masses : Mapping[str, float]
        ``<inertial><mass value>`` of each link, kg (0 for a link without
        ``<inertial>``), in file order.
    """

    name: str
    links: tuple[str, ...]
    joints: Mapping[str, UrdfJoint]
    model_text: str
    link_masses: Mapping[str, float]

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
        The XML is malformed or declares a DTD, or an element is missing,
        duplicated, refers to a link that does not exist, has an attribute
        that is not a number, or a link's inertial is not physical.  The
        message names the file, the link or joint and the tag or attribute.
    """
    _refuse_dtd(text, source)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelFileError(f"{source}: not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise ModelFileError(f"{source}: the root element is <{root.tag}>, a URDF's is <robot>")
    link_masses = _read_links(root, source)
    links = list(link_masses)
    joints = _read_joints(root, source, links)
    _check_tree(source, links, joints)
    for el in root.findall("joint"):
        if el.get("type") == "continuous":
            el.set("type", "revolute")
            limit = el.find("limit")
            if limit is None:  # the URDF spec allows a continuous joint without <limit>
                limit = ET.SubElement(el, "limit", {"effort": "0", "velocity": "0"})
            for attribute in ("effort", "velocity"):  # optional for continuous, required for revolute
                limit.set(attribute, limit.get(attribute, "0"))
            limit.set("lower", repr(-CONTINUOUS_JOINT_RANGE))
            limit.set("upper", repr(CONTINUOUS_JOINT_RANGE))
    model_text = ET.tostring(root, encoding="unicode")
    return UrdfDescription(str(root.get("name", "")), tuple(links), MappingProxyType(joints), model_text,
                           MappingProxyType(link_masses))


class _Prolog(Exception):
    """Raised by :func:`_refuse_dtd`'s handlers to stop reading: the prolog has been seen."""


def _refuse_dtd(text: str, source: str) -> None:
    """Refuse a document with a ``<!DOCTYPE>``; reads only up to the root element's start tag.

    Python's parser expands the entities of an internal DTD subset,
    Pinocchio's does not (``name="&jn;"`` stays ``&jn;``), so the checks and
    the model would read two different robots; a chain of entities can also
    grow a small file into gigabytes.  URDF files have no use for a DTD.
    """
    doctype: list[str] = []

    def on_doctype(name: str, system_id: str | None, public_id: str | None, has_internal_subset: int) -> None:
        doctype.append(str(name))
        raise _Prolog

    def on_start(name: str, attributes: object) -> None:
        raise _Prolog

    parser = expat.ParserCreate()
    parser.StartDoctypeDeclHandler = on_doctype
    parser.StartElementHandler = on_start
    try:
        parser.Parse(text, True)
    except (_Prolog, expat.ExpatError):  # a malformed prolog is reported by the full parse
        pass
    if doctype:
        raise ModelFileError(
            f"{source}: the URDF declares a DTD (<!DOCTYPE {doctype[0]} ...>); Pinocchio's URDF parser "
            "does not expand its entities, so the model would differ from the file: remove the "
            "<!DOCTYPE> and write the entities out")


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
    # Pinocchio's URDF parser reads each number whole, in the C locale: it refuses what Python's
    # float() takes beside the number, the underscores of "1_0", digits other than ASCII ones
    # ("４", "١") and, in a one-number attribute, surrounding blanks, and then builds the link
    # without it (massless).
    try:
        values = [float(p) for p in parts if "_" not in p and p.isascii()]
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


def _read_links(root: ET.Element, source: str) -> dict[str, float]:
    """``{link name: mass in kg}`` in file order (0 for a link without ``<inertial>``)."""
    masses: dict[str, float] = {}
    for index, el in enumerate(root.findall("link")):
        name = _named(el, "<link>", index, source)
        if name in masses:
            raise ModelFileError(f"{source}: link {name!r} is defined twice")
        inertial = el.find("inertial")
        masses[name] = 0.0 if inertial is None else _check_inertial(inertial, f"{source}: link {name!r}")
    if not masses:
        raise ModelFileError(f"{source}: the URDF has no <link>")
    return masses


def _check_inertial(inertial: ET.Element, where: str) -> float:
    """Mass > 0 and a physical inertia tensor, or a massless placeholder (mass 0, inertia 0); returns the mass, kg."""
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
        return float(mass)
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
    return float(mass)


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
    # One root and one parent per link still allows a loop beside the tree (b -> c -> b);
    # Pinocchio builds the tree and drops the loop's links and joints without a word.
    parent_link = {j.child: j.parent for j in joints.values()}
    reached = {roots[0]}
    for start in links:
        walk: list[str] = []
        link = start
        while link not in reached:
            if link in walk:
                shown = ", ".join(repr(name) for name in walk[walk.index(link):][:8])
                raise ModelFileError(f"{source}: links {shown} form a loop of joints that does not "
                                     f"reach the root link {roots[0]!r}")
            walk.append(link)
            link = parent_link[link]
        reached.update(walk)
