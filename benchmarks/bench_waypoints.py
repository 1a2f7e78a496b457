"""Timing a planner's waypoint list: WaypointPath against stopping at every waypoint (issue 20).

Usage: python benchmarks/bench_waypoints.py [--seeds S] [--grid N] [--totg-source DIR]

The shipped UR5 (torque, speed and acceleration limits, friction) through S
seeded waypoint lists as a sampling planner returns them: 6 waypoints from a
mid-range posture, each step up to 0.8 rad per joint (the lists of
tests/test_waypoint_path.py).  For each list, the DP (``cp.solve``, N
intervals, limits held between grid points), every motion audited at 1 ms:

- ``stop``: stopping at every waypoint, ``WaypointPath(max_deviation=0)``'s
  sections timed rest to rest one after the other (``cp.solve_sections``, as
  every motion here: a WaypointPath on its grid refined in the blends);
- ``WaypointPath`` at ``max_deviation`` 0.01, 0.05 and 0.1 rad: ``t_e`` and its
  ratio to ``stop``;
- ``JointPath`` (the interpolating spline through the same waypoints, degree 4),
  for reference, with its largest distance to the polyline (it leaves the tube
  the planner checked).
- small tubes on seed 0: ``cp.solve`` on the uniform grid against
  ``cp.solve_sections`` on the refined one.

With ``--totg-source DIR`` (a checkout of Kunz and Stilman's own TOTG code,
github.com/tobiaskunz/trajectories: Path.cpp, Trajectory.cpp; built here with
g++ against CasADi's Eigen headers), the first list once more on the UR5 with
its speed and acceleration limits only (TOTG's limits; no torque limit, no
friction), TOTG against the DP on the WaypointPath at the same ``max_deviation``,
with TOTG's peak speed and acceleration (differences of its 1 ms samples)
against the limits.
TOTG's ``maxDeviation`` bounds the circular blend's distance to the waypoint
itself, cpptp's the distance to the polyline (no larger): the printed largest
distance to the polyline of each motion says what each used, and the last
columns time the WaypointPath in the tube TOTG's motion used.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path as FsPath

import numpy as np

from cpptp import cp
from cpptp.paths import JointPath, WaypointPath
from cpptp.robots import load

DEVIATIONS = (0.01, 0.05, 0.1)


def waypoints(seed: int, count: int = 6) -> np.ndarray:
    """The seeded planner-like list of tests/test_waypoint_path.py (UR5, rad)."""
    rng = np.random.default_rng(seed)
    start = np.array([0.0, -1.2, 1.6, -1.6, -1.57, 0.0])
    return start + np.cumsum(np.vstack([np.zeros(6), rng.uniform(-0.8, 0.8, (count - 1, 6))]), axis=0)


def distance_to_polyline(points: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Euclidean distance of each row of ``q`` (K, n) to the polyline through ``points``, rad."""
    best = np.full(len(q), np.inf)
    for a, b in zip(points[:-1], points[1:]):
        d = b - a
        lam = np.clip((q - a) @ d / (d @ d), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(q - (a + lam[:, None] * d), axis=1))
    return best


def timed(robot, path, options):
    """``cp.solve_sections``: t_e, wall time, and whether the joined motion's audit at 1 ms passes."""
    t0 = time.perf_counter()
    res = cp.solve_sections(robot, path, options)
    wall = time.perf_counter() - t0
    if not res.ok:
        return float("nan"), wall, False
    return res.duration, wall, res.trajectory.audit(robot).ok


def dp_table(seeds: int, grid: int) -> None:
    robot = load("ur5")
    options = cp.DPOptions(grid=grid)
    timed(robot, JointPath(waypoints(0)[:2]), options)          # compile the kernels outside the figures
    head = "".join(f"  d={d:<5} ratio" for d in DEVIATIONS)
    print(f"UR5 (shipped), DP on {grid} intervals; t_e in s, ratio = t_e / stop")
    print(f"seed  stop   {head}   spline ratio  spline off-tube  solve ms (d=0.05)  audits")
    ratios = {d: [] for d in DEVIATIONS}
    spline_ratios = []
    for seed in range(seeds):
        wp = waypoints(seed)
        stop, _, ok_stop = timed(robot, WaypointPath(wp, max_deviation=0.0), options)
        row, oks = [], [ok_stop]
        wall_mid = float("nan")
        for d in DEVIATIONS:
            t_e, wall, ok = timed(robot, WaypointPath(wp, max_deviation=d), options)
            ratios[d].append(t_e / stop)
            row.append(f"  {t_e:7.4f} {t_e / stop:5.3f}")
            oks.append(ok)
            if d == 0.05:
                wall_mid = wall
        spline = JointPath(wp)
        t_sp, _, ok_sp = timed(robot, spline, options)
        oks.append(ok_sp)
        spline_ratios.append(t_sp / stop)
        off = distance_to_polyline(wp, spline.q(np.linspace(0.0, 1.0, 10_001))).max()
        print(f"{seed:4d} {stop:7.4f}{''.join(row)}   {t_sp:7.4f} {t_sp / stop:5.3f}  {off:8.3f} rad"
              f"        {1e3 * wall_mid:7.1f}        {'all OK' if all(oks) else 'FAILED ' + str(oks)}")
    means = "  ".join(f"d={d}: {np.mean(r):.3f} [{min(r):.3f}, {max(r):.3f}]" for d, r in ratios.items())
    print(f"mean ratio [min, max]: {means}; spline {np.mean(spline_ratios):.3f}")
    print(f"\nseed 0, small tubes: cp.solve on {grid} uniform intervals against cp.solve_sections "
          f"(WaypointPath.grid: {grid} and 40 across each blend)")
    wp = waypoints(0)
    stop, _, _ = timed(robot, WaypointPath(wp, max_deviation=0.0), options)
    for d in (1e-4, 1e-3, 1e-2):
        path = WaypointPath(wp, max_deviation=d)
        uniform = cp.solve(robot, path, options)
        refined, _, ok = timed(robot, path, options)
        text = f"{uniform.duration:.4f} s ({uniform.duration / stop:.3f})" if uniform.ok else uniform.status.value
        print(f"d={d:g}: uniform {text}; refined {refined:.4f} s ({refined / stop:.3f}, audit {'OK' if ok else 'FAILED'})")


