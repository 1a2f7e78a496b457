"""Cold and warm first solve: import cpptp and solve the seed task once (N = 1000).

A cold run uses an empty ``NUMBA_CACHE_DIR``, as a newcomer's first run does, so
it compiles every Numba kernel that a time-optimal solve needs; a warm run
reuses the cache the cold run wrote.  Each run is a fresh interpreter, so the
times include Python start-up and imports.  Wall times depend on the load of
the machine; the CPU time of the child (user + system) much less so, so both
are printed.  Issue 10's figure, the cold first solve including imports, is
``import`` plus ``1st solve`` of a cold run (column ``cold total``): the
process time around it adds the interpreter's start-up (about 0.03 s) and its
exit (0.1-0.3 s once Numba has compiled), which come before and after the
solve.  The last lines summarise the repeats.  With ``--baseline DIR`` (a checkout of other code, e.g. ``git
worktree add /tmp/old HEAD~3``) each repeat runs that code's cold start right
after this one's and prints the ratio, the way to compare on a loaded machine.
``--robot ur5`` solves issue 18's UR5 case instead (a URDF robot's first solve
also compiles its projection kernel, :mod:`cpptp.robots.tree_kernels`).  Run:

    python benchmarks/cold_start.py [--repeat 3] [--baseline DIR] [--robot seed|ur5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import json, math, time
t0, c0 = time.perf_counter(), time.process_time()
import cpptp
from cpptp.cp import solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF
try:
    from cpptp.cp import DPOptions
    options = dict(options=DPOptions(grid=1000))
except ImportError:   # a baseline from before DPOptions
    options = dict(grid=1000)
ROBOT_AND_PATH
t1, c1 = time.perf_counter(), time.process_time()
res = solve(robot, path, **options)
t2, c2 = time.perf_counter(), time.process_time()
res = solve(robot, path, **options)
t3 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first_solve": t2 - t1, "second_solve": t3 - t2,
                  "import_cpu": c1 - c0, "first_solve_cpu": c2 - c1,
                  "status": res.status.name, "duration": res.duration}))
"""

#: The problem the child solves (built after the imports, before the clock of the first solve):
#: the seed task, or with ``--robot ur5`` issue 18's UR5 case (benchmarks/_cases.py, issue18_case),
#: whose first solve also compiles the URDF robot's projection kernel.
PROBLEMS = {
    "seed": "robot, path = Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])",
    "ur5": ("import numpy as np\nfrom cpptp.robots import load\nrobot = load('ur5', friction=None)\n"
            "path = JointPath(np.random.default_rng(0).uniform(-1.2, 1.2, size=(5, 6)))"),
}


def run_child(cache_dir: str, code_dir: Path, problem: str = "seed") -> dict:
    """One fresh interpreter importing cpptp from ``code_dir`` with ``NUMBA_CACHE_DIR=cache_dir``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, PYTHONPATH=str(code_dir))
    start = time.perf_counter()
    before = os.times()
    child = CHILD.replace("ROBOT_AND_PATH", PROBLEMS[problem])
    out = subprocess.run([sys.executable, "-c", child], env=env, capture_output=True, text=True,
                         check=True, cwd=code_dir)
    after = os.times()
    doc = json.loads(out.stdout.strip().splitlines()[-1])
    doc["process"] = time.perf_counter() - start
    doc["process_cpu"] = (after.children_user - before.children_user) + (after.children_system
                                                                         - before.children_system)
    return doc


def cold_and_warm(code_dir: Path, problem: str = "seed") -> tuple[dict, dict]:
    with tempfile.TemporaryDirectory() as cache:
        return run_child(cache, code_dir, problem), run_child(cache, code_dir, problem)


#: Issue 10's goal for the cold first solve including imports, s (printed against, not asserted).
GOAL_SECONDS = 5.0


def first_solve_total(d: dict) -> float:
    """Imports plus the first solve, s: the cold first solve including imports."""
    return d["import"] + d["first_solve"]


def line(label: str, d: dict) -> str:
    return (f"{label:13s} {d['process']:8.2f} {d['process_cpu']:8.2f} {d['import']:8.2f} "
            f"{d['first_solve']:9.2f} {d['first_solve_cpu']:9.2f} {first_solve_total(d):10.2f} "
            f"{d['second_solve']:9.4f}   ({d['status']}, t_e = {d['duration']:.6f} s)")


def summary(label: str, runs: list[dict]) -> str:
    totals = [first_solve_total(d) for d in runs]
    cpu = [d["import_cpu"] + d["first_solve_cpu"] for d in runs]
    process = [d["process"] for d in runs]
    within = sum(t <= GOAL_SECONDS for t in totals)
    return (f"{label}: import + 1st solve median {statistics.median(totals):.2f} s, max {max(totals):.2f} s, "
            f"{within} of {len(totals)} within {GOAL_SECONDS:g} s (cpu median {statistics.median(cpu):.2f} s); "
            f"process median {statistics.median(process):.2f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--baseline", type=Path, default=None,
                        help="directory of other cpptp code to run side by side (its repository root)")
    parser.add_argument("--robot", choices=sorted(PROBLEMS), default="seed",
                        help="the seed task (issue 10's figure) or issue 18's UR5 case")
    args = parser.parse_args()
    here = Path(__file__).resolve().parents[1]
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{'run':13s} {'wall [s]':>8s} {'cpu [s]':>8s} {'import':>8s} {'1st solve':>9s} "
          f"{'(cpu)':>9s} {'cold total':>10s} {'2nd solve':>9s}")
    ratios_wall, ratios_cpu = [], []
    colds, base_colds = [], []
    for _ in range(args.repeat):
        cold, warm = cold_and_warm(here, args.robot)
        colds.append(cold)
        print(line("cold", cold))
        print(line("warm", warm))
        if args.baseline is not None:
            base_cold, base_warm = cold_and_warm(args.baseline.resolve(), args.robot)
            base_colds.append(base_cold)
            print(line("baseline cold", base_cold))
            print(line("baseline warm", base_warm))
            ratios_wall.append(cold["process"] / base_cold["process"])
            ratios_cpu.append(cold["process_cpu"] / base_cold["process_cpu"])
    print(summary("cold", colds))
    if base_colds:
        print(summary("baseline cold", base_colds))
    if ratios_wall:
        print(f"cold process time / baseline's, median of {len(ratios_wall)}: wall "
              f"{statistics.median(ratios_wall):.3f}, cpu {statistics.median(ratios_cpu):.3f}")
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
