"""What a cold first solve compiles (docs/cp.md, "First run"): each kernel once, no value-function code.

A fresh interpreter with an empty Numba cache solves the seed task time-optimally
and lists the dispatchers Numba compiled (its compile events) with their number
of signatures.  A second signature (a literal integer argument, another array
layout) or the value-function kernels in a time-optimal solve would each cost
a first run compile time of their own.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, math
from numba.core import event
compiled = {}

class Compiles(event.Listener):
    def on_start(self, e):
        d = e.data.get("dispatcher")
        if d is not None:
            compiled[d.py_func.__module__ + "." + d.py_func.__qualname__] = d

    def on_end(self, e):
        pass

event.register("numba:compile", Compiles())
from cpptp.cp import DPOptions, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF
res = solve(Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]]), DPOptions(grid=200))
print(json.dumps({"ok": res.ok, "signatures": {k: len(d.signatures) for k, d in compiled.items()}}))
"""


@pytest.mark.slow
def test_cold_time_optimal_solve_compiles_each_kernel_once_and_no_value_function(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True,
                         cwd=ROOT, timeout=300)
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout.strip().splitlines()[-1])
    assert doc["ok"]
    ours = {name: n for name, n in doc["signatures"].items() if name.startswith("cpptp.")}
    for kernel in ("controllable_sets.maximum_velocity_curve", "controllable_sets.controllable_sets",
                   "kernels.transition_interval", "value_kernels.forward_pass",
                   "interval_kernels.check_intervals"):
        assert ours.get("cpptp.cp." + kernel) == 1, (kernel, ours)
    assert all(n == 1 for n in ours.values()), ours
    value_function_code = {"_stage_cost", "_best_next", "_bellman_next", "_interp_value", "_level_w",
                           "_level_position", "value_function"}
    assert not {name.rsplit(".", 1)[1] for name in ours} & value_function_code, ours
