"""PtP against optimal control: the goals of issue 7, measured side by side in one run.

Usage: python benchmarks/bench_ptp.py [--no-ur5] [--workers 2] [--path-only [--stages] [--baseline DIR [--repeat 2]]]

1. Seed arm: single-start PtP (re-solved at N = 1000) against the OCP optimum
   of the same basin (same joint-speed reversals), multi-start PtP on a
   process pool against the best OCP optimum, and the hybrid (OCP from the
   multi-start motion) against the best OCP optimum, all with the same
   transcription (Hermite–Simpson N = 100; the OCP optima from
   ``cpptp.ocp.multistart``).
2. UR5 near the wrist singularity (examples/tasks/ur5_near_singularity.toml):
   the comparison table, PtP over OCP durations and end-to-end times, energies.
3. UR5 path construction: TaskPath build, ``q, q', q''`` between continuation
   points, the PtP search of example 03, in CPU time (``time.process_time``,
   less sensitive than wall time to other work on a shared machine).
   Then the single-start PtP of the UR5 task file as the comparison runs it
   (search at N = 300 and re-solve at 1000: the ``ptp`` row's own time).
   ``--path-only`` runs this part alone, with only what cpptp had before the
   speed-up, so that the same file measures an older checkout too:
   ``git worktree add /tmp/old 30bd8f0 && cd /tmp/old &&
   PYTHONPATH=$PWD python <this checkout>/benchmarks/bench_ptp.py --path-only``.
   ``--baseline DIR`` does that itself: each repeat runs this part in a fresh
   interpreter for this checkout, then for the code in ``DIR`` (e.g. ``git
   archive main | tar -x -C /tmp/base``), and prints the ratios and how many
   digits of the results agree.  ``--stages`` adds the CPU time of each stage
   of the example-03 search (path construction, its step-by-step and batched
   parts, the IK between continuation points, the projection, the DP).
Goals are printed with "met" or "MISSED" and the figure.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

TASKS = Path(__file__).resolve().parents[1] / "examples" / "tasks"
START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])


def straight(a, b, k):
    return np.array([a + (b - a) * f for f in np.linspace(0.0, 1.0, k)])


def goal(text, value, limit, below=True):
    met = value <= limit if below else value >= limit
    print(f"  goal {text}: {value:.4g} ({'<=' if below else '>='} {limit:.4g}) -> {'met' if met else 'MISSED'}")


def reversals(robot, trajectory, dt=1e-3):
    """Joint-speed reversals of a motion, as OptimumSignature counts them for the OCP."""
    from cpptp.ocp.result import OptimumSignature

    fine = trajectory.resample(dt)
    return OptimumSignature.from_solution(fine.tau[:-1], fine.qd, robot.limits.max_torque,
                                          robot.limits.max_joint_speed).speed_reversals


def seed_arm(workers):
    from cpptp import ocp
    from cpptp.cp import DPOptions
    from cpptp.ptp import JointSpaceVariables, multistart
    from cpptp.ptp import solve as ptp_solve
    from cpptp.robots import Planar2DoF

    transcription = ocp.HermiteSimpson(100)
    arm = Planar2DoF()
    print("== seed arm, (-5, -4) -> (pi/2, 0) rad ==")
    ptp_solve(arm, JointSpaceVariables(straight(START, GOAL, 3)), options=DPOptions(grid=50), max_evaluations=3)   # warm-up
    t0 = time.perf_counter()
    oms = ocp.multistart(arm, ocp.MinimumTime(START, GOAL), transcription, starts=8, seed=0)
    t_oms = time.perf_counter() - t0
    optima = {}
    for r in oms.runs:
        if r.ok:
            key = r.optimum.speed_reversals
            if key not in optima or r.duration < optima[key].duration:
                optima[key] = r
    best_ocp = oms.best
    print(f"OCP {transcription.label} multistart (9 starts, {t_oms:.2f} s): optima "
          + ", ".join(f"{r.duration:.5f} s (speed reversals {k})" for k, r in sorted(optima.items(),
                                                                                     key=lambda kv: kv[1].duration)))
    # single start: the straight path through 4 points, 2 free
    single_vars = JointSpaceVariables(straight(START, GOAL, 4), lower=-1.0, upper=1.0)
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        single = ptp_solve(arm, single_vars, options=DPOptions(grid=300), final_grid=1000, max_evaluations=150)
        walls.append(time.perf_counter() - t0)
    rev = reversals(arm, single.trajectory)
    same = optima.get(rev)
    print(f"PtP single start: {single.search_duration:.5f} s at N = 300, {single.duration:.5f} s at N = 1000, "
          f"{single.evaluations} DP solves, {min(walls):.3f} s (best of 3); speed reversals {rev}")
    if same is not None:
        goal("single-start PtP / OCP of the same basin - 1", single.duration / same.duration - 1, 0.003)
    else:
        # no OCP optimum moves the joints as this path does: compare with the nearest one above
        near = min((r for r in optima.values() if r.duration <= single.duration),
                   key=lambda r: single.duration - r.duration)
        print(f"  no OCP optimum found with speed reversals {rev}; the nearest, {near.duration:.5f} s, has "
              f"{near.optimum.speed_reversals}")
        goal("single-start PtP / nearest OCP optimum - 1", single.duration / near.duration - 1, 0.003)
    goal("single-start wall time [s]", min(walls), 0.5)
    # multi-start: 3 free points, wide bounds
    multi_vars = JointSpaceVariables(straight(START, GOAL, 5), lower=-2.5, upper=2.5)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        list(pool.map(abs, range(workers)))          # start the workers before the clock
        t0 = time.perf_counter()
        multi = multistart(arm, multi_vars, starts=8, seed=0, executor=pool, max_evaluations=150)
        t_multi = time.perf_counter() - t0
    print(f"PtP multi-start (9 starts, {workers} processes): {multi.best.duration:.5f} s at N = 1000, "
          f"{t_multi:.2f} s wall ({multi.run_timing.run_sum:.2f} s of runs); optima at N = 300: "
          + ", ".join(f"{o.duration:.4f}" for o in multi.optima))
    goal("multi-start PtP / best OCP - 1", multi.best.duration / best_ocp.duration - 1, 0.01)
    goal(f"multi-start wall time on {workers} processes [s]", t_multi, 3.0)
    t0 = time.perf_counter()
    hybrid = ocp.solve(arm, ocp.MinimumTime(START, GOAL), transcription, guess=multi.best.trajectory)
    t_h = time.perf_counter() - t0
    default = oms.runs[0]
    print(f"OCP default guess: {default.duration:.5f} s, {default.iterations} it; hybrid from the multi-start "
          f"PtP: {hybrid.status.value}, {hybrid.duration:.5f} s, {hybrid.iterations} it, {t_h:.2f} s")
    goal("|hybrid / best OCP - 1|", abs(hybrid.duration / best_ocp.duration - 1), 1e-4)
    print(f"energies (eq. 8): PtP single {single.trajectory.energy():.0f} J, multi {multi.trajectory.energy():.0f} J, "
          f"OCP best {best_ocp.trajectory.energy():.0f} J, OCP default {default.trajectory.energy():.0f} J")


def ur5(workers):
    from cpptp.compare import compare
    from cpptp.tasks import ComparisonMethod, build_robot, load_task, path_variables

    from cpptp.cp import DPOptions
    from cpptp.ptp import solve as ptp_solve

    print("\n== UR5 near the wrist singularity (examples/tasks/ur5_near_singularity.toml) ==")
    task = load_task(TASKS / "ur5_near_singularity.toml")
    # warm up (Numba kernels of every grid, Pinocchio) before the pool forks its workers, which
    # inherit them: as the comparison's own warm-up keeps that out of the serial rows' times
    robot = build_robot(task)
    ptp_solve(robot, path_variables(task, robot), options=DPOptions(grid=50), max_evaluations=3)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        list(pool.map(abs, range(workers)))
        table = compare(task, executor=pool)
    print(f"(multi-start on {workers} processes)")
    print(table.to_markdown())
    plain = table.row(ComparisonMethod.OCP)
    ocp_rows = [r for r in (plain, table.row(ComparisonMethod.OCP_HYBRID)) if r.ok]
    if not ocp_rows:
        print("  goals not measurable: " + "; ".join(f"{r.method.value}: {r.status} {r.message}"
                                                    for r in table.rows if not r.ok))
        return
    best = min(ocp_rows, key=lambda r: r.duration)
    for method in (ComparisonMethod.PTP, ComparisonMethod.PTP_MULTISTART):
        row = table.row(method)
        if not row.ok:
            print(f"  {method.value}: {row.status} {row.message}")
            continue
        goal(f"{method.value} t_e / best OCP t_e", row.duration / best.duration, 1.03)
        if plain.ok:
            goal(f"OCP end to end / {method.value} end to end", plain.end_to_end_time / row.end_to_end_time, 5.0,
                 below=False)
        print(f"  energy (eq. 8): {method.value} {row.energy:.1f} J, OCP {best.energy:.1f} J "
              f"({100 * (row.energy / best.energy - 1):+.0f} %)")


def _ur5_search_setup():
    """Example 03's UR5 task: the shipped UR5, the straight tool line through 4 poses, its variables."""
    from cpptp.ptp import TaskSpaceVariables
    from cpptp.robots import load

    robot = load("ur5")
    qa = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
    qb = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])
    poses = straight(robot.pose(qa), robot.pose(qb), 4)
    variables = TaskSpaceVariables(poses, robot, qa, normal=(-0.2, 0.2), binormal=(-0.2, 0.2), angles=(-0.3, 0.3))
    return robot, qa, poses, variables


