"""Point-to-point by moving intermediate points against direct optimal control (seed 002, Table II).

Usage: python examples/04_ptp_vs_ocp.py [output_folder] [task.toml ...]
(default: out/, examples/tasks/seed_arm.toml and examples/tasks/ur5_near_singularity.toml)

For each task: runs straight-path DP, PtP (single and multi-start), the OCP
minimum time from its default guess and from the multi-start PtP motion
(hybrid), prints the comparison table (Markdown), writes it as CSV and JSON,
and writes seed 002's Figs. 9–16 (tool paths in 3-D, Cardan angles, joint
angles, normalised joint speeds and torques for PtP and for the OCP).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from cpptp.compare import compare  # noqa: E402
from cpptp.plot.ptp import seed_figures  # noqa: E402
from cpptp.tasks import ComparisonMethod, load_task  # noqa: E402

TASKS = Path(__file__).resolve().parent / "tasks"
DEFAULT_TASKS = (TASKS / "seed_arm.toml", TASKS / "ur5_near_singularity.toml")


def run(task_file: Path, out: Path) -> None:
    task = load_task(task_file)
    table = compare(task)
    robot = table.robot
    print(f"\n## {task.name}: {task.description}\n")
    print(table.to_markdown())
    for row in table.rows:
        if not row.ok:
            print(f"\n{row.method.value} did not succeed: {row.message}")
    table.to_csv(out / f"{task.name}_comparison.csv")
    table.to_json(out / f"{task.name}_comparison.json")
    results = {row.method: row.result for row in table.rows}
    dp = results.get(ComparisonMethod.DP_INITIAL)
    multi = results.get(ComparisonMethod.PTP_MULTISTART)
    ptp = multi.best if multi is not None and multi.ok else results.get(ComparisonMethod.PTP)
    hybrid, plain = results.get(ComparisonMethod.OCP_HYBRID), results.get(ComparisonMethod.OCP)
    ocp = min((r for r in (hybrid, plain) if r is not None and r.ok and r.trajectory is not None),
              key=lambda r: r.duration, default=None)
    if dp is None or ptp is None or not ptp.ok:
        print("(no figures: the straight-path DP or the PtP search did not run)")
        return
    written = seed_figures(robot, dp.trajectory, ptp.trajectory, None if ocp is None else ocp.trajectory,
                           out, prefix=f"{task.name}_")
    print(f"\n{len(written)} figures written to {out.resolve()} ({task.name}_fig09 … fig16)")


def main(argv) -> None:
    out = Path(argv[1] if len(argv) > 1 else "out")
    out.mkdir(parents=True, exist_ok=True)
    files = [Path(a) for a in argv[2:]] or list(DEFAULT_TASKS)
    for task_file in files:
        run(task_file, out)


if __name__ == "__main__":
    main(sys.argv)
