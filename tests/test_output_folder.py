"""What ``--out`` holds after a run, a refused run, a full disk, Ctrl-C and two runs at once (issue 16, item 3).

After each case every file in the folder is described by its manifest
(``summary.json``'s ``files``: size and SHA-256), every described file is
there, each trajectory loads and its duration is the one of its row, and no
staging folder is left beside it.
"""

from __future__ import annotations

import errno
import hashlib
import json
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from cli_run import SEED_TASK, TASKS, run, tmpfs

import cpptp
from cpptp.cli import main
from cpptp.cli.output import CliInputError
from cpptp.cli.output_folder import MANIFEST, OutputFolder

HOOKS = Path(__file__).resolve().parent / "cli_hooks.py"


def _quick_task(tmp_path: Path, methods: list[str]) -> Path:
    """The seed task with fewer grid points and evaluations, running ``methods``."""
    text = SEED_TASK.read_text()
    for old, new in (("grid = 300", "grid = 60"), ("final_grid = 1000", "final_grid = 200"),
                     ("max_evaluations = 150", "max_evaluations = 20"),
                     ('run = ["dp_initial", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]', f"run = {methods!r}")):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / f"quick_{len(methods)}.toml"
    path.write_text(text.replace("'", '"'))
    return path


def assert_described_by_manifest(folder: Path) -> dict:
    """The folder holds exactly its manifest's files, each as described; returns the summary."""
    summary = json.loads((folder / MANIFEST).read_text())
    files = summary["files"]
    assert sorted(p.name for p in folder.iterdir()) == sorted([*files, MANIFEST])
    for name, entry in files.items():
        data = (folder / name).read_bytes()
        assert len(data) == entry["bytes"] and hashlib.sha256(data).hexdigest() == entry["sha256"], name
    rows = {row["method"]: row for row in summary.get("rows", [])}
    for name in files:
        if name.endswith(".npz"):
            method = name[len(summary["task"]) + 1: -len(".npz")]
            duration = rows[method]["duration"] if rows else summary["duration"]
            saved = cpptp.Trajectory.load(folder / name)      # the end rounded up to a whole period
            assert duration * (1 - 1e-9) <= saved.duration < duration + saved.period
    assert not [p for p in folder.parent.iterdir() if p.name.endswith(".partial") or ".old-" in p.name]
    return summary


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


def test_a_run_writes_the_files_its_manifest_lists(tmp_path):
    out = tmp_path / "out"
    res = run("solve", SEED_TASK, "--out", out, "--grid", "200", "--plot", "--json")
    assert res.returncode == 0, res.stderr
    summary = assert_described_by_manifest(out)
    assert {"comparison.csv", "seed_arm_dp_initial.npz", "seed_arm_dp_initial.png"} <= set(summary["files"])
    assert sorted(json.loads(res.stdout)["files"]) == sorted(str(out / n) for n in [*summary["files"], MANIFEST])


def test_an_out_that_holds_files_is_refused_before_the_work(tmp_path):
    out = tmp_path / "out"
    assert run("solve", SEED_TASK, "--out", out, "--grid", "200").returncode == 0
    before = _snapshot(out)
    res = run("solve", SEED_TASK, "--out", out, "--grid", "300")
    assert res.returncode == 2 and "--overwrite" in res.stderr and str(out) in res.stderr, res.stderr
    assert _snapshot(out) == before


def test_overwrite_with_fewer_methods_leaves_no_stale_files(tmp_path):
    out = tmp_path / "out"
    res = run("compare", _quick_task(tmp_path, ["dp_initial", "ptp"]), "--out", out)
    assert res.returncode == 0, res.stderr
    assert "seed_arm_ptp.npz" in _snapshot(out)             # the task's name is the stem: seed_arm
    res = run("solve", SEED_TASK, "--out", out, "--grid", "200", "--overwrite")
    assert res.returncode == 0, res.stderr
    summary = assert_described_by_manifest(out)
    assert [r["method"] for r in summary["rows"]] == ["dp_initial"]
    assert not any("ptp" in name for name in _snapshot(out))


def test_overwrite_without_out_is_refused(tmp_path):
    res = run("solve", SEED_TASK, "--overwrite")
    assert res.returncode == 2 and "--overwrite needs --out DIR" in res.stderr


@pytest.mark.parametrize("fresh", [True, False], ids=["fresh folder", "over an earlier run"])
def test_a_full_disk_leaves_nothing_half_written(tmp_path, monkeypatch, capsys, fresh):
    out = tmp_path / "out"
    if not fresh:
        assert main(["solve", str(SEED_TASK), "--out", str(out), "--grid", "200", "--quiet"]) == 0
    before = _snapshot(out) if not fresh else None

    def full(self, path):
        Path(path).write_bytes(b"\0" * 100)      # the first bytes make it, then the disk is full
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(cpptp.Trajectory, "to_npz", full)
    code = main(["solve", str(SEED_TASK), "--out", str(out), "--grid", "300", "--quiet"]
                + ([] if fresh else ["--overwrite"]))
    err = capsys.readouterr().err
    assert code == 1 and "No space left on device" in err and "nothing was written" in err, err
    if fresh:
        assert not out.exists()
    else:
        assert _snapshot(out) == before
        assert_described_by_manifest(out)
    assert [p.name for p in tmp_path.iterdir()] == ([] if fresh else ["out"])


