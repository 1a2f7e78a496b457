"""IPOPT settings, the effort term and the Coulomb smoothing: the figures quoted in docs/ocp.md.

Usage: python benchmarks/ocp_settings.py [--no-ur5]
       python benchmarks/ocp_settings.py --ur5-tasks

1. Minimum time on the seed task (N = 100, linear guess) with and without the
   effort term, and with IPOPT's NLP scaling or adaptive barrier switched off.
2. What the effort term does: total variation of the held torques and energy.
3. A UR5 case, Q0 -> Q1 below (collocation N = 50, viscous friction, rotor
   inertia): defaults, effort = 0, exact Hessian.
4. Coulomb friction: the UR5 with its shipped friction, without and with the
   tightening restarts; the seed arm's open-loop replay miss for two
   smoothing widths.
5. ``--ur5-tasks`` only: the settings behind the "UR5 tasks" section of
   docs/ocp.md, on benchmarks/_ur5_tasks.py (collocation N = 50 unless said):
   IPOPT tol 1e-7 against the default, the exact Hessian, 20 L-BFGS pairs,
   warm-start options for a DP guess, the short task without friction and
   with viscous friction only, N = 100, and the UR5 without rotor inertia
   from the DP guess with t_e bounded by twice the DP's.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import cpptp
from cpptp import ocp
from cpptp.robots import Planar2DoF, load
from cpptp.cp import DPOptions

START, GOAL = [-5.0, -4.0], [math.pi / 2, 0.0]
UR5_Q0 = np.array([0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0])
UR5_Q1 = np.array([math.pi / 2, -math.pi / 3, math.pi / 3, -math.pi / 3, 0.0, math.pi / 2])


def seed_settings(arm):
    print("1. seed task, minimum time, N = 100")
    for effort in (1e-3, 0.0):
        for ipopt in ({}, {"nlp_scaling_method": "none"}, {"mu_strategy": "monotone"}):
            for method in (ocp.MultipleShooting(100, "rk4"), ocp.Collocation(100)):
                res = ocp.solve(arm, ocp.MinimumTime(START, GOAL, effort=effort), method,
                                options=ocp.SolverOptions(ipopt=ipopt))
                print(f"  effort {effort:<6g} {str(ipopt):34} {method.label:22} {res.status.value:10} "
                      f"t_e {res.duration:.5f} s  {res.iterations} it")


def effort_effect(arm):
    print("2. effort term: total variation of u / tau_max per joint, energy (eq. 8)")
    for effort in (1e-3, 0.0):
        for method in (ocp.MultipleShooting(100, "rk4"), ocp.Collocation(100)):
            res = ocp.solve(arm, ocp.MinimumTime(START, GOAL, effort=effort), method)
            tv = np.abs(np.diff(res.u / arm.limits.max_torque, axis=0)).sum(axis=0)
            print(f"  effort {effort:<6g} {method.label:22} t_e {res.duration:.5f} s  "
                  f"TV {np.round(tv, 2)}  energy {res.trajectory.energy():.1f} J")


def ur5_settings():
    from cpptp.robots.shipped import UR5_ASSUMED_FRICTION

    robot = load("ur5", friction={"viscous": UR5_ASSUMED_FRICTION["viscous"]})
    print("3. UR5, collocation N = 50, viscous friction, rotor inertia")
    for label, effort, hessian in (("defaults", 1e-3, "auto"), ("effort = 0", 0.0, "auto"),
                                   ("exact Hessian", 1e-3, "exact")):
        res = ocp.solve(robot, ocp.MinimumTime(UR5_Q0, UR5_Q1, effort=effort), ocp.Collocation(50),
                        options=ocp.SolverOptions(hessian=hessian))
        audit = res.trajectory.audit(robot).worst_ratio if res.trajectory is not None else float("nan")
        print(f"  {label:14} {res.status.value:10} t_e {res.duration:.5f} s  {res.iterations} it  "
              f"set-up {(res.timing.build + res.timing.setup):.1f} s  solve {res.timing.solve:.1f} s  audit {audit:.7f}")


def coulomb(arm_kwargs, with_ur5):
    print("4. Coulomb friction")
    if with_ur5:
        robot = load("ur5")
        for rounds in (0, 4):
            res = ocp.solve(robot, ocp.MinimumTime(UR5_Q0, UR5_Q1), ocp.Collocation(50),
                            options=ocp.SolverOptions(limit_refinements=rounds))
            fine = res.trajectory.audit(robot, dt=1e-4)
            print(f"  UR5, limit_refinements = {rounds}: t_e {res.duration:.5f} s, "
                  f"{res.refinements} restart(s), limit_excess {res.limit_excess:.7f}, audit at 0.1 ms {fine}")
    arm = Planar2DoF(**arm_kwargs)
    for eps in (0.3, 0.01):
        res = ocp.solve(arm, ocp.MinimumEnergy(START, GOAL, duration=3.0), ocp.Collocation(60),
                        options=ocp.SolverOptions(coulomb_epsilon=eps))
        sim = cpptp.simulate(arm, res.trajectory, dt=1e-3)
        miss = np.abs(sim.q[-1] - np.array(GOAL)).max()
        print(f"  seed arm {arm_kwargs}, 3 s minimum energy, eps = {eps}: replay gap {res.replay_gap:.2e} rad, "
              f"open-loop miss {miss:.4f} rad")


def ur5_tasks():
    import sys
    from pathlib import Path

    from cpptp import cp
    from cpptp.paths import JointPath
    from cpptp.robots.shipped import UR5_ASSUMED_FRICTION

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import _ur5_tasks as tasks

    print("5. UR5 tasks, minimum time, collocation")
    robot = tasks.robot()
    near, short = tasks.NEAR_SINGULARITY, tasks.SHORT

    def run(label, robot, task, n=50, guess=None, problem_kw=None, **opts):
        dp = cp.solve(robot, JointPath([task.start, task.goal]), options=DPOptions(grid=1000))
        res = ocp.solve(robot, ocp.MinimumTime(task.start, task.goal, **(problem_kw or {})), ocp.Collocation(n),
                        guess=dp if guess == "dp" else None, options=ocp.SolverOptions(**opts))
        print(f"  {task.name:17} {label:34} N={n:<4d} {res.status.value:10} t_e {res.duration:.5f} s "
              f"(DP {dp.duration:.5f})  {res.iterations} it  set-up {(res.timing.build + res.timing.setup):.1f} s  solve {res.timing.solve:.1f} s",
              flush=True)

    run("tolerance 1e-7", robot, near, tolerance=1e-7)
    run("default (tolerance 1e-6 with L-BFGS)", robot, near)
    run("exact Hessian", robot, near, hessian="exact", max_iter=300)
    run("exact Hessian, DP guess", robot, near, guess="dp", hessian="exact")
    run("20 L-BFGS pairs, tolerance 1e-7", robot, near, tolerance=1e-7, ipopt={"limited_memory_max_history": 20})
    warm = {"mu_init": 1e-3, "bound_push": 1e-5, "bound_frac": 1e-5}
    for task in tasks.TASKS:
        run("DP guess, warm-start options", robot, task, guess="dp", ipopt=warm)
    run("no friction", tasks.robot(friction=None), short)
    run("viscous friction only", tasks.robot(friction={"viscous": UR5_ASSUMED_FRICTION["viscous"]}), short)
    run("default", robot, near, n=100)
    stiff = load("ur5", rotor_inertia=None)
    dp = cp.solve(stiff, JointPath([near.start, near.goal]), options=DPOptions(grid=1000))
    run("no rotor inertia, DP guess, t_e <= 2 DP", stiff, near, guess="dp",
        problem_kw={"max_duration": 2 * dp.duration}, max_iter=300, replay_step=1e-4)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--no-ur5", action="store_true", help="skip the UR5 cases (about two minutes)")
    ap.add_argument("--ur5-tasks", action="store_true", help="only section 5 (ten minutes or more)")
    args = ap.parse_args()
    if args.ur5_tasks:
        ur5_tasks()
        return
    arm = Planar2DoF()
    seed_settings(arm)
    effort_effect(arm)
    if not args.no_ur5:
        ur5_settings()
    coulomb(dict(viscous=(20.0, 8.0), coulomb=(60.0, 30.0)), not args.no_ur5)


if __name__ == "__main__":
    main()
