"""``python tests/cli_hooks.py HOOK MARKER -- ARGS``: the ``cpptp`` command with a hook, for the interrupt tests.

HOOK names where the run signals that it got there, by creating the file
MARKER, before it goes on: ``ipopt`` at the start of every IPOPT call, ``dp`` of every DP solve of a PtP search,
``write`` at the start of each file written into the staging folder, which
then takes a second (so that a signal arrives while the files are written).
The test sends SIGINT once MARKER exists.
"""

import sys
import time
from pathlib import Path


def main() -> None:
    hook, marker = sys.argv[1], Path(sys.argv[2])
    args = sys.argv[sys.argv.index("--") + 1:]
    if hook == "ipopt":
        from cpptp.ocp.solver import PreparedOCP

        original = PreparedOCP._ipopt

        def ipopt(self, *a, **k):
            marker.touch()
            return original(self, *a, **k)

        PreparedOCP._ipopt = ipopt
    elif hook == "dp":
        from cpptp.ptp import problem

        original_solve = problem.cp_solve

        def cp_solve(*a, **k):
            marker.touch()
            return original_solve(*a, **k)

        problem.cp_solve = cp_solve
    elif hook == "write":
        from cpptp.cli import output_folder

        original_write = output_folder._Staging.write

        def write(self, name, writer):
            marker.touch()
            time.sleep(1.0)
            return original_write(self, name, writer)

        output_folder._Staging.write = write
    else:
        raise SystemExit(f"unknown hook {hook!r}")
    from cpptp.cli import run_command

    sys.argv = ["cpptp", *args]
    run_command()


if __name__ == "__main__":
    main()
