"""The work cell of a task file: its ``[[obstacles]]`` tables and its ``[scene]`` table.

::

    [scene]
    safety_distance = 0.02          # m, every link from every obstacle (default 0)
    srdf = "cell.srdf"              # optional: <disable_collisions> pairs, with self_collision = true
    self_collision = false          # check the links against each other (default: cpptp.scene.Scene's)

    [[obstacles]]
    type = "box"                    # "box", "sphere", "cylinder", "capsule" or "mesh"
    name = "fixture"
    size = [0.2, 0.3, 0.4]          # m; sphere: radius; cylinder, capsule: radius, length
    position = [-0.6, -0.1, 0.15]   # m, in the robot's base frame
    rpy = [0.0, 0.0, 0.0]           # rad (not for a sphere)

A mesh obstacle names its ``file`` (``.stl``, ``.obj``, ``.dae``) and may
give ``scale``.  The fields are those of :class:`cpptp.scene.Box`,
:class:`~cpptp.scene.Sphere`, :class:`~cpptp.scene.Cylinder`,
:class:`~cpptp.scene.Capsule` and :class:`~cpptp.scene.Mesh`.

A task file is untrusted input (docs/cli.md, "What a task file can make cpptp
do"): the files it names for the cell, a mesh or an SRDF, must lie in the
task file's folder or below it (relative names, resolved from that folder,
symbolic links followed; absolute names and names that leave the folder are
refused), end in an allowed suffix and be at most :data:`MAX_MESH_BYTES` or
:data:`MAX_SRDF_BYTES` long; an SRDF with a DTD is refused, as a URDF is.
Every failure is a :class:`~cpptp.tasks.TaskFileError` naming the key
(``obstacles[2].size``), the value and the file.
"""

from __future__ import annotations

import enum
import math
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any, NoReturn

from ..keywords import checked_keywords
from .task import TaskFileError

if TYPE_CHECKING:
    from ..scene import Obstacle, Scene

__all__ = ["ObstacleKind", "scene_fields", "cell_file", "OBSTACLE_KEYS", "SCENE_KEYS", "MAX_OBSTACLES", "MAX_MESH_BYTES",
           "MAX_SRDF_BYTES", "MESH_SUFFIXES", "SRDF_SUFFIXES"]

#: The most ``[[obstacles]]`` a task file may list: each adds a collision pair per link, and
#: every clearance check evaluates every pair at every sample.
MAX_OBSTACLES = 1000
#: The largest mesh file a task file may name, bytes (coal builds a bounding-volume tree of it).
MAX_MESH_BYTES = 64 * 2**20
#: The largest SRDF file a task file may name, bytes.
MAX_SRDF_BYTES = 2**20
#: The suffixes of the mesh files a task file may name (compared in lower case).
MESH_SUFFIXES = (".stl", ".obj", ".dae")
#: The suffixes of the SRDF files a task file may name.
SRDF_SUFFIXES = (".srdf",)
#: The keys of ``[scene]``.
SCENE_KEYS = frozenset({"srdf", "safety_distance", "self_collision"})


class ObstacleKind(enum.Enum):
    """The ``type`` of an ``[[obstacles]]`` table: which :mod:`cpptp.scene` obstacle it builds."""

    BOX = "box"
    SPHERE = "sphere"
    CYLINDER = "cylinder"
    CAPSULE = "capsule"
    MESH = "mesh"


class _Field(enum.Enum):
    """How one key of an obstacle table is checked."""

    VECTOR = "a list of 3 numbers"            # position, m; rpy, rad
    POSITIVE_VECTOR = "a list of 3 numbers > 0"
    POSITIVE = "a number > 0"
    NAME = "a non-empty string"
    FILE = "a file name"