DRIVER = r"""
#include <iostream>
#include <list>
#include <Eigen/Core>
#include "Path.h"
#include "Trajectory.h"
int main() {
    int n, m; double dev, step;
    std::cin >> n >> m >> dev >> step;
    Eigen::VectorXd v(n), a(n);
    for (int k = 0; k < n; ++k) std::cin >> v[k];
    for (int k = 0; k < n; ++k) std::cin >> a[k];
    std::list<Eigen::VectorXd> points;
    for (int j = 0; j < m; ++j) { Eigen::VectorXd p(n); for (int k = 0; k < n; ++k) std::cin >> p[k]; points.push_back(p); }
    Trajectory trajectory(Path(points, dev), v, a, step);
    if (!trajectory.isValid()) { std::cout << "invalid" << std::endl; return 1; }
    double T = trajectory.getDuration();
    std::cout.precision(17);
    std::cout << T << std::endl;
    for (double t = 0.0; t < T; t += 1e-3) {
        Eigen::VectorXd q = trajectory.getPosition(t), qd = trajectory.getVelocity(t);
        for (int k = 0; k < n; ++k) std::cout << q[k] << " ";
        for (int k = 0; k < n; ++k) std::cout << qd[k] << " ";
        std::cout << "\n";
    }
    return 0;
}
"""


def build_totg(source: FsPath, folder: FsPath) -> FsPath:
    import casadi

    eigen = FsPath(casadi.__file__).parent / "include" / "eigen3"
    (folder / "driver.cpp").write_text(DRIVER)
    exe = folder / "totg"
    subprocess.run(["g++", "-O2", "-w", f"-I{eigen}", f"-I{source}", str(folder / "driver.cpp"),
                    str(source / "Path.cpp"), str(source / "Trajectory.cpp"), "-o", str(exe)], check=True)
    return exe


def run_totg(exe: FsPath, wp: np.ndarray, deviation: float, v: np.ndarray, a: np.ndarray, step: float = 1e-3):
    """TOTG's duration, its 1 ms samples of q and qd, and its wall time (the process, parsing aside)."""
    text = " ".join(str(x) for x in [wp.shape[1], len(wp), deviation, step, *v, *a, *wp.ravel()])
    t0 = time.perf_counter()
    out = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True).stdout.split("\n")
    wall = time.perf_counter() - t0
    samples = np.array([[float(x) for x in line.split()] for line in out[1:] if line.strip()])
    n = wp.shape[1]
    return float(out[0]), samples[:, :n], samples[:, n:], wall


def totg_table(source: FsPath, grid: int) -> None:
    robot = load("ur5", friction=None, max_torque=np.full(6, 1e6))
    v, a = robot.limits.max_joint_speed, robot.limits.max_joint_acceleration
    wp = waypoints(0)
    options = cp.DPOptions(grid=grid)
    with tempfile.TemporaryDirectory() as tmp:
        exe = build_totg(source, FsPath(tmp))
        print(f"\nseed 0, UR5 speed and acceleration limits only; TOTG (Kunz's code, time step 1 ms) "
              f"against the DP on {grid} intervals")
        print("max_deviation  TOTG t_e  off-polyline  peak |qd|/v  peak |qdd|/a  |  DP t_e   off-polyline  DP/TOTG"
              "  audit  |  DP t_e in TOTG's tube  DP/TOTG")
        for d in (0.0, *DEVIATIONS):
            t_totg, q, qd, _ = run_totg(exe, wp, d, v, a)
            off_totg = distance_to_polyline(wp, q).max()
            speed = float(np.max(np.abs(qd) / v))
            accel = float(np.max(np.abs(np.diff(qd, axis=0)) / 1e-3 / a))     # its 1 ms samples' differences
            path = WaypointPath(wp, max_deviation=d)
            sections = path.sections
            t_dp, _, ok = timed(robot, path, options)
            s = np.linspace(0.0, 1.0, 10_001)
            off_dp = max(distance_to_polyline(wp, sec.q(s)).max() for sec in sections)
            # the DP in the tube TOTG's motion actually used (its largest distance to the polyline)
            t_same, _, ok_same = timed(robot, WaypointPath(wp, max_deviation=off_totg if d > 0 else 0.0),
                                       options)
            print(f"{d:13.2f}  {t_totg:8.4f}  {off_totg:12.4f}  {speed:11.4f}  {accel:12.4f}  |  {t_dp:7.4f}"
                  f"  {off_dp:12.4f}  {t_dp / t_totg:7.3f}  {'OK' if ok else 'FAILED'}    |  {t_same:18.4f}  {t_same / t_totg:7.3f}"
                  f"{'' if ok_same else ' audit FAILED'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--grid", type=int, default=1000)
    parser.add_argument("--totg-source", type=FsPath, default=None,
                        help="folder with Path.cpp and Trajectory.cpp of github.com/tobiaskunz/trajectories")
    args = parser.parse_args()
    dp_table(args.seeds, args.grid)
    if args.totg_source is not None:
        totg_table(args.totg_source, args.grid)


if __name__ == "__main__":
    main()
