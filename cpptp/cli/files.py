"""What the task subcommands write under ``--out``: the folder, the trajectory files and the figures.

Every target is checked before the first file is written, so that a bad name
stops the command with nothing written.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import CpptpValueError
from .output import CliInputError

if TYPE_CHECKING:
    from ..robots import Robot
    from ..trajectory import Trajectory

__all__ = ["DEFAULT_PERIOD", "FileWriter", "check_out", "out_folder", "motion_files", "write_files", "plot_motions"]

#: Sampling period of the written trajectories where ``--period`` is not given, s.
DEFAULT_PERIOD = 1e-3

#: A file to write: its path and the function that writes it there.
FileWriter = tuple[Path, Callable[[Path], None]]


def check_out(out: str | None) -> None:
    """Refuse a ``--out`` that cannot become a folder, before any work is done (None: no ``--out``)."""
    if out is None:
        return
    path = Path(out)
    while not path.exists() and path != path.parent:
        path = path.parent
    if path.exists() and not path.is_dir():
        raise CliInputError(f"--out {out!r}: {str(path)!r} is a file, not a folder")


def out_folder(out: str) -> Path:
    """The ``--out`` folder, made if missing; a path that is a file (or cannot be made) is bad input."""
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise CliInputError(f"--out {out!r} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliInputError(f"--out {out!r}: cannot make the folder: {exc.strerror}") from None
    return folder


def motion_files(trajectory: Trajectory, stem: Path, period: float) -> list[FileWriter]:
    """``stem.csv``, ``stem.json`` and ``stem.npz``: ``trajectory`` sampled every ``period`` s."""
    if period > trajectory.duration:
        raise CliInputError(f"--period {period:g} s is longer than the {trajectory.duration:.6g} s motion of "
                            f"{stem.name}: its files would keep only the two ends; use --period <= "
                            f"{trajectory.duration:.6g}; nothing was written")
    try:
        sampled = trajectory.resample(period)
    except CpptpValueError as exc:
        raise CliInputError(f"--period {period:g}: {exc}; nothing was written") from None
    return [(stem.with_suffix(".csv"), sampled.to_csv), (stem.with_suffix(".json"), sampled.to_json),
            (stem.with_suffix(".npz"), sampled.to_npz)]


def write_files(files: list[FileWriter]) -> list[str]:
    """Write every file of ``files`` after checking all their names; returns the paths written."""
    for path, _ in files:
        if path.exists() and not path.is_file():
            raise CliInputError(f"--out: {str(path)!r} exists and is not a file; nothing was written")
    for path, write in files:
        write(path)
    return [str(path) for path, _ in files]


def plot_motions(robot: Robot, motions: Mapping[str, Trajectory], out: Path, task: str) -> list[str]:
    """One figure per motion (``{name: Trajectory}``): normalised speeds and torques, ``out/<task>_<name>.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..plot import normalised_motion

    written = []
    for name, trajectory in motions.items():
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        normalised_motion(trajectory, robot, axes=axes)
        fig.suptitle(f"{task}, {name}: duration {trajectory.duration:.4f} s")
        fig.tight_layout()
        path = out / f"{task}_{name}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(str(path))
    return written
