"""What the obstacles cost the OCP: the fixture cell's minimum time with and without ``scene=``.

Usage: PYTHONPATH=$PWD python benchmarks/bench_ocp_scene.py [--N 50] [--energy]

The UR5 cell of ``tests/fixture_cell.py`` (a box fixture that the straight
path hits by 0.15 m, a table), minimum time by Legendre collocation
(``ocp.Collocation(N)``), from ``LinearGuess(via=[Q_LIFTED])``, the shoulder
lifted at the middle point, which clears the fixture.  Each case prepared
and solved once (IPOPT's iterations, not timer noise, dominate the spread):
build time (CasADi graph and IPOPT object), solve time (IPOPT, tightening
restarts and the exact clearance audit), iterations, status, t_e, the number
of constraint rows, and the motion's clearance by the scene's exact check
(coal, every 1 ms, proved between samples) against the safety distance.
Then the ratios with / without.  ``--energy`` adds minimum energy at a fixed
1.2 s at the same N.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from fixture_cell import Q_GOAL, Q_LIFTED, Q_START, SAFETY_DISTANCE, fixture_scene  # noqa: E402

from cpptp import ocp  # noqa: E402
from cpptp.robots import load  # noqa: E402


def case(robot, problem, method, scene):
    """Prepare, solve from the lifted guess; (build s, solve s, result, rows, clearance)."""
    kwargs = {} if scene is None else {"scene": scene, "safety_distance": SAFETY_DISTANCE}
    t0 = time.perf_counter()
    prepared = ocp.prepare(robot, problem, method, **kwargs)
    build = time.perf_counter() - t0
    t1 = time.perf_counter()
    res = prepared.solve(ocp.LinearGuess(via=(Q_LIFTED,)))
    solve = time.perf_counter() - t1
    rows = prepared.nlp.lbg.size if prepared.nlp is not None else 0
    clearance = fixture_scene().audit(res.trajectory, robot, safety_distance=SAFETY_DISTANCE) \
        if res.trajectory is not None else None
    return build, solve, res, rows, clearance


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--N", type=int, default=50)
    parser.add_argument("--energy", action="store_true")
    args = parser.parse_args()
    robot = load("ur5")
    problems = [("minimum time", ocp.MinimumTime(Q_START, Q_GOAL), ocp.Collocation(N=args.N))]
    if args.energy:
        problems.append(("minimum energy 1.2 s", ocp.MinimumEnergy(Q_START, Q_GOAL, duration=1.2),
                         ocp.Collocation(N=args.N)))
    print(f"{'problem':22} {'scene':6} {'rows':>6} {'build [s]':>9} {'solve [s]':>9} {'iter':>5} "
          f"{'status':12} {'t_e [s]':>8}  exact clearance")
    for label, problem, method in problems:
        out = {}
        for with_scene in (False, True):
            build, solve, res, rows, clearance = case(robot, problem, method, fixture_scene() if with_scene else None)
            out[with_scene] = (build, solve)
            where = (f"{clearance.distance:+.4f} m, {clearance.pair[0]} / {clearance.pair[1]}"
                     if clearance is not None else "no motion")
            print(f"{label:22} {'yes' if with_scene else 'no':6} {rows:6d} {build:9.2f} {solve:9.2f} "
                  f"{res.iterations:5d} {res.status.value:12} {res.duration:8.5f}  {where}", flush=True)
        print(f"{label:22} with / without: build {out[True][0] / out[False][0]:.2f} x, "
              f"solve {out[True][1] / out[False][1]:.2f} x")


if __name__ == "__main__":
    main()
