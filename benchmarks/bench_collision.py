"""Clearance of a UR5 path against 10 obstacles, against the DP solve on the same grid (issue 19).

Usage: python benchmarks/bench_collision.py [--repeat R] [--samples K] [--no-ptp]

The UR5 (shipped, capsules of 5 cm along the links) on the ``large`` task's
joint-space path (benchmarks/_ur5_tasks.py: every joint moves 1.1 to 3.1
rad), 10 obstacles around it (boxes, spheres, cylinders, capsules; none
touched by the path), K = 300 samples.  In one process, the best of R runs
each:

- the scene's collision model built (``Scene.cell``: once per robot);
- the distances at the K samples only (every pair, no bound between samples);
- ``scene.clearance(robot, path, s=grid)``: the same samples, then bisection
  until the bound between samples is within 1 mm (the proved clearance):
  the broad phase (bounding spheres, one numpy forward-kinematics pass)
  leaves to coal only the pairs it cannot prove far;
- the same clearance with the broad phase off (``cell.spheres = None``:
  every pair through coal, as before it), the peer of the row above;
- the same clearance from 31 first samples (bisection where the bound
  needs it): not the same grid, for comparison only;
- ``cp.solve(robot, path, DPOptions(grid=K - 1))``: the DP on K grid points
  (projection included), what the clearance check guards;
- ``scene.audit(motion, robot)``: the DP's motion checked at 1 ms, with the
  broad phase and with every pair through coal.

Prints the times, ms, the clearance's samples and the ratio clearance / DP
(goal < 1) on the same grid;
then the same path and obstacles with example-robot-data's UR5 meshes
(convex hulls, self-collision pairs too), where it is installed.

Then PtP on the fixture task (tests/fixture_cell.py: the straight path
drives the wrist 0.15 m into a box fixture): ``ptp.solve`` with one and with
two free intermediate points (joint space, ±1 rad), with the fixture scene
and ``safety_distance = 0.02`` m against the same search without obstacles
(which drives through the fixture), end to end (search at N = 300, re-solve
at N = 1000, the final 1 mm check included), best of R each: the times,
DP solves, durations, clearances and the ratio scene / obstacle-free (goal
<= 5); then, on the path found, the search's coarse clearance, the DP on the
search grid (what one evaluation costs) and the final check.  ``--no-ptp``
skips it.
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
    parser.add_argument("--no-ptp", action="store_true", help="skip PtP on the fixture task")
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
    t_all, every = best_of(lambda: _all_pairs(obstacles(), None, robot).clearance(robot, path, s=grid),
                           args.repeat)
    coarse = np.linspace(0.0, 1.0, 31)
    t_coarse, adaptive = best_of(lambda: scene.clearance(robot, path, s=coarse), args.repeat)
    options = cp.DPOptions(grid=args.samples - 1)
    cp.solve(robot, path, options)                 # compile the kernels first
    t_dp, dp = best_of(lambda: cp.solve(robot, path, options), args.repeat)
    print(f"UR5 'large' path, {len(scene.obstacles)} obstacles, {len(cell.pair_names)} pairs, "
          f"{args.samples} samples, best of {args.repeat}")
    print(f"  build the collision model      {1e3 * t_build:8.2f} ms")
    print(f"  distances at the samples only  {1e3 * t_samples:8.2f} ms  (min {values.min():.4f} m)")
    print(f"  clearance (bound, 1 mm)        {1e3 * t_clear:8.2f} ms  ({result.n_samples} samples, "
          f"{result.status.value}, >= {result.distance:.4f} m, {result.pair})")
    print(f"  clearance, every pair by coal  {1e3 * t_all:8.2f} ms  ({every.n_samples} samples, "
          f"{every.status.value}, >= {every.distance:.4f} m, {every.pair})")
    print(f"  clearance from 31 samples      {1e3 * t_coarse:8.2f} ms  ({adaptive.n_samples} samples, "
          f"{adaptive.status.value}, >= {adaptive.distance:.4f} m, {adaptive.pair})")
    print(f"  DP solve, same grid            {1e3 * t_dp:8.2f} ms  ({dp.status.value}, {dp.duration:.3f} s)")
    t_audit, audit = best_of(lambda: scene.audit(dp.trajectory, robot), args.repeat)
    t_audit_all, _ = best_of(lambda: _all_pairs(obstacles(), None, robot).audit(dp.trajectory, robot), args.repeat)
    print(f"  audit of its motion at 1 ms    {1e3 * t_audit:8.2f} ms  ({audit.n_samples} samples, "
          f"{audit.status.value}; every pair by coal {1e3 * t_audit_all:.2f} ms)")
    ratio = t_clear / t_dp
    print(f"  clearance / DP, same grid      {ratio:8.2f}  (goal < 1: {'met' if ratio < 1 else 'MISSED'}; "
          f"every pair by coal / DP {t_all / t_dp:.2f})")
    _meshes(path, grid, args.repeat)
    if not args.no_ptp:
        _ptp_fixture(args.repeat)


def _ptp_fixture(repeat):
    """PtP on the fixture task, with the fixture scene and without obstacles, end to end."""
    from cpptp import ptp
    from cpptp.robots import load

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    import fixture_cell as cell

    robot = load("ur5")
    cp.solve(robot, JointPath([cell.Q_START, cell.Q_GOAL]), cp.DPOptions(grid=50))     # compile first
    straight = cell.fixture_scene().clearance(robot, JointPath([cell.Q_START, cell.Q_GOAL]))
    print(f"PtP on the fixture task (UR5, straight path {straight.distance:.3f} m: {straight.message}), "
          f"safety distance {cell.SAFETY_DISTANCE} m, best of {repeat}")
    for points in (3, 4):
        variables = ptp.JointSpaceVariables(np.linspace(cell.Q_START, cell.Q_GOAL, points), lower=-1.0, upper=1.0)
        t_free, free = best_of(lambda: ptp.solve(robot, variables, max_evaluations=200), repeat)
        scene = cell.fixture_scene()

        def in_scene():
            return ptp.solve(robot, variables, max_evaluations=200, scene=scene,
                             safety_distance=cell.SAFETY_DISTANCE)

        t_scene, res = best_of(in_scene, repeat)
        free_clear = scene.clearance(robot, free.path)
        ratio = t_scene / t_free
        print(f"  {points - 2} free point(s), {variables.size} variables")
        print(f"    obstacle-free search     {1e3 * t_free:8.1f} ms  ({free.status.value}, {free.evaluations} DP "
              f"solves, {1e3 * t_free / free.evaluations:.1f} ms each, t_e {free.duration:.4f} s; its path: clearance {free_clear.distance:.3f} m)")
        print(f"    in the fixture scene     {1e3 * t_scene:8.1f} ms  ({res.status.value}, {res.evaluations} DP "
              f"solves, {1e3 * t_scene / res.evaluations:.1f} ms each, t_e {res.duration:.4f} s; clearance >= {res.clearance.distance:.4f} m, "
              f"{res.clearance.pair})")
        problem = ptp.PtPProblem(robot, variables, scene=scene, safety_distance=cell.SAFETY_DISTANCE)
        t_check, coarse = best_of(lambda: problem.scene_clearance(res.path), repeat)
        t_exact, exact = best_of(lambda: scene.check_path(robot, res.path, safety_distance=cell.SAFETY_DISTANCE),
                                 repeat)
        t_dp, _ = best_of(lambda: cp.solve(robot, res.path, problem.options), repeat)
        print(f"    per evaluation: the search's clearance {1e3 * t_check:.2f} ms ({coarse.n_samples} samples), "
              f"the DP {1e3 * t_dp:.2f} ms; the final 1 mm check {1e3 * t_exact:.2f} ms ({exact.n_samples} samples)")
        print(f"    scene / obstacle-free    {ratio:8.2f}  (goal <= 5: {'met' if ratio <= 5 else 'MISSED'})")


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
    t_all, every = best_of(lambda: _all_pairs(obstacles(), urdf, robot).clearance(robot, path, s=grid), repeat)
    print(f"example-robot-data's UR5 meshes as convex hulls, {len(cell.pair_names)} pairs (self-collision too)")
    print(f"  build the collision model      {1e3 * t_build:8.2f} ms")
    print(f"  distances at the samples only  {1e3 * t_samples:8.2f} ms  (min {values.min():.4f} m)")
    print(f"  clearance (bound, 1 mm)        {1e3 * t_clear:8.2f} ms  ({result.n_samples} samples, "
          f"{result.status.value}, {result.distance:.4f} m, {result.pair})")
    print(f"  clearance, every pair by coal  {1e3 * t_all:8.2f} ms  ({every.n_samples} samples, "
          f"{every.status.value}, {every.distance:.4f} m, {every.pair})")


_ALL_PAIRS = {}


def _all_pairs(obstacle_list, urdf, robot):
    """A scene whose broad phase is off (every pair through coal), built once per URDF."""
    if urdf not in _ALL_PAIRS:
        scene = Scene(obstacle_list, urdf=urdf)
        scene.cell(robot).spheres = None
        _ALL_PAIRS[urdf] = scene
    return _ALL_PAIRS[urdf]


def _built(scene, robot):
    scene.cell(robot)
    return scene


if __name__ == "__main__":
    main()
