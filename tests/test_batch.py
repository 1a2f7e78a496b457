"""Batches of tasks (issue 18, item 5): the same table on any executor, error rows, resuming, Ctrl-C.

The tasks are small (UR5, DP grid 60 for the PtP search, 200 for the motion
handed out, a few PtP evaluations) so that a batch of a few takes seconds.
Tables are compared cell by cell as the CSV file holds them (durations as
written, so exactly), the wall-time columns aside.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import BrokenExecutor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import pytest

from cli_run import SEED_TASK, run as cli
from cpptp.batch import (PARQUET, TABLE, TABLE_COLUMNS, BatchTableError, BatchTask, ResultTable, random_tasks,
                         read_table, run, task_files, task_key)
from cpptp.batch import runner as batch_runner
from cpptp.compare import COLUMNS

#: The columns that hold wall times: they differ between any two runs.
TIMES = {"robot_time", "timing.build", "timing.setup", "timing.solve", "timing.total", "guess_time",
         "end_to_end_time"}
SMALL = dict(grid=60, final_grid=200, max_evaluations=6)


def _cells(rows):
    """The rows without their wall times, sorted by task and method: what must not depend on the executor."""
    return sorted((tuple((k, v) for k, v in r.items() if k not in TIMES) for r in rows))


@pytest.fixture(scope="module")
def tasks():
    return random_tasks(2, "ur5", seed=5, **SMALL)


@pytest.fixture(scope="module")
def serial(tasks, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "out"
    return run(tasks, out=out)


def test_the_table_has_compare_columns_and_one_row_per_task_and_method(serial, tasks):
    assert tuple(TABLE_COLUMNS[:len(COLUMNS)]) == COLUMNS
    assert [(r["task"], r["method"]) for r in sorted(serial.rows, key=lambda r: (r["task"], r["method"]))] == \
        [(t.name, m) for t in tasks for m in ("dp_initial", "ptp")]
    assert serial.ok and serial.ran == 2 and serial.skipped == 0
    # the rows are real motions, not error rows: finite durations of the order of a UR5 move
    assert all(0.05 < float(r["duration"]) < 10.0 and r["status"] != "failed" for r in serial.rows)
    assert read_table(serial.table) == serial.rows


def test_dask_in_process_cluster_gives_the_serial_table(serial, tasks, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as client:
        on_dask = run(tasks, client, out=tmp_path / "out")
    assert on_dask.ran == 2 and _cells(on_dask.rows) == _cells(serial.rows)
    assert _cells(read_table(tmp_path / "out" / TABLE)) == _cells(serial.rows)


def test_multistart_runs_are_units_of_work_on_dask_and_give_the_serial_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    tasks = random_tasks(1, "ur5", seed=8, methods=["ptp_multistart"], **SMALL)
    serial = run(tasks)
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0") as client:
        with distributed.get_task_stream(client) as stream:
            on_dask = run(tasks, client)
    names = [t["key"] if isinstance(t["key"], str) else t["key"][0] for t in stream.data]
    runs = [n for n in names if n.startswith("run_start")]
    # the initial path and the task's starts (8 by default): one unit of work each, beside the task's
    assert len(runs) == tasks[0].task.starts + 1 and sum(n.startswith("run_task") for n in names) == 1, names
    assert _cells(on_dask.rows) == _cells(serial.rows) and serial.rows[0]["ok"] == "True"


def test_process_pool_gives_the_serial_table(serial, tasks, tmp_path):
    with ProcessPoolExecutor(max_workers=2) as pool:
        parallel = run(tasks, pool, out=tmp_path / "out")
    assert parallel.ran == 2 and _cells(parallel.rows) == _cells(serial.rows)


def test_random_tasks_are_seeded(tasks):
    again = random_tasks(2, "ur5", seed=5, **SMALL)
    other = random_tasks(2, "ur5", seed=6, **SMALL)
    assert [t.key for t in again] == [t.key for t in tasks]
    assert not {t.key for t in other} & {t.key for t in tasks}
    for t in tasks:
        lower, upper = -1.2, 1.2
        assert all(lower <= q <= upper for q in t.task.start["q"] + t.task.goal["q"])


def test_a_task_that_raises_is_an_error_row_and_the_others_go_on(tasks, tmp_path):
    bad_robot = BatchTask.from_mapping({"name": "bad_robot", "robot": {"name": "ur5", "options": {"bogus": 1}},
                                        "start": {"q": [0.0] * 6}, "goal": {"q": [0.5] * 6},
                                        "methods": {"run": ["dp_initial", "ptp"]}}, "<test>")
    (tmp_path / "broken.toml").write_text("name = \n")
    result = run([bad_robot, tmp_path / "broken.toml", tasks[0]], out=tmp_path / "out")
    rows = {(r["task"], r["method"]): r for r in result.rows}
    for method in ("dp_initial", "ptp"):
        row = rows["bad_robot", method]
        assert row["status"] == "failed" and row["ok"] == "False" and "bogus" in row["message"]
    broken = rows["broken", ""]
    assert broken["status"] == "failed" and "not a valid TOML file" in broken["message"]
    assert rows[tasks[0].name, "dp_initial"]["ok"] == "True"
    assert result.failed == 2 and not result.ok and result.ran == 3


class _LosesItsFirstTask(ThreadPoolExecutor):
    """A thread pool whose first task is lost, as a worker that dies: its future raises, the task never ran."""

    def __init__(self):
        super().__init__(max_workers=1)
        self.lost = False

    def submit(self, fn, /, *args, **kwargs):
        if self.lost:
            return super().submit(fn, *args, **kwargs)
        self.lost = True
        future = Future()
        future.set_exception(BrokenExecutor("the worker died"))
        return future


def test_a_task_its_executor_lost_is_run_again_by_the_next_batch(tasks, serial, tmp_path):
    with _LosesItsFirstTask() as pool:
        first = run(tasks, pool, out=tmp_path / "out")
    lost = [r for r in first.rows if r["task"] == tasks[0].name]
    assert [r["status"] for r in lost] == ["failed", "failed"] and first.failed == 1
    assert all(r["message"] == "not run: BrokenExecutor: the worker died" for r in lost)
    second = run(tasks, out=tmp_path / "out")
    assert second.ran == 1 and second.skipped == 1 and second.ok
    # the table holds each task once: the lost task's rows are now those of its run
    assert _cells(read_table(tmp_path / "out" / TABLE)) == _cells(serial.rows) == _cells(second.rows)


def _task_file(folder: Path, name: str, grid: int = 200) -> Path:
    text = SEED_TASK.read_text().replace('name = "seed_arm"', f'name = "{name}"')
    text = text.replace("grid = 300", "grid = 60").replace("final_grid = 1000", f"final_grid = {grid}")
    text = text.replace('run = ["dp_initial", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]', 'run = ["dp_initial"]')
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


def test_a_resumed_batch_runs_only_the_missing_tasks(tmp_path, monkeypatch):
    files = [_task_file(tmp_path, f"arm{k}") for k in range(3)]
    first = run(files[:2], out=tmp_path / "out")
    assert first.ran == 2
    ran = []
    real = batch_runner.run_task
    monkeypatch.setattr(batch_runner, "run_task", lambda task, *a: ran.append(task.name) or real(task, *a))
    second = run(files, out=tmp_path / "out")
    assert ran == ["arm2"] and second.ran == 1 and second.skipped == 2
    assert second.rows[:2] == first.rows          # the earlier rows, timings included, untouched
    # an edited file is another task: it runs again
    _task_file(tmp_path, "arm0", grid=150)
    third = run(files, out=tmp_path / "out")
    assert ran == ["arm2", "arm0"] and third.ran == 1 and len(third.rows) == 4


def test_a_task_whose_urdf_changed_runs_again(tmp_path, monkeypatch):
    """The key holds the bytes of the files a task names (old code: the task file's only, so a batch
    kept the rows of a robot whose limits had changed since)."""
    urdf = Path(__file__).resolve().parents[1] / "cpptp" / "robots" / "models" / "ur5.urdf"
    (tmp_path / "arm.urdf").write_text(urdf.read_text())
    text = (Path(__file__).resolve().parents[1] / "examples" / "tasks" / "ur5_short.toml").read_text()
    text = text.replace('name = "ur5"      #', 'urdf = "arm.urdf"\ntool_frame = "tool0"  #')
    text = text.replace('run = ["dp_initial", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]', 'run = ["dp_initial"]')
    task = tmp_path / "arm.toml"
    task.write_text(text.replace("grid = 300", "grid = 60").replace("final_grid = 1000", "final_grid = 100"))
    ran = []
    real = batch_runner.run_task
    monkeypatch.setattr(batch_runner, "run_task", lambda t, *a: ran.append(t.name) or real(t, *a))
    first = run([task], out=tmp_path / "out")
    assert first.ran == 1 and first.rows[0]["status"] == "ok", first.rows
    assert run([task], out=tmp_path / "out").skipped == 1       # nothing changed: skipped
    # slower joints in the robot file, the task file untouched: another task
    (tmp_path / "arm.urdf").write_text(urdf.read_text().replace('velocity="3.141592653589793"', 'velocity="1.0"'))
    third = run([task], out=tmp_path / "out")
    assert third.ran == 1 and len(ran) == 2 and len(third.rows) == 2
    assert float(third.rows[1]["duration"]) > float(third.rows[0]["duration"])


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_a_task_naming_a_device_is_keyed_without_reading_it_and_fails_as_a_row(tmp_path):
    """A task file may name any path as its URDF: planning the batch stats it and reads only regular
    files (here an endless device, which a plain read would exhaust memory on), and the task fails
    when its robot is built, as an error row."""
    text = (Path(__file__).resolve().parents[1] / "examples" / "tasks" / "ur5_short.toml").read_text()
    text = text.replace('name = "ur5"      #', 'urdf = "/dev/zero"\ntool_frame = "tool0"  #')
    task = tmp_path / "zero.toml"
    task.write_text(text)
    (planned,) = task_files([task])
    assert planned.task is not None and planned.error == ""
    result = run([planned], out=tmp_path / "out")
    assert result.rows and {row["status"] for row in result.rows} == {"failed"}, result.rows
    assert all("/dev/zero" in row["message"] for row in result.rows)


def test_a_batch_without_replay_keys_its_rows_apart_from_one_with_replay(tmp_path):
    files = [_task_file(tmp_path, f"arm{k}") for k in range(2)]
    out = tmp_path / "out"
    replayed = run(files, out=out)
    # the default setting's keys are those of the tables written before the replay was part of the key
    assert [r["batch_key"] for r in replayed.rows] == [task_key(f.read_bytes()) for f in files]
    assert all(float(r["replay_error"]) < 1e-6 for r in replayed.rows)
    bare = run(files, out=out, replay_dt=None)
    # the other setting is another task: run again, not skipped as done, and its rows have no replay
    assert bare.ran == 2 and bare.skipped == 0 and len(bare.rows) == 4
    new = bare.rows[2:]
    assert all(r["replay_error"] == "" and float(r["audit_worst"]) <= 1.0 + 1e-9 and r["ok"] == "True"
               for r in new)
    assert not {r["batch_key"] for r in new} & {r["batch_key"] for r in replayed.rows}
    assert [r["duration"] for r in new] == [r["duration"] for r in replayed.rows]      # the same motions
    # and each setting resumes its own rows
    assert run(files, out=out, replay_dt=None).skipped == 2 and run(files, out=out).skipped == 2
    # another step is another setting too (a key apart from both), without running a replay at 0.1 ms
    [item] = task_files(files[:1])
    assert item.for_replay(1e-4).key not in {item.key, item.for_replay(None).key, item.for_replay(2e-4).key}
    assert read_table(out / TABLE)[:4] == bare.rows


def test_a_torn_tail_is_dropped_and_cut_before_the_next_append(tmp_path):
    def row(task, method, n):
        return {**{c: "" for c in COLUMNS}, "task": task, "method": method, "status": "ok", "ok": True,
                "message": "a, b\nc", "batch_key": f"key-{task}", "batch_rows": n}

    table = ResultTable.open(tmp_path / TABLE)
    table.append([row("a", "dp_initial", 2), row("a", "ptp", 2)])
    whole = (tmp_path / TABLE).read_bytes()
    assert whole.count(b"\n") == 3      # header and two rows: the line break in the message is a space
    # a task cut after its first row, and a last line cut in the middle
    with open(tmp_path / TABLE, "ab") as f:
        f.write(table_line := ("b,dp_initial," + "x" * 10).encode())
    assert read_table(tmp_path / TABLE) == table.rows
    first_of_two = ResultTable(None, [])
    first_of_two.append([row("c", "dp_initial", 2)])
    with open(tmp_path / TABLE, "ab") as f:
        f.write(b"\n" + ",".join(first_of_two.rows[0][c] for c in TABLE_COLUMNS).encode() + b"\n")
    assert [r["task"] for r in read_table(tmp_path / TABLE)] == ["a", "a"]
    reopened = ResultTable.open(tmp_path / TABLE)
    assert (tmp_path / TABLE).read_bytes() == whole and table_line not in (tmp_path / TABLE).read_bytes()
    reopened.append([row("d", "dp_initial", 1)])
    assert [r["task"] for r in read_table(tmp_path / TABLE)] == ["a", "a", "d"]
    assert read_table(tmp_path / TABLE)[0]["message"] == "a, b c"


def test_out_holds_only_the_table(tmp_path):
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(Exception, match="notes.txt"):
        run([], out=tmp_path / "other")
    (tmp_path / "linked").mkdir()
    (tmp_path / "elsewhere.csv").write_text("x")
    os.symlink(tmp_path / "elsewhere.csv", tmp_path / "linked" / TABLE)
    with pytest.raises(BatchTableError, match="link"):
        run([], out=tmp_path / "linked")
    assert (tmp_path / "elsewhere.csv").read_text() == "x"


def test_the_command_end_to_end(tmp_path):
    folder = tmp_path / "tasks"
    folder.mkdir()
    _task_file(folder, "arm0")
    single = _task_file(tmp_path, "single")
    res = cli("batch", folder, single, "--out", tmp_path / "out", "--json")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["ok"] and summary["ran"] == 2 and summary["rows"] == 2
    assert sorted(r["task"] for r in read_table(tmp_path / "out" / TABLE)) == ["arm0", "single"]
    # the table and, where pyarrow is installed (the test extra has it), its Parquet copy; nothing else
    copy = [PARQUET] if importlib.util.find_spec("pyarrow") is not None else []
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted([TABLE, *copy])


def test_the_command_without_replay_and_then_with_it(tmp_path):
    single = _task_file(tmp_path, "single")
    bare = cli("batch", single, "--no-replay", "--out", tmp_path / "out", "--json")
    assert bare.returncode == 0, bare.stderr
    assert json.loads(bare.stdout)["ran"] == 1
    [row] = read_table(tmp_path / "out" / TABLE)
    assert row["replay_error"] == "" and row["audit_worst"] != "" and row["ok"] == "True"
    replayed = cli("batch", single, "--out", tmp_path / "out", "--json")
    assert replayed.returncode == 0, replayed.stderr
    assert json.loads(replayed.stdout)["ran"] == 1 and json.loads(replayed.stdout)["skipped"] == 0
    assert [r["replay_error"] != "" for r in read_table(tmp_path / "out" / TABLE)] == [False, True]


def test_the_command_refuses_random_flags_without_random(tmp_path):
    res = cli("batch", SEED_TASK, "--seed", "3", "--out", tmp_path / "out")
    assert res.returncode == 2 and "--seed needs --random" in res.stderr
    res = cli("batch", "--random", "2", "--robot", "ur10", "--out", tmp_path / "out")
    assert res.returncode == 2 and "'ur10'" in res.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_an_interrupted_batch_keeps_only_its_finished_rows_and_resumes(tmp_path):
    folder = tmp_path / "tasks"
    folder.mkdir()
    names = [f"arm{k:02d}" for k in range(8)]
    keys = {t.key for t in task_files([_task_file(folder, name) for name in names])}
    out = tmp_path / "out"
    # SIGINT as a terminal gives it, also where the suite runs in the background (SIGINT ignored)
    proc = subprocess.Popen([sys.executable, "-m", "cpptp", "batch", str(folder), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / TABLE).exists() and (out / TABLE).read_text().count("\n") >= 2:     # the header and a row
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the batch ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "keeps the finished tasks' rows" in err, err
    rows = read_table(out / TABLE)
    finished = {r["batch_key"] for r in rows}
    assert 1 <= len(finished) < len(names) and finished <= keys
    assert len(rows) == len(finished) and all(r["ok"] == "True" for r in rows)
    resumed = cli("batch", folder, "--out", out, "--json")
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout)
    assert summary["skipped"] == len(finished) and summary["ran"] == len(names) - len(finished)
    assert sorted(r["task"] for r in read_table(out / TABLE)) == names


@pytest.mark.slow
def test_the_command_on_a_local_dask_cluster_gives_the_serial_table(tmp_path):
    pytest.importorskip("distributed")
    args = ["batch", "--random", "2", "--seed", "4", "--grid", "200", "--search-grid", "60"]
    here = cli(*args, "--out", tmp_path / "serial")
    on_dask = cli(*args, "--workers", "2", "--out", tmp_path / "dask")
    assert here.returncode == 0 and on_dask.returncode == 0, on_dask.stderr
    assert _cells(read_table(tmp_path / "dask" / TABLE)) == _cells(read_table(tmp_path / "serial" / TABLE))
    assert len(read_table(tmp_path / "dask" / TABLE)) == 4
