"""Seed 001's open-loop optimal control problems on the planar arm (CasADi + IPOPT).

Usage: python examples/02_ocp_seed_arm.py [output_folder]   (default: out/)

The seed task: start (-5, -4) rad, goal (pi/2, 0) rad, at rest at both ends,
|u| <= 1000 Nm, |q'| <= 1.5 pi rad/s.  The script prints

1. OCP1 (minimum control energy), OCP2 (quadratic) and the compromise at
   t_e = 3 s, and OCP3 (minimum time): t_e, objective, energy (eq. 8), audit;
2. the sampling-point sweep of seed 001 section 3.2: minimum time with
   explicit Euler for N = 50 ... 200, which N fail, and how far each
   solution's controls, replayed through the robot, end from the goal;
3. the integrator comparison at N = 100 (Euler, midpoint, Heun, RK4 shooting
   and collocation), each started from the linear guess and from the same
   collocation solution, with the figure of the inputs per integrator;
4. minimum time from the default guess against the best of a multi-start;
5. the DP on the straight joint line against the OCP on the same cost (eq. 6).

Figures: ocp_fixed_time.png, ocp_euler_sweep.png, ocp_integrators.png.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cpptp  # noqa: E402
from cpptp import ocp  # noqa: E402
from cpptp.robots import Planar2DoF  # noqa: E402
from cpptp.cp import DPOptions  # noqa: E402

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])


def goal_miss(arm, res) -> float:
    """Largest |q - goal| after replaying the result's held torques through the robot (RK4, 1 ms), rad."""
    sim = cpptp.simulate(arm, res.trajectory, dt=1e-3)
    return float(np.abs(sim.q[-1] - GOAL).max())


def has_motion(res) -> bool:
    """IPOPT converged and there is a motion to measure (ok, or a status that says what it breaks)."""
    return res.converged and res.trajectory is not None


def line(name, arm, res) -> str:
    if not has_motion(res):
        return f"{name:24} {res.status.value:10} {res.message}"
    audit = res.trajectory.audit(arm, dt=1e-3)
    return (f"{name:24} {res.status.value:10} {res.duration:8.4f} {res.cost:12.6g} "
            f"{res.trajectory.energy():9.1f} {audit.worst_ratio:8.5f} {goal_miss(arm, res):10.2e} "
            f"{res.iterations:5d} {(res.timing.build + res.timing.setup) + res.timing.solve:7.2f}"
            f"  gap {res.replay_gap:.1e}")


HEADER = (f"{'problem / method':24} {'status':10} {'t_e [s]':>8} {'objective':>12} {'energy[J]':>9} "
          f"{'audit':>8} {'miss[rad]':>10} {'iter':>5} {'wall[s]':>7}  replay gap [rad]")


def steps(ax, res, joint, **kw):
    """The held torque of one joint, normalised, as a staircase over time."""
    u = res.u[:, joint] / 1000.0
    ax.step(res.t_nodes, np.append(u, u[-1]), where="post", **kw)


def fixed_time(arm, out):
    print("\n== 1. seed 001's problems (shooting RK4, N = 60; t_e = 3 s where fixed) ==")
    print(HEADER)
    method = ocp.MultipleShooting(60, "rk4")
    problems = {
        "OCP1 minimum energy": ocp.MinimumEnergy(START, GOAL, duration=3.0),
        "OCP2 quadratic": ocp.Quadratic(START, GOAL, duration=3.0),
        "compromise (G = 1e4)": ocp.Compromise(START, GOAL, duration=3.0),
        "OCP3 minimum time": ocp.MinimumTime(START, GOAL),
    }
    results = {}
    for name, problem in problems.items():
        results[name] = res = ocp.solve(arm, problem, method)
        print(line(name, arm, res))
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    for name, res in results.items():
        if has_motion(res):
            for k in range(2):
                steps(axes[k], res, k, label=name)
    for k in range(2):
        axes[k].set_ylabel(f"u{k + 1} / 1000 Nm")
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "ocp_fixed_time.png", dpi=120)
    plt.close(fig)


def euler_sweep(arm, out):
    print("\n== 2. minimum time, explicit Euler, N = 50 ... 200 (seed 001, Fig. 3.1b) ==")
    print(HEADER)
    problem = ocp.MinimumTime(START, GOAL)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    failed, inaccurate = [], []
    for big_n in (50, 60, 70, 80, 100, 125, 150, 175, 200):
        res = ocp.solve(arm, problem, ocp.MultipleShooting(big_n, "euler"))
        print(line(f"Euler N = {big_n}", arm, res) + (f"  {res.optimum.label}" if has_motion(res) else ""))
        if not has_motion(res):
            failed.append(big_n)
            continue
        if not res.ok:
            inaccurate.append(big_n)
        for k in range(2):
            steps(axes[k], res, k, label=f"N = {big_n}", lw=0.8)
    print(f"IPOPT failed: {failed if failed else 'none'}; solved but {cpptp.Status.INACCURATE.value} (a replay "
          f"gap above replay_tolerance = {ocp.SolverOptions().replay_tolerance:g} rad): "
          f"{inaccurate if inaccurate else 'none'}")
    for k in range(2):
        axes[k].set_ylabel(f"u{k + 1} / 1000 Nm")
    axes[0].legend(fontsize=7, ncol=3)
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out / "ocp_euler_sweep.png", dpi=120)
    plt.close(fig)


