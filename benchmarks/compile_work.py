"""What a cold first solve compiles, counted rather than timed: a figure the load of the machine does not move.

A fresh interpreter with an empty ``NUMBA_CACHE_DIR`` solves the seed task
(time-optimal, N = 1000, as ``cold_start.py`` does) and counts, per Numba
dispatcher compiled, the Python calls made while compiling it (Numba's front
end: typing and lowering, nested compiles excluded) and the lines of machine
code of its library (LLVM's work: the callees linked into a kernel are
optimised and compiled again with it).  Both are deterministic to about 1 %,
where wall and even CPU times on a shared 2-core machine vary by 30 %.  The
seconds printed are an estimate, ``CALL_SECONDS`` per call plus
``ASM_LINE_SECONDS`` per line, fitted to one profile of the kernels of main
(commit 3bf452d) on the idle machine (numba's compile events, llvm_lock
times); use them for comparisons, and ``cold_start.py`` for the real time.
With ``--baseline DIR`` the same is counted for another checkout.  ``--robot ur5``
solves issue 18's UR5 case instead (``cold_start.py``'s): a URDF robot's first
solve also compiles its projection kernel, ``robots/tree_kernels.py``.  Run:

    python benchmarks/compile_work.py [--baseline DIR] [--verbose] [--robot seed|ur5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

#: Seconds per Python call made by Numba's compiler (fit, see the module docstring).
CALL_SECONDS = 0.27e-6
#: Seconds per line of machine code (LLVM optimisation and code generation; fit as above).
ASM_LINE_SECONDS = 80e-6

CHILD = r"""
import collections, json, math, sys
from numba.core import event
stack, calls, dispatchers = ["(outside)"], collections.Counter(), []

class Compiles(event.Listener):
    def on_start(self, e):
        d = e.data.get("dispatcher")
        stack.append(d.py_func.__qualname__ if d is not None else "?")
        if d is not None:
            dispatchers.append(d)

    def on_end(self, e):
        stack.pop()

def count(frame, kind, arg):
    if kind == "call":
        calls[stack[-1]] += 1

event.register("numba:compile", Compiles())
from cpptp.cp import solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF
try:
    from cpptp.cp import DPOptions
    options = dict(options=DPOptions(grid=1000))
except ImportError:   # a baseline from before DPOptions
    options = dict(grid=1000)
ROBOT_AND_PATH
sys.setprofile(count)
res = solve(robot, path, **options)
sys.setprofile(None)
asm = collections.Counter()
for d in set(dispatchers):
    for overload in d.overloads.values():
        asm[d.py_func.__qualname__] += overload.library.get_asm_str().count("\n")
calls.pop("(outside)", None)
print(json.dumps({"calls": calls, "asm": asm, "duration": res.duration}))
"""


#: The problem solved, as in cold_start.py: the seed task, or issue 18's UR5 case.
PROBLEMS = {
    "seed": "robot, path = Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])",
    "ur5": ("import numpy as np\nfrom cpptp.robots import load\nrobot = load('ur5', friction=None)\n"
            "path = JointPath(np.random.default_rng(0).uniform(-1.2, 1.2, size=(5, 6)))"),
}


def count_tree(code_dir: Path, problem: str = "seed") -> dict:
    """Calls and machine-code lines per dispatcher of one cold solve of the code in ``code_dir``."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(code_dir))
        child = CHILD.replace("ROBOT_AND_PATH", PROBLEMS[problem])
        out = subprocess.run([sys.executable, "-c", child], env=env, capture_output=True, text=True,
                             cwd=code_dir)
    if out.returncode != 0:
        raise RuntimeError(f"the cold solve of {code_dir} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def estimate(calls: int, asm: int) -> float:
    return CALL_SECONDS * calls + ASM_LINE_SECONDS * asm


def report(label: str, doc: dict, verbose: bool) -> float:
    calls, asm = doc["calls"], doc["asm"]
    names = sorted(set(calls) | set(asm), key=lambda k: -estimate(calls.get(k, 0), asm.get(k, 0)))
    if verbose:
        for name in names:
            c, a = calls.get(name, 0), asm.get(name, 0)
            print(f"  {name:34s} {c / 1e3:8.0f} k calls {a:7d} asm lines  ~{estimate(c, a):.3f} s")
    total_calls, total_asm = sum(calls.values()), sum(asm.values())
    seconds = estimate(total_calls, total_asm)
    print(f"{label:9s} {len(names):3d} dispatchers, {total_calls / 1e6:.3f} M calls, {total_asm:6d} asm lines, "
          f"~{seconds:.2f} s of compilation (t_e = {doc['duration']:.6f} s)")
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, default=None,
                        help="directory of other cpptp code to count as well (its repository root)")
    parser.add_argument("--verbose", action="store_true", help="one line per dispatcher")
    parser.add_argument("--robot", choices=sorted(PROBLEMS), default="seed",
                        help="the seed task (issue 10's figure) or issue 18's UR5 case")
    args = parser.parse_args()
    here = Path(__file__).resolve().parents[1]
    mine = report("this", count_tree(here, args.robot), args.verbose)
    if args.baseline is not None:
        base = report("baseline", count_tree(args.baseline.resolve(), args.robot), args.verbose)
        print(f"estimated compile time / baseline's: {mine / base:.3f}")


if __name__ == "__main__":
    main()
