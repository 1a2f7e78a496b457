"""The memory guards respect the process's limits: rlimits and cgroups, not only the machine's MemAvailable."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from cpptp import memory
from cpptp.errors import CpptpValueError

ROOT = Path(__file__).resolve().parents[1]
MIB = 2 ** 20


@pytest.fixture
def fake_proc(tmp_path, monkeypatch):
    """Point the memory module at fake /proc and cgroup files under ``tmp_path``; no rlimit set."""
    (tmp_path / "meminfo").write_text("MemTotal:       33554432 kB\nMemAvailable:   16777216 kB\n")
    (tmp_path / "status").write_text("Name:\tpython\nVmPeak:\t  900000 kB\nVmSize:\t  524288 kB\n"
                                     "VmData:\t  262144 kB\n")
    (tmp_path / "cgroup").write_text("0::/\n")
    (tmp_path / "cg").mkdir()
    monkeypatch.setattr(memory, "MEMINFO_FILE", str(tmp_path / "meminfo"))
    monkeypatch.setattr(memory, "PROCESS_STATUS_FILE", str(tmp_path / "status"))
    monkeypatch.setattr(memory, "PROCESS_CGROUP_FILE", str(tmp_path / "cgroup"))
    monkeypatch.setattr(memory, "CGROUP_ROOT", str(tmp_path / "cg"))
    monkeypatch.setattr(memory.resource, "getrlimit", lambda which: (memory.resource.RLIM_INFINITY,) * 2)
    return tmp_path


def _cgroup(root: Path, relative: str, **files: str) -> Path:
    folder = root / relative
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (folder / name.replace("_", ".", 1)).write_text(text)
    return folder


def test_without_caps_the_machine_limit_applies(fake_proc):
    assert memory.memory_limit() == memory.MemoryLimit(16 * 2 ** 30, "the machine's MemAvailable")
    assert memory.available_memory() == 16 * 2 ** 30


def test_rlimit_as_less_the_address_space_in_use(fake_proc, monkeypatch):
    limits = {memory.resource.RLIMIT_AS: (1024 * MIB, 2048 * MIB)}
    monkeypatch.setattr(memory.resource, "getrlimit",
                        lambda which: limits.get(which, (memory.resource.RLIM_INFINITY,) * 2))
    # soft limit 1 GiB less VmSize 512 MiB
    assert memory.memory_limit() == memory.MemoryLimit(512 * MIB, "the process's RLIMIT_AS, ulimit -v")
    limits[memory.resource.RLIMIT_DATA] = (300 * MIB, memory.resource.RLIM_INFINITY)
    # 300 MiB less VmData 256 MiB is the tighter one
    assert memory.memory_limit() == memory.MemoryLimit(44 * MIB, "the process's RLIMIT_DATA, ulimit -d")


def test_cgroup_v2_limit_of_the_process_group_and_its_parents(fake_proc):
    (fake_proc / "cgroup").write_text("0::/user.slice/job\n")
    root = fake_proc / "cg"
    _cgroup(root, "", memory_max="max\n", memory_current="123456789\n")
    job = _cgroup(root, "user.slice/job", memory_max=f"{2048 * MIB}\n", memory_current=f"{1600 * MIB}\n",
                  memory_stat=f"anon 1000\nfile 5000\ninactive_file {100 * MIB}\nactive_file 7\n")
    # 2 GiB less the 1.5 GiB not reclaimable (1600 MiB used, 100 MiB of it inactive page cache)
    assert memory.memory_limit() == memory.MemoryLimit(548 * MIB, f"the memory.max of cgroup {job}")
    slice_ = _cgroup(root, "user.slice", memory_max=f"{1024 * MIB}\n", memory_current=f"{1000 * MIB}\n")
    assert memory.memory_limit() == memory.MemoryLimit(24 * MIB, f"the memory.max of cgroup {slice_}")


def test_cgroup_v1_limit(fake_proc):
    (fake_proc / "cgroup").write_text("5:cpu,cpuacct:/a\n4:memory:/box\n0::/\n")
    root = fake_proc / "cg"
    _cgroup(root, "memory", memory_limit_in_bytes="9223372036854771712\n", memory_usage_in_bytes="1\n")
    box = _cgroup(root, "memory/box", memory_limit_in_bytes=f"{512 * MIB}\n",
                  memory_usage_in_bytes=f"{200 * MIB}\n", memory_stat=f"total_inactive_file {10 * MIB}\n")
    assert memory.memory_limit() == memory.MemoryLimit(322 * MIB, f"the memory.limit_in_bytes of cgroup {box}")


def test_unreadable_or_garbled_files_are_no_limit(fake_proc):
    (fake_proc / "cgroup").write_text("garbage\n0::/job\n")
    _cgroup(fake_proc / "cg", "job", memory_max="lots\n", memory_current="12\n")
    (fake_proc / "meminfo").write_text("MemAvailable: many kB\n")
    limit = memory.memory_limit()
    assert limit is not None and limit.source == "the machine's physical memory"


def test_the_message_names_the_limit_that_applied(fake_proc):
    (fake_proc / "cgroup").write_text("0::/job\n")
    job = _cgroup(fake_proc / "cg", "job", memory_max=f"{1024 * MIB}\n", memory_current=f"{24 * MIB}\n")
    with pytest.raises(CpptpValueError, match=rf"grid = 10000000 needs 1e\+07 grid points, about 9.31 GiB of memory; "
                                              rf"1e\+03 MiB is available \(limited by the memory.max of cgroup "
                                              rf"{job}; at most 50%"):
        memory.memory_guard("grid", 10 ** 7, 1e7, 1000, "grid points")


#: A DP solve under an address-space cap (``ulimit -v``) of 512 MiB above what the process maps after a
#: first, small solve; prints the error's type and message.
CAPPED_CHILD = """
import resource
import cpptp.cp as cp
from cpptp.robots import Planar2DoF
from cpptp.paths import JointPath
robot, path = Planar2DoF(), JointPath([[-5.0, -4.0], [1.5, 0.0]])
cp.solve(robot, path, options=cp.DPOptions(grid=50))
in_use = [int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith("VmSize:")][0]
resource.setrlimit(resource.RLIMIT_AS, (in_use + 512 * 2 ** 20, resource.RLIM_INFINITY))
try:
    cp.solve(robot, path, options=cp.DPOptions(grid=GRID))
