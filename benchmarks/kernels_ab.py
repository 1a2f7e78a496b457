"""Warm speed of the time-optimal DP kernels against another checkout's, side by side.

Loads the kernel modules (``cpptp/cp/kernels.py``, ``value_kernels.py``) of
this tree and of ``--baseline DIR`` (e.g. a ``git worktree add /tmp/old HEAD~3``
of the code before a change) into one process and times MVC, controllable sets and forward pass of each on the same
arrays, alternating between the two, best of ``--repeat`` after a warm-up
(seed arm and UR5 path of ``_cases.py``, N = 1000 and 5000, bounds at the grid
points).  Prints milliseconds and the ratio this/baseline, and checks that both
give the same profile bit for bit.  Run:

    python benchmarks/kernels_ab.py --baseline DIR [--repeat 20]
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
import types
from pathlib import Path

import numpy as np
from _cases import seed_case, ur5_case

from cpptp.cp import project


def load_kernels(root: Path, alias: str):
    """The kernel modules ``cp.kernels`` and ``cp.value_kernels`` of the tree at ``root``, as package ``alias``."""
    for name, folder in ((alias, root / "cpptp"), (alias + ".cp", root / "cpptp" / "cp")):
        package = types.ModuleType(name)
        package.__path__ = [str(folder)]
        sys.modules[name] = package
    kernels = importlib.import_module(alias + ".cp.kernels")
    try:   # the MVC and the backward sweep have had a module of their own since issue 15
        sweeps = importlib.import_module(alias + ".cp.controllable_sets")
        kernels = types.SimpleNamespace(**{**vars(kernels), "maximum_velocity_curve": sweeps.maximum_velocity_curve,
                                           "controllable_sets": sweeps.controllable_sets,
                                           "rest_intervals": getattr(sweeps, "rest_intervals", None)})
    except ModuleNotFoundError:
        pass
    try:
        value_kernels = importlib.import_module(alias + ".cp.value_kernels")
    except ModuleNotFoundError:   # a tree from before the time-energy kernels had a module of their own
        value_kernels = None
    return kernels, value_kernels


def time_optimal(modules, A, B, C, D, lo, hi, s, xcap):
    """The three kernels of a time-optimal DP round; returns (x, seconds of each).

    Kernels that write into arrays passed in (``WORK_SHAPE`` defined) or take
    the rows stacked (``stack_rows``) and those of older trees are all called.
    """
    k, v = modules
    writes = hasattr(k, "WORK_SHAPE")
    if hasattr(k, "stack_rows"):   # kernels that take the rows stacked
        rows = k.stack_rows(A, B, C, D, lo, hi)
    else:
        rows = (A, B, C, D, lo, hi)
    t0 = time.perf_counter()
    if writes:
        mvc = np.empty(s.size)
        k.maximum_velocity_curve(*rows, xcap, mvc)
    else:
        mvc = k.maximum_velocity_curve(A, B, C, D, lo, hi, xcap)
    t1 = time.perf_counter()
    none = (np.zeros(0), np.zeros(0), np.zeros(0, dtype=np.bool_))
    # since the sweep hands the forward pass the intervals its tops reach (top_next), both take one more array
    # and the intervals on which holding still is admissible (rest_intervals) to the sweep
    new = k.controllable_sets.py_func.__code__.co_argcount == 13
    top = (np.empty((2, s.size)),) if new else ()
    if writes:
        k_lo, k_hi, work = np.empty(s.size), np.empty(s.size), np.empty(k.WORK_SHAPE)
        rests = (k.rest_intervals(*rows),) if new else ()
        k.controllable_sets(*rows, s, mvc, 0.0, *none, k_lo, k_hi, *top, *rests, work)
    else:
        k_lo, k_hi, _ = k.controllable_sets(A, B, C, D, lo, hi, s, mvc, 0.0, *none)
    t2 = time.perf_counter()
    if writes:
        x = np.empty(s.size)
        v.forward_pass(*rows, np.ones(1), 0, s, k_lo, k_hi, *top, None, 0, 0.0, 0.0, 1e-8, x, work)
    elif hasattr(k, "time_optimal_forward_pass"):
        x = k.time_optimal_forward_pass(A, B, C, D, lo, hi, s, k_lo, k_hi, 0.0)[0]
    else:
        x = k.forward_pass(A, B, C, D, lo, hi, np.ones(1), 0, s, k_lo, k_hi, np.zeros((s.size, 1)), 0,
                           0.0, 0.0, 1e-8)[0]
    t3 = time.perf_counter()
    return x, np.array([t1 - t0, t2 - t1, t3 - t2])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, required=True)
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    mine = load_kernels(Path(__file__).resolve().parents[1], "kernels_this")
    base = load_kernels(args.baseline.resolve(), "kernels_baseline")
    print(f"{'case':9s} {'N':>5s} {'stage':>12s} {'this [ms]':>10s} {'base [ms]':>10s} {'ratio':>7s}")
    for name, robot, path in (seed_case(), ur5_case()):
        for n in (1000, 5000):
            pd = project(robot, path, n)
            A, B, C, D, lo, hi = pd.constraint_rows()
            lo = np.ascontiguousarray(np.broadcast_to(lo, A.shape))
            hi = np.ascontiguousarray(np.broadcast_to(hi, A.shape))
            args_ = (A, B, C, D, lo, hi, pd.s, np.minimum(pd.speed_bound(), 1e12))
            x_mine, _ = time_optimal(mine, *args_)   # warm-up (compiles or loads the cache)
            x_base, _ = time_optimal(base, *args_)
            assert np.array_equal(x_mine, x_base), "the two kernels give different profiles"
            best = {id(mine): np.full(3, np.inf), id(base): np.full(3, np.inf)}
            for _ in range(args.repeat):
                for modules in (mine, base):
                    best[id(modules)] = np.minimum(best[id(modules)], time_optimal(modules, *args_)[1])
            stages = ("MVC", "controllable", "forward", "total")
            b_mine = np.append(best[id(mine)], best[id(mine)].sum()) * 1e3
            b_base = np.append(best[id(base)], best[id(base)].sum()) * 1e3
            for stage, t_m, t_b in zip(stages, b_mine, b_base):
                print(f"{name:9s} {n:5d} {stage:>12s} {t_m:10.3f} {t_b:10.3f} {t_m / t_b:7.3f}")


if __name__ == "__main__":
    main()
