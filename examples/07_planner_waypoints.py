"""A motion planner in the loop: OMPL plans a UR5 joint path around the fixture, cpptp times it (issue 20).

Usage: python examples/07_planner_waypoints.py [output_folder]   (default: out/)
Needs the planning extra: pip install "cpptp[planning]" (OMPL's Python bindings, PyPI ``ompl``).

The cell is examples/tasks/ur5_fixture.toml: the UR5 swings its shoulder from
-0.9 to 0.9 rad, and the straight joint path drives the wrist into a box
fixture.

1. OMPL's RRTConnect (seeded) plans a joint path from the start to the goal
   with coal, through the scene, as its validity checker: a state is valid
   when every link is more than MARGIN from every obstacle, and
   MARGIN = safety distance + L * TUBE, so that a tube of TUBE rad around the
   planner's segments is left for the corner blends (L, m/rad, bounds how
   fast any link point moves per rad of joint motion: the scene's
   ``pair_bounds``).
2. OMPL checks its segments at a resolution (states 0.5 % of the space's
   extent apart), which proves nothing between them.  cpptp PROVES the
   polyline's clearance with ``Scene.check_path`` on
   ``WaypointPath(waypoints, max_deviation=0)`` (the polyline itself); if
   that fails it says so and plans again.
3. Blends: a point of the blended path lies within ``max_deviation`` rad of
   the polyline, so its clearance is at least the polyline's minus
   ``L * max_deviation``; ``max_deviation`` is chosen so that this bound keeps
   the safety distance, and the blended path's clearance is then proved by
   ``Scene.check_path`` too (halving ``max_deviation`` until it is).
4. Three motions through the same waypoints, each audited (every limit and the
   clearance, at 1 ms with the bound between samples): the blended waypoint
   path (``cp.solve`` on ``path.grid``), the motion that stops at every
   waypoint (``cp.solve_sections`` on the polyline), and the interpolating
   degree-4 spline (``JointPath``), which does not keep to the checked
   segments: its clearance is whatever it is, and is reported as such.

Prints the waypoints, a table (t_e, clearance, largest distance from the
polyline, audit) and the lower bound of any motion's t_e; writes waypoints.csv, one CSV and one 3-D HTML page per motion
(``motion_<name>.csv``, ``motion_<name>.html``).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cpptp import cp
from cpptp.cp import DPOptions
from cpptp.paths import JointPath, WaypointPath
from cpptp.tasks import build_robot, build_scene, goal_q, load_task, start_q

TASK_FILE = Path(__file__).resolve().parent / "tasks" / "ur5_fixture.toml"
#: OMPL's random seed (the planner and its path simplifier draw from it).
SEED = 3
#: Tube left around the planner's segments for the blends, rad (joint space, Euclidean).
TUBE = 0.04
#: The planner's box in joint space: the start's and goal's range widened by this, rad.
BOX_MARGIN = 1.0
#: OMPL checks a segment at states this fraction of the space's extent apart.
CHECK_RESOLUTION = 0.005
PLANNING_TIME = 5.0      # s, the most RRTConnect may take
ATTEMPTS = 3             # plans tried before giving up on a polyline that is not proved clear
GRID = 1000              # DP intervals (plus 40 across each blend on the waypoint path's grid)
DEVIATION_SAMPLES = 10_001


@dataclass
class Motion:
    """One timed motion of the comparison."""

    name: str
    path: object
    result: object
    audit: object
    deviation: float      # largest distance of the path from the planner's polyline, rad


@dataclass
class PlannerRun:
    """What :func:`main` found, for the tests and for a user who imports it."""

    waypoints: np.ndarray
    margin: float                 # m, the planner's validity margin
    polyline_clearance: object    # cpptp.scene.Clearance of the polyline
    blended_clearance: object     # ... of the blended path
    max_deviation: float          # rad, the blended path's tube
    motions: dict
    planning_time: float          # s, OMPL's solve and simplification of the plan kept


def plan(cell, q_start, q_goal, margin, seed):
    """RRTConnect from ``q_start`` to ``q_goal``, states valid where every pair is more than ``margin`` apart.

    Returns the simplified solution's waypoints, shape (m+1, 6), and the
    planning time, s.  Every OMPL object is local here and gone when this
    returns: nanobind lists (as "leaked") every bound instance still alive
    when the interpreter exits, and the ``ompl`` module does not expose
    nanobind's ``set_leak_warnings`` to turn that off.
    """
    from ompl import base as ob, geometric as og, util as ou

    ou.setLogLevel(ou.LOG_WARN)            # no Info/Debug lines from the planner
    # OMPL 2.0.1 reseeds also after it has drawn random numbers (the same seed gives the same path
    # twice in one process), but then prints an error line saying it will not: quiet for this call
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed)
    ou.setLogLevel(ou.LOG_WARN)
    n = len(q_start)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    low = np.minimum(q_start, q_goal) - BOX_MARGIN
    high = np.maximum(q_start, q_goal) + BOX_MARGIN
    for i in range(n):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(
        lambda state: bool(cell.distances(np.array([state[i] for i in range(n)])).min() > margin))
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i], goal[i] = float(q_start[i]), float(q_goal[i])
    setup.setStartAndGoalStates(start, goal)
    setup.getSpaceInformation().setStateValidityCheckingResolution(CHECK_RESOLUTION)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    t0 = time.perf_counter()
    setup.solve(PLANNING_TIME)
    if not setup.haveExactSolutionPath():
        raise SystemExit(f"OMPL found no path in {PLANNING_TIME} s with a margin of {margin:.3f} m")
    setup.simplifySolution()
    elapsed = time.perf_counter() - t0
    found = setup.getSolutionPath()
    waypoints = np.array([[found.getState(k)[i] for i in range(n)] for k in range(found.getStateCount())])
    return waypoints, elapsed


def distance_from_polyline(q, waypoints):
    """Largest distance of the points ``q`` (K, n) from the polyline through ``waypoints``, rad."""
    a, b = waypoints[:-1], waypoints[1:]
    step = b - a
    # the foot of each point on each segment, clipped to the segment
    t = np.einsum("kmn,mn->km", q[:, None, :] - a[None], step) / np.einsum("mn,mn->m", step, step)
    feet = a[None] + np.clip(t, 0.0, 1.0)[..., None] * step[None]
    return float(np.linalg.norm(q[:, None, :] - feet, axis=2).min(axis=1).max())


def fastest_rest_to_rest(robot, q_start, q_goal):
    """A lower bound of any motion's t_e, s: the slowest joint alone, rest to rest, at its speed and acceleration limits.

    Joint ``j`` must cover at least ``d = |q_goal - q_start|``: at best
    accelerating at ``a``, coasting at ``v`` and braking, ``d/v + v/a`` (or
    ``2 sqrt(d/a)`` where it never reaches ``v``).  Torques and the path only
    add to it.
    """
    d = np.abs(q_goal - q_start)
    v, a = robot.limits.max_joint_speed, robot.limits.max_joint_acceleration
    return float(np.max(np.where(d >= v * v / a, d / v + v / a, 2.0 * np.sqrt(d / a))))


def timed(name, robot, scene, safety, path, waypoints, solver):
    result = solver(path)
    if not result.ok:
        raise SystemExit(f"{name}: {result.status.name}: {result.message}")
    audit = result.trajectory.audit(robot, scene=scene, safety_distance=safety)
    deviation = distance_from_polyline(path.q(np.linspace(0.0, 1.0, DEVIATION_SAMPLES)), waypoints)
    return Motion(name, path, result, audit, deviation)


def main(argv):
    try:
        import ompl  # noqa: F401
    except ImportError:
        raise SystemExit('this example needs OMPL\'s Python bindings: pip install "cpptp[planning]"') from None
    out = Path(argv[1] if len(argv) > 1 else "out")
    out.mkdir(parents=True, exist_ok=True)
    task = load_task(TASK_FILE)
    robot = build_robot(task)
    scene = build_scene(task, robot)
    safety = task.safety_distance
    q_start, q_goal = start_q(task, robot), goal_q(task, robot)
    cell = scene.cell(robot)
    # L: |d distance / dq| <= |pair_bounds[p]| (Euclidean) for every pair p, anywhere in the joint limits
    lipschitz = float(np.linalg.norm(cell.pair_bounds, axis=1).max())
    margin = safety + lipschitz * TUBE
    print(f"cell          {TASK_FILE.name}: {', '.join(o.name for o in scene.obstacles)}; "
          f"safety distance {safety} m")
    print(f"planner       OMPL RRTConnect, seed {SEED}, valid states > {margin:.4f} m from every obstacle "
          f"(safety + L * {TUBE} rad, L = {lipschitz:.3f} m/rad)")

    for attempt in range(ATTEMPTS):
        waypoints, planning_time = plan(cell, q_start, q_goal, margin, SEED + attempt)
        polyline = WaypointPath(waypoints, max_deviation=0.0)
        polyline_clearance = scene.check_path(robot, polyline, safety)
        print(f"plan {attempt}        {len(waypoints)} waypoints in {1e3 * planning_time:.1f} ms; the polyline: "
              f"{polyline_clearance.message}")
        if polyline_clearance.ok:
            break
        print("              OMPL's segments are not proved clear: planning again")
    else:
        raise SystemExit(f"no plan of {ATTEMPTS} had a polyline proved clear")
    np.savetxt(out / "waypoints.csv", waypoints, delimiter=",", header=",".join(robot.joint_names))
    with np.printoptions(precision=4, suppress=True):
        print(f"waypoints     (rad)\n{waypoints}")

    # the largest tube the Lipschitz bound keeps clear, then proved on the blended path itself
    max_deviation = (polyline_clearance.distance - safety) / lipschitz
    while True:
        blended = WaypointPath(waypoints, max_deviation=max_deviation)
        blended_clearance = scene.check_path(robot, blended, safety)
        if blended_clearance.ok:
            break
        print(f"tube          {max_deviation:.4f} rad: the blended path is not proved clear; halving it")
        max_deviation /= 2.0
    print(f"tube          max_deviation {max_deviation:.4f} rad (largest blend {blended.deviations.max():.4f} "
          f"rad); the blended path: {blended_clearance.message}")

    motions = {
        "blended": timed("blended", robot, scene, safety, blended, waypoints,
                         lambda path: cp.solve(robot, path, DPOptions(grid=path.grid(GRID)))),
        "stops": timed("stops", robot, scene, safety, polyline, waypoints,
                       lambda path: cp.solve_sections(robot, path, DPOptions(grid=GRID))),
        "spline": timed("spline", robot, scene, safety, JointPath(waypoints), waypoints,
                        lambda path: cp.solve(robot, path, DPOptions(grid=GRID))),
    }
    label = {"blended": f"waypoint path, blends in {max_deviation:.3f} rad", "stops": "stop at every waypoint",
             "spline": "interpolating spline (degree 4)"}
    print(f"\n{'motion':<36} {'t_e [s]':>8} {'clearance [m]':>14} {'from polyline [rad]':>20}  audit")
    for name, motion in motions.items():
        clearance = motion.audit.clearance
        verdict = "ok" if motion.audit.ok else ("COLLIDES" if clearance.distance < 0.0 else "FAILS") + \
            f": {clearance.message}"
        print(f"{label[name]:<36} {motion.result.duration:>8.4f} {clearance.distance:>14.4f} "
              f"{motion.deviation:>20.4f}  {verdict}")
    print("(clearance: the smallest link-obstacle distance along the timed motion, proved between 1 ms samples;"
          f" safety distance {safety} m)")
    print(f"no motion from the start to the goal takes less than {fastest_rest_to_rest(robot, q_start, q_goal):.4f} s "
          "(the slowest joint alone, rest to rest at its speed and acceleration limits)")
    for name, motion in motions.items():
        motion.result.trajectory.to_csv(out / f"motion_{name}.csv")
        motion.result.trajectory.to_html(out / f"motion_{name}.html", robot, scene, title=f"UR5: {label[name]}")
    print(f"\nwaypoints, CSVs and 3-D pages written to {out.resolve()}")
    return PlannerRun(waypoints=waypoints, margin=margin, polyline_clearance=polyline_clearance,
                      blended_clearance=blended_clearance, max_deviation=max_deviation, motions=motions,
                      planning_time=planning_time)


if __name__ == "__main__":
    main(sys.argv)
