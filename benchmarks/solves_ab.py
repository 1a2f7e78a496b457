"""Whole DP solves against another checkout's: every array bit for bit, and the time side by side in one process.

``bits`` (the default): each tree, in a fresh interpreter with ``PYTHONPATH``
pointing at it, solves a set of problems and writes every array of the results
(status, message, duration, cost, ``s, x, u, t``, MVC, controllable sets,
rounds, the projection ``PathDynamics``, the trajectory's samples) and of the
projections and interval checks it builds (``project``, ``project_at`` at the
midpoints, ``IntervalCheck``'s stacked rows) to an ``.npz``; the two files are
compared with every float array read as int64 bit patterns.  The problems:
``_cases.seeded_suite`` (40, N = 1000, limits held throughout), each again with
grid points only (N = 200) and at N = 150; on the first 12, the UR5 with its
friction, with acceleration limits and with tool limits, the seed arm with
friction and acceleration limits, time–energy (``energy_weight`` 0.3), start
and end speeds; a path that turns inside one interval
(``tests/test_between_grid_cusp.py``, N = 100 and 1000), robustness problem
9/31 (margins refined), and jerk-limited robots (the moving average).

``time``: both trees imported into one process as two packages, issue 18's
UR5 case and the seeded suite solved by each tree's ``cp.solve`` (the default)
and by toppra, call after call, best of R each: the ratios DP/toppra of both
trees against the same toppra times, so that a load peak hits both alike.
Run from the repository root:

    python benchmarks/solves_ab.py --baseline DIR [--part bits time] [--repeat R]
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
TESTS = HERE.parent / "tests"


def dump(out: str) -> None:
    """Solve the problems of the module docstring with the cpptp on ``sys.path``; write their arrays to ``out``."""
    sys.path[:0] = [str(HERE), str(TESTS)]
    from _cases import seeded_suite
    from robustness_cases import QUICK_GRIDS, problem
    from test_between_grid_cusp import turning_path

    from cpptp.cp import DPOptions, LimitEnforcement, ToolLimits, project, solve
    from cpptp.cp.intervals import IntervalCheck, midpoints
    from cpptp.cp.projection import project_at
    from cpptp.robots import Planar2DoF, load

    arrays: dict[str, np.ndarray] = {}

    def put(key, res):
        arrays[key + "/status"] = np.array(res.status.name)
        arrays[key + "/message"] = np.array(res.message)
        for name in ("duration", "cost"):
            arrays[f"{key}/{name}"] = np.array(getattr(res, name))
        for name in ("s", "x", "u", "t", "mvc", "controllable"):
            arrays[f"{key}/{name}"] = np.asarray(getattr(res, name))
        for name in ("rounds", "interior_ratio", "evaluations"):
            arrays[f"{key}/stats.{name}"] = np.array(getattr(res.stats, name))
        for name in ("s", "q", "dq", "ddq", "a", "b", "c", "viscous", "coulomb", "max_torque", "max_joint_speed"):
            arrays[f"{key}/dynamics.{name}"] = getattr(res.dynamics, name)
        if res.trajectory is not None:
            for name in ("t", "q", "qd", "qdd", "tau"):
                arrays[f"{key}/trajectory.{name}"] = np.asarray(getattr(res.trajectory, name))

    def projected(key, robot, path, grid):
        pd = project(robot, path, grid)
        middle = project_at(robot, path, midpoints(pd.s))
        for label, p in (("grid", pd), ("middle", middle)):
            for name in ("s", "q", "dq", "ddq", "a", "b", "c", "viscous", "coulomb"):
                arrays[f"{key}/{label}.{name}"] = getattr(p, name)
        check = IntervalCheck(pd, middle)
        for name in ("_stacked", "_stacked_mid", "_limits", "lo", "hi", "_scale", "_margins", "_speed",
                     "_max_speed", "_speed_mid", "margin_speed", "_speed2", "_max_speed2"):
            arrays[f"{key}/check.{name}"] = np.asarray(getattr(check, name))

    suite = seeded_suite()
    for name, robot, path, grid in suite:
        put(f"{name}/default", solve(robot, path, options=DPOptions(grid=grid)))
        put(f"{name}/grid points", solve(robot, path, options=DPOptions(grid=200,
                                                                          enforcement=LimitEnforcement.GRID_POINTS)))
        put(f"{name}/N150", solve(robot, path, options=DPOptions(grid=150)))
    ur5_friction = load("ur5")
    ur5_acceleration = load("ur5", friction=None, max_joint_acceleration=[8.0] * 6)
    arm_friction = Planar2DoF(viscous=[0.5, 0.3], coulomb=[2.0, 1.0], max_joint_acceleration=[30.0, 40.0])
    tool = ToolLimits(max_speed=0.5, max_acceleration=2.0, max_angular_speed=2.0)
    for name, robot, path, _ in suite[:12]:
        if name.startswith("UR5"):
            put(f"{name}/friction", solve(ur5_friction, path, options=DPOptions(grid=300)))
            put(f"{name}/acceleration", solve(ur5_acceleration, path, options=DPOptions(grid=300)))
            put(f"{name}/tool", solve(robot, path, options=DPOptions(grid=300), tool_limits=tool))
            projected(f"{name}/projected friction", ur5_friction, path, 300)
            projected(f"{name}/projected acceleration", ur5_acceleration, path, 300)
        else:
            put(f"{name}/friction", solve(arm_friction, path, options=DPOptions(grid=300)))
            projected(f"{name}/projected friction", arm_friction, path, 300)
        put(f"{name}/energy", solve(robot, path, options=DPOptions(grid=200, energy_weight=0.3)))
        put(f"{name}/speeds", solve(robot, path, options=DPOptions(grid=300), start_speed=0.05, end_speed=0.02))
        projected(f"{name}/projected", robot, path, 300)
    arm = load("planar2dof")
    for grid in (100, 1000):
        put(f"turning path/{grid}", solve(arm, turning_path(), options=DPOptions(grid=grid)))
    case = problem(9, 31, QUICK_GRIDS)
    put("robustness 9/31", solve(case.robot, case.path, options=DPOptions(grid=case.grid)))
    jerky_arm = Planar2DoF(max_joint_jerk=[400.0, 400.0])
    jerky_ur5 = load("ur5", friction=None, max_joint_jerk=[300.0] * 6)
    for name, robot, path, _ in suite[:4]:
        put(f"{name}/jerk", solve(jerky_arm if name.startswith("seed") else jerky_ur5, path,
                                  options=DPOptions(grid=200)))
    np.savez(out, **arrays)


def bits(baseline: Path) -> None:
    """Dump this tree's and ``baseline``'s arrays (a fresh interpreter each) and compare them bit for bit."""
    with tempfile.TemporaryDirectory() as folder:
        files = []
        for label, tree in (("this", HERE.parent), ("baseline", baseline)):
            out = os.path.join(folder, label + ".npz")
            env = dict(os.environ, PYTHONPATH=str(tree))
            subprocess.run([sys.executable, __file__, "--dump", out], env=env, check=True, cwd=folder)
            files.append(np.load(out))
        this, base = files
        differ = [key for key in base.files if key not in this.files or not _same(this[key], base[key])]
        print(f"{len(base.files)} arrays, {len(differ)} differ (float arrays as int64 bit patterns)")
        for key in differ[:20]:
            print("  differs:", key)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a.reshape(-1).view(np.int64), b.reshape(-1).view(np.int64)))
    return bool(np.array_equal(a, b))


def _package(root: Path, alias: str):
    """The cpptp of the tree at ``root`` imported as package ``alias`` (its subpackages cp, robots, paths, reference)."""
    spec = importlib.util.spec_from_file_location(alias, root / "cpptp" / "__init__.py",
                                                  submodule_search_locations=[str(root / "cpptp")])
    module = importlib.util.module_from_spec(spec)
    sys.modules[alias] = module
    spec.loader.exec_module(module)
    return {sub: importlib.import_module(f"{alias}.{sub}") for sub in ("cp", "robots", "paths", "reference")}


def _problems(package):
    """Issue 18's UR5 case, then ``_cases.seeded_suite``'s 40 problems, built from ``package``'s classes."""
    robots, paths = package["robots"], package["paths"]
    ur5 = robots.load("ur5", friction=None)
    out = [("UR5 issue 18", ur5, paths.JointPath(np.random.default_rng(0).uniform(-1.2, 1.2, size=(5, 6))))]
    for k in range(40):     # as _cases.seeded_suite
        rng = np.random.default_rng((18, k))
        points = int(rng.integers(3, 8))
        if k % 2 == 0:
            out.append((f"seed arm {k}", robots.Planar2DoF(), paths.JointPath(rng.uniform(-3.0, 3.0, size=(points, 2)))))
        else:
            out.append((f"UR5 {k}", ur5, paths.JointPath(rng.uniform(-1.2, 1.2, size=(points, 6)))))
    return out


