"""The files the task subcommands write under ``--out``: the trajectory files, the figures and the 3-D pages.

Each is a :data:`~cpptp.cli.output_folder.FileWriter`, a name and the
function that writes it, so that :class:`~cpptp.cli.output_folder.OutputFolder`
writes them all into its staging folder and moves them into place at once;
every one is checked (names, ``--period``) before the first is written.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import CpptpValueError
from ..trajectory_formats import column_names
from .output import CliInputError
from .output_folder import FileWriter

if TYPE_CHECKING:
    from ..robots import Robot
    from ..scene import Scene
    from ..tool_audit import ToolLimits
    from ..trajectory import Trajectory

__all__ = ["DEFAULT_PERIOD", "motion_files", "plot_motions", "motion_pages"]

#: Sampling period of the written trajectories where ``--period`` is not given, s.
DEFAULT_PERIOD = 1e-3


def motion_files(trajectory: Trajectory, stem: str, period: float) -> list[FileWriter]:
    """``stem.csv``, ``stem.json`` and ``stem.npz``: ``trajectory`` sampled at ``k · period`` s.

    The end is rounded up to a whole period and held at rest
    (:meth:`cpptp.Trajectory.resample`); the files name the joints.
    """
    if period > trajectory.duration:
        raise CliInputError(f"--period {period:g} s is longer than the {trajectory.duration:.6g} s motion of "
                            f"{stem}: its files would keep only the two ends; use --period <= "
                            f"{trajectory.duration:.6g}; nothing was written")
    try:
        sampled = trajectory.resample(period)
        column_names(sampled.n_dof, sampled.joint_names)     # a name a CSV header cannot hold: before writing
    except CpptpValueError as exc:
        raise CliInputError(f"--period {period:g}: {exc}; nothing was written") from None
    return [(f"{stem}.csv", sampled.to_csv), (f"{stem}.json", sampled.to_json), (f"{stem}.npz", sampled.to_npz)]


def plot_motions(robot: Robot, motions: Mapping[str, Trajectory], task: str,
                 tool_limits: ToolLimits | None = None, period: float | None = None) -> list[FileWriter]:
    """One figure per motion (``{name: Trajectory}``), ``<task>_<name>.png``: normalised speeds,
    accelerations and torques, jerks and torque rates where the robot limits them (at controller
    ``period`` s; None: continuous time) and the tool's motion where ``tool_limits`` sets a limit
    (:func:`cpptp.plot.normalised_motion`)."""

    def figure(name: str, trajectory: Trajectory) -> FileWriter:
        def write(path: Path) -> None:
            # a Figure of its own, not pyplot's: the command runs in a worker thread (cli.main)
            from matplotlib.figure import Figure

            from ..plot import motion_panels, normalised_motion

            panels = motion_panels(robot, tool_limits, period)
            fig = Figure(figsize=(7, 2.5 * len(panels)))
            axes = fig.subplots(len(panels), 1, sharex=True)
            normalised_motion(trajectory, robot, axes=axes, tool_limits=tool_limits, period=period)
            fig.suptitle(f"{task}, {name}: duration {trajectory.duration:.4f} s")
            fig.tight_layout()
            fig.savefig(path, format="png")

        return f"{task}_{name}.png", write

    return [figure(name, trajectory) for name, trajectory in motions.items()]


def motion_pages(robot: Robot, motions: Mapping[str, Trajectory], task: str,
                 scene: Scene | None = None) -> list[FileWriter]:
    """One 3-D page per motion, ``<task>_<name>.html``, and ``<task>_tool_paths.html`` with every tool path.

    Each page holds the robot moving, ``scene``'s obstacles (a
    :class:`cpptp.scene.Scene` or None) and the tool path, with play, pause
    and scrub controls (:func:`cpptp.viewer.motion_page`); the last shows
    every motion's tool path in one cell (:func:`cpptp.viewer.tool_paths_page`).
    """

    def page(name: str, trajectory: Trajectory) -> FileWriter:
        def write(path: Path) -> None:
            trajectory.to_html(path, robot, scene, title=f"{task}, {name}: {trajectory.duration:.4f} s")

        return f"{task}_{name}.html", write

    def tool_paths(path: Path) -> None:
        from ..viewer import tool_paths_page

        path.write_text(tool_paths_page(motions, robot, scene, title=f"{task}: the tool paths of every method"),
                        encoding="utf-8")

    return [page(name, trajectory) for name, trajectory in motions.items()] + [(f"{task}_tool_paths.html",
                                                                                tool_paths)]
