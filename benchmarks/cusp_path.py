"""The check between grid points on a path through a resampled OCP motion (issue 18, item 2).

Usage: python benchmarks/cusp_path.py [N ...]   (default: 100 1000 2500 5000 10000 20000 40000)
       python benchmarks/cusp_path.py --ur5-time [N ...]   (default: 1000 5000)

The seed arm's minimum-time OCP (Hermite–Simpson, N = 100) from the default
guess and the best of an 8-start multi-start (seed 0), each resampled at 1 ms;
the path through those samples is a quintic spline on their chord length
(``JointPath(q, degree=5)``).  It turns within the first 0.1 % of ``s``, where
the motion starts from rest.  For each grid ``N`` the script prints, with the
default ``LimitEnforcement.THROUGHOUT``: the status, the number of grid points
after refinement, the duration, its gap to ``GRID_POINTS`` on the same
(refined) grid and on the uniform grid of ``N`` intervals, and the audit's
worst ratio at 0.1 ms (``ok`` within the audit's default tolerance 1e-6).

``--ur5-time``: the wall time of such a path on the UR5 instead: the path
through the 1 ms samples of the DP's motion along 5 random joint points in
±1.2 rad (seed 0, N = 300), solved with ``THROUGHOUT`` and with
``GRID_POINTS`` on N intervals, best of 5 each, alternating.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from cpptp import ocp
from cpptp.cp import DPOptions, LimitEnforcement, solve
from cpptp.paths import JointPath
from cpptp.robots import load

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
GRIDS = (100, 1000, 2500, 5000, 10000, 20000, 40000)


def resampled_path(res) -> JointPath:
    """The quintic spline through the 1 ms samples of an OCP motion (repeated samples dropped)."""
    q = res.trajectory.resample(1e-3).q
    return JointPath(q[np.r_[True, np.any(np.diff(q, axis=0) != 0.0, axis=1)]], degree=5)


def ur5_time(grids: list[int]) -> None:
    """Best-of-5 wall times of THROUGHOUT and GRID_POINTS on a UR5 path through 1 ms samples."""
    import time

    ur5 = load("ur5")
    points = np.random.default_rng(0).uniform(-1.2, 1.2, size=(5, 6))
    path = resampled_path(solve(ur5, JointPath(points), DPOptions(grid=300)))
    print(f"UR5 path through the 1 ms samples of a DP motion: {path.interior_knots.size + 1} pieces")
    solve(ur5, path, DPOptions(grid=grids[0]))          # kernels loaded and compiled outside the clock
    for grid in grids:
        best = {LimitEnforcement.THROUGHOUT: math.inf, LimitEnforcement.GRID_POINTS: math.inf}
        for _ in range(5):
            for enforcement in best:
                t0 = time.perf_counter()
                solve(ur5, path, DPOptions(grid=grid, enforcement=enforcement))
                best[enforcement] = min(best[enforcement], time.perf_counter() - t0)
        through, points_only = best[LimitEnforcement.THROUGHOUT], best[LimitEnforcement.GRID_POINTS]
        print(f"N = {grid:6d}: THROUGHOUT {1e3 * through:7.1f} ms, GRID_POINTS {1e3 * points_only:6.1f} ms, "
              f"ratio {through / points_only:5.1f}")


def main(argv: list[str]) -> None:
    if "--ur5-time" in argv:
        ur5_time([int(a) for a in argv[1:] if a != "--ur5-time"] or [1000, 5000])
        return
    grids = [int(a) for a in argv[1:]] or list(GRIDS)
    arm = load("planar2dof")
    problem, method = ocp.MinimumTime(START, GOAL), ocp.HermiteSimpson(100)
    default = ocp.solve(arm, problem, method)
    best = ocp.multistart(arm, problem, method, starts=8, seed=0).best
    print(f"OCP t_e: default guess {default.duration:.6f} s, best of 8 {best.duration:.6f} s")
    print(f"{'path':8} {'N':>6} {'status':18} {'points':>6} {'t_e [s]':>9} {'gap same grid':>13} "
          f"{'gap uniform':>11} {'audit 0.1 ms':>13}")
    for name, res in (("default", default), ("best", best)):
        path = resampled_path(res)
        for grid in grids:
            dp = solve(arm, path, DPOptions(grid=grid))
            uniform = solve(arm, path, DPOptions(grid=grid, enforcement=LimitEnforcement.GRID_POINTS))
            if not dp.ok:
                print(f"{name:8} {grid:6d} {dp.status.value:18} {dp.s.size:6d} {'':>9} {'':>13} {'':>11} "
                      f"{'':>13}  GRID_POINTS {uniform.status.value} {uniform.duration:.6f}")
                continue
            same = solve(arm, path, DPOptions(grid=dp.s, enforcement=LimitEnforcement.GRID_POINTS))
            audit = dp.trajectory.audit(arm, dt=1e-4)
            print(f"{name:8} {grid:6d} {dp.status.value:18} {dp.s.size:6d} {dp.duration:9.6f} "
                  f"{dp.duration / same.duration - 1:13.3e} {dp.duration / uniform.duration - 1:11.3e} "
                  f"{audit.worst_ratio:11.7f} {'ok' if audit.ok else 'NO'}")


if __name__ == "__main__":
    main(sys.argv)
