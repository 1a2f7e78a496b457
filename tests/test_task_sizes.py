"""Task files' sizes (``ocp.N``, ``mpc.duration``, ``mpc.intervals``) and IPOPT option values: refused on reading.

Each is refused with a :class:`TaskFileError` naming the file and the key, and
the command exits 2; before, a size ended in MemoryError, and an IPOPT value
of the wrong type in CasADi's RuntimeError (exit 1).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_run import SEED_TASK, run

from cpptp.tasks import TaskFileError, load_task
from cpptp.tasks import reader

TEXT = SEED_TASK.read_text()


def _task(folder: Path, old: str, new: str) -> Path:
    assert old in TEXT
    path = folder / "task.toml"
    path.write_text(TEXT.replace(old, new))
    return path


@pytest.mark.parametrize("old, new, words", [
    ("N = 100", "N = 1_000_000_000_000", ["ocp.N = 1000000000000", "OCP intervals", "PiB of memory", "is available"]),
    ("duration = 5.0", "duration = 1e12",
     ["mpc.duration = 1000000000000.0", "steps of mpc.period = 0.02 s", "of memory", "is available"]),
    ("intervals = 50", "intervals = 1_000_000_000_000", ["mpc.intervals = 1000000000000", "PiB of memory"]),
    ("N = 100", 'N = 100\noptions = { ipopt = { tol = "abc" } }',
     ["ocp.options.ipopt.tol = 'abc'", "must be a real number with 0 < tol"]),
    ("N = 100", 'N = 100\noptions = { ipopt = { mu_strategy = "sideways" } }',
     ["ocp.options.ipopt.mu_strategy = 'sideways'", "is not one of ['monotone', 'adaptive']"]),
    ("N = 100", "N = 100\noptions = { ipopt = { max_iter = 2.5 } }",
     ["ocp.options.ipopt.max_iter = 2.5", "must be an integer"]),
])
def test_sizes_and_ipopt_values_are_refused_naming_file_and_key(tmp_path, old, new, words):
    path = _task(tmp_path, old, new)
    with pytest.raises(TaskFileError) as info:
        load_task(path)
    for text in [str(path), *words]:
        assert text in str(info.value)


def test_the_command_exits_2_naming_file_and_key(tmp_path):
    path = _task(tmp_path, "N = 100", 'N = 100\noptions = { ipopt = { tol = "abc" } }')
    done = run("ocp", path, "--json")
    assert done.returncode == 2, done.stderr
    assert f"{path}: ocp.options.ipopt.tol = 'abc'" in done.stderr
    done = run("mpc", _task(tmp_path, "duration = 5.0", "duration = 1e12"), "--json")
    assert done.returncode == 2 and "mpc.duration = 1000000000000.0" in done.stderr, done.stderr


def test_the_floors_agree_with_the_solvers_estimates():
    ocp = pytest.importorskip("cpptp.ocp")
    from cpptp.mpc import closed_loop
    from cpptp.ocp import transcription

    assert reader.OCP_INTERVAL_FLOOR_BYTES == min(
        transcription.interval_bytes(m, 1) for m in (ocp.Collocation(1, degree=1), ocp.HermiteSimpson(1),
                                                     ocp.MultipleShooting(1, "euler")))
    assert reader.MPC_STEP_FLOOR_BYTES == closed_loop.STEP_RECORD_BYTES + closed_loop.STEP_RECORD_BYTES_PER_JOINT
