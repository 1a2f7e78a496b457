"""Batches of tasks: each task a unit of work on any executor, the rows streamed to one resumable table.

:func:`run` runs many :class:`cpptp.tasks.Task` through
:func:`cpptp.compare.compare`, each task on a ``concurrent.futures.Executor``
(a ``ProcessPoolExecutor``, a Dask ``distributed.Client``), and appends each
task's rows (the columns of :data:`cpptp.compare.COLUMNS`, one row per task
and method, and the task's key) to ``results.csv`` as it finishes, and at the
end writes the whole table as ``results.parquet`` (typed columns) where
pyarrow is installed (``pip install 'cpptp[parquet]'``).  A task
that raises is an error row; a task the table already holds (the same
content, cpptp version, grid overrides and replay setting) is skipped, so a batch that was
interrupted resumes::

    from cpptp.batch import random_tasks, run
    result = run(random_tasks(20, "ur5", seed=1), out="batch_out")

The package: :mod:`~cpptp.batch.items` (:class:`BatchTask`, :func:`task_files`,
the keys), :mod:`~cpptp.batch.random_tasks` (:func:`random_tasks`),
:mod:`~cpptp.batch.table` (the table on disk, whole tasks only) and
:mod:`~cpptp.batch.runner` (:func:`run`).
"""

from __future__ import annotations

from .items import BatchTask, cpptp_version, task_files, task_key
from .random_tasks import RANDOM_METHODS, random_tasks
from .runner import BatchResult, run, run_task
from .table import (BATCH_COLUMNS, NOT_RUN, PARQUET, TABLE, TABLE_COLUMNS, BatchTableError, ResultTable, not_run,
                    parquet_types, read_table, write_parquet)

__all__ = ["run", "run_task", "BatchResult", "BatchTask", "task_files", "task_key", "cpptp_version",
           "random_tasks", "RANDOM_METHODS", "read_table", "not_run", "NOT_RUN", "ResultTable", "BatchTableError",
           "TABLE", "PARQUET", "BATCH_COLUMNS", "TABLE_COLUMNS", "parquet_types", "write_parquet"]
