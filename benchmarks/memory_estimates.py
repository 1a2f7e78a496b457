"""Peak memory per item of the work that cpptp's size guards estimate up front.

The guards (``cpptp.memory.memory_guard``) refuse a ``grid``, an audit
``dt`` or a simulation ``dt`` whose arrays cannot fit; their bytes-per-item
constants must lie above what is measured here.  Prints, for the seed arm
(2 joints) and the UR5 (6 joints), tracemalloc's peak divided by the number of
items and by the number of joints, next to the constant used.

    PYTHONPATH=$PWD OMP_NUM_THREADS=1 python benchmarks/memory_estimates.py
"""

from __future__ import annotations

import math
import tracemalloc

import numpy as np

import cpptp
from cpptp.cp import DPOptions, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load


def peak(fn) -> int:
    tracemalloc.start()
    tracemalloc.reset_peak()
    fn()
    _, top = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return top


def _held_control(robot, tr, intervals):
    """``tr``'s states at ``intervals + 1`` nodes under its mid-interval torques, held (cpptp.ocp's sampler)."""
    from cpptp.ocp.sampler import HeldControlSampler

    t = np.linspace(0.0, tr.duration, intervals + 1)
    q, qd, _, _ = tr.sampler.sample(t)
    sampler = HeldControlSampler(robot, t, np.hstack([q, qd]), tr.sampler.sample(0.5 * (t[:-1] + t[1:]))[3])
    return cpptp.Trajectory(t, q, qd, *sampler.sample(t)[2:], source="held", sampler=sampler)


def main() -> None:
    import importlib

    trajectory_module = importlib.import_module("cpptp.trajectory")
    simulate_module = importlib.import_module("cpptp.simulate")
    cases = [("seed arm", Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])),
             ("ur5", load("ur5"), JointPath([[0.0, -1.5, 1.5, -1.5, -1.5, 0.0],
                                            [1.0, -1.0, 1.0, -1.0, -1.0, 1.0]]))]
    print(f"{'case':10s} {'work':26s} {'items':>9s} {'bytes/item/joint':>17s} {'guard':>7s}")
    for label, robot, path in cases:
        n = robot.n_dof
        solve(robot, path, options=DPOptions(grid=50))          # compile the kernels outside the measurement
        for grid, levels in ((20000, None), (20000, 40)):
            options = DPOptions(grid=grid) if levels is None else DPOptions(grid=grid, energy_weight=0.3, levels=levels)
            top = peak(lambda: solve(robot, path, options))
            from cpptp import memory

            guard = memory.GRID_BYTES_PER_JOINT + memory.GRID_BYTES_PER_LEVEL * (levels or 0) / n
            print(f"{label:10s} {'cp.solve levels=' + str(levels):26s} {grid + 1:9d} "
                  f"{top / (grid + 1) / n:17.1f} {guard:7.0f}")
        tr = solve(robot, path, options=DPOptions(grid=1000)).trajectory
        dt = tr.duration / 20000
        top = peak(lambda: tr.audit(robot, dt=dt))
        print(f"{label:10s} {'Trajectory.audit':26s} {20001:9d} {top / 20001 / n:17.1f} "
              f"{trajectory_module.SAMPLE_BYTES_PER_JOINT:7.0f}")
        # a held-control motion (OCP, NMPC) of 1000 intervals: the vectorised replay's arrays
        held = _held_control(robot, tr, 1000)
        top = peak(lambda: held.audit(robot, dt=dt))
        print(f"{label:10s} {'Trajectory.audit, held':26s} {20001:9d} {top / 20001 / n:17.1f} "
              f"{trajectory_module.SAMPLE_BYTES_PER_JOINT:7.0f}")
        dt = tr.duration / 5000
        top = peak(lambda: cpptp.simulate(robot, tr, dt=dt))
        print(f"{label:10s} {'simulate':26s} {5001:9d} {top / 5001 / n:17.1f} "
              f"{simulate_module.STEP_BYTES_PER_JOINT:7.0f}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
