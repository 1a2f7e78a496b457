"""The ``cpptp`` subcommands that run methods of a task file: ``solve``, ``ptp``, ``ocp``, ``compare``.

Each runs :func:`cpptp.compare.compare` on the methods it names and prints
the table (``--json``: the rows in the result protocol's names, each DP and
PtP row with the path that rebuilds its motion, see
:meth:`cpptp.compare.ComparisonRow.to_dict`).  With ``--out`` it writes
``comparison.csv``, every motion as CSV, JSON and NPZ sampled every
``--period`` s, with ``--plot`` a figure and a 3-D page (HTML, for the
browser) of each and one page of every method's tool path, and ``summary.json`` (the
same rows and the manifest of the files), all at once
(:class:`~cpptp.cli.output_folder.OutputFolder`).
"""

from __future__ import annotations

import sys
from argparse import Namespace
from typing import TYPE_CHECKING, Any

from .arguments import task_of
from .files import DEFAULT_PERIOD, motion_files, motion_pages, plot_motions
from .output import EXIT_FAILED, EXIT_OK, emit
from .output_folder import FileWriter, OutputFolder

if TYPE_CHECKING:
    from ..compare import Comparison
    from ..tasks import ComparisonMethod, Task

__all__ = ["run_methods"]


def _methods(args: Namespace) -> tuple[ComparisonMethod, ...] | None:
    """The methods the subcommand runs (None for ``compare``: the task's own list)."""
    from ..tasks import ComparisonMethod

    if args.command == "solve":
        return (ComparisonMethod.DP_INITIAL,)
    if args.command == "ptp":
        return (ComparisonMethod.PTP_MULTISTART,) if args.multistart else (ComparisonMethod.PTP,)
    if args.command == "ocp":
        return (ComparisonMethod.OCP_HYBRID,) if args.hybrid else (ComparisonMethod.OCP,)
    return None


def _write_outputs(args: Namespace, folder: OutputFolder, comparison: Comparison, task: Task) -> list[str]:
    """The rows, the motions and (``--plot``) their figures and pages under ``--out``; returns the files written."""
    period = DEFAULT_PERIOD if args.period is None else args.period
    files: list[FileWriter] = [("comparison.csv", comparison.to_csv)]
    motions = {row.method.value: row.trajectory for row in comparison.rows if row.trajectory is not None}
    for name, trajectory in motions.items():
        files += motion_files(trajectory, f"{comparison.task}_{name}", period)
    if args.plot and motions:
        assert comparison.robot is not None        # compare() gives the robot it ran on
        from ..tasks import tool_limits

        # the figure shows the task's tool limits, and the jerk as the controller reading the files sees it
        files += plot_motions(comparison.robot, motions, comparison.task, tool_limits(task, comparison.robot),
                              period)
        files += motion_pages(comparison.robot, motions, comparison.task, task.scene)
    return folder.publish(files, comparison.to_dict())


def run_methods(args: Namespace) -> int:
    """``cpptp solve|ptp|ocp|compare TASK``: exit 1 where a method did not succeed."""
    from ..compare import compare

    task = task_of(args.task, final_grid=args.grid, search_grid=args.search_grid)
    folder = None if args.out is None else OutputFolder(args.out, args.overwrite)   # refused before the work
    # tqdm bars on stderr, only where a person watches it
    progress = not (args.quiet or args.json) and sys.stderr.isatty()
    from ..compare import REPLAY_DT

    comparison = compare(task, methods=_methods(args), progress=progress,
                         replay_dt=None if args.no_replay else REPLAY_DT)
    written = _write_outputs(args, folder, comparison, task) if folder is not None else []
    failed = [r for r in comparison.rows if not r.ok]
    summary: dict[str, Any] = {"task": comparison.task, "ok": not failed, "files": written,
                               "rows": comparison.to_dict()["rows"]}
    lines = [str(comparison)] + ([f"wrote {len(written)} files under {args.out}"] if written else [])
    emit(args, summary, lines)
    for row in failed:
        print(f"cpptp {args.command}: {row.method.value} did not succeed ({row.status.value}): {row.message}",
              file=sys.stderr)
    return EXIT_FAILED if failed else EXIT_OK
