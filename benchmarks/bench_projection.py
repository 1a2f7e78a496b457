"""Projection of the dynamics onto a UR5 path: cpptp versus toppra's coefficients.

Usage: python benchmarks/bench_projection.py [--repeat R] [--grid N]

Times `cpptp.cp.project` on N+1 grid points (default 1000 intervals) against
toppra's `JointTorqueConstraint.compute_constraint_params` for the same path
and grid, and prints both and the ratio.  Best of R runs after a warm-up.
"""

from __future__ import annotations

import argparse

import numpy as np
from _cases import best_of, ur5_case

from cpptp.cp import project
from cpptp.reference import Scheme, toppra_constraints
from cpptp.reference.toppra import _toppra_path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--grid", type=int, default=1000)
    args = ap.parse_args()
    name, robot, path = ur5_case()
    grid = np.linspace(0.0, 1.0, args.grid + 1)
    torque = toppra_constraints(robot, Scheme.COLLOCATION)[0]
    tpath = _toppra_path(path)
    project(robot, path, grid)
    torque.compute_constraint_params(tpath, grid)
    t_cp, pd = best_of(lambda: project(robot, path, grid), args.repeat)
    t_tp, _ = best_of(lambda: torque.compute_constraint_params(tpath, grid), args.repeat)
    print(f"{name} projection on {grid.size} grid points (best of {args.repeat}):")
    print(f"  cpptp.cp.project                      {1e3 * t_cp:8.2f} ms")
    print(f"  toppra compute_constraint_params      {1e3 * t_tp:8.2f} ms")
    print(f"  ratio cpptp/toppra                    {t_cp / t_tp:8.3f}")


if __name__ == "__main__":
    main()
