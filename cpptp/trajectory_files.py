"""Trajectory files: CSV, JSON and NPZ readers and writers, and the atomic write.

Every writer goes through :func:`atomic_write` (a temporary file in the
target's folder, renamed over it), so a failed write leaves nothing behind, and
the file gets the mode an ordinary ``open`` would give it.  Each format keeps
the trajectory's ``source``; the CSV in a last comment line
``# source = "<json string>"`` (after the samples, so that line 1 stays the
header; a file without that line reads as ``"file"``).
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path as FsPath
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import validation as check
from .validation import finite_array
from .errors import TrajectoryFileError

#: The last line of a CSV written by cpptp, before the JSON-quoted source.
CSV_SOURCE_PREFIX = "# source = "
#: Mode of a new file before the umask, as ``open(..., "w")`` creates it.
NEW_FILE_MODE = 0o666
#: Suffix of each format (lower case, as :func:`reader` compares).
SUFFIXES = {"csv": ".csv", "json": ".json", "npz": ".npz"}

_KEYS = ("t", "q", "qd", "qdd", "tau")

#: What a reader returns: the arrays ``[t, q, qd, qdd, tau]`` and the trajectory's source.
Contents = tuple[list[NDArray[np.float64]], str]
#: A file path: ``str`` or ``os.PathLike``.
FilePath = str | os.PathLike[str]


def _file_error(name: str, what: str) -> TrajectoryFileError:
    return TrajectoryFileError(f"trajectory file {name!r}: {what}")


def _read_npz(name: str) -> Contents:
    # The file is opened here, not by np.load, so that it is closed when the archive is bad.
    with open(name, "rb") as f, np.load(f, allow_pickle=False) as z:
        missing = [k for k in _KEYS if k not in z.files]
        if missing:
            raise _file_error(name, f"missing arrays {missing} (has {sorted(z.files)})")
        arrays = [np.array(z[k]) for k in _KEYS]
        source = str(z["source"]) if "source" in z.files else "file"
    return arrays, source


def _read_json(name: str) -> Contents:
    with open(name, encoding="utf-8") as f:
        try:
            doc = json.load(f)
        except json.JSONDecodeError as exc:
            raise _file_error(name, f"not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise _file_error(name, f"expected a JSON object with keys {list(_KEYS)}, got a {type(doc).__name__}")
    missing = [k for k in _KEYS if k not in doc]
    if missing:
        raise _file_error(name, f"missing keys {missing} (has {sorted(doc)})")
    arrays = [finite_array(k, doc[k]) for k in _KEYS]
    source = doc.get("source", "file")
    return arrays, source if isinstance(source, str) else "file"


def _read_csv(name: str) -> Contents:
    with open(name, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        body = f.read()
    if len(header) < 5 or (len(header) - 1) % 4:
        raise _file_error(name, f"header has {len(header)} columns {header[:6]}...; expected "
                                f"1 + 4 n: t, q0.., qd0.., qdd0.., tau0..")
    n = (len(header) - 1) // 4
    expected = ["t"] + [f"{key}{k}" for key in ("q", "qd", "qdd", "tau") for k in range(n)]
    if header != expected:
        wrong = next(i for i, (h, e) in enumerate(zip(header, expected)) if h != e)
        raise _file_error(name, f"header column {wrong} is {header[wrong]!r}, expected {expected[wrong]!r} "
                                f"(header must be {','.join(expected)})")
    rows = [line for line in body.splitlines() if line.strip()]
    source = "file"
    if rows and rows[-1].startswith(CSV_SOURCE_PREFIX):
        text = rows.pop()[len(CSV_SOURCE_PREFIX):]
        try:
            source = json.loads(text)
        except json.JSONDecodeError as exc:
            raise _file_error(name, f"last line: the source after {CSV_SOURCE_PREFIX!r} is not a JSON "
                                    f"string ({exc})") from None
        if not isinstance(source, str):
            raise _file_error(name, f"last line: the source must be a JSON string, got {text[:60]!r}")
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
    return [data[:, 0], *blocks], source


def _new_file_mode(target: FsPath) -> int:
    """The mode ``open(target, "w")`` would leave: the existing file's, else 0o666 less the umask."""
    try:
        return stat.S_IMODE(os.stat(target).st_mode)
    except OSError:
        pass
    return NEW_FILE_MODE & ~_umask()


def _umask() -> int:
    """The process's umask: from /proc on Linux (no change), else by setting it and back."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    # os.umask can only be read by setting it (briefly, for every thread); set it straight back.
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write(path: FilePath, writer: Callable[[IO[bytes]], object], kind: str | None = None) -> None:
    """Write to a temporary file next to ``path`` and rename: nothing half-written.

    ``mkstemp`` creates the temporary file with mode 0600; before the rename it
    gets the mode an ordinary ``open`` would give ``path`` (the existing file's,
    else ``0o666 & ~umask``).  ``kind`` (``"csv"``, ``"json"``, ``"npz"``): the
    name must carry that format's suffix (see :func:`check_suffix`).
    """
    target = FsPath(check.file_path("path", path, error=TrajectoryFileError))
    if not target.parent.is_dir():
        raise TrajectoryFileError(f"path {str(target)!r}: folder {str(target.parent)!r} does not exist")
    if target.is_dir():
        raise TrajectoryFileError(f"path {str(target)!r} is a folder, not a file name")
    if kind is not None:
        check_suffix(target, kind)
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=target.suffix)
    except OSError as exc:
        raise TrajectoryFileError(f"path {str(target)!r}: cannot write in its folder: {exc}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            writer(f)
        os.chmod(tmp, _new_file_mode(target))
        os.replace(tmp, target)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise TrajectoryFileError(f"path {str(target)!r}: cannot write: {exc}") from None
        raise


def check_suffix(path: FilePath, kind: str) -> None:
    """Refuse writing format ``kind`` to a name that ``Trajectory.load`` would not read back as it."""
    name = check.file_path("path", path, error=TrajectoryFileError)
    suffix = FsPath(name).suffix
    want = SUFFIXES[kind]
    if suffix.lower() != want:
        raise TrajectoryFileError(
            f"path {name!r} has suffix {suffix!r}, but to_{kind} writes {kind.upper()}: "
            f"Trajectory.load reads a file by its suffix, so name it *{want}")


def write_csv(path: FilePath, source: str, names: Sequence[str], data: ArrayLike) -> None:
    """The samples as CSV: the header line, one row per sample (17 digits), the source line."""
    atomic_write(path, lambda f: np.savetxt(f, data, delimiter=",", header=",".join(names), comments="",
                                             footer=CSV_SOURCE_PREFIX + json.dumps(source), fmt="%.17g"), "csv")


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
