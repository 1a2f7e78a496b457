"""DP versus toppra, side by side, on the seed arm and a UR5 path, issue 18's UR5 case and a seeded suite.

Usage: python benchmarks/bench_cp.py [--repeat R] [--part table issue suite stages]

``table``: for N = 200, 1000, 5000 prints each solver's duration t_e, its wall
time (projection of the dynamics included for both: cpptp's `solve` projects,
toppra computes its constraint coefficients inside the solve) and the ratio
DP/toppra, for the default (limits held throughout every interval) and for
``LimitEnforcement.GRID_POINTS`` (constraints at both ends of each interval
only, toppra's interpolation scheme, the same problem as toppra's).  Same grid
for all.  Best of R runs after a warm-up.

``issue``: issue 18's UR5 case (the shipped UR5 without friction, 5 random
joint points in ±1.2 rad, N = 1000): the same columns, and the default's wall
time split into set-up (projection at the grid points and the midpoints,
checks) and solve (DP rounds, interval checks, the trajectory), from
``CPResult.timing`` of its best run.

``stages``: where the default's time goes on issue 18's case: the path's
evaluation, the rigid-body terms, the projections at the grid points and the
midpoints (apart, and in the one pass ``solve`` makes where the tree has
``project_at_pair``), the interval check's set-up, and the rest (best of R
each; needs this code's ``Robot.rigid_path_terms``).

``suite``: the 40 seeded problems of ``_cases.seeded_suite`` (20 seed arm,
20 UR5, N = 1000): the median ratio DP/toppra over the problems both solve,
per robot and overall, for the default and for grid points only.
"""

from __future__ import annotations

import argparse
import statistics

from _cases import best_of, issue18_case, seed_case, seeded_suite, ur5_case

from cpptp.cp import DPOptions, LimitEnforcement, solve
from cpptp.reference import Scheme, toppra_solve


def _timed(robot, path, N, repeat):
    """Best wall times (s) and results: default DP, grid-points-only DP, toppra; and the default's best timing."""
    best = [float("inf")] * 3
    results = [None] * 3
    timing = None
    for _ in range(repeat):      # alternating, so that a load peak hits all three alike
        for k, run in enumerate((
                lambda: solve(robot, path, options=DPOptions(grid=N)),
                lambda: solve(robot, path, options=DPOptions(grid=N, enforcement=LimitEnforcement.GRID_POINTS)),
                lambda: toppra_solve(robot, path, grid=N, scheme=Scheme.INTERPOLATION))):
            t, out = best_of(run, 1)
            if t < best[k]:
                best[k], results[k] = t, out
                if k == 0:
                    timing = out.timing
    return best, results, timing


def table(repeat):
    print(f"{'case':9} {'N':>5} {'t_e DP [s]':>12} {'t_e toppra [s]':>15} {'diff %':>9} "
          f"{'DP [ms]':>9} {'toppra [ms]':>12} {'DP/toppra':>10} {'grid-only/toppra':>17}")
    for name, robot, path in (seed_case(), ur5_case()):
        solve(robot, path, options=DPOptions(grid=100))  # warm-up: loads the Numba cache
        toppra_solve(robot, path, grid=100)
        for N in (200, 1000, 5000):
            (t_dp, t_grid, t_tp), (res, _, ref), _ = _timed(robot, path, N, repeat)
            diff = 100.0 * (res.duration / ref.duration - 1.0)
            print(f"{name:9} {N:5d} {res.duration:12.6f} {ref.duration:15.6f} {diff:9.4f} "
                  f"{1e3 * t_dp:9.2f} {1e3 * t_tp:12.2f} {t_dp / t_tp:10.3f} {t_grid / t_tp:17.3f}")


