"""What jerk and torque-rate limits cost the OCP (the torque as a state, its rate the control).

Two cases, each with and without the limits, one solve each, same run:

- the Panda line of issue 17 (``(0, −0.785, 0, −2.356, 0, 1.571, 0.785)`` to
  ``(1.2, 0.2, −0.5, −1.2, 0.6, 2.4, −0.4)``), ``MinimumTime`` by
  ``Collocation(N)`` (implicit, the default for 7 joints): ``load("panda")``
  (Franka's jerk and torque rate) against ``load("panda",
  max_joint_jerk=None, max_torque_rate=None)``;
- the seed arm's task (``examples/tasks/seed_arm.toml``, its ``ocp`` row:
  Hermite–Simpson, N = 100) through ``cpptp.compare``, with ``[robot.limits]``
  ``max_joint_jerk = 200`` rad/s³ (assumed, as ``bench_jerk.py``), against
  the task as it is.

Each row: status, ``t_e``, IPOPT's iterations and tightening restarts, build
and solve wall times, and the audit at 1 kHz (``period=1e-3``): the worst
ratio and, where set, the worst jerk and torque-rate ratios.

    PYTHONPATH=$PWD OMP_NUM_THREADS=1 python benchmarks/bench_ocp_rates.py [--N 20] [--no-panda]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = np.array([1.2, 0.2, -0.5, -1.2, 0.6, 2.4, -0.4])
SEED_TASK = Path(__file__).resolve().parents[1] / "examples" / "tasks" / "seed_arm.toml"
SEED_LIMITS = {"max_joint_jerk": 200.0}


def _rates(trajectory, robot) -> str:
    audit = trajectory.audit(robot, period=1e-3)
    parts = [f"worst {audit.worst_ratio:.4f}"]
    for name in ("jerk", "torque rate"):
        ratios = [c.ratio for c in audit.checks if c.limit == name]
        if ratios:
            parts.append(f"{name} {max(ratios):.4f}")
    return ", ".join(parts)


def panda(big_n: int) -> None:
    from cpptp import ocp
    from cpptp.robots import load

    print(f"Panda line, MinimumTime, Collocation(N={big_n})")
    print("| robot | status | t_e [s] | iterations | restarts | build [s] | solve [s] | audit at 1 kHz |")
    print("|---|---|---|---|---|---|---|---|")
    for label, robot in (("no rate limits", load("panda", max_joint_jerk=None, max_torque_rate=None)),
                         ("Franka's jerk and torque rate", load("panda"))):
        t0 = time.perf_counter()
        res = ocp.solve(robot, ocp.MinimumTime(PANDA_START, PANDA_GOAL), ocp.Collocation(big_n))
        wall = time.perf_counter() - t0
        audit = _rates(res.trajectory, robot) if res.trajectory is not None else "-"
        print(f"| {label} | {res.status.value} | {res.duration:.6f} | {res.iterations} | {res.refinements} | "
              f"{res.timing.build:.1f} | {res.timing.solve:.1f} | {audit} |  (wall {wall:.1f} s)")
        if not res.ok:
            print("   ", res.message[:300])


def seed_compare() -> None:
    import tomllib

    from cpptp.compare import compare
    from cpptp.tasks import parse_task

    data = tomllib.loads(SEED_TASK.read_text())
    data["methods"] = {"run": ["dp_initial", "ocp"]}
    print("Seed arm task (examples/tasks/seed_arm.toml), compare, rows dp_initial and ocp")
    print("| limits | row | status | t_e [s] | solve [s] | total [s] | audit_worst (row's own) |")
    print("|---|---|---|---|---|---|---|")
    for label, limits in (("none", {}), ("jerk 200", SEED_LIMITS)):
        task_data = dict(data, robot=dict(data["robot"], limits=limits)) if limits else data
        table = compare(parse_task(task_data, str(SEED_TASK)), replay_dt=None)
        for row in table.rows:
            print(f"| {label} | {row.method.value} | {row.status.value} | {row.duration:.6f} | "
                  f"{row.timing.solve:.2f} | {row.timing.total:.2f} | {row.audit_worst:.4f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=20, help="Panda collocation intervals")
    parser.add_argument("--no-panda", action="store_true", help="only the seed arm's compare")
    args = parser.parse_args()
    seed_compare()
    if not args.no_panda:
        panda(args.N)


if __name__ == "__main__":
    main()