def _best(fn, k=5):
    """Least CPU time (``time.process_time``) of ``k`` calls of ``fn``, s."""
    out = []
    for _ in range(k):
        t0 = time.process_time()
        fn()
        out.append(time.process_time() - t0)
    return min(out)


def path_construction(quiet=False) -> dict:
    from cpptp.cp import solve
    from cpptp.paths import TaskPath
    try:
        from cpptp.ptp import solve as ptp_solve
    except ImportError:     # before the one verb: ptp.optimise
        from cpptp.ptp import optimise as ptp_solve

    if not quiet:
        print("\n== UR5 path construction (task of examples/03), CPU time ==")
    robot, qa, poses, variables = _ur5_search_setup()
    try:
        from cpptp.cp import DPOptions
        grid = {"options": DPOptions(grid=300)}
    except ImportError:     # a checkout from before DPOptions (30bd8f0) takes the flat keyword
        grid = {"grid": 300}
    solve(robot, TaskPath(poses, robot, qa), **grid)       # warm-up

    path = TaskPath(poses, robot, qa)
    s = np.linspace(0.0, 1.0, 301)
    import inspect

    # the search alone: no re-solve of the best path (a checkout from before final_grid has none)
    extra = {"final_grid": None} if "final_grid" in inspect.signature(ptp_solve).parameters else {}
    t_opt = _best(lambda: ptp_solve(robot, variables, max_evaluations=150, **grid, **extra), k=2)
    res = ptp_solve(robot, variables, max_evaluations=150, **grid, **extra)
    out = {"build_ms": 1e3 * _best(lambda: TaskPath(poses, robot, qa)),
           "search_build_ms": 1e3 * _best(lambda: variables.path_for_grid(variables.initial, 300)),
           "evaluate_ms": 1e3 * _best(lambda: path.evaluate(s)), "search_s": t_opt,
           "search_solves": res.evaluations, "search_t_e": res.duration}
    if not quiet:
        print(f"TaskPath build (201 continuation points) {out['build_ms']:.1f} ms, as the search builds it "
              f"(301 points, path_for_grid) {out['search_build_ms']:.1f} ms; "
              f"q, q', q'' at 301 points between them {out['evaluate_ms']:.1f} ms; "
              f"PtP search {res.evaluations} DP solves {t_opt:.2f} s (best of 2), t_e {res.duration:.6f} s at N = 300")
    if extra:
        out.update(_task_single_start(ptp_solve, quiet))
    return out


