"""The robustness suites of tests/test_robustness.py, with figures (not a test).

Usage: python benchmarks/robustness.py [--quick]

For each seeded random CP problem (tests/robustness_cases.py; the quick suite's
100 and the slow suite's 500) it solves with the default
``LimitEnforcement.THROUGHOUT`` and with ``GRID_POINTS``, audits both at 1 ms,
and, without friction, runs toppra (interpolation scheme, same grid).  Prints:
the counts of outcomes and of toppra agreement, the distribution of the audit's
worst ratio for both schemes, the t_e cost of THROUGHOUT against GRID_POINTS
by grid size, and the wall time of both against toppra's on the frictionless
problems (projection included for both; sums over the problems).
"""

from __future__ import annotations

import argparse
import collections
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

from robustness_cases import (QUICK_GRIDS, SLOW_GRIDS, leaves_range, problem,  # noqa: E402
                              toppra_profile_admissible)

from cpptp.cp import DPOptions, LimitEnforcement, solve  # noqa: E402
from cpptp.reference import Scheme, toppra_solve  # noqa: E402

SUITES = (("quick", 9, 100, QUICK_GRIDS), ("slow", 90, 500, SLOW_GRIDS))


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _quantiles(values):
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return "none"
    q = np.quantile(v, [0.0, 0.5, 0.9, 0.99, 1.0])
    return "min {:.7f}  median {:.7f}  p90 {:.7f}  p99 {:.7f}  max {:.7f}".format(*q)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the quick suite only")
    args = ap.parse_args()
    warm = problem(9, 0)
    solve(warm.robot, warm.path, options=DPOptions(grid=50))
    toppra_solve(warm.robot, warm.path, grid=50)
    for name, seed, count, grids in SUITES[:1] if args.quick else SUITES:
        outcomes = collections.Counter()
        ratios = {LimitEnforcement.THROUGHOUT: [], LimitEnforcement.GRID_POINTS: []}
        audit_fail = collections.Counter()
        cost = collections.defaultdict(list)
        rounds = collections.Counter()
        agree = disagree = toppra_bad = 0
        toppra_gap = []
        wall = collections.Counter()
        for k in range(count):
            p = problem(seed, k, grids)
            res, t_new = _timed(lambda: solve(p.robot, p.path, options=DPOptions(grid=p.grid), **p.speeds))
            old, t_old = _timed(lambda: solve(p.robot, p.path, options=DPOptions(grid=p.grid, enforcement=LimitEnforcement.GRID_POINTS), **p.speeds))
            outcomes[res.status.name] += 1
            if res.status.name == "INFEASIBLE_POSITION" and not leaves_range(p):
                outcomes["position false alarm"] += 1
            if res.ok:
                rounds[res.stats.rounds] += 1
            for scheme, r in ((LimitEnforcement.THROUGHOUT, res), (LimitEnforcement.GRID_POINTS, old)):
                if r.ok:
                    audit = r.trajectory.audit(p.robot, dt=1e-3)
                    ratios[scheme].append(audit.worst_ratio)
                    audit_fail[scheme] += not audit.ok
            if res.ok and old.ok:
                cost[p.grid].append(res.duration / old.duration - 1.0)
            if p.frictionless and not p.has_range:
                ref, t_ref = _timed(lambda: toppra_solve(p.robot, p.path, grid=p.grid,
                                                         scheme=Scheme.INTERPOLATION, **p.speeds))
                toppra_ok = ref.ok
                toppra_bad += toppra_ok and not toppra_profile_admissible(p, ref)
                toppra_ok = toppra_ok and toppra_profile_admissible(p, ref)
                same = res.ok == toppra_ok
                agree += same
                disagree += not same
                if res.ok and toppra_ok:
                    toppra_gap.append(res.duration / ref.duration - 1.0)
                wall["throughout"] += t_new
                wall["grid points"] += t_old
                wall["toppra"] += t_ref
        print(f"== {name} suite: {count} problems (seed {seed}, N in {grids})")
        print("  outcomes (THROUGHOUT): " + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items())))
        print(f"  DP rounds of the feasible ones: {dict(sorted(rounds.items()))}")
        for scheme, vals in ratios.items():
            print(f"  audit worst ratio at 1 ms, {scheme.name:10}: {len(vals)} feasible, "
                  f"{audit_fail[scheme]} fail the default audit")
            print(f"      {_quantiles(vals)}")
        print("  t_e cost of THROUGHOUT against GRID_POINTS (relative):")
        for grid in sorted(cost):
            c = np.asarray(cost[grid])
            print(f"      N = {grid:4d}: {c.size:3d} problems, median {np.median(c):.2e}, "
                  f"p90 {np.quantile(c, 0.9):.2e}, max {c.max():.2e}")
        print(f"  toppra (frictionless, no joint range): {toppra_bad} toppra profiles break a limit at "
              f"their own grid points (counted infeasible); feasibility agrees {agree}, differs {disagree}; "
              f"t_e / t_e toppra - 1: {_quantiles(toppra_gap)}")
        print(f"  wall time on those, sum: THROUGHOUT {wall['throughout']:.3f} s, GRID_POINTS "
              f"{wall['grid points']:.3f} s, toppra {wall['toppra']:.3f} s; ratios to toppra "
              f"{wall['throughout'] / wall['toppra']:.3f} and {wall['grid points'] / wall['toppra']:.3f}")


if __name__ == "__main__":
    main()
