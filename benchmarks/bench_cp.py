"""DP versus toppra, side by side, on the seed arm and a UR5 path.

Usage: python benchmarks/bench_cp.py [--repeat R]

For N = 200, 1000, 5000 prints each solver's duration t_e, its wall time
(projection of the dynamics included for both: cpptp's `solve` projects,
toppra computes its constraint coefficients inside the solve) and the ratio
DP/toppra, for the default (limits held throughout every interval) and for
``LimitEnforcement.GRID_POINTS`` (constraints at both ends of each interval
only, toppra's interpolation scheme, the same problem as toppra's).  Same grid
for all.  Best of R runs after a warm-up.
"""

from __future__ import annotations

import argparse

from _cases import best_of, seed_case, ur5_case

from cpptp.cp import DPOptions, LimitEnforcement, solve
from cpptp.reference import Scheme, toppra_solve


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"{'case':9} {'N':>5} {'t_e DP [s]':>12} {'t_e toppra [s]':>15} {'diff %':>9} "
          f"{'DP [ms]':>9} {'toppra [ms]':>12} {'DP/toppra':>10} {'grid-only/toppra':>17}")
    for name, robot, path in (seed_case(), ur5_case()):
        solve(robot, path, options=DPOptions(grid=100))  # warm-up: loads the Numba cache
        toppra_solve(robot, path, grid=100)
        for N in (200, 1000, 5000):
            t_dp, res = best_of(lambda: solve(robot, path, options=DPOptions(grid=N)), args.repeat)
            t_tp, ref = best_of(lambda: toppra_solve(robot, path, grid=N, scheme=Scheme.INTERPOLATION),
                                args.repeat)
            t_grid, _ = best_of(lambda: solve(robot, path, options=DPOptions(grid=N, enforcement=LimitEnforcement.GRID_POINTS)),
                                args.repeat)
            diff = 100.0 * (res.duration / ref.duration - 1.0)
            print(f"{name:9} {N:5d} {res.duration:12.6f} {ref.duration:15.6f} {diff:9.4f} "
                  f"{1e3 * t_dp:9.2f} {1e3 * t_tp:12.2f} {t_dp / t_tp:10.3f} {t_grid / t_tp:17.3f}")


if __name__ == "__main__":
    main()
