"""Audit of held-control motions (OCP, NMPC): the vectorised replay against the scalar one.

Usage: python benchmarks/bench_audit.py [--repeat R]

``Trajectory.audit(robot, dt=1e-3)`` on motions sampled by
``cpptp.ocp.HeldControlSampler``, once with its vectorised replay (all
intervals' RK4 steps side by side through ``robot.forward_dynamics_batch``)
and once with ``HeldControlSampler.sample_one_by_one`` (the scalar replay it
replaced, one sample and interval at a time through ``forward_dynamics``), in
one process, the best of R runs each; prints both times, the ratio and the
largest difference of the two audits' worst ratios.  Cases:

- NMPC: docs/mpc.md's example (seed arm, RTI, model error, noise 0.01, seed 0,
  5 s at 20 ms: 250 intervals), with the closed loop's own wall time without
  its audit (``audit_dt=None``) and with it (``audit_dt=1e-3``, the default),
  alternating, best of R each;
- OCP, seed arm: minimum time, Legendre collocation N = 50;
- UR5: the ``short`` task's DP motion (benchmarks/_ur5_tasks.py) held at 50
  node states with its torques at the interval midpoints: a held-control
  motion of the UR5's size without a 20 s OCP solve (Pinocchio dynamics).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from cpptp import Trajectory, cp, ocp
from cpptp.mpc import NMPC, RealTimeIteration, simulate_closed_loop
from cpptp.mpc.closed_loop import AUDIT_DT
from cpptp.ocp import HeldControlSampler
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF
from _cases import best_of


class _OneByOne:
    """The sampler's scalar replay behind the sampler interface."""

    def __init__(self, sampler):
        self.duration, self.breakpoints = sampler.duration, sampler.breakpoints
        self.sample = sampler.sample_one_by_one



def _compare(label, robot, traj, repeat, note=""):
    scalar = Trajectory(traj.t, traj.q, traj.qd, traj.qdd, traj.tau, traj.source, _OneByOne(traj.sampler))
    t_new, a_new = best_of(lambda: traj.audit(robot, dt=1e-3), repeat)
    t_old, a_old = best_of(lambda: scalar.audit(robot, dt=1e-3), repeat)
    print(f"{label:34} {traj.sampler.u.shape[0]:5d} {t_old * 1e3:10.1f} {t_new * 1e3:10.1f} {t_old / t_new:7.1f} "
          f"{abs(a_new.worst_ratio - a_old.worst_ratio):9.1e} {note}", flush=True)


def _held_from(robot, traj, intervals):
    """A held-control motion through ``traj``'s states at ``intervals + 1`` nodes, its mid-interval torques."""
    t = np.linspace(0.0, traj.duration, intervals + 1)
    q, qd, _, _ = traj.sampler.sample(t)
    tau = traj.sampler.sample(0.5 * (t[:-1] + t[1:]))[3]
    sampler = HeldControlSampler(robot, t, np.hstack([q, qd]), tau)
    return Trajectory(t, q, qd, *sampler.sample(t)[2:], source="held", sampler=sampler)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per timing, best kept (default 3)")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}; audit at dt = 1 ms, best of {args.repeat}")
    print(f"{'case':34} {'N':>5} {'scalar [ms]':>10} {'vector [ms]':>10} {'ratio':>7} {'|Δ worst|':>9}")

    model, plant = Planar2DoF(), Planar2DoF(b1=180, b2=45)
    rti = NMPC(model, horizon=1.0, intervals=50, target=[math.pi / 2, 0], solver=RealTimeIteration())

    def closed_loop(audit_dt):
        return simulate_closed_loop(rti, plant, [-5, -4], duration=5.0, period=0.02, noise_std=0.01,
                                    seed=0, progress=False, audit_dt=audit_dt)

    # the closed loop without and with its audit (the default audit_dt), alternating, best of R each
    loops = {None: [], "default": []}
    for _ in range(args.repeat):
        for key in loops:
            t0 = time.perf_counter()
            run = closed_loop(None) if key is None else closed_loop(AUDIT_DT)
            loops[key].append(time.perf_counter() - t0)
    loop, audited = min(loops[None]), min(loops["default"])
    _compare("NMPC RTI, seed arm, 5 s", plant, run.trajectory, args.repeat,
             f"(the closed loop: {loop * 1e3:.0f} ms without its audit, {audited * 1e3:.0f} ms with it)")

    arm = Planar2DoF()
    res = ocp.solve(arm, ocp.MinimumTime([-5.0, -4.0], [math.pi / 2, 0.0]), ocp.Collocation(50))
    _compare("OCP min. time, seed arm", arm, res.trajectory, args.repeat, f"({res.status.value})")

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import _ur5_tasks as tasks

    ur5 = tasks.robot()
    task = tasks.task("short")
    dp = cp.solve(ur5, JointPath([task.start, task.goal]), options=cp.DPOptions(grid=1000))
    _compare("UR5 short, DP held at 50 nodes", ur5, _held_from(ur5, dp.trajectory, 50), args.repeat)


if __name__ == "__main__":
    main()