def _task_single_start(ptp_solve, quiet) -> dict:
    """The ``ptp`` row of the UR5 comparison: the task file's robot and settings, timed twice."""
    from cpptp.cp import DPOptions
    from cpptp.tasks import build_robot, load_task, path_variables

    task = load_task(TASKS / "ur5_near_singularity.toml")
    robot = build_robot(task)
    variables = path_variables(task, robot)
    options = dict(options=DPOptions(grid=task.grid, levels=task.levels), final_grid=task.final_grid,
                   max_evaluations=task.max_evaluations, relative_tolerance=task.relative_tolerance)
    ptp_solve(robot, variables, options=DPOptions(grid=50), max_evaluations=3)     # warm-up, final grid too
    runs = []
    for _ in range(2):
        c0 = time.process_time()
        res = ptp_solve(robot, variables, **options)
        runs.append((res.timing.total, time.process_time() - c0))
    wall, cpu = min(runs)
    out = {"task_total_s": wall, "task_cpu_s": cpu, "task_t_e": res.duration, "task_search_t_e": res.search_duration,
           "task_solves": res.evaluations}
    if not quiet:
        print(f"PtP single start of {task.name} (search N = {task.grid}, re-solve N = {task.final_grid}): "
              f"timing.total {wall:.2f} s ({cpu:.2f} s CPU, best of 2), {res.evaluations} DP solves, "
              f"t_e {res.duration:.9f} s (search {res.search_duration:.9f} s)")
    return out