#: Per kind: every key (after ``type``) with its check, and the required ones.
OBSTACLE_KEYS: dict[ObstacleKind, dict[str, _Field]] = {
    ObstacleKind.BOX: {"size": _Field.POSITIVE_VECTOR, "position": _Field.VECTOR, "rpy": _Field.VECTOR,
                       "name": _Field.NAME},
    ObstacleKind.SPHERE: {"radius": _Field.POSITIVE, "position": _Field.VECTOR, "name": _Field.NAME},
    ObstacleKind.CYLINDER: {"radius": _Field.POSITIVE, "length": _Field.POSITIVE, "position": _Field.VECTOR,
                            "rpy": _Field.VECTOR, "name": _Field.NAME},
    ObstacleKind.CAPSULE: {"radius": _Field.POSITIVE, "length": _Field.POSITIVE, "position": _Field.VECTOR,
                           "rpy": _Field.VECTOR, "name": _Field.NAME},
    ObstacleKind.MESH: {"file": _Field.FILE, "position": _Field.VECTOR, "rpy": _Field.VECTOR,
                        "scale": _Field.POSITIVE_VECTOR, "name": _Field.NAME},
}
_REQUIRED = {ObstacleKind.BOX: ("size", "position"), ObstacleKind.SPHERE: ("radius", "position"),
             ObstacleKind.CYLINDER: ("radius", "length", "position"),
             ObstacleKind.CAPSULE: ("radius", "length", "position"), ObstacleKind.MESH: ("file",)}
_UNITS = {"size": "m", "position": "m", "rpy": "rad", "radius": "m", "length": "m", "scale": ""}


def _fail(source: str, key: str, value: object, why: str) -> NoReturn:
    raise TaskFileError(f"{source}: {key} = {value!r} {why}")