def test_a_full_tmpfs_leaves_nothing_half_written(tmp_path):
    """A real full disk: a 300 KiB tmpfs, where the seed arm's 1 ms trajectory files do not fit."""
    with tmpfs(tmp_path / "small", "size=300k") as mount:
        res = run("solve", SEED_TASK, "--out", mount / "out")
        assert res.returncode == 1 and "No space left on device" in res.stderr, res.stderr
        assert list(mount.iterdir()) == []


def _interrupted(tmp_path: Path, hook: str, args: list[str]) -> tuple[subprocess.CompletedProcess, float]:
    """Run ``cpptp ARGS`` with ``hook``, SIGINT once the hook is reached; the process and its exit time, s."""
    marker = tmp_path / f"{hook}.reached"
    # SIGINT as a terminal gives it: a suite started in the background (``&``) hands its children
    # SIGINT ignored, which the command keeps (as nohup asks)
    proc = subprocess.Popen([sys.executable, str(HOOKS), hook, str(marker), "--", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 240
    while not marker.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the hook was never reached"
        time.sleep(0.02)
    time.sleep(0.3)                       # inside IPOPT's iterations / between two writes
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err), time.monotonic() - sent


@pytest.mark.slow
def test_ctrl_c_during_ipopt_exits_130_within_2_s(tmp_path):
    out = tmp_path / "out"
    res, elapsed = _interrupted(tmp_path, "ipopt", ["ocp", str(TASKS / "ur5_near_singularity.toml"),
                                                    "--out", str(out)])
    assert res.returncode == 130, res.stderr
    assert elapsed < 2.0
    assert res.stderr.strip().splitlines()[-1] == f"cpptp ocp: interrupted; nothing was written under {out}"
    assert "Traceback" not in res.stderr
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["ipopt.reached"]


@pytest.mark.slow
def test_ctrl_c_during_a_ptp_search_exits_130_within_2_s(tmp_path):
    res, elapsed = _interrupted(tmp_path, "dp", ["ptp", str(TASKS / "ur5_large.toml"), "--multistart", "--json"])
    assert res.returncode == 130 and elapsed < 2.0, res.stderr
    assert res.stdout == "" and res.stderr.strip() == "cpptp ptp: interrupted"


def test_ctrl_c_during_the_writes_keeps_the_earlier_run(tmp_path):
    out = tmp_path / "out"
    assert run("solve", SEED_TASK, "--out", out, "--grid", "200").returncode == 0
    before = _snapshot(out)
    res, elapsed = _interrupted(tmp_path, "write", ["solve", str(SEED_TASK), "--out", str(out), "--grid", "300",
                                                    "--overwrite"])
    assert res.returncode == 130 and "interrupted" in res.stderr, res.stderr
    assert elapsed < 2.0
    assert _snapshot(out) == before
    assert_described_by_manifest(out)


def test_two_runs_into_one_folder_at_once_leave_one_whole_run(tmp_path):
    out = tmp_path / "out"
    grids = ["150", "250", "350"]
    with ThreadPoolExecutor(len(grids)) as pool:
        runs = list(pool.map(lambda g: run("solve", SEED_TASK, "--out", out, "--grid", g, "--overwrite"), grids))
    assert [r.returncode for r in runs] == [0] * len(grids), [r.stderr for r in runs]
    summary = assert_described_by_manifest(out)
    assert len(summary["rows"]) == 1


def test_the_second_of_two_runs_started_on_a_missing_folder_is_refused(tmp_path):
    """Both were checked before either wrote: the second to finish finds the folder taken."""
    out = tmp_path / "out"
    first, second = OutputFolder(str(out), overwrite=False), OutputFolder(str(out), overwrite=False)

    def text(content):
        return lambda path: path.write_text(content)

    first.publish([("a.txt", text("first"))], {"run": 1})
    with pytest.raises(CliInputError, match="got files while this run worked"):
        second.publish([("a.txt", text("second"))], {"run": 2})
    assert (out / "a.txt").read_text() == "first"
    assert json.loads((out / MANIFEST).read_text())["run"] == 1
    third = OutputFolder(str(out), overwrite=True)
    third.publish([("b.txt", text("third"))], {"run": 3})
    assert sorted(p.name for p in out.iterdir()) == ["b.txt", MANIFEST]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
