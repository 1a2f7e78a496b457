"""The command's error contract on the cases that ended in a traceback (issue 16, item 5).

Each runs ``cpptp`` as a user does and asserts the exit code, that the
message names the key or flag, and that no traceback is printed.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from cli_run import SEED_TASK, TASKS, run, tmpfs


def _task(tmp_path: Path, source: Path, old: str, new: str) -> Path:
    text = source.read_text()
    assert old in text
    path = tmp_path / "task.toml"
    path.write_text(text.replace(old, new, 1))
    return path


TASK_CASES = [
    ("ragged via", SEED_TASK, "points = 4 ", "via = [[-5.0, -4.0], [0.0], [1.0, 0.0]]\n# ",
     ["path.via", "must have rows of equal length"]),
    ("via rows of another length", SEED_TASK, "points = 4 ", "via = [[-5.0, -4.0, 1.0], [1.0, 0.0, 2.0]]\n# ",
     ["path.via has rows of 3 numbers", "2 joint angles"]),
    ("via beside points", SEED_TASK, "points = 4 ", "via = [[-1.0, -2.0]]\npoints = 4 ",
     ["path.points = 4 and path.via are both given", "give one"]),
    ("path option unknown", TASKS / "ur5_near_singularity.toml", "[path]\n", "[path]\noptions = { bogus = 1 }\n",
     ["[path]", "bogus = 1 is not a keyword", "grid_points"]),
    ("robot option unknown", SEED_TASK, 'name = "planar2dof"', 'name = "planar2dof"\noptions = { name = "x" }',
     ["[robot]", "name = 'x' is not a keyword"]),
    ("ipopt option value", SEED_TASK, "N = 100", 'N = 100\noptions = { ipopt = { tol = "abc" } }',
     ["ocp.options.ipopt.tol = 'abc'"]),
]


@pytest.mark.parametrize("source, old, new, texts", [c[1:] for c in TASK_CASES], ids=[c[0] for c in TASK_CASES])
def test_task_file_errors_exit_2_naming_the_key(tmp_path, source, old, new, texts):
    task = _task(tmp_path, source, old, new)
    res = run("ocp" if "ipopt" in new else "solve", task)
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr and str(task) in res.stderr
    for text in texts:
        assert text in res.stderr, (text, res.stderr)


def test_robots_with_stdout_closed_exits_1_saying_so():
    res = subprocess.run(f"{sys.executable} -m cpptp robots >&-", shell=True, capture_output=True, text=True)
    assert res.returncode == 1 and "stdout is closed" in res.stderr and "Traceback" not in res.stderr, res.stderr
    quiet = subprocess.run(f"{sys.executable} -m cpptp robots --quiet >&-", shell=True, capture_output=True,
                           text=True)
    assert quiet.returncode == 0 and quiet.stderr == ""


@pytest.fixture(scope="module")
def saved_motion(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("motion") / "out"
    assert run("solve", SEED_TASK, "--grid", "200", "--out", out).returncode == 0
    return out / "seed_arm_dp_initial.npz"


def test_show_into_a_folder_exits_2_naming_output(tmp_path, saved_motion):
    folder = tmp_path / "figure.png"
    folder.mkdir()
    res = run("show", saved_motion, "--robot", "planar2dof", "--output", folder)
    assert res.returncode == 2 and "--output" in res.stderr and "is a folder" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr


def test_show_on_a_read_only_mount_exits_2_and_writes_nothing(tmp_path, saved_motion):
    with tmpfs(tmp_path / "ro", "size=1m,ro") as mount:
        res = run("show", saved_motion, "--robot", "planar2dof", "--output", mount / "figure.png")
        assert res.returncode == 2 and "--output" in res.stderr and "Read-only file system" in res.stderr
        assert "Traceback" not in res.stderr and list(mount.iterdir()) == []


def test_show_writes_the_figure_whole(tmp_path, saved_motion):
    res = run("show", saved_motion, "--robot", "planar2dof", "--output", tmp_path / "figure.svg")
    assert res.returncode == 0, res.stderr
    assert re.search(r"</svg>\s*$", (tmp_path / "figure.svg").read_text())
    assert [p.name for p in tmp_path.iterdir()] == ["figure.svg"]


def test_no_replay_empties_the_replay_column_only():
    res = run("solve", SEED_TASK, "--grid", "200", "--no-replay", "--json")
    assert res.returncode == 0, res.stderr
    row = json.loads(res.stdout)["rows"][0]
    assert row["replay_error"] is None and row["audit_worst"] <= 1 + 1e-6


def test_a_dp_only_command_loads_no_casadi():
    """``cpptp solve`` runs no OCP, so it does not pay CasADi's import (issue 18, item 3)."""
    code = ("import sys; from cpptp.cli import main; "
            f"code = main(['solve', {str(SEED_TASK)!r}, '--grid', '100', '--quiet']); "
            "assert code == 0, code; print('casadi' in sys.modules)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "False"
