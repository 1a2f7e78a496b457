"""The ``--out`` folder of one run: staged beside it, moved into place whole, described by its manifest.

A run writes every file into a hidden staging folder beside ``--out``
(``.NAME.XXXXXXXX.partial``), writes ``summary.json`` last with the manifest
of the others (``files``: name, size in bytes and SHA-256 of each), and only
then renames the staging folder to ``--out``.  A rename within one file
system is atomic, so ``--out`` holds either a whole run or what it held
before: a crash, a full disk or Ctrl-C during the writes leaves no mix of two
runs and no file that the manifest does not describe.  Two runs into one
folder at once each stage apart; without ``--overwrite`` the second to finish
is refused, with it the last one wins, whole.

An existing ``--out`` that holds files is refused before any work, unless
``--overwrite`` is given; then it is replaced as a whole, never file by file.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import threading
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import CpptpError, TrajectoryFileError
from ..interrupts import raise_if_interrupted
from .output import CliInputError, json_ready

__all__ = ["MANIFEST", "OutputFolder", "OutputFolderError", "FileWriter", "discard_staging"]

#: The file of every ``--out`` folder that describes the run and lists the others.
MANIFEST = "summary.json"

#: A file to write into the folder: its name and the function that writes it at a given path.
FileWriter = tuple[str, Callable[[Path], None]]

#: How often a run with ``--overwrite`` tries again where another run replaced the folder in between.
_MOVE_ATTEMPTS = 8


class OutputFolderError(CpptpError):
    """The files of a run could not be written or moved into place (disk full, permissions); none were."""


class _Staging:
    """A staging folder; its writes and its removal exclude each other, so that removal is final."""

    _lock = threading.Lock()
    _open: set[_Staging] = set()

    def __init__(self, parent: Path, name: str) -> None:
        # a fresh name, made with the mode (umask applied) that ``--out`` gets: mkdtemp would give 0o700
        self.path = parent / f".{name}.{uuid.uuid4().hex[:8]}.partial"
        self.path.mkdir(mode=0o777)
        self.closed = False
        with self._lock:
            self._open.add(self)

    def write(self, name: str, writer: Callable[[Path], None]) -> None:
        with self._lock:
            if self.closed:            # discarded by the command's Ctrl-C handling
                raise KeyboardInterrupt
            writer(self.path / name)

    def commit(self, move: Callable[[Path], None]) -> None:
        with self._lock:
            if self.closed:
                raise KeyboardInterrupt
            raise_if_interrupted()
            move(self.path)
            self.closed = True
            self._open.discard(self)

    def discard(self) -> None:
        with self._lock:
            self._discard()

    def _discard(self) -> None:
        self.closed = True
        shutil.rmtree(self.path, ignore_errors=True)
        self._open.discard(self)

    @classmethod
    def discard_all(cls) -> None:
        with cls._lock:
            for staging in list(cls._open):
                staging._discard()


def discard_staging() -> None:
    """Remove every staging folder still open (the command was interrupted); later writes to them fail."""
    _Staging.discard_all()


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class OutputFolder:
    """The ``--out`` folder ``out`` of one run, checked before the run does any work.

    Parameters
    ----------
    out : str
        The folder (made with its parents where missing).
    overwrite : bool
        Replace an existing folder that holds files (else it is refused).

    Raises
    ------
    CliInputError
        ``out`` is a file, lies under a file, holds files without
        ``overwrite``, or its parent cannot be written.
    """

    def __init__(self, out: str, overwrite: bool) -> None:
        self.out, self.overwrite = out, overwrite
        self.path = Path(out).absolute()
        if self.path.exists() and not self.path.is_dir():
            raise CliInputError(f"--out {out!r} is a file, not a folder")
        held = list(self.path.iterdir()) if self.path.is_dir() and not overwrite else []
        if held:
            raise CliInputError(f"--out {out!r} already holds {len(held)} files or folders (an earlier run?); "
                                "give --overwrite to replace the folder as a whole, or name another")
        ancestor = self.path.parent
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise CliInputError(f"--out {out!r}: {str(ancestor)!r} is a file, not a folder")
        if not os.access(ancestor, os.W_OK | os.X_OK):
            raise CliInputError(f"--out {out!r}: cannot write in {str(ancestor)!r} (permission denied)")

    def publish(self, files: list[FileWriter], summary: dict[str, Any]) -> list[str]:
        """Write ``files`` and :data:`MANIFEST` (``summary`` plus the manifest) and move them into place.

        Returns the paths of the files now under ``--out``, the manifest last.
        Nothing is left under ``--out`` or beside it where any write fails
        (:class:`OutputFolderError`) or the run is interrupted.
        """
        names = [name for name, _ in files]
        if MANIFEST in names or len(set(names)) != len(names):
            raise CliInputError(f"--out: two files of this run would share a name: {sorted(names)}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            staging = _Staging(self.path.parent, self.path.name)
        except OSError as exc:
            raise CliInputError(f"--out {self.out!r}: cannot make a folder beside it: {exc.strerror}") from None
        try:
            for name, write in files:
                staging.write(name, write)
            manifest = {name: {"bytes": (staging.path / name).stat().st_size,
                               "sha256": _digest(staging.path / name)} for name in names}
            text = json.dumps(json_ready({**summary, "files": manifest}), indent=1, allow_nan=False)

            def write_manifest(path: Path) -> None:
                path.write_text(text, encoding="utf-8")

            staging.write(MANIFEST, write_manifest)
            staging.commit(self._move_into_place)
        except (OSError, TrajectoryFileError) as exc:
            staging.discard()
            raise OutputFolderError(f"--out {self.out!r}: cannot write the run's files ({exc}); nothing was "
                                    "written there") from None
        except BaseException:
            staging.discard()
            raise
        return [str(Path(self.out) / name) for name in names + [MANIFEST]]

    def _move_into_place(self, staging: Path) -> None:
        """Rename ``staging`` to the folder; with ``overwrite``, the old folder goes aside first and then away."""
        for _ in range(_MOVE_ATTEMPTS):
            try:
                os.rename(staging, self.path)       # atomic where the folder is missing or empty
                return
            except OSError as exc:
                if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                    raise
            if not self.overwrite:
                raise CliInputError(f"--out {self.out!r} got files while this run worked (another run into "
                                    "the same folder?); this run wrote nothing there; give --overwrite to "
                                    "replace it")
            aside = self.path.with_name(f".{self.path.name}.old-{uuid.uuid4().hex[:8]}")
            try:
                os.rename(self.path, aside)
            except FileNotFoundError:           # another run moved it aside in between
                continue
            try:
                os.rename(staging, self.path)
            except OSError as exc:
                if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                    raise
                continue                        # another run moved its own in between: try again
            finally:
                shutil.rmtree(aside, ignore_errors=True)
            return
        raise OutputFolderError(f"--out {self.out!r}: other runs kept replacing the folder; this run wrote "
                                "nothing there")
