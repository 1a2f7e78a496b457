"""What tool limits cost: t_e and the DP's wall time with and without ``cp.ToolLimits``.

Usage: python benchmarks/bench_tool_limits.py [--repeat R]

Cases (N = 1000, ``LimitEnforcement.THROUGHOUT``, the shipped robots):

- UR5, the straight tool line of tests/test_tool_limits.py (0.3 m from the pose
  of q = (0, −1.2, 1.5, −1.9, −1.57, 0));
- seed arm, the curved hand path of the same tests (three points in the plane).

For each: t_e free, with a tool-speed cap, with speed and acceleration caps
(and the angular speed on the seed arm), the lower bound ``L / v_max`` on the
line, the audit's worst tool ratio at 1 ms, and the best of R wall times of
``cp.solve`` side by side in this process (the tool rows' setup included), with
the ratio to the free solve.
"""

from __future__ import annotations

import argparse

import numpy as np

from cpptp.cp import ToolLimits, solve
from cpptp.paths import TaskPath
from cpptp.robots import Planar2DoF, load
from _cases import best_of



def _case(label, robot, path, variants, repeat, length=None):
    free_time, free = best_of(lambda: solve(robot, path), repeat)
    print(f"{label}: free t_e = {free.duration:.6f} s, solve {1e3 * free_time:.1f} ms")
    for name, limits in variants:
        wall, res = best_of(lambda: solve(robot, path, tool_limits=limits), repeat)
        audit = res.trajectory.audit(robot, dt=1e-3, tool_limits=limits)
        tool = max(c.ratio for c in audit.checks if c.joint == -1)
        bound = f", L/v_max = {length / limits.max_speed:.6f} s" if length and limits.max_speed else ""
        print(f"  {name}: t_e = {res.duration:.6f} s ({res.duration / free.duration:.3f} x free){bound}; "
              f"audit ok {audit.ok}, worst tool ratio {tool:.9f}; solve {1e3 * wall:.1f} ms "
              f"({wall / free_time:.2f} x free), rounds {res.stats.rounds}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    ur5 = load("ur5")
    q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
    shift = np.array([0.2, 0.2, -0.1])
    p0 = ur5.pose(q0)
    p1 = p0.copy()
    p1[:3] += shift
    line = TaskPath([p0, p1], ur5, q0)
    solve(ur5, line)          # compile the kernels before any clock starts
    _case("UR5 tool line 0.3 m", ur5, line, [
        ("max_speed 0.25 m/s", ToolLimits(max_speed=0.25)),
        ("max_speed 1.0 m/s", ToolLimits(max_speed=1.0)),
        ("max_speed 0.25 m/s, max_acceleration 1 m/s²", ToolLimits(max_speed=0.25, max_acceleration=1.0)),
    ], args.repeat, length=float(np.linalg.norm(shift)))

    arm = Planar2DoF()
    curve = TaskPath([[0.6, 0.2], [0.3, 0.55], [-0.2, 0.6]], arm, arm.inverse_kinematics([0.6, 0.2]))
    _case("seed arm curved hand path", arm, curve, [
        ("max_speed 0.5 m/s", ToolLimits(max_speed=0.5)),
        ("max_speed 0.5, max_acceleration 1.5, max_angular_speed 1.2",
         ToolLimits(max_speed=0.5, max_acceleration=1.5, max_angular_speed=1.2)),
    ], args.repeat)


if __name__ == "__main__":
    main()
