"""What jerk and torque-rate limits cost (issue 17): the DP's check, Ruckig's 1-D optimum, the moving average, the NLP.

Usage: python benchmarks/bench_jerk.py [--repeat R] [--steps N] [--no-nlp] [--robustness COUNT] [--only-robustness]

The issue's straight joint line of the Panda (``load("panda")``, Franka's FCI
limits), from ``(0, −0.785, 0, −2.356, 0, 1.571, 0.785)`` to ``(1.2, 0.2, −0.5,
−1.2, 0.6, 2.4, −0.4)``:

- the jerk-free DP (N = 1000; the robot loaded with ``max_joint_jerk=None,
  max_torque_rate=None``): ``t_e``, its largest torque ratio (far below 1, so
  the line is a kinematic 1-D problem), and its jerk and torque rate as a
  1 kHz controller sees them (``audit(period=1e-3)``, every phase, steps from
  and to rest included);
- the 1-D jerk-limited optimum of the same line (Ruckig, tests/jerk_reference.py:
  speed, acceleration and jerk limits mapped onto ``s``), at Franka's jerk
  limits and 10 x and 100 x tighter: what any jerk-limited method can reach on
  this line (exact where the torques stay inside their limits; the torque rate
  is not in it), and its cost over the jerk-free ``t_e``;
- Ruckig with the jerk limit far away against the DP: the mapping's check;
- the wall time of ``cp.solve`` on the robot with the limits, defaults (the
  DP and its moving average, cpptp.cp.fir, audited in continuous time) and
  at ``DPOptions(period=1e-3)`` (audited at 1 kHz), against the jerk-free
  solve, side by side, best of R each.

Then the two jerk-limited methods against the jerk-free DP at N = 1000, side
by side in one run: the default moving average of the DP's profile
(``cp.solve`` with ``DPOptions(grid=1000, period=1e-3)``, cpptp.cp.fir; best
of R) and the NLP of ``DPOptions(jerk_steps=N)`` (cpptp.cp.jerk, N = 100 by
default; one solve, it takes seconds; ``--no-nlp`` leaves it out): ``t_e``,
its cost over the jerk-free ``t_e``, the gap to Ruckig where the line is a 1-D
problem (torque rate off), the audit at 1 kHz, and the wall-time ratio, on

- the Panda line: Franka's jerk only, Franka's jerk and torque rate, the
  jerk 10 x and 100 x tighter (torque rate off), and 10 x tighter with the
  torque rate;
- a UR5 straight joint line (``load("ur5")``: assumed acceleration limits,
  friction) with an assumed jerk limit of 50 x its acceleration limit (20 ms
  ramps; UR publishes none);
- the seed arm's start-to-goal joint line (``Planar2DoF``, torque-limited)
  with an assumed jerk limit of 200 rad/s³.

Last, ``ptp.solve`` on the Panda (three points, the middle one free within
±0.1 rad, 30 evaluations, default options) with and without the rate
limits: every evaluation of the search is then a filtered DP.

With ``--robustness COUNT`` (``--only-robustness``: nothing else), the
first COUNT problems of the quick robustness suite (tests/robustness_cases.py,
seed 9) given a jerk limit of 20 x their acceleration limit (10 rad/s³ x
their speed limit without one), default options at ``period=1e-3``: the
outcomes, the ok motions that fail the 1 kHz audit (none may), the ``t_e``
cost over the jerk-free DP and the wall times.

Needs ``ruckig`` (the test extra) and CasADi.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cpptp import cp
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from jerk_reference import line_limits, ruckig_duration  # noqa: E402

START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
GOAL = np.array([1.2, 0.2, -0.5, -1.2, 0.6, 2.4, -0.4])


def best_time(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--no-nlp", dest="nlp", action="store_false", help="leave the NLP rows out")
    parser.add_argument("--robustness", type=int, default=0, metavar="COUNT",
                        help="also the first COUNT problems of the quick robustness suite given jerk limits")
    parser.add_argument("--only-robustness", action="store_true", help="the robustness rows only")
    args = parser.parse_args()
    if args.only_robustness:
        _robustness_rows(args.robustness or 100)
        return
    panda = load("panda")
    plain = load("panda", max_joint_jerk=None, max_torque_rate=None)
    path = JointPath([START, GOAL])
    options = cp.DPOptions(grid=1000)
    free = cp.solve(plain, path, options)
    assert free.ok, free.message
    audit = free.trajectory.audit(panda, period=1e-3)
    lim = panda.limits
    print(f"jerk-free DP, N = 1000: t_e = {free.duration:.6f} s, worst torque ratio "
          f"{audit.worst('torque').ratio:.3f}, at 1 kHz: jerk {audit.worst('jerk').ratio:.3f} x "
          f"(joint {audit.worst('jerk').joint}), torque rate {audit.worst('torque rate').ratio:.3f} x "
          f"(joint {audit.worst('torque rate').joint})")
    delta = GOAL - START
    unlimited = ruckig_duration(1.0, line_limits(delta, lim.max_joint_speed, lim.max_joint_acceleration, 1e12))
    print(f"Ruckig, jerk far away: t_e = {unlimited:.6f} s ({100 * (free.duration / unlimited - 1):+.3f} % DP)")
    for tighter in (1.0, 10.0, 100.0):
        jerk = lim.max_joint_jerk / tighter
        t_e = ruckig_duration(1.0, line_limits(delta, lim.max_joint_speed, lim.max_joint_acceleration, jerk))
        print(f"Ruckig, Franka's jerk / {tighter:g}: t_e = {t_e:.6f} s, {100 * (t_e / free.duration - 1):+.2f} % "
              f"over the jerk-free DP")
    without = best_time(lambda: cp.solve(plain, path, options), args.repeat)
    continuous = best_time(lambda: cp.solve(panda, path, options), args.repeat)
    at_1khz = best_time(lambda: cp.solve(panda, path, options.replace(period=1e-3)), args.repeat)
    print(f"cp.solve N = 1000, best of {args.repeat}: jerk-free {without:.4f} s; with the limits (the DP "
          f"and its moving average) in continuous time {continuous:.4f} s (ratio {continuous / without:.2f}), at period 1 ms "
          f"{at_1khz:.4f} s (ratio {at_1khz / without:.2f})")
    print(f"jerk-limited motions against the jerk-free DP, N = 1000, period 1 ms (moving average: best of "
          f"{args.repeat}; NLP: jerk_steps = {args.steps}, one solve):")
    cases = [("panda, Franka's jerk", load("panda", max_torque_rate=None), path, True),
             ("panda, Franka's jerk and torque rate", panda, path, False),
             ("panda, jerk / 10", load("panda", max_joint_jerk=lim.max_joint_jerk / 10, max_torque_rate=None), path,
              True),
             ("panda, jerk / 100", load("panda", max_joint_jerk=lim.max_joint_jerk / 100, max_torque_rate=None),
              path, True),
             ("panda, jerk / 10 and torque rate", load("panda", max_joint_jerk=lim.max_joint_jerk / 10), path, False)]
    ur5 = load("ur5")
    cases.append(("ur5, jerk 50 x acceleration", load("ur5", max_joint_jerk=50 * ur5.limits.max_joint_acceleration),
                  JointPath([[0.0, -1.2, 1.0, -1.4, -1.57, 0.0], [1.5, -0.6, 0.4, -1.0, -0.8, 1.0]]), False))
    cases.append(("seed arm, jerk 200", Planar2DoF(max_joint_jerk=200.0),
                  JointPath([[-5.0, -4.0], [np.pi / 2, 0.0]]), False))
    filtered_options = cp.DPOptions(grid=1000, period=1e-3)
    for name, robot, case_path, one_d in cases:
        free_robot = _without_rates(robot)
        free_case = cp.solve(free_robot, case_path, options)
        t_free = best_time(lambda: cp.solve(free_robot, case_path, options), args.repeat)
        res = cp.solve(robot, case_path, filtered_options)
        t_fir = best_time(lambda: cp.solve(robot, case_path, filtered_options), args.repeat)
        rows = [("moving average", res, t_fir)]
        if args.nlp:
            t0 = time.perf_counter()
            nlp = cp.solve(robot, case_path, filtered_options.replace(jerk_steps=args.steps))
            rows.append((f"NLP N = {args.steps}", nlp, time.perf_counter() - t0))
        reference = None
        if one_d:
            rl = robot.limits
            q = case_path.evaluate(np.array([0.0, 1.0]))[0]
            reference = ruckig_duration(1.0, line_limits(q[1] - q[0], rl.max_joint_speed, rl.max_joint_acceleration,
                                                         rl.max_joint_jerk))
        print(f"  {name}: jerk-free t_e = {free_case.duration:.6f} s ({t_free * 1e3:.1f} ms)"
              + ("" if reference is None else f", Ruckig {reference:.6f} s"))
        for label, found, wall in rows:
            ok = found.trajectory is not None and found.trajectory.audit(robot, period=1e-3).ok
            gap = "" if reference is None else f", {100 * (found.duration / reference - 1):+.4f} % over Ruckig"
            print(f"    {label}: {found.status.name} t_e = {found.duration:.6f} s "
                  f"({100 * (found.duration / free_case.duration - 1):+.2f} %{gap}), audit at 1 kHz ok: {ok}; "
                  f"wall {wall * 1e3:.1f} ms (ratio {wall / t_free:.2f})")
    _ptp_rows(panda)
    if args.robustness:
        _robustness_rows(args.robustness)


def _ptp_rows(panda) -> None:
    """ptp.solve on the Panda with and without its rate limits: what filtering every evaluation costs."""
    from cpptp import ptp

    variables = ptp.JointSpaceVariables(np.linspace(START, GOAL, 3), lower=-0.1, upper=0.1)
    for label, robot in (("jerk-free", _without_rates(panda)), ("jerk and torque rate", panda)):
        t0 = time.perf_counter()
        res = ptp.solve(robot, variables, max_evaluations=30)
        wall = time.perf_counter() - t0
        ok = res.trajectory is not None and res.trajectory.audit(panda, period=1e-3).ok
        print(f"ptp.solve, Panda, {label}: {res.status.name} t_e = {res.duration:.6f} s, {res.evaluations} "
              f"evaluations, {wall:.2f} s, passes the Panda's limits at 1 kHz: {ok}")


def _robustness_rows(count: int) -> None:
    """The quick robustness suite (tests/robustness_cases.py, seed 9) given jerk limits, default options at 1 ms:
    outcomes, how many ok motions fail the 1 kHz audit (none may), the t_e cost over the jerk-free DP, wall times."""
    import collections

    from robustness_cases import QUICK_GRIDS, problem, with_jerk_limit

    outcomes: collections.Counter[str] = collections.Counter()
    fails, costs = 0, []
    wall = {kind: {"free": 0.0, "jerk": 0.0, "count": 0} for kind in ("rest to rest", "boundary speeds (NLP)")}
    for k in range(count):
        case = problem(9, k, QUICK_GRIDS)
        robot = with_jerk_limit(case.robot)
        options = cp.DPOptions(grid=case.grid, period=1e-3)
        t0 = time.perf_counter()
        free = cp.solve(case.robot, case.path, options, **case.speeds)
        t1 = time.perf_counter()
        res = cp.solve(robot, case.path, options, **case.speeds)
        t2 = time.perf_counter()
        outcomes[res.status.name] += 1
        if res.ok:
            fails += not res.trajectory.audit(robot, period=1e-3).ok
            if free.ok:
                costs.append(res.duration / free.duration - 1.0)
                kind = wall["boundary speeds (NLP)" if any(case.speeds.values()) else "rest to rest"]
                kind["free"] += t1 - t0
                kind["jerk"] += t2 - t1
                kind["count"] += 1
    c = np.asarray(costs)
    print(f"robustness (quick suite, seed 9, {count} problems, jerk 20 x acceleration): "
          + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items()))
          + f"; ok motions failing the 1 kHz audit: {fails}; t_e over jerk-free: median {100 * np.median(c):.2f} %, "
          f"p90 {100 * np.quantile(c, 0.9):.2f} %, max {100 * c.max():.2f} %; wall on the ok ones: "
          + "; ".join(f"{name} ({w['count']}) {w['jerk']:.2f} s against {w['free']:.2f} s (ratio "
                      f"{w['jerk'] / max(w['free'], 1e-12):.1f})" for name, w in wall.items()))


def _without_rates(robot):
    """The same robot without jerk and torque-rate limits (the jerk-free DP's)."""
    import copy
    import dataclasses

    plain = copy.copy(robot)
    plain.limits = dataclasses.replace(robot.limits, max_joint_jerk=None, max_torque_rate=None)
    return plain


if __name__ == "__main__":
    main()
