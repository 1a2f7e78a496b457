"""Peak memory of reading trajectory files, per byte: the constants of the readers' size guards.

``Trajectory.load`` refuses a file before reading it when the memory its
reading would take (``cpptp.trajectory_files.JSON_BYTES_PER_FILE_BYTE`` and
``CSV_BYTES_PER_FILE_BYTE`` per byte of the file, ``NPZ_BYTES_PER_ARRAY_BYTE``
per byte of the arrays its members declare, as float64) exceeds
``cpptp.memory.memory_guard``'s share.  The constants must lie above what is
measured here: tracemalloc's peak of ``Trajectory.load`` (reading and building
the trajectory) on files written by cpptp and on files made to take the most
memory per byte that the reader holds before it refuses them (short numbers,
empty lists and lines).  Run:

    PYTHONPATH=$PWD python benchmarks/file_memory.py
"""

from __future__ import annotations

import json
import os
import tempfile
import tracemalloc
from pathlib import Path

import numpy as np

import cpptp
from cpptp import trajectory_files as files


def peak_of_load(path: Path) -> int:
    """tracemalloc's peak of ``Trajectory.load(path)``, bytes (a refusal counts as read)."""
    tracemalloc.start()
    tracemalloc.reset_peak()
    try:
        cpptp.Trajectory.load(path)
    except cpptp.errors.TrajectoryFileError:
        pass
    _, top = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return top


def trajectory(samples: int, joints: int) -> cpptp.Trajectory:
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 2.0, samples)
    q, qd, qdd, tau = (rng.standard_normal((samples, joints)) for _ in range(4))
    return cpptp.Trajectory(t, q, qd, qdd, tau, source="benchmark")


def main() -> None:
    folder = Path(tempfile.mkdtemp())
    tr = trajectory(20000, 6)
    rows = 400000
    cases = {
        "json": {"cpptp (20000 x 6)": None,
                 "short floats [0.0, ...]": '{"t": [' + ",".join(["0.0"] * rows * 5) + "]}",
                 "small ints [0, ...]": '{"t": [' + ",".join(["0"] * rows * 5) + "]}",
                 "empty lists [[], ...]": '{"t": [' + ",".join(["[]"] * rows * 5) + "]}",
                 "empty objects [{}, ...]": '{"t": [' + ",".join(["{}"] * rows * 5) + "]}",
                 "one-float rows [[0.0], ...]": '{"t": [' + ",".join(["[0.0]"] * rows * 2) + "]}",
                 "short strings ['a', ...]": '{"t": [' + ",".join(['"a"'] * rows * 5) + "]}"},
        "csv": {"cpptp (20000 x 6)": None,
                "short rows 0,0,0,0,0": "t,q0,qd0,qdd0,tau0\n" + "0,0,0,0,0\n" * rows,
                "blank lines": "t,q0,qd0,qdd0,tau0\n" + "\n" * rows * 10,
                "rows of one-digit cells (n = 25)": "t," + ",".join(f"{k}{j}" for k in ("q", "qd", "qdd", "tau")
                                                                      for j in range(25)) + "\n"
                                                    + (",".join(["0"] * 101) + "\n") * (rows // 10)},
        "npz": {"cpptp (20000 x 6)": None, "int32 arrays (20000 x 6)": "int32"},
    }
    constant = {"json": files.JSON_BYTES_PER_FILE_BYTE, "csv": files.CSV_BYTES_PER_FILE_BYTE,
                "npz": files.NPZ_BYTES_PER_ARRAY_BYTE}
    print(f"{'format':6s} {'file':36s} {'MB':>8s} {'peak/byte':>10s} {'guard':>6s}")
    for kind, texts in cases.items():
        for label, text in texts.items():
            path = folder / f"x.{kind}"
            per = "file byte"
            if text is None:
                getattr(tr, f"to_{kind}")(path)
            elif kind == "npz":
                arrays = {k: (np.arange(20000) if k == "t" else 100 * getattr(tr, k)).astype(text)
                          for k in ("t", "q", "qd", "qdd", "tau")}
                np.savez(path, **arrays)
            else:
                path.write_text(text)
            size = os.path.getsize(path)
            if kind == "npz":
                size = sum(getattr(tr, k).size * 8 for k in ("t", "q", "qd", "qdd", "tau"))
                per = "array byte (as float64)"
            top = peak_of_load(path)
            print(f"{kind:6s} {label:36s} {size / 1e6:8.2f} {top / size:10.2f} {constant[kind]:6.1f}   per {per}")
    print(json.dumps({"python": os.sys.version.split()[0], "numpy": np.__version__}))


if __name__ == "__main__":
    main()