def timed(baseline: Path, repeat: int) -> None:
    """Both trees' default DP and toppra, call after call in one process (see the module docstring)."""
    trees = {"this": _package(HERE.parent, "cpptp_this"), "baseline": _package(baseline, "cpptp_baseline")}
    problems = {label: _problems(package) for label, package in trees.items()}
    reference = trees["baseline"]["reference"]
    ratios: dict[str, dict[str, list[float]]] = {label: {"seed arm": [], "UR5": []} for label in trees}
    for p in range(len(problems["this"])):
        name = problems["this"][p][0]
        runs = {}
        for label, package in trees.items():
            _, robot, path = problems[label][p]
            cp = package["cp"]
            runs[label] = (lambda cp=cp, robot=robot, path=path: cp.solve(robot, path, options=cp.DPOptions(grid=1000)))
            runs[label]()       # warm: loads the kernels
        _, robot, path = problems["baseline"][p]
        runs["toppra"] = lambda robot=robot, path=path: reference.toppra_solve(
            robot, path, grid=1000, scheme=reference.Scheme.INTERPOLATION)
        best = {label: float("inf") for label in runs}
        results = {}
        for r in range(repeat):
            order = ["this", "baseline", "toppra"] if r % 2 == 0 else ["baseline", "this", "toppra"]
            for label in order:
                start = time.perf_counter()
                out = runs[label]()
                seconds = time.perf_counter() - start
                if seconds < best[label]:
                    best[label], results[label] = seconds, out
        if results["this"].duration != results["baseline"].duration and results["this"].status.ok:
            print(f"  {name}: durations differ, {results['this'].duration!r} against {results['baseline'].duration!r}")
        if p == 0:
            print(f"{name}, N = 1000 (best of {repeat}): toppra {1e3 * best['toppra']:.2f} ms")
            for label in trees:
                timing = results[label].timing
                print(f"  {label:8} DP {1e3 * best[label]:.2f} ms (set-up {1e3 * timing.setup:.2f}, solve "
                      f"{1e3 * timing.solve:.2f}), DP/toppra {best[label] / best['toppra']:.3f}")
            continue
        if not (results["this"].status.ok and results["baseline"].status.ok and results["toppra"].ok):
            continue
        group = "seed arm" if name.startswith("seed") else "UR5"
        for label in trees:
            ratios[label][group].append(best[label] / best["toppra"])
    print(f"seeded suite, N = 1000 (best of {repeat}), median DP/toppra:")
    for label, groups in ratios.items():
        both = groups["seed arm"] + groups["UR5"]
        print(f"  {label:8} seed arm {statistics.median(groups['seed arm']):.3f}, UR5 {statistics.median(groups['UR5']):.3f}, "
              f"all {statistics.median(both):.3f} ({len(both)} problems)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path)
    parser.add_argument("--part", nargs="+", choices=["bits", "time"], default=["bits"])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--dump", help=argparse.SUPPRESS)       # the child's job in `bits`
    args = parser.parse_args()
    if args.dump:
        dump(args.dump)
        return
    if args.baseline is None:
        parser.error("--baseline DIR is required")
    baseline = args.baseline.resolve()
    if "bits" in args.part:
        bits(baseline)
    if "time" in args.part:
        timed(baseline, args.repeat)


if __name__ == "__main__":
    main()