def stages():
    """CPU time of each stage of example 03's search (N = 300), by wrapping the functions that do them."""
    import importlib
    from collections import Counter

    from cpptp.cp import DPOptions
    from cpptp.ptp import solve as ptp_solve

    spent = Counter()
    labels = []

    def wrap(owner, name, label):
        labels.append(label)
        if owner is None or not hasattr(owner, name):
            return
        function = getattr(owner, name)

        def timed(*args, **kwargs):
            t0 = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                spent[label] += time.process_time() - t0
        setattr(owner, name, timed)
        return timed

    cont = importlib.import_module("cpptp.paths.continuation")
    task = importlib.import_module("cpptp.paths.task")
    projection = importlib.import_module("cpptp.cp.projection")
    cp_solve_module = importlib.import_module("cpptp.cp.solve")
    problem = importlib.import_module("cpptp.ptp.problem")
    wrap(task.TaskPath, "__init__", "TaskPath construction")
    wrap(getattr(cont, "IKContinuation", None), "_advance", "  continuation steps one by one (_advance)")
    wrap(getattr(cont, "IKContinuation", None), "_accept", "  their q', q'' and checks (_accept)")
    try:
        batched = importlib.import_module("cpptp.paths.batched_continuation").BatchedSteps
    except ImportError:     # a checkout from before the batched continuation
        batched = None
    wrap(batched, "build", "  batched steps, incl. their coarse pass")
    problem.cp_solve = wrap(cp_solve_module, "solve", "cp.solve (projection, DP, interval check)")
    cp_solve_module.project_at = wrap(projection, "project_at", "  projection at grid points and midpoints")
    wrap(task.TaskPath, "_derivatives", "    q, q', q'' (path.evaluate)")
    wrap(task.TaskPath, "_solve_q", "      IK between continuation points")
    robot, _, _, variables = _ur5_search_setup()
    ptp_solve(robot, variables, DPOptions(grid=300), max_evaluations=5, final_grid=None)    # warm-up
    spent.clear()
    t0 = time.process_time()
    res = ptp_solve(robot, variables, DPOptions(grid=300), max_evaluations=150, final_grid=None)
    total = time.process_time() - t0
    print(f"\n== stages of example 03's search: {total:.3f} s CPU, {res.evaluations} DP solves ==")
    for label in sorted(spent, key=list(labels).index):
        print(f"  {label:48s} {spent[label]:6.3f} s {100 * spent[label] / total:5.1f} %")


def _digits(a, b):
    """Significant digits in which ``a`` and ``b`` agree."""
    return 17 if a == b else max(0, int(-math.log10(abs(a - b) / abs(b))))


def baseline_runs(baseline: str, repeat: int):
    """``--path-only`` for this checkout and for ``baseline`` in turn, ``repeat`` times; ratios."""
    here = Path(__file__).resolve().parents[1]
    trees = {"this": here, "baseline": Path(baseline).resolve()}
    runs = {name: [] for name in trees}
    for k in range(repeat):
        for name, tree in trees.items():
            env = dict(os.environ, PYTHONPATH=str(tree))
            done = subprocess.run([sys.executable, __file__, "--path-only", "--json"], env=env, cwd=tree,
                                  capture_output=True, text=True, check=True)
            runs[name].append(json.loads(done.stdout.strip().splitlines()[-1]))
            load = os.getloadavg()[0]
            print(f"repeat {k + 1} {name:8s} (load {load:.1f}): " + ", ".join(
                f"{key} {value:.6g}" for key, value in runs[name][-1].items()))
    print("\nbaseline / this (best of the repeats; CPU time but for task_total_s, wall):")
    for key in runs["this"][0]:
        if key.endswith(("_ms", "_s")):
            new = min(r[key] for r in runs["this"])
            old = min(r[key] for r in runs["baseline"])
            print(f"  {key:14s} {old:9.4g} -> {new:9.4g}   {old / new:.2f} x")
        else:
            new, old = runs["this"][0][key], runs["baseline"][0][key]
            if isinstance(new, float):
                print(f"  {key:14s} {old!r} -> {new!r}   ({_digits(new, old)} digits agree)")
            else:
                print(f"  {key:14s} {old} -> {new}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-ur5", action="store_true", help="skip the UR5 comparison (minutes)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--path-only", action="store_true", help="only the path-construction timings")
    parser.add_argument("--stages", action="store_true", help="with --path-only: the search's time per stage")
    parser.add_argument("--baseline", metavar="DIR", help="with --path-only: the same for the code in DIR, in turn")
    parser.add_argument("--repeat", type=int, default=2, help="repeats of --baseline (default 2)")
    parser.add_argument("--json", action="store_true", help=argparse.SUPPRESS)    # the child of --baseline
    args = parser.parse_args()
    if args.path_only:
        if args.baseline:
            baseline_runs(args.baseline, args.repeat)
        elif args.json:
            print(json.dumps(path_construction(quiet=True)))
        else:
            path_construction()
        if args.stages:
            stages()
        return
    seed_arm(args.workers)
    path_construction()
    if not args.no_ur5:
        ur5(args.workers)


if __name__ == "__main__":
    main()
