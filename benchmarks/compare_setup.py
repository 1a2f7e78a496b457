"""Wall time of ``compare`` on a task with the PtP, OCP and hybrid OCP rows, and each row's NLP build.

Since issue 18 the plain and the hybrid OCP rows share one NLP
(``ocp.prepare``); each row's ``timing.build`` still includes it.  Run it on
two checkouts, one after the other on the same machine, to compare:

    PYTHONPATH=<checkout> python benchmarks/compare_setup.py [TASK]   (default: examples/tasks/ur5_near_singularity.toml)
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import cpptp
from cpptp.compare import compare
from cpptp.tasks import ComparisonMethod, load_task

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    task = load_task(sys.argv[1] if len(sys.argv) > 1 else ROOT / "examples" / "tasks" / "ur5_near_singularity.toml")
    t0 = time.perf_counter()
    table = compare(task, methods=[ComparisonMethod.PTP, ComparisonMethod.OCP, ComparisonMethod.OCP_HYBRID])
    wall = time.perf_counter() - t0
    print(f"cpptp from {Path(cpptp.__file__).parent}; load average {os.getloadavg()[0]:.1f}")
    print(f"compare [ptp, ocp, ocp_hybrid] on {task.name}: wall {wall:.2f} s")
    for r in table.rows:
        print(f"  {r.method.value:11s} {r.status.value:10s} t_e {r.duration:.5f} s  build {r.timing.build:6.2f} s  "
              f"total {r.timing.total:6.2f} s")


if __name__ == "__main__":
    main()
