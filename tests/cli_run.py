"""Running the ``cpptp`` command in a subprocess, as a user runs it, for the command's tests."""

import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import pytest

#: The shipped task files.
TASKS = Path(__file__).resolve().parents[1] / "examples" / "tasks"
SEED_TASK = TASKS / "seed_arm.toml"


def run(*args, cwd=None):
    """``python -m cpptp ARGS``: the finished process, its stdout and stderr as text."""
    return subprocess.run([sys.executable, "-m", "cpptp", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


@contextmanager
def tmpfs(folder, options):
    """A tmpfs mounted at the new folder ``folder`` with ``options`` (``"size=300k"``), unmounted after.

    Skips the test where this machine lets no one mount (not root, or a container without the right).
    """
    folder.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs ({options}) here: {made.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)
