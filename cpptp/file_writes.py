"""Writing a file whole or not at all: :func:`atomic_write`, and the suffix each trajectory format needs.

A temporary file in the target's folder, renamed over it, so that a failed
write leaves nothing behind; it gets the mode an ordinary ``open`` would give
the target.  :mod:`cpptp.trajectory_files` and the command's figures and
tables write through it.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import IO

from . import validation as check
from .errors import TrajectoryFileError

__all__ = ["NEW_FILE_MODE", "SUFFIXES", "atomic_write", "check_suffix"]

#: Mode of a new file before the umask, as ``open(..., "w")`` creates it.
NEW_FILE_MODE = 0o666
#: Suffix of each trajectory format (lower case, as ``cpptp.trajectory_files.reader`` compares).
SUFFIXES = {"csv": ".csv", "json": ".json", "npz": ".npz"}
#: A file path: ``str`` or ``os.PathLike``.
FilePath = str | os.PathLike[str]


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
