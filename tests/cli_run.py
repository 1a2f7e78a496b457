"""Running the ``cpptp`` command in a subprocess, as a user runs it, for the command's tests."""

import subprocess
import sys
from pathlib import Path

#: The shipped task files.
TASKS = Path(__file__).resolve().parents[1] / "examples" / "tasks"
SEED_TASK = TASKS / "seed_arm.toml"


def run(*args, cwd=None):
    """``python -m cpptp ARGS``: the finished process, its stdout and stderr as text."""
    return subprocess.run([sys.executable, "-m", "cpptp", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=300)
