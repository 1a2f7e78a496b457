"""Time-optimal continuous-path motions of the seed arm and a UR5 (seed 002, section 2).

Usage: python examples/01_cp_time_optimal.py [output_folder]   (default: out/)

Prints duration, energy and the limit audit of each motion, and writes the
phase-plane figure (limit curves with friction, speed limits, MVC, optimal
profile) and the normalised joint speeds and torques for each.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cpptp  # noqa: E402
from cpptp import plot  # noqa: E402
from cpptp.cp import DPOptions, solve  # noqa: E402
from cpptp.paths import JointPath  # noqa: E402
from cpptp.robots import Planar2DoF, load  # noqa: E402


def report(name, robot, path, out, options):
    res = solve(robot, path, options)
    print(f"\n== {name} ==")
    print(f"status: {res.status.name}: {res.message}")
    if not res.ok:
        return res
    tr = res.trajectory
    audit = tr.audit(robot, dt=1e-3, tolerance=5e-3)
    sim = cpptp.simulate(robot, tr, dt=2e-4)
    print(f"duration        {res.duration:.4f} s  (grid {res.s.size - 1} intervals, "
          f"solve {1e3 * res.timing.total:.1f} ms)")
    print(f"energy (eq. 8)  {tr.energy():.1f} J   control energy {tr.control_energy():.4g} Nm^2 s")
    print(f"audit at 1 ms   {audit}")
    reference = tr.sampler.sample(sim.t)[0]
    err = np.abs(sim.q - reference).max(axis=1)
    first_2s = err[sim.t <= 2.0].max()
    print(f"replay (RK4)    open loop: position error {first_2s:.2e} rad over the first 2 s, "
          f"{sim.final_position_error:.2e} rad at the end")
    fig, ax = plt.subplots(figsize=(7, 4))
    plot.phase_plane(res, ax=ax, title=name)
    fig.tight_layout()
    fig.savefig(out / f"{name}_phase_plane.png", dpi=120)
    panels = plot.motion_panels(robot)        # speed, acceleration, torque; jerk, torque rate where limited
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7, 2.3 * len(panels)))
    plot.normalised_motion(tr, robot, axes=axes)
    axes[0].set_title(name)
    fig.tight_layout()
    fig.savefig(out / f"{name}_motion.png", dpi=120)
    plt.close("all")
    return res


def main(argv):
    out = Path(argv[1] if len(argv) > 1 else "out")
    out.mkdir(parents=True, exist_ok=True)
    arm = Planar2DoF()
    seed_path = JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])
    report("seed_arm", arm, seed_path, out, DPOptions(grid=1000))
    report("seed_arm_friction", Planar2DoF(viscous=[80.0, 40.0], coulomb=[20.0, 10.0]), seed_path,
           out, DPOptions(grid=1000))
    ur5 = load("ur5")
    rng = np.random.default_rng(5)
    ur5_path = JointPath(rng.uniform(-2.0, 2.0, size=(5, 6)))
    report("ur5", ur5, ur5_path, out, DPOptions(grid=1000))
    report("ur5_time_energy", ur5, ur5_path, out, DPOptions(grid=1000, energy_weight=1.0))
    print(f"\nfigures written to {out.resolve()}")


if __name__ == "__main__":
    main(sys.argv)
