"""Direct transcriptions side by side: minimum time on the seed task and a UR5 rest-to-rest motion.

Usage: python benchmarks/bench_ocp.py [--no-ur5]
       python benchmarks/bench_ocp.py --ur5 [--effort] [--stiff]
       python benchmarks/bench_ocp.py --hybrid
       python benchmarks/bench_ocp.py --build [--no-solve]

For every transcription at N = 50 and 100 (seed task: start (-5, -4), goal
(pi/2, 0), at rest, linear initial guess) prints the set-up time (CasADi
graph, IPOPT object), the solve time (IPOPT, restarts after limit tightening
included), iterations, t_e, which local optimum was found, and the solve time
relative to RK4 shooting at the same N.  Then a UR5 case, Q0 -> Q1 below
(collocation, N = 50, viscous friction, reflected rotor inertia).  One run
each: IPOPT's iteration count, not timer noise, dominates the spread.

``--ur5``: the three UR5 tasks of ``benchmarks/_ur5_tasks.py`` (minimum time,
collocation N = 50, shipped friction with Coulomb, rotor inertia), each
prepared once and solved from the default guess, from the straight-line DP
trajectory and (near-singularity task) from the PtP result of example 03's
task-space search.  Prints status, t_e against the DP's, iterations, set-up
and solve time, the 1 ms audit, the replay gap (largest ``|q|`` miss of one
interval replayed from its node through the robot's exact-friction dynamics)
and the end error of the open-loop replay of the whole motion (``simulate``),
then the tightening restarts, the between-node ``limit_excess`` and the
audit at 0.1 ms (docs/ocp.md, "Statuses").
``--effort`` adds the t_e of ``effort=0`` (default guess); ``--stiff`` the
near-singularity task on ``load("ur5", rotor_inertia=None)`` (alone, if
given without ``--ur5``).

``--hybrid``: the seed task, minimum time, from the default guess, the
straight-line DP, example 03's single-start PtP and a 12-start PtP (the
stand-in of tests/test_ocp_hybrid.py), for several transcriptions.

``--build``: where an OCP build spends its time on the UR5 and the Panda
(collocation, N = 50): the robot's CasADi functions, the NLP graph, each IPOPT
solver object as before issue 18 and as now, a disk cache of the functions
tried, ``prepare`` and one solve (``--no-solve`` skips it); see
``benchmarks/_ocp_build.py``.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from cpptp import ocp
from cpptp.robots import Planar2DoF, load
from cpptp.cp import DPOptions

METHODS = (
    lambda n: ocp.MultipleShooting(n, "euler"),
    lambda n: ocp.MultipleShooting(n, "midpoint"),
    lambda n: ocp.MultipleShooting(n, "heun"),
    lambda n: ocp.MultipleShooting(n, "rk4"),
    lambda n: ocp.HermiteSimpson(n),
    lambda n: ocp.Collocation(n, 3, "legendre"),
    lambda n: ocp.Collocation(n, 3, "radau"),
)

HEADER = (f"{'case':9} {'method':24} {'N':>4} {'status':10} {'t_e [s]':>9} {'iter':>5} "
          f"{'setup [s]':>9} {'solve [s]':>9} {'solve/RK4':>9}  optimum")


def row(case, res, reference_solve):
    ratio = res.timing.solve / reference_solve if reference_solve else float("nan")
    label = res.optimum.label if res.optimum else ""
    return (f"{case:9} {res.method.label:24} {res.method.N:4d} {res.status.value:10} {res.duration:9.5f} "
            f"{res.iterations:5d} {(res.timing.build + res.timing.setup):9.3f} {res.timing.solve:9.3f} {ratio:9.2f}  {label}")


def ur5_tasks(with_effort: bool, with_stiff: bool, with_tasks: bool = True):
    import sys
    import time
    from pathlib import Path

    import cpptp
    from cpptp import cp
    from cpptp.paths import JointPath

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import _ur5_tasks as tasks

    robot = tasks.robot()
    method = ocp.Collocation(50)
    if with_tasks:
        print(f"{'task':17} {'guess':7} {'status':10} {'t_e [s]':>8} {'DP [s]':>8} {'iter':>5} {'setup [s]':>9} "
              f"{'solve [s]':>9} {'audit 1ms':>10} {'gap [rad]':>9} {'replay end [rad]':>16} {'restarts':>8} "
              f"{'limit_excess':>12} {'audit 0.1ms':>11}")
    for task in tasks.TASKS if with_tasks else ():
        t0 = time.perf_counter()
        dp = cp.solve(robot, JointPath([task.start, task.goal]), options=DPOptions(grid=1000))
        dp_time = time.perf_counter() - t0
        guesses = [("default", None), ("DP", dp)]
        if task.name == "near_singularity":
            guesses.append(("PtP", _ptp_result(robot)))
        problem = ocp.MinimumTime(task.start, task.goal)
        prepared = ocp.prepare(robot, problem, method)
        for label, guess in guesses:
            res = prepared.solve(guess)
            audit, end, fine = float("nan"), float("nan"), float("nan")
            if res.trajectory is not None:
                audit = res.trajectory.audit(robot, dt=1e-3).worst_ratio
                fine = res.trajectory.audit(robot, dt=1e-4).worst_ratio
                sim = cpptp.simulate(robot, res.trajectory, dt=1e-4)
                end = float(np.abs(sim.q[-1] - task.goal).max())
            print(f"{task.name:17} {label:7} {res.status.value:10} {res.duration:8.5f} {dp.duration:8.5f} "
                  f"{res.iterations:5d} {(res.timing.build + res.timing.setup):9.2f} {res.timing.solve:9.2f} {audit:10.6f} {res.replay_gap:9.1e} "
                  f"{end:16.2e} {res.refinements:8d} {res.limit_excess:12.7f} {fine:11.7f}",
                  flush=True)
        print(f"{'':17} (DP on the straight joint line, N = 1000: {dp_time:.2f} s)")
        if with_effort:
            res0 = ocp.solve(robot, ocp.MinimumTime(task.start, task.goal, effort=0.0), method)
            print(f"{task.name:17} effort=0: {res0.status.value}, t_e {res0.duration:.5f} s, "
                  f"{res0.iterations} it, solve {res0.timing.solve:.2f} s")
    if with_stiff:
        from cpptp.robots import load

        stiff = load("ur5", rotor_inertia=None)
        task = tasks.NEAR_SINGULARITY
        res = ocp.solve(stiff, ocp.MinimumTime(task.start, task.goal), method,
                        options=ocp.SolverOptions(max_iter=300, replay_step=1e-4))
        print(f"load('ur5', rotor_inertia=None), near_singularity, default guess, max_iter 300: "
              f"{res.status.value}, t_e {res.duration:.3f} s, {res.iterations} it, solve {res.timing.solve:.1f} s")


def hybrid():
    import sys
    import time
    from pathlib import Path

    from cpptp import cp
    from cpptp.paths import JointPath

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from test_ocp_hybrid import GOAL, START, _multi_start_ptp, _single_start_ptp

    arm = Planar2DoF()
    guesses = [("default", None, 0.0)]
    for label, make in (("DP straight", lambda: cp.solve(arm, JointPath([START, GOAL]), options=DPOptions(grid=1000))),
                        ("PtP single", lambda: _single_start_ptp(arm)),
                        ("PtP 12 starts", lambda: _multi_start_ptp(arm))):
        t0 = time.perf_counter()
        res = make()
        guesses.append((f"{label} ({res.duration:.4f} s)", res, time.perf_counter() - t0))
    print(f"{'method':22} {'N':>4} {'guess':26} {'guess [s]':>9} {'status':8} {'t_e [s]':>8} {'iter':>5} "
          f"{'solve [s]':>9}  optimum")
    for method in (ocp.MultipleShooting(100, "rk4"), ocp.MultipleShooting(100, "euler"),
                   ocp.HermiteSimpson(100), ocp.Collocation(100)):
        prepared = ocp.prepare(arm, ocp.MinimumTime(START, GOAL), method)
        for label, guess, wall in guesses:
            res = prepared.solve(guess)
            print(f"{method.label:22} {method.N:4d} {label:26} {wall:9.2f} {res.status.value:8} {res.duration:8.5f} "
                  f"{res.iterations:5d} {res.timing.solve:9.2f}  {res.optimum.label}", flush=True)


def _ptp_result(robot):
    """Example 03's task-space PtP search, on the tasks' robot."""
    from cpptp.ptp import TaskSpaceVariables, solve as ptp_solve
    import _ur5_tasks as tasks

    poses = np.array([robot.pose(tasks.QA) + (robot.pose(tasks.QB) - robot.pose(tasks.QA)) * f
                      for f in np.linspace(0.0, 1.0, 4)])
    variables = TaskSpaceVariables(poses, robot, tasks.QA, normal=(-0.2, 0.2), binormal=(-0.2, 0.2),
                                   angles=(-0.3, 0.3))
    res = ptp_solve(robot, variables, options=DPOptions(grid=300), max_evaluations=150)
    end = res.path.q(np.array([1.0]))[0]
    print(f"{'':17} (PtP: {res.status.value}, t_e {res.duration:.5f} s re-solved at grid {res.final_grid} after a search at grid 300, "
          f"{res.evaluations} DP solves, "
          f"{res.timing.total:.1f} s; path ends {np.abs(end - tasks.Q_END).max():.1e} rad from Q_END)")
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-ur5", action="store_true", help="skip the UR5 case (about a minute)")
    ap.add_argument("--ur5", action="store_true", help="only the three UR5 tasks (several minutes)")
    ap.add_argument("--effort", action="store_true", help="with --ur5: also effort = 0")
    ap.add_argument("--stiff", action="store_true", help="load('ur5', rotor_inertia=None) (with --ur5: also the tasks)")
    ap.add_argument("--hybrid", action="store_true", help="only the seed-arm hybrid table (under a minute)")
    ap.add_argument("--build", action="store_true", help="only the UR5 and Panda build times (minutes)")
    ap.add_argument("--no-solve", action="store_true", help="with --build: no solve after the build")
    args = ap.parse_args()
    if args.build:
        from _ocp_build import build_times

        build_times(solve=not args.no_solve)
        return
    if args.hybrid:
        hybrid()
        return
    if args.ur5 or args.stiff:
        ur5_tasks(args.effort, args.stiff, with_tasks=args.ur5)
        return
    arm = Planar2DoF()
    problem = ocp.MinimumTime([-5.0, -4.0], [math.pi / 2, 0.0])
    ocp.solve(arm, problem, ocp.MultipleShooting(10))  # warm-up: loads CasADi and IPOPT
    print(HEADER)
    for big_n in (50, 100):
        results = [ocp.solve(arm, problem, make(big_n)) for make in METHODS]
        rk4 = next(r for r in results if r.method.label == "shooting-rk4")
        for res in results:
            print(row("seed arm", res, rk4.timing.solve))
    if args.no_ur5:
        return
    from cpptp.robots.shipped import UR5_ASSUMED_FRICTION

    ur5 = load("ur5", friction={"viscous": UR5_ASSUMED_FRICTION["viscous"]})
    q0 = np.array([0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0])
    q1 = np.array([math.pi / 2, -math.pi / 3, math.pi / 3, -math.pi / 3, 0.0, math.pi / 2])
    res = ocp.solve(ur5, ocp.MinimumTime(q0, q1), ocp.Collocation(50))
    print(row("UR5", res, None))


if __name__ == "__main__":
    main()
