"""The table of a batch on disk: ``results.csv``, whole tasks appended, a torn tail dropped on reading.

Why appends and not one rename per update: a rename rewrites the whole
table for every finished task, which is quadratic in the batch (a batch of
10⁵ tasks would rewrite 10⁵ times up to ~100 MB).  An append writes only the
new rows, once; what it needs is a reader that never takes a half-written
task for a finished one:

- Every row is one line: a cell's line breaks are written as spaces.
- A task's rows (one per method) are written by one ``write`` of whole lines
  and ``fsync``-ed before the next task's; each row carries the task's key
  (``batch_key``) and its number of rows (``batch_rows``).
- :func:`read_table` keeps a task only where all its rows are there, whole:
  a last line without its line break (a write cut by a crash or by
  ``os._exit`` after Ctrl-C) and a task with fewer rows than ``batch_rows``
  are dropped.  :meth:`ResultTable.open` cuts the file back to its whole
  rows (one atomic rename) before it appends again, so a torn tail never
  merges with a new row.

The columns are :data:`cpptp.compare.COLUMNS` and :data:`BATCH_COLUMNS`.

The Parquet copy (:data:`PARQUET`, :func:`write_parquet`) is the whole
table, rewritten at the end of a batch and renamed into place.  Its
columns have one type whatever the rows hold (:func:`parquet_types`): a
column that no row fills (``clearance`` without a scene, ``replay_error``
without a replay) is still a column of floats, all null, so the copies of
two batches have one schema.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..compare import COLUMNS
from ..errors import CpptpValueError, TrajectoryFileError
from ..keywords import checked_keywords
from ..trajectory_files import atomic_write

__all__ = ["TABLE", "PARQUET", "BATCH_COLUMNS", "TABLE_COLUMNS", "NOT_RUN", "ResultTable", "read_table", "not_run",
           "BatchTableError", "parquet_types", "write_parquet"]

#: The table's file name under a batch's ``--out``.
TABLE = "results.csv"
#: The table's Parquet copy under a batch's ``--out`` (written at the end of a batch where pyarrow is installed).
PARQUET = "results.parquet"
#: The columns a batch adds to :data:`cpptp.compare.COLUMNS`: the task's key and its number of rows.
BATCH_COLUMNS = ("batch_key", "batch_rows")
#: How the message of each row of a task that its executor lost begins (the worker died, the
#: future was cancelled): the task did not fail, it did not run, and a later batch runs it again.
NOT_RUN = "not run: "
#: Every column of the table, in order.
TABLE_COLUMNS = (*COLUMNS, *BATCH_COLUMNS)


class BatchTableError(CpptpValueError):
    """A file named as a batch's table is not one (other columns, a link, a folder)."""


def _header() -> str:
    return ",".join(TABLE_COLUMNS) + "\n"


def _lines(rows: Sequence[Mapping[str, Any]]) -> str:
    """``rows`` as CSV lines of :data:`TABLE_COLUMNS`, line breaks inside cells as spaces."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=TABLE_COLUMNS, lineterminator="\n", extrasaction="raise")
    for row in rows:
        writer.writerow({k: (v.replace("\r", " ").replace("\n", " ") if isinstance(v, str) else v)
                         for k, v in row.items()})
    return buf.getvalue()


def _whole_tasks(text: str) -> Iterator[list[dict[str, str]]]:
    """The tasks of a table's text after its header whose rows are all there and whole, in file order."""
    lines = text.split("\n")
    lines.pop()          # "" after the last line break, or a torn last line without one
    block: list[dict[str, str]] = []
    for fields in csv.reader(lines):
        if len(fields) != len(TABLE_COLUMNS):
            block = []        # not a row of this table (a torn or foreign line): its task is not whole
            continue
        row = dict(zip(TABLE_COLUMNS, fields))
        if block and row["batch_key"] != block[0]["batch_key"]:
            block = []        # a task cut short, followed by another
        block.append(row)
        try:
            complete = len(block) == int(block[0]["batch_rows"])
        except ValueError:
            complete, block = False, []
        if complete:
            yield block
            block = []