def _is_number(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


@checked_keywords
def cell_file(source: str, key: str, value: object, suffixes: tuple[str, ...], max_bytes: int) -> str:
    """The file ``key = value`` names, resolved from the task file's folder and checked (see the module).

    ``source`` is the task file (``"<mapping>"``: names are resolved from
    the current folder, and must stay in it).  Returns the resolved path.
    """
    if not isinstance(value, str) or not value:
        _fail(source, key, value, "must be a file name relative to the task file's folder")
    name = FsPath(value)
    if name.is_absolute():
        _fail(source, key, value, "must be relative to the task file's folder (a task file names no file "
                                  "outside it)")
    folder = (FsPath(".") if source == "<mapping>" else FsPath(source).parent).resolve()
    path = (folder / name).resolve()
    if not path.is_relative_to(folder):
        _fail(source, key, value, f"leaves the task file's folder {str(folder)!r} (resolved: {str(path)!r}); a "
                                  "task file names no file outside it")
    if name.suffix.lower() not in suffixes or path.suffix.lower() not in suffixes:
        _fail(source, key, value, f"must end in {' or '.join(suffixes)}")
    if not path.is_file():
        _fail(source, key, value, f"is not a file (looked for {str(path)!r})")
    size = path.stat().st_size
    if size > max_bytes:
        _fail(source, key, value, f"is {size} bytes; a task file's {key.rpartition('.')[2]} may be at most "
                                  f"{max_bytes} bytes")
    return str(path)


def _srdf(source: str, value: object) -> str:
    """``scene.srdf``, checked as :func:`cell_file`, and refused where it holds a DTD (as a URDF is)."""
    path = cell_file(source, "scene.srdf", value, SRDF_SUFFIXES, MAX_SRDF_BYTES)
    head = FsPath(path).read_bytes().upper()
    if b"<!DOCTYPE" in head or b"<!ENTITY" in head:
        _fail(source, "scene.srdf", value, "holds a DTD (<!DOCTYPE or <!ENTITY); an SRDF has no use for one")
    return path


def _value(source: str, key: str, value: Any, kind: _Field) -> Any:
    """``key = value`` of an obstacle table, checked as ``kind``; a vector as a tuple of floats."""
    unit = _UNITS.get(key.rpartition(".")[2], "")
    unit_text = f" ({unit})" if unit else ""
    if kind in (_Field.VECTOR, _Field.POSITIVE_VECTOR):
        if not (isinstance(value, list) and len(value) == 3 and all(_is_number(v) for v in value)):
            _fail(source, key, value, f"must be {kind.value}{unit_text}")
        if kind is _Field.POSITIVE_VECTOR and min(value) <= 0:
            _fail(source, key, value, f"must have every entry > 0{unit_text}")
        return tuple(float(v) for v in value)
    if kind is _Field.POSITIVE:
        if not _is_number(value) or value <= 0:
            _fail(source, key, value, f"must be a finite number > 0{unit_text}")
        return float(value)
    if kind is _Field.NAME:
        if not isinstance(value, str) or not value:
            _fail(source, key, value, "must be a non-empty string")
        return value
    return cell_file(source, key, value, MESH_SUFFIXES, MAX_MESH_BYTES)


def _obstacle(source: str, index: int, table: object) -> Obstacle:
    """The obstacle of ``obstacles[index]``."""
    from .. import scene

    where = f"obstacles[{index}]"
    if not isinstance(table, dict):
        _fail(source, where, table, "must be a table ([[obstacles]])")
    raw = table.get("type")
    kinds = [k.value for k in ObstacleKind]
    if raw is None:
        raise TaskFileError(f"{source}: {where}.type is required: one of {kinds}")
    try:
        kind = ObstacleKind(raw)
    except ValueError:
        _fail(source, f"{where}.type", raw, f"is not one of {kinds}")
    fields = OBSTACLE_KEYS[kind]
    unknown = sorted(set(table) - set(fields) - {"type"})
    if unknown:
        raise TaskFileError(f"{source}: unknown key '{where}.{unknown[0]}' for type = {kind.value!r}; allowed: "
                            f"{sorted(set(fields) | {'type'})}")
    missing = [key for key in _REQUIRED[kind] if key not in table]
    if missing:
        raise TaskFileError(f"{source}: {where}.{missing[0]} is required for type = {kind.value!r}")
    # the file last: every cheap check first, and no file touched for a table that is refused anyway
    keys = sorted((key for key in fields if key in table), key=lambda key: fields[key] is _Field.FILE)
    values = {key: _value(source, f"{where}.{key}", table[key], fields[key]) for key in keys}
    cls = {ObstacleKind.BOX: scene.Box, ObstacleKind.SPHERE: scene.Sphere, ObstacleKind.CYLINDER: scene.Cylinder,
           ObstacleKind.CAPSULE: scene.Capsule, ObstacleKind.MESH: scene.Mesh}[kind]
    try:
        obstacle: Obstacle = cls(**values)
    except scene.SceneError as exc:
        # what the reader's checks leave to the class: a mesh coal cannot read
        raise TaskFileError(f"{source}: {where}: {exc}") from exc
    return obstacle


@checked_keywords
def scene_fields(data: dict[str, Any], source: str) -> dict[str, Any]:
    """The Task fields of ``[[obstacles]]`` and ``[scene]``: ``scene`` (a cpptp.scene.Scene or None) and
    ``safety_distance`` (m).

    ``data`` is the task file's mapping, ``source`` the file (for the
    messages and the folder its cell files are resolved from).
    """
    settings = data.get("scene", {})
    if not isinstance(settings, dict):
        _fail(source, "scene", settings, "must be a table")
    unknown = sorted(set(settings) - SCENE_KEYS)
    if unknown:
        raise TaskFileError(f"{source}: unknown key 'scene.{unknown[0]}' in [scene]; allowed: {sorted(SCENE_KEYS)}")
    tables = data.get("obstacles", [])
    if not isinstance(tables, list):
        _fail(source, "obstacles", tables, "must be an array of tables ([[obstacles]])")
    if len(tables) > MAX_OBSTACLES:
        raise TaskFileError(f"{source}: obstacles lists {len(tables)} obstacles; a task file may list at most "
                            f"{MAX_OBSTACLES}")
    safety = settings.get("safety_distance", 0.0)
    if not _is_number(safety) or safety < 0:
        _fail(source, "scene.safety_distance", safety, "must be a finite number >= 0 (m)")
    self_collision = settings.get("self_collision")
    if self_collision is not None and not isinstance(self_collision, bool):
        _fail(source, "scene.self_collision", self_collision, "must be true or false")
    if "srdf" in settings and self_collision is not True:
        _fail(source, "scene.srdf", settings["srdf"], "names self-collision pairs to leave out, but the links are "
                                                      "not checked against each other: set scene.self_collision = "
                                                      "true")
    obstacles = [_obstacle(source, i, table) for i, table in enumerate(tables)]
    if not obstacles and not self_collision:
        if settings:
            raise TaskFileError(f"{source}: [scene] is set, but the task has no [[obstacles]] and "
                                "scene.self_collision is not true: the scene has nothing to check")
        return dict(scene=None, safety_distance=0.0)
    from .. import scene     # here: a task without a cell is read without loading coal

    srdf = _srdf(source, settings["srdf"]) if "srdf" in settings else None
    try:
        cell: Scene = scene.Scene(obstacles, srdf=srdf, self_collision=self_collision)
    except scene.SceneError as exc:     # two obstacles of one name: "obstacles[1]: name 'a' is used twice"
        raise TaskFileError(f"{source}: {exc}") from exc
    return dict(scene=cell, safety_distance=float(safety))