except Exception as exc:
    print(type(exc).__name__, exc)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/status (Linux)")
def test_a_grid_under_an_address_space_cap_is_refused_not_a_memory_error():
    # 3.4 GiB (2 joints x 600 bytes x 3e6): within the machine's memory, not within the cap; the guard
    # that read MemAvailable only let it through, and the DP's allocation raised MemoryError
    grid = 3_000_000
    if memory.available_memory() is not None and memory.MEMORY_SHARE * memory.available_memory() < 4e9:
        pytest.skip("this machine's own memory already refuses the grid: the cap would not be what is tested")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", CAPPED_CHILD.replace("GRID", str(grid))], env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("CpptpValueError "), out.stdout
    for text in ("grid = 3000000", "GiB of memory", "is available (limited by the process's RLIMIT_AS, ulimit -v"):
        assert text in out.stdout, out.stdout


def test_a_small_need_reads_no_limit(monkeypatch):
    # a DP on 1000 intervals needs a few MB: the guard answers without the dozen /proc and
    # cgroup reads (0.1-0.3 ms each time, as much as the projection); a large need still reads them
    def unread():
        raise AssertionError("memory_limit was read")

    monkeypatch.setattr(memory, "memory_limit", unread)
    memory.memory_guard("grid", 1000, 1001, 6 * memory.GRID_BYTES_PER_JOINT, "grid points")
    memory.grid_guard(1000, 6)
    memory.memory_guard("grid", 10 ** 6, 1.0, memory.SMALL_NEED, "grid points")
    with pytest.raises(AssertionError, match="was read"):
        memory.memory_guard("grid", 10 ** 6, 2.0, memory.SMALL_NEED, "grid points")
