"""What a batch runs: :class:`BatchTask`, a task with the key that says whether a table already holds it.

A task file from anyone is data: it is read and checked here (in the
process that plans the batch), and a file that cannot be read or checked
is a task that fails, an error row, not the end of the batch.  The key is
the SHA-256 of the task file's bytes, of the files it names (its URDF, the
cell's SRDF and mesh files: :func:`named_files`), the cpptp version and any
grid overrides, so that an edited file, another cpptp or another grid runs
again and an unchanged one is skipped.  The files a URDF names in turn (its
own meshes) are not in the key.  A batch run with another replay
step than :data:`cpptp.compare.REPLAY_DT`, or none (``--no-replay``), keys
each task by the key and that setting (:meth:`BatchTask.for_replay`): its
rows are other rows (``replay_error`` empty without a replay), so a table
never takes them for the default run's, and the default keys stay those of
tables written before the setting was part of the key.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import stat
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from .. import validation as check
from ..compare import REPLAY_DT
from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..tasks import Task, TaskFileError, parse_task
from ..trajectory_files import FilePath

__all__ = ["BatchTask", "task_files", "task_key", "cpptp_version"]

#: The largest grid override (the command's ``--grid`` bound), intervals.
MAX_GRID = 10**6
#: The suffix of the task files a folder given to :func:`task_files` contributes.
TASK_SUFFIX = ".toml"


@checked_keywords
def cpptp_version() -> str:
    """The installed cpptp's version (part of every task key: another cpptp may give other rows)."""
    try:
        return metadata.version("cpptp")
    except metadata.PackageNotFoundError:      # run from a source tree that was never installed
        return "unknown"


def named_files(task: Task) -> list[Path]:
    """The files ``task`` names beyond itself, in a fixed order: its URDF, the scene's SRDF and URDF,
    and its mesh obstacles' files (each path as the task resolved it)."""
    files: list[Path] = [] if task.urdf is None else [Path(task.urdf)]
    scene = task.scene
    if scene is not None:
        files += [Path(f) for f in (scene.srdf, scene.urdf) if f is not None]
        files += [Path(f) for f in (getattr(o, "file", None) for o in scene.obstacles) if f is not None]
    return files


#: The largest named file whose bytes a key holds (the largest mesh a task file may name); a larger
#: one enters the key by its size alone.
MAX_HASHED_BYTES = 64 * 2**20
#: Bytes read at a time while hashing a named file.
_HASH_CHUNK = 2**20


def _files_digest(files: Iterable[Path]) -> bytes:
    """What the key takes of ``files``: the SHA-256 of each one's bytes, in order; not their paths, so
    that a folder of tasks and their files keeps its keys where it moves.  Only a regular file of at
    most :data:`MAX_HASHED_BYTES` is read (a task file may name ``/dev/zero`` or a FIFO: its task
    fails later, as an error row, and planning the batch must not hang on it); anything else enters
    the key as what it is."""
    parts = []
    for path in files:
        try:
            info = os.stat(path)
            if not stat.S_ISREG(info.st_mode):
                digest = "not a regular file"
            elif info.st_size > MAX_HASHED_BYTES:
                digest = f"{info.st_size} bytes, not hashed"
            else:
                h = hashlib.sha256()
                with open(path, "rb") as f:
                    for chunk in iter(lambda: f.read(_HASH_CHUNK), b""):
                        h.update(chunk)
                        if f.tell() > MAX_HASHED_BYTES:      # grown since the stat
                            break
                digest = h.hexdigest()
        except OSError as exc:
            digest = f"unreadable: {type(exc).__name__}"
        parts.append(f"\0file {digest}".encode())
    return b"".join(parts)


@checked_keywords
def task_key(content: bytes, overrides: Mapping[str, Any] | None = None) -> str:
    """The hex SHA-256 of ``content``, the cpptp version and the grid ``overrides``.

    ``content`` is what identifies the task: :class:`BatchTask` passes the task file's bytes
    followed by the digests of the files it names (:func:`named_files`)."""
    h = hashlib.sha256()
    h.update(content)
    h.update(b"\0cpptp " + cpptp_version().encode())
    h.update(b"\0" + json.dumps(dict(overrides or {}), sort_keys=True).encode())
    return h.hexdigest()


