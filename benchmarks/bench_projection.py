"""Projection of the dynamics onto a UR5 path: cpptp versus toppra's coefficients.

Usage: python benchmarks/bench_projection.py [--repeat R] [--grid N]

Times `cpptp.cp.project` on N+1 grid points (default 1000 intervals) against
toppra's `JointTorqueConstraint.compute_constraint_params` for the same path
and grid, and prints both and the ratio.  Where the robot has
`rigid_path_terms` (the compiled projection), it also times the projection
through the base class's three `rnea_batch` calls (Pinocchio point by point,
the projection before it) and the rigid-body terms alone both ways.  Best of R
runs after a warm-up, the candidates alternating.
"""

from __future__ import annotations

import argparse

import numpy as np
from _cases import best_of, ur5_case

from cpptp.cp import project
from cpptp.reference import Scheme, toppra_constraints
from cpptp.reference.toppra import _toppra_path
from cpptp.robots import Robot


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--grid", type=int, default=1000)
    args = ap.parse_args()
    name, robot, path = ur5_case()
    grid = np.linspace(0.0, 1.0, args.grid + 1)
    torque = toppra_constraints(robot, Scheme.COLLOCATION)[0]
    tpath = _toppra_path(path)
    runs = {"cpptp.cp.project": lambda: project(robot, path, grid),
            "toppra compute_constraint_params": lambda: torque.compute_constraint_params(tpath, grid)}
    compiled = hasattr(Robot, "rigid_path_terms")
    if compiled:
        reference = type("RneaProjection", (type(robot),), {"rigid_path_terms": Robot.rigid_path_terms})(
            robot.model, robot.tool_frame, limits=robot.limits, friction=robot.friction, name=robot.name)
        q, dq, ddq = path.evaluate(grid)
        runs.update({"project, Pinocchio point by point": lambda: project(reference, path, grid),
                     "rigid_path_terms, compiled": lambda: robot.rigid_path_terms(q, dq, ddq),
                     "rigid_path_terms, Pinocchio point by point": lambda: Robot.rigid_path_terms(robot, q, dq, ddq)})
    best = {label: float("inf") for label in runs}
    for run in runs.values():
        run()
    for _ in range(args.repeat):
        for label, run in runs.items():
            best[label] = min(best[label], best_of(run, 1)[0])
    print(f"{name} projection on {grid.size} grid points (best of {args.repeat}):")
    for label, t in best.items():
        print(f"  {label:44} {1e3 * t:8.2f} ms")
    print(f"  ratio cpptp/toppra{'':26} {best['cpptp.cp.project'] / best['toppra compute_constraint_params']:8.3f}")
    if compiled:
        print(f"  ratio compiled/point by point, project{'':6} "
              f"{best['cpptp.cp.project'] / best['project, Pinocchio point by point']:8.3f}")


if __name__ == "__main__":
    main()
