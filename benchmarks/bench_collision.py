"""Clearance of a UR5 path against 10 obstacles, against the DP solve on the same grid (issue 19).

Usage: python benchmarks/bench_collision.py [--repeat R] [--samples K]

The UR5 (shipped, capsules of 5 cm along the links) on the ``large`` task's
joint-space path (benchmarks/_ur5_tasks.py: every joint moves 1.1 to 3.1
rad), 10 obstacles around it (boxes, spheres, cylinders, capsules; none
touched by the path), K = 300 samples.  In one process, the best of R runs
each:

- the scene's collision model built (``Scene.cell``: once per robot);
- the distances at the K samples only (every pair, no bound between samples);
- ``scene.clearance(robot, path, s=grid)``: the same samples, then bisection
  until the bound between samples is within 1 mm (the proved clearance);
- ``cp.solve(robot, path, DPOptions(grid=K - 1))``: the DP on K grid points
  (projection included), what the clearance check guards.

Prints the times, ms, the clearance's samples and the ratio clearance / DP;
then the same path and obstacles with example-robot-data's UR5 meshes
(convex hulls, self-collision pairs too), where it is installed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cpptp import cp
from cpptp.paths import JointPath
from cpptp.scene import Box, Capsule, Cylinder, Scene, Sphere
from _cases import best_of



def obstacles():
    """10 obstacles around the UR5's workspace, none on the ``large`` path."""
    return [
        Box(size=(1.2, 1.2, 0.05), position=(0.0, 0.0, -0.1), name="table"),
        Box(size=(0.2, 0.2, 0.4), position=(1.1, 0.0, 0.2), name="fixture"),
        Box(size=(0.3, 0.1, 0.3), position=(0.0, 1.1, 0.5), rpy=(0.0, 0.0, 0.4), name="shelf"),
        Sphere(radius=0.1, position=(-1.1, 0.3, 0.6), name="ball"),
        Sphere(radius=0.15, position=(0.5, -1.0, 1.0), name="lamp"),
        Cylinder(radius=0.08, length=1.5, position=(-0.9, -0.9, 0.75), name="post"),
        Cylinder(radius=0.2, length=0.3, position=(0.9, 0.9, 0.15), name="drum"),
        Capsule(radius=0.05, length=0.8, position=(0.0, -1.2, 0.4), rpy=(0.0, 1.57, 0.0), name="rail"),
        Capsule(radius=0.1, length=0.4, position=(-1.2, -0.2, 0.2), name="bollard"),
        Box(size=(2.0, 0.05, 1.5), position=(0.0, -1.5, 0.75), name="wall"),
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--samples", type=int, default=300)
    args = parser.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import _ur5_tasks as tasks

    robot = tasks.robot()
    task = tasks.task("large")
    path = JointPath([task.start, task.goal])
    grid = np.linspace(0.0, 1.0, args.samples)

    def build():
        scene = Scene(obstacles())
        scene.cell(robot)
        return scene

    t_build, scene = best_of(build, args.repeat)
    cell = scene.cell(robot)
    t_samples, values = best_of(lambda: cell.distances(path.q(grid)), args.repeat)
    t_clear, result = best_of(lambda: scene.clearance(robot, path, s=grid), args.repeat)
    options = cp.DPOptions(grid=args.samples - 1)
    cp.solve(robot, path, options)                 # compile the kernels first
    t_dp, dp = best_of(lambda: cp.solve(robot, path, options), args.repeat)
    print(f"UR5 'large' path, {len(scene.obstacles)} obstacles, {len(cell.pair_names)} pairs, "
          f"{args.samples} samples, best of {args.repeat}")
    print(f"  build the collision model      {1e3 * t_build:8.2f} ms")
    print(f"  distances at the samples only  {1e3 * t_samples:8.2f} ms  (min {values.min():.4f} m)")
    print(f"  clearance (bound, 1 mm)        {1e3 * t_clear:8.2f} ms  ({result.n_samples} samples, "
          f"{result.status.value}, >= {result.distance:.4f} m, {result.pair})")
    print(f"  DP solve, same grid            {1e3 * t_dp:8.2f} ms  ({dp.status.value}, {dp.duration:.3f} s)")
    print(f"  clearance / DP                 {t_clear / t_dp:8.2f}")
    _meshes(path, grid, args.repeat)


def _meshes(path, grid, repeat):
    """The same path and obstacles with example-robot-data's UR5 meshes (convex hulls), self-collision on."""
    import importlib.metadata
    import os

    from cpptp.robots import from_urdf

    try:
        share = str(importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share"))
    except importlib.metadata.PackageNotFoundError:
        print("example-robot-data is not installed: no mesh row")
        return
    urdf = os.path.join(share, "example-robot-data/robots/ur_description/urdf/ur5_robot.urdf")
    robot = from_urdf(urdf, "tool0")
    t_build, scene = best_of(lambda: _built(Scene(obstacles(), urdf=urdf), robot), repeat)
    cell = scene.cell(robot)
    t_samples, values = best_of(lambda: cell.distances(path.q(grid)), repeat)
    t_clear, result = best_of(lambda: scene.clearance(robot, path, s=grid), repeat)
    print(f"example-robot-data's UR5 meshes as convex hulls, {len(cell.pair_names)} pairs (self-collision too)")
    print(f"  build the collision model      {1e3 * t_build:8.2f} ms")
    print(f"  distances at the samples only  {1e3 * t_samples:8.2f} ms  (min {values.min():.4f} m)")
    print(f"  clearance (bound, 1 mm)        {1e3 * t_clear:8.2f} ms  ({result.n_samples} samples, "
          f"{result.status.value}, {result.distance:.4f} m, {result.pair})")


def _built(scene, robot):
    scene.cell(robot)
    return scene


if __name__ == "__main__":
    main()
