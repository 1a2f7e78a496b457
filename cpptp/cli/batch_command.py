"""``cpptp batch TASK_OR_DIR... --out DIR``: many tasks, each a unit of work, their rows in one resumable table.

The tasks run serially here, on a local Dask cluster of ``--workers N``
processes, or on the Dask scheduler at ``--scheduler ADDRESS``
(:func:`cpptp.batch.run`).  ``--random N`` adds seeded random tasks made in
memory (``--robot``, ``--seed``).  Unlike the other task subcommands, whose
``--out`` holds one whole run and is replaced whole, a batch's ``--out`` is
resumed: it holds ``results.csv`` (whole tasks only, appended as they finish)
and a task the table holds is not run again.  Nothing is written outside
``--out``, and nothing in it but the table (and its Parquet copy).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from .output import EXIT_FAILED, EXIT_OK, CliInputError, emit

__all__ = ["add_batch_command", "run_batch"]

#: The largest ``--random`` and ``--workers``: far beyond one machine, below what exhausts its memory in tasks.
_MOST_RANDOM = 10**6
_MOST_WORKERS = 4096


def _bounded_int(flag: str, lowest: int, highest: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is not an integer") from None
        if not lowest <= value <= highest:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} must lie in [{lowest}, {highest}]")
        return value

    return parse


def add_batch_command(sub: argparse._SubParsersAction[argparse.ArgumentParser],
                      common: argparse.ArgumentParser) -> None:
    """Register ``batch`` with its flags."""
    p = sub.add_parser("batch", parents=[common],
                       help="many tasks, on a Dask cluster or here, their rows in one resumable table")
    p.add_argument("tasks", nargs="*", metavar="TASK_OR_DIR", help="task files, and folders of *.toml task files")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="folder of results.csv; a later batch into it runs only the tasks it lacks")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="a running Dask scheduler (tcp://host:8786); its workers must have cpptp")
    where.add_argument("--workers", type=_bounded_int("--workers", 1, _MOST_WORKERS), default=None, metavar="N",
                       help="a local Dask cluster of N worker processes (default: serial in this process)")
    p.add_argument("--random", type=_bounded_int("--random", 1, _MOST_RANDOM), default=None, metavar="N",
                   help="also N seeded random tasks: straight joint paths, methods dp_initial and ptp")
    p.add_argument("--robot", default=None, metavar="NAME", help="the shipped robot of --random (default ur5)")
    p.add_argument("--seed", type=_bounded_int("--seed", 0, 2**63 - 1), default=None, metavar="S",
                   help="seed of --random (default 0)")
    p.add_argument("--grid", type=_bounded_int("--grid", 2, 10**6), default=None, metavar="N",
                   help="DP grid intervals of each motion handed out (each task's dp.final_grid)")
    p.add_argument("--search-grid", type=_bounded_int("--search-grid", 2, 10**6), default=None, metavar="N",
                   help="DP grid intervals of each PtP search (each task's dp.grid)")
    p.add_argument("--no-replay", action="store_true",
                   help="skip the open-loop replay of each motion (its column is empty; the audit stays); "
                        "part of each task's key, so a batch into the same --out without it runs the tasks again")
    # Ctrl-C keeps the finished tasks' rows: main() says so instead of "nothing was written"
    p.set_defaults(run=run_batch, needs=(), resumable_out=True)


@contextmanager
def _executor(args: argparse.Namespace) -> Iterator[cf.Executor | None]:
    """The executor ``--scheduler`` or ``--workers`` name (None: serial), closed after the batch."""
    if args.scheduler is None and args.workers is None:
        yield None
        return
    try:
        import distributed
    except ImportError:
        raise CliInputError(f"{'--scheduler' if args.scheduler else '--workers'} needs Dask: pip install "
                            "'cpptp[batch]' (dask and distributed)") from None
    if args.scheduler is not None:
        try:
            client = distributed.Client(args.scheduler, timeout=30)
        except (OSError, ValueError, TypeError) as exc:
            raise CliInputError(f"--scheduler {args.scheduler!r}: cannot connect ({exc})") from None
        with client:
            yield client.get_executor()
        return
    # one thread per worker: a task's kernels hold a core, and its robot model is not shared between threads
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        yield client.get_executor()


def _tasks(args: argparse.Namespace) -> list[Any]:
    """The batch's tasks: those of the TASK_OR_DIR arguments, then ``--random``'s."""
    from ..batch import random_tasks, task_files
    from ..robots import available

    if not args.tasks and args.random is None:
        raise CliInputError("batch needs task files or folders (TASK_OR_DIR), or --random N")
    for flag, value in (("--robot", args.robot), ("--seed", args.seed)):
        if value is not None and args.random is None:
            raise CliInputError(f"{flag} needs --random N: it sets the random tasks")
    tasks: list[Any] = task_files(args.tasks, grid=args.search_grid, final_grid=args.grid) if args.tasks else []
    if args.random is not None:
        robot = "ur5" if args.robot is None else args.robot
        if robot.lower() not in available():
            raise CliInputError(f"--robot {robot!r} is not a shipped robot {list(available())}")
        grids = {k: v for k, v in (("grid", args.search_grid), ("final_grid", args.grid)) if v is not None}
        tasks += random_tasks(args.random, robot, 0 if args.seed is None else args.seed, **grids)
    return tasks


def run_batch(args: argparse.Namespace) -> int:
    """``cpptp batch``: exit 1 where a row of the table did not succeed."""
    from ..batch import run
    from ..compare import REPLAY_DT

    tasks = _tasks(args)
    progress = not (args.quiet or args.json) and sys.stderr.isatty()
    with _executor(args) as executor:
        result = run(tasks, executor, out=args.out, progress=progress,
                     replay_dt=None if args.no_replay else REPLAY_DT)
    bad = [{k: r[k] for k in ("task", "method", "status", "message")} for r in result.rows if r["ok"] != "True"]
    summary: dict[str, Any] = {"ok": result.ok, "out": args.out, "table": str(result.table),
                               "parquet": None if result.parquet is None else str(result.parquet),
                               "ran": result.ran, "skipped": result.skipped, "failed": result.failed,
                               "rows": len(result.rows), "not_ok": bad, "notes": result.notes}
    lines = [f"cpptp batch: {result.message}", f"table: {result.table}"]
    lines += [f"  {r['task']} {r['method']}: {r['status']} {r['message']}" for r in bad]
    emit(args, summary, lines)
    return EXIT_OK if result.ok else EXIT_FAILED
