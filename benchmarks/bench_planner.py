"""The planner example over seeds: OMPL's waypoints timed blended, stopping and as a spline (issue 20).

Usage: python benchmarks/bench_planner.py [--seeds S]      (needs the planning extra: OMPL)

Runs ``main`` of examples/07_planner_waypoints.py (the UR5 fixture cell; OMPL
RRTConnect with coal as its validity checker, the polyline and the blended
path proved clear) for OMPL seeds 1 … S, each into a temporary folder, and
prints one row per seed: the waypoints, the tube, t_e of the three motions
(and their ratio to stopping at every waypoint), each motion's clearance
(proved between 1 ms samples), the spline's largest distance from the
polyline, which audits fail, and the wall times of the plan and of the
whole example.  The lower bound of any motion's t_e (the slowest joint
alone, rest to rest at its speed and acceleration limits) is printed once.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
import sys
import tempfile
import time
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "07_planner_waypoints.py"


def load_example():
    spec = importlib.util.spec_from_file_location("planner_waypoints_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module          # its dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    example = load_example()
    print("| seed | waypoints | tube, rad | blended, s | stop, s | spline, s | clearance blended, stop, spline, m "
          "| spline from polyline, rad | audits failing | plan, example, s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for seed in range(1, args.seeds + 1):
        example.SEED = seed
        with tempfile.TemporaryDirectory() as out, contextlib.redirect_stdout(io.StringIO()):
            t0 = time.perf_counter()
            run = example.main(["07_planner_waypoints.py", out])
            wall = time.perf_counter() - t0
        motions = run.motions
        blended, stop, spline = (motions[k].result.duration for k in ("blended", "stops", "spline"))
        clearances = ", ".join(f"{motions[k].audit.clearance.distance:.4f}" for k in ("blended", "stops", "spline"))
        failing = ", ".join(k for k, m in motions.items() if not m.audit.ok) or "none"
        print(f"| {seed} | {len(run.waypoints)} | {run.max_deviation:.4f} | {blended:.4f} ({blended / stop:.3f}) "
              f"| {stop:.4f} | {spline:.4f} ({spline / stop:.3f}) | {clearances} | {motions['spline'].deviation:.3f} "
              f"| {failing} | {run.planning_time:.3f}, {wall:.2f} |", flush=True)
    task = example.load_task(example.TASK_FILE)
    robot = example.build_robot(task)
    bound = example.fastest_rest_to_rest(robot, example.start_q(task, robot), example.goal_q(task, robot))
    print(f"\nno motion from the start to the goal takes less than {bound:.4f} s")


if __name__ == "__main__":
    main()
