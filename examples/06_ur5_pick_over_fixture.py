"""A UR5 pick over a box fixture: the straight path collides, PtP and the OCP go around it (issue 19).

Usage: python examples/06_ur5_pick_over_fixture.py [output_folder]   (default: out/)

Runs ``examples/tasks/ur5_fixture.toml``: the DP on the straight joint path
(refused: the wrist passes 0.15 m into the fixture, and the row says which
link, where and how deep), PtP moving the one free middle point (single and
multi-start), and the hybrid OCP (from the multi-start's motion) with the links' bounding spheres kept clear of
the fixture.  Every motion handed out is audited against the cell at 1 ms
(coal's exact distances, proved between samples).  Writes the comparison
table (CSV), the clearance along each motion (``fixture_clearance.png``),
the normalised joint speeds and torques of each motion, and one 3-D page
per motion plus one with every tool path (open them in a browser, no
network needed).  The straight path's page shows its motion timed without
the fixture, to see the collision.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cpptp.compare import compare  # noqa: E402
from cpptp.cp import solve  # noqa: E402
from cpptp.plot import motion_panels, normalised_motion  # noqa: E402
from cpptp.tasks import initial_path, load_task  # noqa: E402
from cpptp.viewer import tool_paths_page  # noqa: E402

TASK = Path(__file__).resolve().parent / "tasks" / "ur5_fixture.toml"
#: Sampling period of the clearance curves, s.
CLEARANCE_DT = 5e-3


def clearance_curve(scene, robot, motion, dt=CLEARANCE_DT):
    """Times, s, and the smallest link–obstacle distance, m, at each (the figure; the audit proves it between)."""
    times = np.linspace(0.0, motion.duration, int(np.ceil(motion.duration / dt)) + 1)
    q = motion.sampler.sample(times)[0]
    return times, np.array([min(scene.distances(robot, qk).values()) for qk in q])


def run(out: Path) -> dict:
    """The comparison on the fixture task, its figures and pages in ``out``; returns the motions by name."""
    task = load_task(TASK)
    table = compare(task)
    robot, scene = table.robot, task.scene
    print(f"## {task.name}: {task.description}\n")
    print(table.to_markdown())
    for row in table.rows:
        if not row.ok:
            print(f"\n{row.method.value}: {row.status.value}: {row.message}")
    table.to_csv(out / "fixture_comparison.csv")

    motions = {row.method.value: row.trajectory for row in table.rows if row.ok and row.trajectory is not None}
    # the straight path, timed as if the fixture were not there: what the DP row refused to hand out
    straight = solve(robot, initial_path(task, robot))
    shown = {"straight, fixture ignored": straight.trajectory, **motions}

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for name, motion in shown.items():
        t, d = clearance_curve(scene, robot, motion)
        ax.plot(t / motion.duration, d, label=f"{name} ({motion.duration:.3f} s)")
    ax.axhline(task.safety_distance, color="k", ls="--", lw=0.8, label="safety distance")
    ax.axhline(0.0, color="r", lw=0.8)
    ax.set_xlabel("t / t_e")
    ax.set_ylabel("smallest link–obstacle distance, m")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fixture_clearance.png", dpi=120)
    plt.close(fig)

    for name, motion in motions.items():
        panels = motion_panels(robot)
        fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7, 2.5 * len(panels)))
        normalised_motion(motion, robot, axes=axes)
        fig.suptitle(f"{task.name}, {name}: {motion.duration:.4f} s")
        fig.tight_layout()
        fig.savefig(out / f"fixture_{name}.png", dpi=120)
        plt.close(fig)
    for name, motion in shown.items():
        slug = name.split(",")[0]
        motion.to_html(out / f"fixture_{slug}.html", robot, scene, title=f"{task.name}, {name}: "
                                                                         f"{motion.duration:.4f} s")
    (out / "fixture_tool_paths.html").write_text(tool_paths_page(shown, robot, scene,
                                                                 title=f"{task.name}: every tool path"),
                                                 encoding="utf-8")
    print(f"\nfigures and pages written to {out.resolve()}")
    return {"table": table, "straight": straight, "motions": motions}


def main(argv) -> dict:
    out = Path(argv[1] if len(argv) > 1 else "out")
    out.mkdir(parents=True, exist_ok=True)
    return run(out)


if __name__ == "__main__":
    main(sys.argv)
