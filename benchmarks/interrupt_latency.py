"""How long ``cpptp`` takes to stop after Ctrl-C: SIGINT at given times into a run, then the exit.

Starts ``python -m cpptp ARGS`` for each delay, sends SIGINT after it, and
prints the exit code and the seconds from the signal to the exit (the
command's promise: 130 within a second, nothing left under ``--out``).

    PYTHONPATH=$PWD python benchmarks/interrupt_latency.py --delays 2 6 10 -- ocp examples/tasks/ur5_near_singularity.toml --out /tmp/out
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--delays", type=float, nargs="+", default=[2.0, 6.0, 10.0], help="s after the start")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- then the cpptp arguments")
    args = parser.parse_args()
    command = [a for a in args.command if a != "--"]
    for delay in args.delays:
        proc = subprocess.Popen([sys.executable, "-m", "cpptp", *command], stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        if proc.poll() is not None:
            print(f"SIGINT at {delay:g} s: the run had already ended (exit {proc.returncode})")
            continue
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        last = err.strip().splitlines()[-1] if err.strip() else ""
        print(f"SIGINT at {delay:g} s: exit {proc.returncode} after {time.monotonic() - sent:.2f} s  ({last})")
    print(f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
