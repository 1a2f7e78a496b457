"""Batches (issue 18, item 5): throughput of 200 seeded UR5 CP tasks, serial and on 2 local Dask workers.

Usage: python benchmarks/bench_batch.py [--tasks 200] [--workers 2] [--seed 0]

The tasks are ``cpptp.batch.random_tasks(N, "ur5", seed)`` with the one
method ``dp_initial`` (the DP along a straight joint path at
``dp.final_grid = 1000``, then compare's measurements: the audit at 1 ms and
the open-loop replay).  Printed, each in tasks per second and with the wall
time:

1. serial in this process (``cpptp.batch.run(tasks, out=...)``), after a
   first small task that loads cpptp's kernels (as each worker gets below);
2. a Dask ``LocalCluster`` of ``--workers`` processes, one thread each: the
   cluster's start, each worker's load of cpptp, Numba's cached kernels and
   Pinocchio with a first small task, then the batch;
3. what stays serial in the process that runs the batch, per task: making
   and keying the tasks, one Dask round trip of an empty task, and one
   table append with its fsync; and what a worker holds (its RSS after the
   batch).

Both tables are checked to be equal (durations exactly, wall times aside).
The machine's load average is printed before and after: the figures are
ratios of one run on a shared machine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from cpptp.batch import ResultTable, random_tasks, run
from cpptp.tasks import ComparisonMethod

TIMES = {"robot_time", "timing.build", "timing.setup", "timing.solve", "timing.total", "guess_time",
         "end_to_end_time"}


def _cells(rows: list[dict[str, str]]) -> list[tuple[tuple[str, str], ...]]:
    return sorted(tuple((k, v) for k, v in r.items() if k not in TIMES) for r in rows)


def _noop() -> int:
    return 0


def _cpu_seconds() -> float:
    """This process's CPU time (user + system), s."""
    import psutil

    times = psutil.Process().cpu_times()
    return float(times.user + times.system)


def _load_worker() -> float:
    """What a worker loads before its first task: cpptp, Numba's cached kernels, Pinocchio's UR5; s."""
    t0 = time.perf_counter()
    from cpptp.batch import random_tasks, run_task

    warm = random_tasks(1, "ur5", seed=10**6, methods=[ComparisonMethod.DP_INITIAL], final_grid=50)[0]
    assert warm.task is not None
    run_task(warm.task, warm.key)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    import distributed

    print(f"load average before: {os.getloadavg()}, {os.cpu_count()} CPUs")
    t0 = time.perf_counter()
    tasks = random_tasks(args.tasks, "ur5", seed=args.seed, methods=[ComparisonMethod.DP_INITIAL])
    plan = time.perf_counter() - t0
    print(f"this process: loading cpptp and a first task {_load_worker():.1f} s (not timed below, as on the workers)")
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), time.process_time()
        serial = run(tasks, out=Path(tmp) / "serial")
        t_serial, c_serial = time.perf_counter() - t0, time.process_time() - c0
        print(f"serial: {args.tasks} tasks in {t_serial:.1f} s = {args.tasks / t_serial:.2f} tasks/s, CPU "
              f"{c_serial:.1f} s ({100 * c_serial / t_serial:.0f} % of the wall time) ({serial.message})")
        t0 = time.perf_counter()
        with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, distributed.Client(cluster) as client:
            t_start = time.perf_counter() - t0
            t0 = time.perf_counter()
            loads = client.run(_load_worker)
            t_load = time.perf_counter() - t0
            cpu0 = client.run(_cpu_seconds)
            t0, c0 = time.perf_counter(), time.process_time()
            on_dask = run(tasks, client, out=Path(tmp) / "dask")
            t_dask, c_client = time.perf_counter() - t0, time.process_time() - c0
            cpu = {w: v - cpu0[w] for w, v in client.run(_cpu_seconds).items()}
            rss = client.run(lambda: __import__("psutil").Process().memory_info().rss)
            t0 = time.perf_counter()
            for _ in range(200):
                client.submit(_noop, pure=False).result()
            round_trip = (time.perf_counter() - t0) / 200
        print(f"dask, {args.workers} workers: cluster start {t_start:.1f} s, loading cpptp and a first task on "
              f"each {t_load:.1f} s (" + ", ".join(f"{v:.1f}" for v in loads.values()) + " s in the workers); "
              f"{args.tasks} tasks in {t_dask:.1f} s = {args.tasks / t_dask:.2f} tasks/s, "
              f"{t_serial / t_dask:.2f} x serial; with the start and load "
              f"{args.tasks / (t_dask + t_start + t_load):.2f} tasks/s")
        print("dask: CPU of each worker during the batch " + ", ".join(f"{v:.1f} s ({100 * v / t_dask:.0f} %)"
                                                                  for v in cpu.values())
              + f"; of this process (client and scheduler) {c_client:.1f} s")
        print(f"tables equal (wall times aside): {_cells(serial.rows) == _cells(on_dask.rows)}")
        table = ResultTable.open(Path(tmp) / "append.csv")
        rows = serial.rows[:1]
        t0 = time.perf_counter()
        for _ in range(200):
            table.append(rows)
        append = (time.perf_counter() - t0) / 200
    print(f"serial per task: making and keying {1e3 * plan / args.tasks:.2f} ms, Dask round trip of an empty "
          f"task {1e3 * round_trip:.2f} ms, table append with fsync {1e3 * append:.2f} ms")
    print("worker RSS after the batch: " + ", ".join(f"{v / 2**20:.0f} MiB" for v in rss.values()))
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
