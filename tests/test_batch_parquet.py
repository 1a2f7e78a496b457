"""The Parquet copy of a batch's table (issue 18): the CSV's rows with typed columns, whole, renamed into place.

The tasks are the seed arm's straight-path DP with small grids (about a
second each), and task files that are not tasks (error rows, no work).
Every cell of the copy is compared with the CSV file's text, read by
:func:`cpptp.batch.read_table`: a float as ``repr`` writes it, a null as
the empty cell.
"""

from __future__ import annotations

import sys

import pytest

from test_batch import _task_file
from cpptp.batch import PARQUET, TABLE, TABLE_COLUMNS, BatchTableError, parquet_types, read_table, run
from cpptp.batch import runner as batch_runner

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

#: The columns that are numbers: each a float column of the copy, whatever the rows hold.
NUMBERS = {"duration", "search_duration", "cost", "energy", "control_energy", "robot_time", "timing.build",
           "timing.setup", "timing.solve", "timing.total", "guess_time", "end_to_end_time", "audit_worst",
           "replay_error", "clearance"}


def _as_csv_text(value):
    """A cell of the copy as the CSV file writes it (None: the empty cell)."""
    return "" if value is None else repr(value) if isinstance(value, float) else str(value)


def _copy_is_the_table(out):
    """The copy's rows, each cell as the CSV's text, equal the table's; and its columns have their types."""
    copy = pq.read_table(out / PARQUET)
    assert copy.column_names == list(TABLE_COLUMNS)
    types = {f.name: f.type for f in copy.schema}
    assert all(types[c] == pa.float64() for c in NUMBERS), types
    assert all(types[c] == pa.string() for c in ("task", "method", "status", "solver_status", "message",
                                                 "batch_key")), types
    assert types["ok"] == pa.bool_() and all(types[c] == pa.int64() for c in ("solves", "iterations",
                                                                              "batch_rows")), types
    assert {c: str(t) for c, t in types.items()} == parquet_types()
    rows = [{c: _as_csv_text(v) for c, v in r.items()} for r in copy.to_pylist()]
    assert rows == read_table(out / TABLE)
    return copy


def _not_a_task(folder, name):
    path = folder / f"{name}.toml"
    path.write_text("name = \n")
    return path


def test_the_copy_holds_the_tables_rows_with_typed_columns(tmp_path):
    files = [_not_a_task(tmp_path, "broken"), _task_file(tmp_path, "arm0"), _task_file(tmp_path, "arm1")]
    # without a replay and without a scene: replay_error and clearance are empty in every row
    result = run(files, out=tmp_path / "out", replay_dt=None)
    assert result.parquet == tmp_path / "out" / PARQUET and len(result.rows) == 3
    copy = _copy_is_the_table(tmp_path / "out")
    assert copy.column("replay_error").null_count == copy.column("clearance").null_count == 3
    assert copy.column("status").to_pylist() == ["failed", "ok", "ok"]
    assert copy.column("ok").to_pylist() == [False, True, True]
    durations = copy.column("duration").to_pylist()
    assert durations[0] is None and all(0.5 < d < 10.0 for d in durations[1:])


def test_a_resumed_batch_rewrites_the_whole_copy_with_the_same_schema(tmp_path):
    broken, arm0 = _not_a_task(tmp_path, "broken"), _task_file(tmp_path, "arm0")
    assert run([broken], out=tmp_path / "out").parquet is not None
    # an error row only: the number columns are all null, and still floats
    first = _copy_is_the_table(tmp_path / "out")
    second = run([broken, arm0], out=tmp_path / "out")
    assert second.skipped == 1 and second.ran == 1
    copy = _copy_is_the_table(tmp_path / "out")
    assert copy.schema == first.schema and copy.column("task").to_pylist() == ["broken", "arm0"]
    assert copy.slice(0, 1).to_pylist() == first.to_pylist()       # the earlier row, as it was


class _Crash(BaseException):
    """Ends a batch in the middle, as Ctrl-C or a killed process does: no code after it runs."""


def test_a_batch_cut_short_leaves_no_copy_behind_the_table(tmp_path, monkeypatch):
    files = [_task_file(tmp_path, f"arm{k}") for k in range(3)]
    run(files[:1], out=tmp_path / "out")
    real = batch_runner.run_task

    def crash_at_arm2(task, *args):
        if task.name == "arm2":
            raise _Crash
        return real(task, *args)

    monkeypatch.setattr(batch_runner, "run_task", crash_at_arm2)
    with pytest.raises(_Crash):
        run(files, out=tmp_path / "out")
    # the table holds arm0 and arm1; a copy with arm0 alone would contradict it: there is none
    assert [r["task"] for r in read_table(tmp_path / "out" / TABLE)] == ["arm0", "arm1"]
    assert not (tmp_path / "out" / PARQUET).exists()
    monkeypatch.setattr(batch_runner, "run_task", real)
    resumed = run(files, out=tmp_path / "out")
    assert resumed.ran == 1 and resumed.skipped == 2
    assert _copy_is_the_table(tmp_path / "out").column("task").to_pylist() == ["arm0", "arm1", "arm2"]


def test_the_copy_is_renamed_into_place_and_a_failed_write_leaves_the_old_one(tmp_path, monkeypatch):
    broken = _not_a_task(tmp_path, "broken")
    run([broken], out=tmp_path / "out")
    old = (tmp_path / "out" / PARQUET).read_bytes()
    real = pq.write_table

    def write_half_then_fail(table, where, **kwargs):
        # while the new copy is being written, the old one is whole where readers look for it
        assert (tmp_path / "out" / PARQUET).read_bytes() == old
        where.write(b"PAR1 half a file")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pq, "write_table", write_half_then_fail)
    again = run([broken], out=tmp_path / "out")
    assert again.parquet is None and again.skipped == 1
    assert any(n.startswith(f"{PARQUET} not written") and "No space left" in n for n in again.notes), again.notes
    assert (tmp_path / "out" / PARQUET).read_bytes() == old
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted([PARQUET, TABLE])      # no temporary file left
    monkeypatch.setattr(pq, "write_table", real)
    assert run([broken], out=tmp_path / "out").parquet is not None


def test_without_pyarrow_the_copy_is_skipped_and_the_extra_named(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)       # import pyarrow now raises ImportError
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    result = run([_not_a_task(tmp_path, "broken")], out=tmp_path / "out")
    assert result.parquet is None and not (tmp_path / "out" / PARQUET).exists()
    assert "pyarrow is not installed (pip install 'cpptp[parquet]')" in result.message


def test_a_folder_or_link_in_place_of_the_copy_is_refused(tmp_path):
    (tmp_path / "out" / PARQUET).mkdir(parents=True)
    with pytest.raises(BatchTableError, match="results.parquet.*link or a folder"):
        run([], out=tmp_path / "out")
