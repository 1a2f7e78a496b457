"""What a 7-joint tool path costs: the Panda's tool line against a UR5 line of the same length.

Usage: python benchmarks/bench_redundancy.py [--repeat R] [--length L]

Cases: a straight tool line of L m (default 0.3, orientation held) from the
pose of a Panda posture (elbow bent, wrist up; along (−1, 0.5, 1)/1.5) and
from the pose of a UR5 posture (along (1, 0, −1)/√2).  The Panda's redundancy is resolved by the default
``NullSpace()`` (distance from the joint limits) and, for comparison, by
``HeldJoint("panda_joint3", …)`` at its start value and by ``ArmAngle(0)``
(the elbow's swivel of the start posture).  Shipped robots, the
Panda without its jerk and torque-rate limits (the DP does not plan with
them).  For each: best of R wall times of building the ``TaskPath``
(``StepByStep`` and ``Batched``, 201 grid points), of ``path.evaluate`` on
the DP's 1001 grid points, and of ``cp.solve`` (N = 1000, the default
``LimitEnforcement.THROUGHOUT``), with ``t_e``; the ratios Panda / UR5 in the
same run.
"""

from __future__ import annotations

import argparse

import numpy as np

from cpptp.cp import DPOptions, solve
from cpptp.paths import ArmAngle, Batched, HeldJoint, TaskPath
from cpptp.robots import load
from _cases import best_of

PANDA_Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
UR5_Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])


#: The lines' directions (unit): the Panda's keeps its shoulder off q2 = 0, where ArmAngle is singular.
PANDA_DIRECTION = np.array([-1.0, 0.5, 1.0]) / 1.5
UR5_DIRECTION = np.array([1.0, 0.0, -1.0]) / np.sqrt(2.0)


def _line(robot, q0, length, direction):
    start = robot.pose(q0)
    return np.array([start, start + np.concatenate([length * direction, np.zeros(3)])])


def _measure(label, robot, poses, q0, repeat, **kwargs):
    build, path = best_of(lambda: TaskPath(poses, robot, q0, **kwargs), repeat)
    batched, _ = best_of(lambda: TaskPath(poses, robot, q0, continuation=Batched(), **kwargs), repeat)
    s = np.linspace(0.0, 1.0, 1001)
    evaluate, _ = best_of(lambda: path.evaluate(s), repeat)
    wall, res = best_of(lambda: solve(robot, path, options=DPOptions(grid=1000)), repeat)
    print(f"{label:<28} {len(path.s_grid):>5} {1e3 * build:>9.1f} {1e3 * batched:>11.1f} {1e3 * evaluate:>9.1f} "
          f"{1e3 * wall:>9.1f} {res.duration:>10.6f}  {res.status.value}")
    return build, batched, evaluate, wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--length", type=float, default=0.3)
    args = parser.parse_args()
    panda = load("panda", max_joint_jerk=None, max_torque_rate=None)
    ur5 = load("ur5")
    solve(ur5, TaskPath(_line(ur5, UR5_Q0, 0.05, UR5_DIRECTION), ur5, UR5_Q0), options=DPOptions(grid=50))   # compile once
    print(f"tool line of {args.length} m, best of {args.repeat}")
    print(f"{'case':<28} {'nodes':>5} {'build ms':>9} {'batched ms':>11} {'eval ms':>9} {'solve ms':>9} "
          f"{'t_e [s]':>10}  status")
    ur5_times = _measure("UR5", ur5, _line(ur5, UR5_Q0, args.length, UR5_DIRECTION), UR5_Q0, args.repeat)
    panda_poses = _line(panda, PANDA_Q0, args.length, PANDA_DIRECTION)
    null_times = _measure("Panda NullSpace()", panda, panda_poses, PANDA_Q0, args.repeat)
    start = TaskPath(panda_poses, panda, PANDA_Q0).q(0.0)
    held_times = _measure("Panda HeldJoint(joint3)", panda, panda_poses, start, args.repeat,
                          redundancy=HeldJoint("panda_joint3", float(start[2])))
    angle_times = _measure("Panda ArmAngle(0)", panda, panda_poses, PANDA_Q0, args.repeat, redundancy=ArmAngle(0.0))
    for label, times in (("NullSpace / UR5", null_times), ("HeldJoint / UR5", held_times),
                         ("ArmAngle / UR5", angle_times)):
        print(f"{label:<28} {'':>5} " + " ".join(f"{a / b:>{w}.2f}" for a, b, w in
                                             zip(times, ur5_times, (9, 11, 9, 9))))


if __name__ == "__main__":
    main()
