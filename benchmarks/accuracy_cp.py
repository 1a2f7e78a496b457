"""Accuracy figures of the DP quoted in docs/cp.md and in the closing notes (not timings).

Usage: python benchmarks/accuracy_cp.py

Prints, on the cases of tests/test_cp.py: the worst limit ratio of the audit at
the grid points and at a 1 ms sampling for N = 250 and 1000, for the default
(limits held throughout) and the grid-point-only scheme, with the t_e cost of
the first against the second, the duration with
and without friction, duration and energy over six energy weights, the ratio
of successive duration changes for N = 500, 1000, 2000 (about 2 for 1/N
convergence) and the open-loop replay error of the seed DP trajectory.
"""

from __future__ import annotations

import math

import numpy as np

import cpptp
from cpptp.cp import DPOptions, LimitEnforcement, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load


def main():
    arm = Planar2DoF()
    seed_path = JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])
    ur5 = load("ur5", friction=None, rotor_inertia=None)     # the rigid body of benchmarks/_cases.py
    ur5_path = JointPath(np.random.default_rng(5).uniform(-2.0, 2.0, size=(5, 6)))
    print("audit: worst |value| / limit")
    for name, robot, path in (("seed arm", arm, seed_path), ("UR5", ur5, ur5_path)):
        for big_n in (250, 1000):
            durations = {}
            for scheme in LimitEnforcement:
                res = solve(robot, path, options=DPOptions(grid=big_n, enforcement=scheme))
                durations[scheme] = res.duration
                fine = res.trajectory.audit(robot, dt=1e-3).worst_ratio
                grid = res.trajectory.audit(robot, dt=None).worst_ratio
                print(f"  {name:8} N = {big_n:4d} {scheme.name:11}: at the grid points {grid:.9f}, "
                      f"at 1 ms {fine:.7f}, t_e {res.duration:.6f} s")
            cost = durations[LimitEnforcement.THROUGHOUT] / durations[LimitEnforcement.GRID_POINTS] - 1
            print(f"  {name:8} N = {big_n:4d} t_e cost of THROUGHOUT: {cost:.2e}")
    plain = solve(arm, seed_path, options=DPOptions(grid=1000)).duration
    friction = solve(Planar2DoF(viscous=[80.0, 40.0], coulomb=[20.0, 10.0]), seed_path, options=DPOptions(grid=1000)).duration
    print(f"friction (viscous 80, 40; Coulomb 20, 10): t_e = {friction:.4f} s, without {plain:.4f} s")
    print("energy weight (N = 300, 40 levels): t_e [s], energy eq. 8 [J]")
    for weight in (0.0, 0.3, 1.0, 3.0, 10.0, 30.0):
        res = solve(arm, seed_path, options=DPOptions(grid=300, energy_weight=weight, levels=40 if weight else None))
        print(f"  {weight:5.1f}  {res.duration:.3f}  {res.trajectory.energy():.0f}")
    d = [solve(arm, seed_path, options=DPOptions(grid=big_n)).duration for big_n in (500, 1000, 2000)]
    print(f"convergence: (t_500 - t_1000) / (t_1000 - t_2000) = {(d[0] - d[1]) / (d[1] - d[2]):.3f}")
    tr = solve(arm, seed_path, options=DPOptions(grid=1000)).trajectory
    sim = cpptp.simulate(arm, tr, dt=1e-4)
    print(f"replay (RK4, 0.1 ms) of the seed DP trajectory: final position error {sim.final_position_error:.2g} rad")


if __name__ == "__main__":
    main()