def issue(repeat):
    name, robot, path = issue18_case()
    solve(robot, path, options=DPOptions(grid=100))
    toppra_solve(robot, path, grid=100)
    (t_dp, t_grid, t_tp), (res, grid, ref), timing = _timed(robot, path, 1000, repeat)
    print(f"{name}, N = 1000 (best of {repeat}): t_e DP {res.duration:.6f} s, grid points only "
          f"{grid.duration:.6f} s, toppra {ref.duration:.6f} s")
    print(f"  DP {1e3 * t_dp:.2f} ms (set-up {1e3 * timing.setup:.2f} ms, solve {1e3 * timing.solve:.2f} ms, "
          f"rounds {res.stats.rounds}), grid points only {1e3 * t_grid:.2f} ms, toppra {1e3 * t_tp:.2f} ms")
    print(f"  DP/toppra {t_dp / t_tp:.3f}, grid-only/toppra {t_grid / t_tp:.3f}")


def stages(repeat):
    from cpptp.cp import project
    from cpptp.cp.intervals import IntervalCheck, midpoints
    from cpptp.cp import projection
    from cpptp.cp.projection import make_grid, project_at

    name, robot, path = issue18_case()
    s = make_grid(1000)
    middle_s = midpoints(s)
    q, dq, ddq = path.evaluate(s)
    grid_pd, middle_pd = project(robot, path, 1000), project_at(robot, path, middle_s)
    steps = {
        "solve (default), all of it": lambda: solve(robot, path, options=DPOptions(grid=1000)),
        "path.evaluate, grid points": lambda: path.evaluate(s),
        "path.evaluate, midpoints": lambda: path.evaluate(middle_s),
        "rigid_path_terms, grid points": lambda: robot.rigid_path_terms(q, dq, ddq),
        "project, grid points (all)": lambda: project(robot, path, 1000),
        "project_at, midpoints (all)": lambda: project_at(robot, path, middle_s),
        # solve's own: the grid and its midpoints in one pass (a tree before it has none)
        **({"project_at_pair, both (all)": lambda: projection.project_at_pair(robot, path, s, middle_s)}
           if hasattr(projection, "project_at_pair") else {}),
        "IntervalCheck set-up": lambda: IntervalCheck(grid_pd, middle_pd),
        "PathDynamics.constraint_rows": grid_pd.constraint_rows,
    }
    best = {label: float("inf") for label in steps}
    for step in steps.values():
        step()
    for _ in range(repeat):
        for label, step in steps.items():
            best[label] = min(best[label], best_of(step, 1)[0])
    timing = solve(robot, path, options=DPOptions(grid=1000)).timing
    print(f"{name}, N = 1000, where the default's time goes (best of {repeat}, ms):")
    for label, seconds in best.items():
        print(f"  {label:32} {1e3 * seconds:7.3f}")
    print(f"  (one more solve's timing: set-up {1e3 * timing.setup:.3f}, solve {1e3 * timing.solve:.3f})")


def suite(repeat):
    ratios = {"seed arm": ([], []), "UR5": ([], [])}
    skipped = 0
    for name, robot, path, N in seeded_suite():
        solve(robot, path, options=DPOptions(grid=100))
        (t_dp, t_grid, t_tp), (res, grid, ref), _ = _timed(robot, path, N, repeat)
        if not (res.status.ok and grid.status.ok and ref.ok):
            skipped += 1
            continue
        group = ratios["seed arm" if name.startswith("seed") else "UR5"]
        group[0].append(t_dp / t_tp)
        group[1].append(t_grid / t_tp)
    every = ([r for g in ratios.values() for r in g[0]], [r for g in ratios.values() for r in g[1]])
    print(f"seeded suite, N = 1000 (best of {repeat}; {skipped} problems not solved by all three left out):")
    for label, (default, grid) in (*ratios.items(), ("all", every)):
        print(f"  {label:9} {len(default):3d} problems: median DP/toppra {statistics.median(default):.3f}, "
              f"grid-only/toppra {statistics.median(grid):.3f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--part", nargs="+", choices=("table", "issue", "suite", "stages"),
                    default=["table", "issue", "suite"])
    args = ap.parse_args()
    for part in args.part:
        {"table": table, "issue": issue, "suite": suite, "stages": stages}[part](args.repeat)


if __name__ == "__main__":
    main()