@checked_keywords
@dataclass(frozen=True, eq=False)
class BatchTask:
    """One task of a batch, checked and keyed before any work.

    Attributes
    ----------
    name : str
        The task's ``name`` (:data:`cpptp.tasks.TASK_NAME`); the file's stem where the file could not be read.
    key : str
        :func:`task_key` of its content and the files it names: a table row with this key is this
        task, done.
    source : str
        The file, or a description of a task made in memory.
    task : Task or None
        The task, None where it could not be read (then ``error`` says why).
    error : str
        Why the task could not be read (``""`` where it was).
    """

    name: str
    key: str
    source: str
    task: Task | None
    error: str = ""

    def for_replay(self, replay_dt: float | None) -> BatchTask:
        """This task keyed for a batch whose replay step is ``replay_dt`` s (None: no replay).

        At the default step (:data:`cpptp.compare.REPLAY_DT`) it is this task, its key unchanged;
        else the key is the SHA-256 of this key and ``replay_dt``, so that rows made with another
        replay setting are another task's, run again rather than skipped or mixed in.
        """
        if replay_dt is not None and not isinstance(replay_dt, bool) and replay_dt == REPLAY_DT:
            return self
        h = hashlib.sha256(self.key.encode())
        h.update(b"\0replay_dt " + json.dumps(replay_dt).encode())
        return dataclasses.replace(self, key=h.hexdigest())

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], source: str) -> BatchTask:
        """The task of a TOML-shaped mapping (what a task file parses to), keyed by its canonical JSON."""
        content = json.dumps(data, sort_keys=True).encode()
        return cls._checked(content, str(data.get("name", source)), source, lambda: parse_task(dict(data), source))

    @classmethod
    def from_file(cls, path: FilePath, overrides: Mapping[str, Any] | None = None) -> BatchTask:
        """The task in file ``path``, with the ``overrides`` of its fields (``grid``, ``final_grid``) applied."""
        from ..tasks import load_task

        path = Path(path)
        try:
            content = path.read_bytes()
        except OSError as exc:
            content = f"unreadable {path}: {exc}".encode()
        changes = dict(overrides or {})

        def read() -> Task:
            task = load_task(path)
            return dataclasses.replace(task, **changes) if changes else task

        return cls._checked(content, path.stem, str(path), read, changes)

    @classmethod
    def _checked(cls, content: bytes, fallback_name: str, source: str, read: Callable[[], Task],
                 overrides: Mapping[str, Any] | None = None) -> BatchTask:
        """The task ``read()`` gives, keyed by ``content`` and the files it names; where it raises bad
        input, a task that failed (keyed by ``content``)."""
        try:
            task = read()
        except (TaskFileError, CpptpValueError, OSError) as exc:
            return cls(name=fallback_name, key=task_key(content, overrides), source=source, task=None,
                       error=f"{type(exc).__name__}: {exc}")
        return cls(name=task.name, key=task_key(content + _files_digest(named_files(task)), overrides),
                   source=source, task=task)


@checked_keywords
def task_files(paths: Iterable[FilePath], grid: int | None = None, final_grid: int | None = None) -> list[BatchTask]:
    """The tasks of ``paths``: task files, and the ``*.toml`` files of folders (sorted, not recursive).

    Parameters
    ----------
    paths : iterable of str or os.PathLike
        Task files and folders of task files.
    grid, final_grid : int, optional
        Replace every task's ``dp.grid`` (the PtP search's) and ``dp.final_grid`` (part of the key).

    Raises
    ------
    CpptpValueError
        A path that is neither a file nor a folder, or a folder without task files.
    """
    overrides = {k: check.integer(k, v, lower=2, upper=MAX_GRID) for k, v in (("grid", grid), ("final_grid", final_grid))
                 if v is not None}
    found: list[BatchTask] = []
    for raw in paths:
        if isinstance(raw, bytes) or not isinstance(raw, (str, os.PathLike)):
            raise CpptpValueError(f"paths: {raw!r} is not a file path (str or os.PathLike)")
        path = Path(raw)
        if path.is_dir():
            files = sorted(p for p in path.iterdir() if p.suffix == TASK_SUFFIX and p.is_file())
            if not files:
                raise CpptpValueError(f"paths: folder {str(path)!r} holds no task files (*{TASK_SUFFIX})")
            found += [BatchTask.from_file(p, overrides) for p in files]
        elif path.is_file():
            found.append(BatchTask.from_file(path, overrides))
        else:
            raise CpptpValueError(f"paths: {str(path)!r} is neither a task file nor a folder")
    return found