@checked_keywords
def read_table(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """The rows of a batch table's whole tasks, as strings by :data:`TABLE_COLUMNS`.

    A task that appears twice (two batches into one folder) is kept once, its first whole rows; a task
    whose executor lost it (:func:`not_run`) gives way to the rows of a later batch that ran it.

    Raises
    ------
    BatchTableError
        The file's header is not this table's.
    """
    path = Path(path)
    text = path.read_bytes().decode("utf-8", errors="replace")
    if not text.startswith(_header()):
        first = text.split("\n", 1)[0][:200]
        raise BatchTableError(f"{str(path)!r} is not a batch table: its header is {first!r}, expected the "
                              f"columns {list(TABLE_COLUMNS)}")
    chosen: dict[str, list[dict[str, str]]] = {}
    for block in _whole_tasks(text[len(_header()):]):
        key = block[0]["batch_key"]
        if key not in chosen or (not_run(chosen[key]) and not not_run(block)):
            chosen.pop(key, None)        # a task its executor lost, run since: its rows where they now stand
            chosen[key] = block
    return [row for block in chosen.values() for row in block]


@checked_keywords
def not_run(rows: Sequence[Mapping[str, Any]]) -> bool:
    """Whether ``rows`` (one task's) say that its executor lost it (:data:`NOT_RUN`): a later batch runs it again."""
    return all(str(r["message"]).startswith(NOT_RUN) for r in rows)


@checked_keywords
class ResultTable:
    """The batch table at ``path``, open for appending whole tasks (see the module's docstring).

    Use :meth:`open`: it makes the file with its header, or cuts an existing
    one back to its whole tasks.  ``ResultTable(None, [])`` keeps its rows in
    memory only.
    """

    def __init__(self, path: Path | None, rows: list[dict[str, str]]) -> None:
        self.path = path
        #: The rows of the whole tasks in the file, as strings (those read at open, then those appended).
        self.rows = rows

    @classmethod
    def open(cls, path: str | os.PathLike[str]) -> ResultTable:
        """The table at ``path``: made (header only) where missing, else read and cut back to whole tasks."""
        path = Path(path)
        if path.is_symlink() or (path.exists() and not path.is_file()):
            raise BatchTableError(f"{str(path)!r} is a link or a folder, not a batch table: a batch writes only "
                                  "plain files under its --out")
        rows = read_table(path) if path.exists() else []
        text = _header() + _lines(rows)
        if not path.exists() or path.read_bytes() != text.encode("utf-8"):
            atomic_write(path, lambda f: f.write(text.encode("utf-8")))
        return cls(path, rows)

    @property
    def done(self) -> set[str]:
        """The keys of the tasks the table holds (those their executor lost aside: they run again)."""
        return {row["batch_key"] for row in self.rows if not row["message"].startswith(NOT_RUN)}

    def append(self, rows: Sequence[Mapping[str, Any]]) -> list[dict[str, str]]:
        """Append one task's ``rows`` (dicts over :data:`TABLE_COLUMNS`) in one write, then ``fsync``.

        Returns them as the strings the file holds.
        """
        text = _lines(rows)
        if self.path is not None:
            self._write(text.encode("utf-8"))
        strings = [dict(zip(TABLE_COLUMNS, fields)) for fields in csv.reader(text.split("\n")[:-1])]
        keys = {row["batch_key"] for row in strings}
        # the rows of a task run again replace those that said its executor had lost it, as read_table does
        self.rows = [row for row in self.rows if row["batch_key"] not in keys] + strings
        return strings

    def _write(self, data: bytes) -> None:
        """``data`` at the end of the file in whole (a loop over short writes), then ``fsync``."""
        assert self.path is not None
        # O_NOFOLLOW: a link put in place of the table since open() is not followed out of --out
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0))
        try:
            written = 0
            while written < len(data):
                written += os.write(fd, data[written:])
            os.fsync(fd)
        finally:
            os.close(fd)


#: The columns of the table that hold text: verbatim in the Parquet copy, ``""`` included.
_TEXT_COLUMNS = ("task", "method", "status", "solver_status", "message", "batch_key")
#: The columns of the table that hold counts (integers in the Parquet copy); ``ok`` is its one boolean.
_COUNT_COLUMNS = ("solves", "iterations", "batch_rows")


@checked_keywords
def parquet_types() -> dict[str, str]:
    """The type of each column of the Parquet copy, by :data:`TABLE_COLUMNS`: its pyarrow type's name.

    ``"string"`` for the text columns (``task``, ``method``, ``status``, ...), ``"bool"`` for ``ok``,
    ``"int64"`` for the counts, ``"double"`` for every other column (durations in s, energies, errors,
    times); an empty number cell (nan, or a row without that measure) is null.
    """
    return {c: "string" if c in _TEXT_COLUMNS else "int64" if c in _COUNT_COLUMNS else "bool" if c == "ok"
            else "double" for c in TABLE_COLUMNS}


def _cell(kind: str, text: str) -> Any:
    """The CSV cell ``text`` as a value of the Parquet type ``kind`` (an empty number: None, null)."""
    if kind == "string":
        return text
    if text == "":
        return None
    if kind == "double":
        return float(text)
    if kind == "int64":
        return int(text)
    return text == "True"


@checked_keywords
def write_parquet(folder: str | os.PathLike[str], rows: Sequence[Mapping[str, str]]) -> tuple[Path | None, str]:
    """Write ``rows`` (the table's strings) as ``folder/results.parquet``, renamed into place.

    Returns the file, or None and why it was not written: pyarrow is not installed
    (``pip install 'cpptp[parquet]'``), or the file could not be written (the folder full,
    not writable); the earlier copy, if any, is then left as it was.
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None, (f"{PARQUET} not written: pyarrow is not installed (pip install 'cpptp[parquet]'); "
                      f"{TABLE} holds the rows")
    types = parquet_types()
    schema = pa.schema([(c, pa.type_for_alias(t)) for c, t in types.items()])
    table = pa.Table.from_arrays([pa.array([_cell(t, r[c]) for r in rows], type=pa.type_for_alias(t))
                                  for c, t in types.items()], schema=schema)
    path = Path(folder) / PARQUET
    try:
        atomic_write(path, lambda f: pq.write_table(table, f))
    except TrajectoryFileError as exc:      # an OSError while writing: the rows are in the CSV all the same
        return None, f"{PARQUET} not written: {exc}; {TABLE} holds the rows"
    return path, ""
