"""Point-to-point motions by moving intermediate points (seed 002, sections 3 and 4.1).

Usage: python examples/03_ptp_intermediate_points.py [output_folder]   (default: out/)

1. Seed arm, joint space: the straight joint path (−5, −4) → (π/2, 0) through
   two intermediate points, which BOBYQA moves in both joints.
2. UR5, task space: a straight tool line that passes near the wrist
   singularity (q5 → 0), where the joint-speed limits slow the motion down;
   the intermediate positions move along the path's normal and binormal and
   the orientations in α and β, as in seed 002.
Prints initial and optimised t_e, energy and computing time, and writes a
figure of the initial and optimised profiles.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cpptp.ptp import JointSpaceVariables, TaskSpaceVariables, solve  # noqa: E402
from cpptp.robots import Planar2DoF, load  # noqa: E402
from cpptp.cp import DPOptions  # noqa: E402


def straight(a, b, k):
    return np.array([a + (b - a) * f for f in np.linspace(0.0, 1.0, k)])


def show(name, robot, res, out):
    print(f"\n== {name} ==")
    print(f"status       {res.status.name}: {res.message}")
    print(f"t_e          {res.initial_duration:.4f} s -> {res.search_duration:.4f} s on the search grid "
          f"({100 * (res.search_duration / res.initial_duration - 1):+.1f} %), "
          f"{res.duration:.4f} s re-solved at N = {res.final_grid}")
    print(f"energy       {res.initial_cp.trajectory.energy():.1f} J -> {res.trajectory.energy():.1f} J (eq. 8)")
    print(f"evaluations  {res.evaluations} DP solves, {res.timing.total:.2f} s "
          f"({res.final_solve_time:.2f} s of it the re-solve)")
    print(f"audit        {res.trajectory.audit(robot, dt=1e-3, tolerance=5e-3)}")
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for label, cp in (("initial", res.initial_cp), ("optimised", res.search_cp)):
        ax.plot(cp.s, np.sqrt(cp.x), label=f"{label}, t_e = {cp.duration:.3f} s")
    ax.set_xlabel("s")
    ax.set_ylabel("ds/dt [1/s]")
    ax.set_title(name)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / f"{name}_ptp_profiles.png", dpi=120)
    plt.close(fig)


def main(argv):
    out = Path(argv[1] if len(argv) > 1 else "out")
    out.mkdir(parents=True, exist_ok=True)
    arm = Planar2DoF()
    start, goal = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
    joint_vars = JointSpaceVariables(straight(start, goal, 4), lower=-1.0, upper=1.0)
    show("seed_arm_joint_space", arm, solve(arm, joint_vars, options=DPOptions(grid=300), max_evaluations=150), out)

    ur5 = load("ur5")
    qa = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
    qb = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])
    poses = straight(ur5.pose(qa), ur5.pose(qb), 4)
    task_vars = TaskSpaceVariables(poses, ur5, qa, normal=(-0.2, 0.2), binormal=(-0.2, 0.2),
                                   angles=(-0.3, 0.3))
    res = solve(ur5, task_vars, options=DPOptions(grid=300), max_evaluations=150)
    show("ur5_task_space", ur5, res, out)
    s = np.linspace(0.0, 1.0, 201)
    print(f"wrist        min |q5| {np.abs(res.initial_cp.dynamics.q[:, 4]).min():.3f} rad -> "
          f"{np.abs(res.path.q(s)[:, 4]).min():.3f} rad (away from the singularity)")
    q_end = res.path.q(1.0)
    print(f"end          the path ends at q = {np.round(q_end, 4).tolist()}: the pose of qb on the IK branch "
          f"of qa, not qb = {qb.tolist()} (|difference| per joint "
          f"{np.round(np.abs(q_end - qb), 3).tolist()} rad); an OCP must be given this end "
          f"(examples/04_ptp_vs_ocp.py does)")
    print(f"\nfigures written to {out.resolve()}")


if __name__ == "__main__":
    main(sys.argv)
