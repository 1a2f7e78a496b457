"""Wall time of the quick command, ``cpptp solve`` on the seed task with a warm Numba cache (issue 18, item 3).

Runs ``cpptp solve examples/tasks/seed_arm.toml --quiet --out TMP`` as a user
does (a fresh process each time, the cache already written by a first run;
wall and CPU time, the latter less sensitive to the machine's load),
with and without ``--no-replay``, and ``cpptp robots`` (no solver), best and
median of ``--repeat``.  Then one child process times where the time goes:
the imports of numpy, Numba, ``scipy.interpolate`` and cpptp, the first
solve (which loads Numba's cached kernels) and the second (the job itself).
A last child splits the first solve's kernel loading: Numba's own set-up on its
first use of any kernel (``target_context.refresh()``: the imports and
registrations of its typing and lowering modules, which a cache load runs
first), then each dispatcher that the solve loads from the cache, with its
time, and whether anything compiles (a second signature would).
Run:

    python benchmarks/quick_command.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "examples" / "tasks" / "seed_arm.toml"

CHILD = r"""
import json, time
marks = [("start", time.perf_counter())]
import numpy
marks.append(("numpy", time.perf_counter()))
import numba
marks.append(("numba", time.perf_counter()))
import scipy.interpolate
marks.append(("scipy.interpolate", time.perf_counter()))
import cpptp.cli, cpptp.cp, cpptp.compare
marks.append(("cpptp (cli, cp, compare)", time.perf_counter()))
from cpptp.cp import DPOptions, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF
arm, path = Planar2DoF(), JointPath([[-5.0, -4.0], [1.5707963267948966, 0.0]])
solve(arm, path, options=DPOptions(grid=1000))
marks.append(("first solve (loads the cached kernels)", time.perf_counter()))
solve(arm, path, options=DPOptions(grid=1000))
marks.append(("second solve (the job)", time.perf_counter()))
print(json.dumps([(name, t - marks[0][1]) for name, t in marks]))
"""


LOADS = r"""
import json, time
from numba.core import caching, event
from numba.core.registry import cpu_target
loads, compiles = [], []
load_overload = caching.Cache.load_overload


def timed_load(self, sig, target_context):
    t = time.perf_counter()
    data = load_overload(self, sig, target_context)
    loads.append((self._name.split(" at ")[0].removeprefix("<function "), time.perf_counter() - t, data is not None))
    return data


class Compiles(event.Listener):
    def on_start(self, e):
        compiles.append(e.data["dispatcher"].py_func.__qualname__)

    def on_end(self, e):
        pass


caching.Cache.load_overload = timed_load
event.register("numba:compile", Compiles())
import cpptp.cli, cpptp.cp, cpptp.compare
from cpptp.cp import DPOptions, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF
arm, path = Planar2DoF(), JointPath([[-5.0, -4.0], [1.5707963267948966, 0.0]])
t = time.perf_counter()
cpu_target.target_context.refresh()
refresh = time.perf_counter() - t
t = time.perf_counter()
solve(arm, path, options=DPOptions(grid=1000))
print(json.dumps({"refresh": refresh, "solve": time.perf_counter() - t, "loads": loads, "compiles": compiles}))
"""


def _wall(args: list[str], out: Path | None) -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of one ``cpptp`` process (its ``--out`` folder removed first)."""
    if out is not None and out.exists():
        shutil.rmtree(out)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "cpptp", *args], check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    repeat = parser.parse_args().repeat
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        solve = ["solve", str(TASK), "--quiet", "--out", str(out)]
        _wall(solve, out)                      # fills the Numba cache where it is cold
        cases = {"cpptp solve seed --quiet": solve, "cpptp solve seed --quiet --no-replay": solve + ["--no-replay"],
                 "cpptp robots": ["robots", "--json"]}
        print(f"{'command':<40} {'wall best [s]':>13} {'median':>7} {'CPU best [s]':>13} {'median':>7}")
        for name, args in cases.items():
            wall, cpu = zip(*(_wall(args, out if "--out" in args else None) for _ in range(repeat)))
            print(f"{name:<40} {min(wall):13.3f} {statistics.median(wall):7.3f} {min(cpu):13.3f} "
                  f"{statistics.median(cpu):7.3f}")
    res = subprocess.run([sys.executable, "-c", CHILD], check=True, capture_output=True, text=True, cwd=ROOT)
    marks = json.loads(res.stdout)
    print("\nin one process (seconds since the child's first line; interpreter start-up not included):")
    last = 0.0
    for name, t in marks[1:]:
        print(f"  {name:<42} {t - last:7.3f}   (at {t:6.3f})")
        last = t
    res = subprocess.run([sys.executable, "-c", LOADS], check=True, capture_output=True, text=True, cwd=ROOT)
    doc = json.loads(res.stdout)
    print("\nthe first solve's kernel loading, in another process:")
    print(f"  Numba's set-up on its first use (target_context.refresh) {doc['refresh']:7.3f}")
    for name, seconds, hit in doc["loads"]:
        print(f"  load {name:<50} {seconds:7.4f}{'' if hit else '   (not in the cache)'}")
    print(f"  the first solve after the set-up, loads included        {doc['solve']:7.3f}")
    print(f"  dispatchers loaded: {len(doc['loads'])}; compiled: {len(doc['compiles'])} {doc['compiles'] or ''}")


if __name__ == "__main__":
    main()
