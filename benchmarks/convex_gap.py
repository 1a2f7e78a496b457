"""How far the DP's time–energy cost is from the exact optimum of the same discretised problem.

Usage: python benchmarks/convex_gap.py [--grids 100 200 500 1000] [--levels 40 160]

For the seed arm's straight line and the UR5 path of benchmarks/_cases.py
(no friction), each grid N and each energy weight k_E, solves the DP
(`cpptp.cp.solve` with the limits at the grid points, the problem the
reference solves, at each level count; k_E = 0 at its default, no levels)
and the convex reference (`cpptp.reference.convex_solve`, an SOCP
by Clarabel on the DP's own projection), and prints:

- J ref: the reference's cost (eq. 6 of its profile, recomputed in NumPy), s;
- ref bracket: (J ref − Clarabel's dual bound) / J ref, how tightly the
  reference pins the optimum;
- gap M: (J DP − J ref) / J ref of the DP at M levels;
- DP ms / ref ms: wall times of the DP at the first level count and of the
  reference (model building included), and their ratio.

Then the checks that make the reference a reference: the DP's reported cost
against its profile's cost recomputed by the reference's cost function, the
DP profile's limit violation in the reference's constraints, and at k_E = 0
the reference's duration against the DP's and toppra's (interpolation scheme).
"""

from __future__ import annotations

import argparse
import time
import warnings

from _cases import seed_case, ur5_case

from cpptp.cp import solve
from cpptp.reference import Scheme, convex_solve, limit_violation, profile_cost, toppra_solve

ENERGY_WEIGHTS = (0.0, 0.1, 0.3, 1.0, 3.0, 10.0)

# The reference is the DP's problem with the limits at the grid points; cp.solve's
# margins for the limits between grid points (LimitEnforcement.THROUGHOUT) make a
# tighter problem, so the DP runs with the grid-point scheme here.
from cpptp.cp import DPOptions, LimitEnforcement  # noqa: E402

GRID_POINTS = LimitEnforcement.GRID_POINTS


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grids", type=int, nargs="+", default=[100, 200, 500, 1000])
    ap.add_argument("--levels", type=int, nargs="+", default=[40, 160])
    args = ap.parse_args()
    gap_heads = " ".join(f"{'gap ' + str(m) + ' %':>11}" for m in args.levels)
    print(f"{'case':9} {'N':>5} {'k_E':>5} {'J ref [s]':>12} {'ref bracket':>12} {gap_heads} "
          f"{'DP ms':>8} {'ref ms':>8} {'DP/ref':>7}  ref status")
    worst_cost_check = worst_violation = worst_t0 = worst_ref_violation = worst_bracket = 0.0
    worst_gap = {m: 0.0 for m in args.levels}
    for name, robot, path in (seed_case(), ur5_case()):
        solve(robot, path, options=DPOptions(grid=100, energy_weight=1.0))  # warm-up: loads the Numba cache
        for N in args.grids:
            for k_e in ENERGY_WEIGHTS:
                runs = []
                for m in (args.levels if k_e > 0 else [None]):
                    t0 = time.perf_counter()
                    res = solve(robot, path, options=DPOptions(grid=N, energy_weight=k_e, levels=m, enforcement=GRID_POINTS))
                    runs.append((res, time.perf_counter() - t0))
                    assert res.ok, res.message
                    own, _ = profile_cost(res.dynamics, res.x, k_e)
                    worst_cost_check = max(worst_cost_check, abs(own / res.cost - 1.0))
                    worst_violation = max(worst_violation, limit_violation(res.dynamics, res.x))
                with warnings.catch_warnings():
                    # Clarabel's "reduced accuracy" stop is reported in the status column
                    warnings.simplefilter("ignore")
                    ref = convex_solve(robot, path, dynamics=runs[0][0].dynamics, energy_weight=k_e)
                bracket = (ref.cost - ref.dual_cost) / ref.cost
                worst_bracket = max(worst_bracket, bracket)
                worst_ref_violation = max(worst_ref_violation, ref.violation)
                gaps = [r.cost / ref.cost - 1.0 for r, _ in runs]
                if k_e > 0:
                    for m, g in zip(args.levels, gaps):
                        worst_gap[m] = max(worst_gap[m], g)
                    cells = " ".join(f"{100 * g:11.5f}" for g in gaps)
                else:
                    cells = f"{100 * gaps[0]:11.5f}" + " " * (12 * (len(args.levels) - 1))
                    tp = toppra_solve(robot, path, grid=N, scheme=Scheme.INTERPOLATION)
                    worst_t0 = max(worst_t0, abs(ref.duration / runs[0][0].duration - 1.0),
                                   abs(ref.duration / tp.duration - 1.0))
                t_dp = runs[0][1]
                print(f"{name:9} {N:5d} {k_e:5.1f} {ref.cost:12.6f} {bracket:12.1e} {cells} "
                      f"{1e3 * t_dp:8.1f} {1e3 * ref.timing.total:8.1f} {t_dp / ref.timing.total:7.3f}  "
                      f"{ref.solver_status}", flush=True)
    print()
    for m in args.levels:
        print(f"largest DP gap at {m} levels (k_E > 0): {100 * worst_gap[m]:.5f} %")
    print(f"DP cost against its profile's cost by the reference's cost function: {worst_cost_check:.1e} (relative)")
    print(f"DP profiles' largest limit violation in the reference's constraints: {worst_violation:.1e} (relative)")
    print(f"reference: largest bracket {worst_bracket:.1e}, largest limit violation {worst_ref_violation:.1e} (relative)")
    print(f"k_E = 0: reference duration against the DP's and toppra's: {worst_t0:.1e} (relative)")


if __name__ == "__main__":
    main()
