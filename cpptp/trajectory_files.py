"""Trajectory files: CSV, JSON and NPZ readers and writers, and the atomic write.

Every writer goes through :func:`atomic_write` (:mod:`cpptp.file_writes`: a
temporary file in the target's folder, renamed over it), so a failed write leaves nothing behind, and
the file gets the mode an ordinary ``open`` would give it.  Each format keeps
the trajectory's ``source``, joint names, robot name and period
(:mod:`cpptp.trajectory_formats`); the CSV in comment lines after the samples
(``# source = "<json string>"``, ``# robot = ...``, ``# period = ...``), so that
line 1 stays the header; a file without them reads as source ``"file"``, with
no joint names, robot or period.  A JSON file may also be a ROS 2
JointTrajectory (:func:`cpptp.trajectory_formats.joint_trajectory`).

A file to read may come from anyone: the readers decide on what it declares
before they read its contents.  A CSV or JSON file is refused on its size
(``os.stat``) where reading it could not fit in memory; an NPZ archive on the
unpacked sizes its directory declares, then on the shapes and dtypes in its
arrays' ``.npy`` headers (a trajectory's, within memory), and ``t`` is read
and checked before the other arrays are unpacked.
"""

from __future__ import annotations

import json
import math
import os
import sys
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path as FsPath
from typing import Any

import numpy as np
from numpy.lib import format as npy_format
from numpy.typing import ArrayLike, NDArray

from .errors import CpptpValueError, TrajectoryFileError
from .memory import format_bytes, memory_guard
from .validation import finite_array
# handed on: the command's figures and tables write through cpptp.trajectory_files.atomic_write too
from .file_writes import atomic_write
from .trajectory_formats import (KEYS, UNITS, Metadata, check_declared_period, column_names, from_joint_trajectory,
                                 is_joint_trajectory, parse_header)

#: The last lines of a CSV written by cpptp: ``# <key> = <JSON value>``, the source first.
CSV_SOURCE_PREFIX = "# source = "
#: The facts a CSV's comment lines carry, and the :class:`Metadata` field each fills.
CSV_FACTS = {"source": "source", "robot": "robot_name", "period": "period"}

_KEYS = KEYS

#: Peak memory of ``Trajectory.load`` per byte of a JSON file, bytes: measured 3.2 on a file
#: cpptp wrote, up to 25 on one made to take the most (``[{}, {}, ...]``), by
#: benchmarks/file_memory.py; with a margin.  A file is refused on its size before it is read.
JSON_BYTES_PER_FILE_BYTE = 32
#: The same for a CSV file: measured 2.5 (cpptp's), up to 12 (rows ``0,0,0,0,0``).
CSV_BYTES_PER_FILE_BYTE = 16
#: Peak memory of ``Trajectory.load`` of an NPZ file per byte of its arrays as float64 (the
#: shapes their headers declare), bytes: measured 2.1, float64 and int32 arrays alike.
NPZ_BYTES_PER_ARRAY_BYTE = 3

#: What a reader returns: the arrays ``[t, q, qd, qdd, tau]`` and what the file says about them.
Contents = tuple[list[NDArray[np.float64]], Metadata]
#: A file path: ``str`` or ``os.PathLike``.
FilePath = str | os.PathLike[str]


def _file_error(name: str, what: str) -> TrajectoryFileError:
    return TrajectoryFileError(f"trajectory file {name!r}: {what}")


def check_times(t: object) -> NDArray[np.float64]:
    """A trajectory's sample times: finite, at least 2, from ``t[0] = 0``, strictly increasing.

    Parameters
    ----------
    t : array_like, shape (K,)
        Sample times, s.

    Returns
    -------
    ndarray, shape (K,)
        ``t`` as float64.

    Raises
    ------
    cpptp.errors.CpptpValueError
        Naming the first sample that breaks a rule, and its value.
    """
    times = finite_array("t", t, (None,))
    if times.size < 2:
        raise CpptpValueError(f"a trajectory needs at least 2 samples, got {times.size}")
    if times[0] != 0.0:
        raise CpptpValueError(f"t must start at 0, got t[0] = {float(times[0])!r}")
    if np.any(np.diff(times) <= 0):
        i = int(np.argmax(np.diff(times) <= 0))
        raise CpptpValueError(f"t must increase: t[{i}] = {float(times[i])!r}, "
                              f"t[{i + 1}] = {float(times[i + 1])!r}")
    return times


