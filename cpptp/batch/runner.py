"""Running a batch: :func:`run`, each task one unit of work on any ``concurrent.futures.Executor``.

The process that calls :func:`run` plans (reads and keys the tasks, skips
those the table holds), hands the rest out, and writes each task's rows to
the table as its future finishes, in the order they finish.  A worker
runs :func:`run_task`: :func:`cpptp.compare.compare` on one task, its rows
as the columns of :data:`cpptp.compare.COLUMNS`; a task that raises gives
one error row per method (status ``failed``, the exception as message), so
the others go on.
"""

from __future__ import annotations

import concurrent.futures as cf
import sys
from collections.abc import Iterable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..compare import COLUMNS, REPLAY_DT, compare
from ..errors import CpptpValueError
from ..interrupts import raise_if_interrupted
from ..keywords import checked_keywords
from ..status import Status
from ..trajectory_files import FilePath
from .items import BatchTask, task_files
from .table import NOT_RUN, PARQUET, TABLE, BatchTableError, ResultTable, write_parquet

if TYPE_CHECKING:
    from ..ptp.multistart import RunExecutor
    from ..tasks import Task

__all__ = ["run", "run_task", "BatchResult"]


@checked_keywords
@dataclass(frozen=True, eq=False)
class BatchResult:
    """What a batch did, and the whole table it leaves.

    Attributes
    ----------
    status : cpptp.Status
        ``OK`` where every row of the table is ok, else ``FAILED``.
    message : str
        The counts, and what was not written (the Parquet copy without pyarrow).
    rows : list of dict
        Every row of the table, as the strings the CSV file holds (:data:`cpptp.batch.TABLE_COLUMNS`):
        the rows of earlier runs into the same ``out`` first, then this run's in the order they finished.
    ran, skipped : int
        Tasks run now; tasks the table already held (same key).
    failed : int
        Tasks of this run with a row that is not ok (error rows included).
    table, parquet : pathlib.Path or None
        The files written (None: no ``out``, or no pyarrow).
    notes : list of str
        What the batch did not write, and why (also in ``message``).
    """

    status: Status
    message: str
    rows: list[dict[str, str]]
    ran: int
    skipped: int
    failed: int
    table: Path | None = None
    parquet: Path | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Whether every row of the table is ok."""
        return self.status is Status.OK


def _error_rows(item_name: str, methods: Iterable[str], message: str) -> list[dict[str, Any]]:
    """One row per method (one with method ``""`` where the task could not be read): ``failed``, ``message``."""
    rows = []
    for method in list(methods) or [""]:
        row: dict[str, Any] = {c: None for c in COLUMNS}
        row.update(task=item_name, method=method, status=Status.FAILED.value, ok=False, solves=0, iterations=0,
                   message=message)
        rows.append(row)
    return rows


def _dask_worker_client() -> AbstractContextManager[Any] | None:
    """``distributed.worker_client()`` where this runs inside a Dask worker, else None.

    Its executor hands a task's multi-start runs back to the cluster; the
    task's thread leaves the worker's pool while it waits (``secede``), so
    the runs cannot starve for the thread that waits for them.
    """
    try:
        import distributed
    except ImportError:
        return None
    try:
        distributed.get_worker()
    except ValueError:        # not in a worker
        return None
    return distributed.worker_client()


def _item_error_rows(item: BatchTask, message: str) -> list[dict[str, Any]]:
    """The error rows of ``item`` (one per method of its task, one where it has none), keyed."""
    rows = _error_rows(item.name, [] if item.task is None else [m.value for m in item.task.methods], message)
    for row in rows:
        row.update(batch_key=item.key, batch_rows=len(rows))
    return rows


@checked_keywords
def run_task(task: Task, key: str, replay_dt: float | None = REPLAY_DT, run_executor: RunExecutor | None = None,
             runs_on_cluster: bool = False) -> list[dict[str, Any]]:
    """The rows of one task (what a worker runs): :func:`cpptp.compare.compare`, or error rows where it raises.

    Each row is ``ComparisonRow.columns()`` with the task's ``batch_key`` and
    ``batch_rows``.  ``replay_dt``: the largest RK4 step of each motion's open-loop
    replay, s (None: no replay, ``replay_error`` empty; the audit runs all the same).
    ``run_executor`` runs the task's multi-start runs; with
    ``runs_on_cluster``, inside a Dask worker, they are units of work on the
    worker's cluster instead.
    """
    from ..tasks import ComparisonMethod

    nested = None
    if runs_on_cluster and run_executor is None and ComparisonMethod.PTP_MULTISTART in task.methods:
        nested = _dask_worker_client()
    try:
        with nested if nested is not None else nullcontext() as client:
            executor = run_executor if client is None else client.get_executor()
            rows = [r.columns() for r in compare(task, executor=executor, replay_dt=replay_dt).rows]
    except Exception as exc:      # noqa: BLE001 - any failure of one task is its rows, not the batch's end
        rows = _error_rows(task.name, [m.value for m in task.methods], f"{type(exc).__name__}: {exc}")
    for row in rows:
        row.update(batch_key=key, batch_rows=len(rows))
    return rows


def _items(tasks: Iterable[BatchTask | FilePath]) -> list[BatchTask]:
    """``tasks`` as :class:`BatchTask` (paths read by :func:`task_files`), each key once, in order."""
    items: list[BatchTask] = []
    seen: set[str] = set()
    for t in tasks:
        for item in [t] if isinstance(t, BatchTask) else task_files([t]):
            if item.key not in seen:
                seen.add(item.key)
                items.append(item)
    return items


def _executor(executor: object) -> cf.Executor | None:
    """``executor`` as a ``concurrent.futures.Executor`` (a Dask ``Client``: its ``get_executor()``)."""
    if executor is None or isinstance(executor, cf.Executor):
        return executor
    get_executor = getattr(executor, "get_executor", None)
    if callable(get_executor):
        made = get_executor()
        if isinstance(made, cf.Executor):
            return made
    raise CpptpValueError(f"executor = {executor!r} must be a concurrent.futures.Executor or a Dask "
                          "distributed.Client")


def _out_folder(out: FilePath | None) -> Path | None:
    """The folder ``out`` (made where missing), checked: a folder, and one that holds a batch or nothing."""
    if out is None:
        return None
    from .. import validation as check

    folder = Path(check.file_path("out", out))
    if folder.exists() and not folder.is_dir():
        raise CpptpValueError(f"out = {str(folder)!r} is a file, not a folder")
    parquet = folder / PARQUET
    if parquet.is_symlink() or (parquet.exists() and not parquet.is_file()):
        raise BatchTableError(f"{str(parquet)!r} is a link or a folder, not a batch's Parquet copy: a batch writes "
                              "only plain files under its --out")
    if folder.is_dir():
        others = sorted(p.name for p in folder.iterdir() if p.name not in (TABLE, PARQUET) and not p.name.startswith("."))
        if others:
            raise CpptpValueError(f"out = {str(folder)!r} holds {others[:5]} and no batch table alone: a batch "
                                  f"writes {TABLE} (and {PARQUET}) there and resumes from it; name a new or empty "
                                  "folder, or the folder of an earlier batch")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CpptpValueError(f"out = {str(folder)!r} cannot be made: {exc.strerror}") from None
    return folder


@checked_keywords
def run(tasks: Iterable[BatchTask | FilePath], executor: cf.Executor | Any = None, *, out: FilePath | None = None,
        progress: bool = False, replay_dt: float | None = REPLAY_DT, run_executor: RunExecutor | None = None,
        runs_on_cluster: bool = True) -> BatchResult:
    """Run every task of ``tasks`` through its methods, each on ``executor``, the rows streamed to one table.

    Parameters
    ----------
    tasks : iterable of BatchTask or file paths
        From :func:`cpptp.batch.task_files` or :func:`cpptp.batch.random_tasks`; a path is a task file
        or a folder of them.  A task whose key comes twice runs once.
    executor : concurrent.futures.Executor or distributed.Client, optional
        Runs each task (:func:`run_task`); default serial in this process.  A Dask ``Client`` stands
        for its ``get_executor()``.  The workers must import cpptp (and read a task's URDF file, if any).
    out : str or os.PathLike, optional
        Folder of the table ``results.csv`` (and its copy ``results.parquet`` where pyarrow is
        installed: ``pip install 'cpptp[parquet]'``).  A task the table holds (same key) is skipped:
        a batch into the same ``out`` resumes.  Without ``out`` the rows are only returned.
    progress : bool
        A tqdm bar (stderr) over the tasks to run.
    replay_dt : float or None
        Largest RK4 step of each motion's open-loop replay, s (:func:`cpptp.compare.compare`);
        None: no replay (each row's ``replay_error`` empty; the audit at 1 ms still runs).  A
        setting other than the default is part of each task's key (:meth:`BatchTask.for_replay`):
        a batch into the same ``out`` with another setting runs the tasks again.
    run_executor : RunExecutor, optional
        Runs the multi-start runs inside each task, where the tasks run serially here
        (``executor`` None).
    runs_on_cluster : bool
        On a Dask executor, a task's multi-start runs are units of work on the cluster too
        (``distributed.worker_client``); else, and on other executors, its worker runs them itself.

    Returns
    -------
    BatchResult
        The whole table (rows of earlier runs into ``out`` included) and the counts.
    """
    from .. import validation as check

    progress = check.boolean("progress", progress)
    runs_on_cluster = check.boolean("runs_on_cluster", runs_on_cluster)
    # checked here, not by each task's compare: a bad value is bad input, not a table of error rows
    replay_dt = check.real("replay_dt", replay_dt, lower=0.0, lower_open=True, unit="s", allow_none=True)
    pool = _executor(executor)
    if pool is not None and run_executor is not None:
        raise CpptpValueError("run_executor is for a batch that runs its tasks here (executor=None); on an "
                              "executor a task's multi-start runs go to the Dask cluster (runs_on_cluster) or "
                              "run in the task's worker")
    items = [item.for_replay(replay_dt) for item in _items(tasks)]
    folder = _out_folder(out)
    table = ResultTable.open(folder / TABLE) if folder is not None else ResultTable(None, [])
    done = table.done
    todo = [item for item in items if item.key not in done]
    skipped = len(items) - len(todo)
    failed = 0
    if folder is not None and todo:
        # a copy that is not the whole table is never left behind: an interrupted batch leaves none,
        # and the next batch to finish writes it again, whole
        (folder / PARQUET).unlink(missing_ok=True)

    def record(rows: list[dict[str, Any]]) -> None:
        nonlocal failed
        raise_if_interrupted()      # after Ctrl-C nothing more is written
        failed += any(not r["ok"] for r in rows)
        table.append(rows)

    from tqdm.auto import tqdm

    with tqdm(total=len(todo), disable=not progress, file=sys.stderr, unit="task") as bar:
        for item in todo:
            if item.task is None:       # a file that is no task: its row, before any work
                record(_item_error_rows(item, item.error))
                bar.update()
        runnable = [(item, item.task) for item in todo if item.task is not None]
        if pool is None:
            for item, task in runnable:
                record(run_task(task, item.key, replay_dt, run_executor))
                bar.update()
        else:
            futures = {pool.submit(run_task, task, item.key, replay_dt, None, runs_on_cluster): item
                       for item, task in runnable}
            try:
                for future in cf.as_completed(futures):
                    item = futures[future]
                    try:
                        rows = future.result()
                    except (Exception, cf.CancelledError) as exc:     # noqa: BLE001 - the worker died, ...
                        # ... not the task (run_task turns its failures into rows): a later batch runs it again
                        rows = _item_error_rows(item, f"{NOT_RUN}{type(exc).__name__}: {exc}")
                    record(rows)
                    bar.update()
            finally:
                for future in futures:
                    future.cancel()
    notes: list[str] = []
    parquet = None
    if folder is not None:
        parquet, why = write_parquet(folder, table.rows)
        notes += [why] if why else []
    all_ok = all(r["ok"] == "True" for r in table.rows)
    message = (f"{len(todo)} tasks run, {skipped} already in the table, {failed} with a row that is not ok; "
               f"the table holds {len(table.rows)} rows")
    return BatchResult(status=Status.OK if all_ok else Status.FAILED, message="; ".join([message, *notes]),
                       rows=table.rows, ran=len(todo), skipped=skipped, failed=failed,
                       table=table.path, parquet=parquet, notes=notes)

