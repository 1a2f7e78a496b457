"""Seed 001's closed-loop studies (sections 4-5): NMPC of the planar arm with model error and noise.

Usage: python examples/05_nmpc_seed_arm.py [output_folder]   (default: out/)

The controller's model is the nominal arm; the plant with model error is
seed 001's Planar2DoF(b1=180, b2=45).  Task: start (-5, -4) rad, target
(pi/2, 0) rad, at rest; 20 ms sampling, 1 s horizon, 50 RK4 intervals.
The script prints and draws

(a) the OCP's open-loop torques (minimum energy, t_e = 3 s, 150 RK4
    intervals) against NMPC on the plant with model error (seed Fig. 4.1);
(b) NMPC without and with measurement noise sigma = 0.01: outputs and
    inputs (seed Figs. 4.2-4.3);
(c) V_N along the nominal loop (IPOPT) and the terminal decrease check;
(d) tracking of the DP's time-optimal trajectory on the mismatched plant:
    feed-forward alone against NMPC with the DP torques as feed-forward,
    planned with 100 %, 90 % and 80 % of the torque limits (the margin the
    feedback needs), with the tracking error and t_e of each;
(e) seed 001's weights Q = I, R = I on unscaled torques against the defaults.

Figures: mpc_a_model_error.png, mpc_b_noise_states.png, mpc_b_noise_torques.png,
mpc_c_value.png, mpc_d_tracking.png, mpc_e_weights.png.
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
from cpptp.cp import DPOptions, solve as dp_solve  # noqa: E402
from cpptp.mpc import (NMPC, FeedForward, Ipopt, QuadraticTerminal, RealTimeIteration,  # noqa: E402
                       check_terminal_decrease, simulate_closed_loop)
from cpptp.paths import JointPath  # noqa: E402
from cpptp.plot import mpc as mplot  # noqa: E402
from cpptp.robots import Planar2DoF  # noqa: E402

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
TARGET = np.r_[GOAL, 0.0, 0.0]
DURATION = 5.0
TRACKING_Q = [100.0, 100.0, 1.0, 1.0]
#: speeds bounded at 99.5 % of the limit in the NLP: the DP reference runs on the speed limit
TRACKING_SPEED_MARGIN = 0.005


def miss(x) -> float:
    return float(np.abs(np.asarray(x) - TARGET).max())


def save(fig, out, name):
    fig.tight_layout()
    fig.savefig(out / name, dpi=120)
    plt.close(fig)


def model_error(model, plant, out):
    print("\n(a) open-loop OCP torques against NMPC, plant b1 = 180, b2 = 45")
    res = ocp.solve(model, ocp.MinimumEnergy(START, GOAL, 3.0), ocp.MultipleShooting(150))
    print(f"    OCP1 on the model: {res.status.value}, t_e = {res.duration} s")
    runs = {
        "OCP open loop, model": simulate_closed_loop(FeedForward(res.trajectory, model), model, START, DURATION,
                                                     progress=False),
        "OCP open loop, plant": simulate_closed_loop(FeedForward(res.trajectory, model), plant, START, DURATION,
                                                     progress=False),
        "NMPC (RTI), plant": simulate_closed_loop(NMPC(model, target=GOAL, solver=RealTimeIteration()), plant,
                                                  START, DURATION, progress=False),
    }
    for label, run in runs.items():
        print(f"    {label:24} max |x - x_e| at 3 s: {miss(run.x[150]):8.2e}   at 5 s: {miss(run.x[-1]):8.2e}")
    axes = mplot.closed_loop_states(runs, target=TARGET)
    axes[0].set_title("(a) open loop misses the target under model error, NMPC reaches it")
    save(axes[0].figure, out, "mpc_a_model_error.png")


def noise(model, plant, out):
    print("\n(b) NMPC (RTI) on the plant without and with noise sigma = 0.01")
    nmpc = NMPC(model, target=GOAL, solver=RealTimeIteration())
    runs = {f"sigma = {s:g}": simulate_closed_loop(nmpc, plant, START, DURATION, noise_std=s, seed=0,
                                                   progress=False) for s in (0.0, 0.01)}
    for label, run in runs.items():
        err = np.abs(run.x - TARGET).max(axis=1)
        outside = np.nonzero(err > 0.01)[0]
        settle = "never" if outside.size and outside[-1] == run.t.size - 1 else (
            f"{run.t[outside[-1] + 1]:.2f} s" if outside.size else "0 s")
        print(f"    {label:14} max |x - x_e| over the last second: {run.max_error_after(DURATION - 1):.4f}, "
              f"within 0.01 from t = {settle} on, energy {run.trajectory.energy():8.1f} J, "
              f"max |u| in the first second {np.abs(run.u[:50]).max():.0f} Nm")
    axes = mplot.closed_loop_states(runs, target=TARGET)
    axes[0].set_title("(b) outputs without and with measurement noise")
    save(axes[0].figure, out, "mpc_b_noise_states.png")
    axes = mplot.closed_loop_torques(runs)
    axes[0].set_title("(b) inputs without and with measurement noise")
    save(axes[0].figure, out, "mpc_b_noise_torques.png")


def stability(model, out):
    print("\n(c) V_N along the nominal loop (IPOPT), terminal decrease condition")
    nmpc = NMPC(model, target=GOAL, solver=Ipopt())
    ing = nmpc.terminal_ingredients
    check = check_terminal_decrease(nmpc, samples=5000, seed=7)
    print(f"    terminal region V_f <= c = {ing.level:.4g}; decrease on 5000 samples: {check.ok} "
          f"(worst V_f(x+) - V_f(x) + l = {check.worst_excess:.3e})")
    bigger = check_terminal_decrease(nmpc, samples=5000, seed=7, level=8 * ing.level)
    print(f"    at 8 c: {bigger.ok} (admissible: {bigger.admissible})")
    run = simulate_closed_loop(nmpc, model, START, DURATION, progress=False)
    dec = run.value_decrease()
    print(f"    V_N(x_k+1) - V_N(x_k) <= -l(x_k, u_k) at every step: {dec.ok} "
          f"(worst excess over the tolerance {dec.worst:.2e}); V_N from {run.value[0]:.4g} to {run.value[-1]:.3g}")
    axes = mplot.value_decrease(run)
    axes[0].set_title("(c) V_N along the nominal closed loop")
    save(axes[0].figure, out, "mpc_c_value.png")


def tracking(model, plant, out):
    print("\n(d) tracking the DP time-optimal trajectory on the plant (RTI, Q = diag(100, 100, 1, 1), "
          "speed margin 0.5 %; without it in the last column)")
    path = JointPath([START, GOAL])
    print(f"    {'limits':>7} {'t_e [s]':>8} {'cost':>6} {'FF ZOH end':>11} {'FF exact end':>12} "
          f"{'NMPC end':>9} {'NMPC max |dq|':>13} {'audit':>7} {'no margin':>9}")
    runs, t_full = {}, None
    for frac in (1.0, 0.9, 0.8):
        planner = Planar2DoF(max_torque=1000.0 * frac)
        dp = dp_solve(planner, path, options=DPOptions(grid=1000))
        ref = dp.trajectory
        t_full = t_full or dp.duration
        span = ref.duration + 1.0
        ff = simulate_closed_loop(FeedForward(ref, model), plant, START, span, progress=False)
        exact = cpptp.simulate(plant, ref)
        nmpc = NMPC(model, reference=ref, Q=TRACKING_Q, solver=RealTimeIteration(),
                    speed_margin=TRACKING_SPEED_MARGIN)
        run = simulate_closed_loop(nmpc, plant, START, span, progress=False)
        audit = run.trajectory.audit(plant, dt=1e-3)
        bare = simulate_closed_loop(NMPC(model, reference=ref, Q=TRACKING_Q, solver=RealTimeIteration()), plant,
                                    START, span, progress=False)
        bare_audit = bare.trajectory.audit(plant, dt=1e-3)
        print(f"    {frac:7.0%} {dp.duration:8.4f} {dp.duration / t_full - 1:6.1%} {ff.final_error():11.3e} "
              f"{exact.final_position_error:12.3e} {run.final_error():9.2e} "
              f"{np.abs(run.error[:, :2]).max():13.4f} {audit.worst_ratio:7.4f} {bare_audit.worst_ratio:9.4f}")
        runs[f"NMPC, {frac:.0%} limits"] = run
        if frac == 0.9:
            runs["feed-forward alone, 90 %"] = ff
    print("    end: max |x - x_ref| at t_e + 1 s; FF exact: max |q - q_ref| at t_e of cpptp.simulate "
          "(the continuous DP torques, no sampling); audit: worst |value| / limit on the plant")
    ax = mplot.tracking_error(runs)
    ax.set_title("(d) tracking error of the time-optimal reference on the mismatched plant")
    save(ax.figure, out, "mpc_d_tracking.png")


def weights(model, plant, out):
    print("\n(e) seed 001's Q = I, R = I on unscaled torques against the shipped defaults (RTI, plant)")
    seed_weights = NMPC(model, target=GOAL, Q=1.0, R=1.0, control_scale=1.0, terminal=QuadraticTerminal(0.0),
                        solver=RealTimeIteration())
    runs = {
        "seed Q = I, R = I, no terminal cost": simulate_closed_loop(seed_weights, plant, START, DURATION,
                                                                    progress=False),
        "defaults": simulate_closed_loop(NMPC(model, target=GOAL, solver=RealTimeIteration()), plant, START,
                                         DURATION, progress=False),
    }
    for label, run in runs.items():
        print(f"    {label:36} max |u| = {np.abs(run.u).max():8.3f} Nm, max |x - x_e| at 5 s: {miss(run.x[-1]):.3g}")
    axes = mplot.closed_loop_states(runs, target=TARGET, speeds=False)
    axes[0].set_title("(e) seed weights: the torque term dominates, the arm swings under gravity")
    save(axes[0].figure, out, "mpc_e_weights.png")


def main(argv):
    out = Path(argv[1] if len(argv) > 1 else "out")
    out.mkdir(parents=True, exist_ok=True)
    model, plant = Planar2DoF(), Planar2DoF(b1=180.0, b2=45.0)
    t0 = time.perf_counter()
    model_error(model, plant, out)
    noise(model, plant, out)
    stability(model, out)
    tracking(model, plant, out)
    weights(model, plant, out)
    print(f"\nfigures written to {out.resolve()} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main(sys.argv)