def _guard(name: str, when: str, label: str, value: object, items: float, bytes_per_item: float,
           what: str) -> None:
    """:func:`memory_guard` of the file ``name``: its error names the file and says what was refused."""
    try:
        memory_guard(label, value, items, bytes_per_item, what, error=TrajectoryFileError)
    except TrajectoryFileError as exc:
        raise _file_error(name, f"refused {when}: {exc}") from None


def _guard_file_size(name: str, bytes_per_byte: float, what: str) -> None:
    """Refuse a file whose reading (``bytes_per_byte`` per byte of it) cannot fit in memory."""
    size = os.stat(name).st_size
    _guard(name, "before reading it", "size", size, size, bytes_per_byte, f"bytes of {what}")


def _npz_member(archive: zipfile.ZipFile, key: str) -> zipfile.ZipInfo | None:
    """The member of ``archive`` that ``np.load`` reads as ``key`` (``key.npy``, else ``key``), or None."""
    for member in (f"{key}.npy", key):
        try:
            return archive.getinfo(member)
        except KeyError:
            pass
    return None


#: What an ``.npy`` header declares: the array's shape and dtype.
Header = tuple[tuple[int, ...], np.dtype[Any]]


def _npy_header(name: str, archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> Header:
    """Shape and dtype an ``.npy`` member declares, read from its header alone (a few hundred bytes).

    Refuses a member that is not an ``.npy`` array or whose data would be
    longer than the member's declared unpacked size.
    """
    with archive.open(info) as f:
        try:
            version = npy_format.read_magic(f)
            if version == (1, 0):
                shape, _, dtype = npy_format.read_array_header_1_0(f)
            elif version == (2, 0):
                shape, _, dtype = npy_format.read_array_header_2_0(f)
            else:
                raise ValueError(f"format version {version}, not 1.0 or 2.0")
            if any(size < 0 for size in shape):
                raise ValueError(f"negative size in its shape {shape}")
        except ValueError as exc:
            raise _file_error(name, f"member {info.filename!r} is not a NumPy array (.npy): {exc}") from None
        header = f.tell()
    data = math.prod(shape) * dtype.itemsize
    if data > info.file_size - header:
        raise _file_error(name, f"member {info.filename!r} declares shape {shape} of {dtype} "
                                f"({format_bytes(data)}) but holds {format_bytes(info.file_size - header)}: "
                                f"truncated or corrupted")
    return shape, dtype


def _check_npz_headers(name: str, headers: Mapping[str, Header]) -> None:
    """Refuse, from the headers alone, arrays no trajectory has: ``t`` (K,), the others (K, n) of numbers."""
    strings = {"source": (), "robot": (), "joint_names": (headers["q"][0][-1:]), "units": (len(_KEYS),)}
    for key, (shape, dtype) in headers.items():
        if key in strings:
            if dtype.kind != "U" or shape != strings[key]:
                raise _file_error(name, f"array {key!r} has shape {shape} and dtype {dtype}; expected "
                                        f"strings (shape {strings[key]}, dtype <U)")
        elif key == "period":
            if dtype.kind != "f" or shape != ():
                raise _file_error(name, f"array 'period' has shape {shape} and dtype {dtype}; expected a "
                                        f"number of seconds (shape (), float)")
        elif dtype.kind not in "biuf":
            raise _file_error(name, f"array {key!r} has dtype {dtype}; a trajectory's arrays are real numbers")
    t_shape, q_shape = headers["t"][0], headers["q"][0]
    if len(t_shape) != 1:
        raise _file_error(name, f"array 't' has shape {t_shape}; expected (K,), one time per sample")
    if len(q_shape) != 2 or q_shape[0] != t_shape[0]:
        raise _file_error(name, f"array 'q' has shape {q_shape}; expected (K, n) = ({t_shape[0]}, n), "
                                f"a row per sample of 't'")
    for key in ("qd", "qdd", "tau"):
        if headers[key][0] != q_shape:
            raise _file_error(name, f"array {key!r} has shape {headers[key][0]}; expected {q_shape}, "
                                    f"the shape of 'q'")


def _read_npz(name: str) -> Contents:
    """The arrays of an NPZ file, refused on the sizes and shapes it declares before any is unpacked."""
    try:
        with zipfile.ZipFile(name) as archive:
            keys = [*_KEYS, *NPZ_FACTS]
            members = {key: _npz_member(archive, key) for key in keys}
            missing = [k for k in _KEYS if members[k] is None]
            if missing:
                has = sorted(n[:-4] if n.endswith(".npy") else n for n in archive.namelist())
                raise _file_error(name, f"missing arrays {missing} (has {has})")
            infos = {key: info for key, info in members.items() if info is not None}
            unpacked = sum(info.file_size for info in infos.values())
            # What the archive's directory declares, before a byte is unpacked ...
            _guard(name, "before unpacking it", "declared unpacked size", unpacked, unpacked, 1.0, "bytes")
            # ... then what the arrays' headers declare (the first few hundred bytes of each member).
            headers = {key: _npy_header(name, archive, info) for key, info in infos.items()}
            _check_npz_headers(name, headers)
            as_float = sum(math.prod(shape) * max(dtype.itemsize, 8) for shape, dtype in headers.values())
            _guard(name, "before unpacking it", "declared arrays", {k: shape for k, (shape, _) in headers.items()},
                   as_float, NPZ_BYTES_PER_ARRAY_BYTE, "bytes of float64 arrays")
            arrays = {}
            for key, info in infos.items():     # t first: K numbers that can refuse the rest unread
                with archive.open(info) as f:
                    arrays[key] = npy_format.read_array(f, allow_pickle=False)
                if key == "t":
                    try:
                        check_times(arrays["t"])
                    except CpptpValueError as exc:
                        raise _file_error(name, f"{exc} (the other arrays were not unpacked)") from None
    except (RuntimeError, NotImplementedError) as exc:
        # zipfile's words for an encrypted member or a compression it cannot unpack.
        raise _file_error(name, f"member cannot be unpacked: {exc}") from None
    times = arrays["t"]
    try:
        _check_units(arrays["units"].tolist() if "units" in arrays else None)
        period = check_declared_period(float(arrays["period"]) if "period" in arrays else None, times)
    except ValueError as exc:
        raise _file_error(name, str(exc)) from None
    facts = Metadata(source=str(arrays["source"]) if "source" in arrays else "file",
                     joint_names=tuple(arrays["joint_names"].tolist()) if "joint_names" in arrays else None,
                     robot_name=str(arrays["robot"]) if "robot" in arrays else None, period=period)
    return [arrays[k] for k in _KEYS], facts


#: The NPZ members beside the arrays: what they say about them.
NPZ_FACTS = ("source", "joint_names", "robot", "period", "units")


def _check_units(units: object) -> None:
    """Refuse a file's ``units`` (a list in :data:`KEYS` order, or a mapping) other than cpptp's."""
    if units is None:
        return
    if isinstance(units, list) and len(units) == len(_KEYS):
        units = dict(zip(_KEYS, units))
    if not isinstance(units, dict) or units != dict(UNITS):
        raise ValueError(f"units = {str(units)[:120]}, but cpptp reads {dict(UNITS)} (convert the file)")


def _read_json(name: str) -> Contents:
    _guard_file_size(name, JSON_BYTES_PER_FILE_BYTE, "JSON")
    with open(name, encoding="utf-8") as f:
        try:
            doc = json.load(f)
        except json.JSONDecodeError as exc:
            raise _file_error(name, f"not valid JSON ({exc})") from None
        except RecursionError:
            # Python's JSON reader recurses once per level and stops at the recursion limit, at once.
            raise _file_error(name, f"nested deeper than Python's JSON reader goes ({sys.getrecursionlimit()} "
                                    f"levels); a trajectory nests 3: an object of arrays of rows") from None
    if not isinstance(doc, dict):
        raise _file_error(name, f"expected a JSON object with keys {list(_KEYS)}, got a {type(doc).__name__}")
    if is_joint_trajectory(doc):
        try:
            arrays, joint_names = from_joint_trajectory(doc)
        except ValueError as exc:
            raise _file_error(name, f"a ROS JointTrajectory, but {exc}") from None
        return arrays, Metadata(source="ros", joint_names=joint_names)
    missing = [k for k in _KEYS if k not in doc]
    if missing:
        raise _file_error(name, f"missing keys {missing} (has {sorted(doc)}); a ROS JointTrajectory has "
                                f"'joint_names' and 'points'")
    arrays = [finite_array(k, doc[k]) for k in _KEYS]
    source = doc.get("source", "file")
    robot = doc.get("robot")
    if robot is not None and not isinstance(robot, str):
        raise _file_error(name, f"robot = {str(robot)[:60]} must be a string or null")
    try:
        _check_units(doc.get("units"))
        times = finite_array("t", doc["t"])
        period = check_declared_period(doc.get("period"), times) if times.ndim == 1 and times.size > 1 else None
    except ValueError as exc:
        raise _file_error(name, str(exc)) from None
    names = doc.get("joint_names")
    return arrays, Metadata(source=source if isinstance(source, str) else "file",
                            joint_names=None if names is None else tuple(names) if isinstance(names, list) else names,
                            robot_name=robot, period=period)


def _read_csv(name: str) -> Contents:
    _guard_file_size(name, CSV_BYTES_PER_FILE_BYTE, "CSV")
    with open(name, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        body = f.read()
    try:
        n, joint_names = parse_header(header)
    except ValueError as exc:
        raise _file_error(name, str(exc)) from None
    rows = [line for line in body.splitlines() if line.strip()]
    facts = _csv_facts(name, rows)
    data = np.empty((len(rows), len(header)))
    for i, line in enumerate(rows):
        cells = line.split(",")
        if len(cells) != len(header):
            raise _file_error(name, f"line {i + 2} has {len(cells)} values, the header {len(header)}")
        try:
            data[i] = [float(c) for c in cells]
        except ValueError:
            raise _file_error(name, f"line {i + 2} is not numeric: {line[:60]!r}") from None
    blocks = [data[:, 1 + i * n:1 + (i + 1) * n] for i in range(4)]
    period = facts.pop("period", None)
    if period is not None and data.shape[0] > 1:
        try:
            period = check_declared_period(period, data[:, 0])
        except ValueError as exc:
            raise _file_error(name, f"comment line: {exc}") from None
    return [data[:, 0], *blocks], Metadata(joint_names=joint_names, period=period, **facts)


def _csv_facts(name: str, rows: list[str]) -> dict[str, Any]:
    """The facts of a CSV's closing comment lines ``# <key> = <JSON>``, removed from ``rows``.

    Keys other than :data:`CSV_FACTS` are skipped (a later cpptp may write more).
    """
    facts: dict[str, Any] = {}
    while rows and rows[-1].startswith("#"):
        line = rows.pop()
        key, sep, text = line[1:].partition("=")
        key = key.strip()
        if not sep or not key:
            raise _file_error(name, f"comment line {line[:60]!r} is not '# <key> = <JSON value>'")
        try:
            value = json.loads(text)
        except json.JSONDecodeError as exc:
            raise _file_error(name, f"comment line: the {key} after '# {key} = ' is not JSON ({exc})") from None
        if key in ("source", "robot") and not isinstance(value, str):
            raise _file_error(name, f"comment line: the {key} must be a JSON string, got {text.strip()[:60]!r}")
        if key in CSV_FACTS:
            facts[CSV_FACTS[key]] = value
    return facts


def write_csv(path: FilePath, facts: Metadata, data: ArrayLike) -> None:
    """The samples as CSV: the header line (:func:`column_names`), one row per sample (17 digits), the facts.

    ``data`` has shape (K, 1 + 4 n): ``t, q, qd, qdd, tau`` side by side.
    """
    n = (np.shape(data)[1] - 1) // 4
    names = column_names(n, facts.joint_names)
    lines = [CSV_SOURCE_PREFIX + json.dumps(facts.source)]
    if facts.robot_name is not None:
        lines.append(f"# robot = {json.dumps(facts.robot_name)}")
    if facts.period is not None:
        lines.append(f"# period = {facts.period!r}")
    atomic_write(path, lambda f: np.savetxt(f, data, delimiter=",", header=",".join(names), comments="",
                                             footer="\n".join(lines), fmt="%.17g"), "csv")


def write_json(path: FilePath, doc: Mapping[str, Any]) -> None:
    """``doc`` (lists of floats and the source) as JSON."""
    atomic_write(path, lambda f: f.write(json.dumps(doc).encode()), "json")


def write_npz(path: FilePath, arrays: Mapping[str, Any]) -> None:
    """``arrays`` as an uncompressed NumPy ``.npz`` archive."""
    atomic_write(path, lambda f: np.savez(f, **arrays), "npz")


def reader(name: str) -> Callable[[str], Contents]:
    """The reader for the file ``name`` by its suffix: returns ``([t, q, qd, qdd, tau], source)``."""
    readers = {".npz": _read_npz, ".json": _read_json, ".csv": _read_csv}
    suffix = FsPath(name).suffix.lower()
    if suffix not in readers:
        raise TrajectoryFileError(
            f"unknown trajectory file type {suffix!r} of {name!r}: use .csv, .json or .npz")
    return readers[suffix]


#: What a broken file raises inside NumPy, json or zipfile.
READ_ERRORS = (OSError, ValueError, KeyError, IndexError, TypeError, EOFError, zipfile.BadZipFile)