METHODS = {
    "shooting Euler": ocp.MultipleShooting(100, "euler"),
    "shooting midpoint": ocp.MultipleShooting(100, "midpoint"),
    "shooting Heun": ocp.MultipleShooting(100, "heun"),
    "shooting RK4": ocp.MultipleShooting(100, "rk4"),
    "Hermite-Simpson": ocp.HermiteSimpson(100),
    "Legendre 3": ocp.Collocation(100, 3, "legendre"),
    "Radau 3": ocp.Collocation(100, 3, "radau"),
}


def integrators(arm, out):
    problem = ocp.MinimumTime(START, GOAL)
    reference = ocp.solve(arm, problem, ocp.Collocation(100))
    for title, guess in (("linear guess", None), ("started from the Legendre-3 solution", reference)):
        print(f"\n== 3. minimum time, N = 100, {title} ==")
        print(HEADER + "  optimum")
        results = {}
        for name, method in METHODS.items():
            results[name] = res = ocp.solve(arm, problem, method, guess=guess)
            print(line(name, arm, res) + (f"  {res.optimum.label}" if has_motion(res) else ""))
        if guess is None:
            fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
            for name, res in results.items():
                if has_motion(res):
                    for k in range(2):
                        steps(axes[k], res, k, label=f"{name} ({res.duration:.3f} s)", lw=0.8,
                              ls="--" if name == "Legendre 3" else "-")
            for k in range(2):
                axes[k].set_ylabel(f"u{k + 1} / 1000 Nm")
            axes[0].legend(fontsize=6, ncol=2)
            axes[0].set_title("minimum time, N = 100, from the linear guess")
            axes[1].set_xlabel("t [s]")
            fig.tight_layout()
            fig.savefig(out / "ocp_integrators.png", dpi=120)
            plt.close(fig)


def multistart(arm):
    print("\n== 4. minimum time: default guess against a multi-start (Hermite-Simpson, N = 100) ==")
    t0 = time.perf_counter()
    ms = ocp.multistart(arm, ocp.MinimumTime(START, GOAL), ocp.HermiteSimpson(100), starts=8, seed=0)
    wall = time.perf_counter() - t0
    default = ms.runs[0]
    print(f"default guess : t_e = {default.duration:.4f} s  {default.optimum.label}")
    print(f"best of {len(ms.runs)}    : t_e = {ms.best.duration:.4f} s  {ms.best.optimum.label}  "
          f"({wall:.1f} s wall)")
    for optimum in ms.optima:
        print(f"  optimum t_e = {optimum.duration:.4f} s, objective {optimum.cost:.5f}, found "
              f"{len(optimum.runs)}x: {optimum.label}")
    print("seed 001 reports 2.39 s; see docs/ocp.md for why these differ")


def dp_versus_ocp(arm):
    print("\n== 5. the DP on the straight joint line against the free-path OCP, same cost (eq. 6) ==")
    from cpptp.cp import solve as dp_solve
    from cpptp.paths import JointPath

    path = JointPath([START, GOAL])
    for k_e in (0.0, 1.0):
        dp = dp_solve(arm, path, options=DPOptions(grid=1000, energy_weight=k_e, levels=40 if k_e else None))
        problem = (ocp.TimeEnergy(START, GOAL, time_weight=1.0, energy_weight=k_e) if k_e
                   else ocp.MinimumTime(START, GOAL, effort=0.0))
        res = ocp.solve(arm, problem, ocp.Collocation(100), guess=dp.trajectory)
        print(f"k_E = {k_e:g}: DP (N = 1000) cost {dp.cost:.4f}, t_e {dp.duration:.4f} s; "
              f"OCP (Legendre N = 100, from the DP trajectory) cost {res.cost:.4f}, t_e {res.duration:.4f} s")


def main(argv):
    out = Path(argv[1] if len(argv) > 1 else "out")
    out.mkdir(parents=True, exist_ok=True)
    arm = Planar2DoF()
    print("audit: largest |value| / limit at a 1 ms sampling; miss: replay "
          "of the held torques (RK4, 1 ms steps ending on the nodes), distance to the goal")
    fixed_time(arm, out)
    euler_sweep(arm, out)
    integrators(arm, out)
    multistart(arm)
    dp_versus_ocp(arm)
    print(f"\nfigures written to {out.resolve()}")


if __name__ == "__main__":
    main(sys.argv)
