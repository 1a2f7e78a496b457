"""Seed 002's Figs. 9–16: a PtP motion against an OCP motion, in one style.

- Fig. 9: initial and optimised tool paths in 3-D (:func:`tool_paths`);
- Fig. 10: Cardan angles of the tool along the optimised motion (:func:`cardan_angles`);
- Figs. 11–13 (PtP) and 14–16 (OCP): joint angles, joint speeds over their
  limits, torques over their limits (:func:`joint_angles`,
  :func:`normalised_speeds`, :func:`normalised_torques`).

Every function takes :class:`cpptp.Trajectory` objects, samples them at
``dt`` (1 ms) by their exact samplers and recomputes the torques with the
robot's inverse dynamics, as the audit does.  :func:`seed_figures` writes
the eight figures.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import joint_labels

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..robots.base import Robot
    from ..trajectory import Trajectory

#: Sampling period of every curve, s.
PLOT_DT = 1e-3
_JOINT_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
_METHOD_STYLES = {"initial": dict(color="0.55", ls="--"), "PtP": dict(color="tab:blue", ls="-"),
                  "OCP": dict(color="tab:red", ls="-.")}


def _new_axes(ax: Any, projection: str | None = None, figsize: tuple[float, float] = (6.4, 3.6)) -> Any:
    import matplotlib.pyplot as plt

    if ax is not None:
        return ax
    fig = plt.figure(figsize=figsize)
    return fig.add_subplot(111, projection=projection)


def _fine(trajectory: Trajectory, dt: float) -> Trajectory:
    return trajectory.resample(dt)


def _colour(k: int) -> str:
    return _JOINT_COLOURS[k % len(_JOINT_COLOURS)]


def tool_positions(robot: Robot, trajectory: Trajectory, dt: float = PLOT_DT) -> NDArray[np.float64]:
    """Tool positions along a trajectory, shape ``(K, 3)`` (m)."""
    fine = _fine(trajectory, dt)
    return np.array([robot.forward_kinematics(q)[0] for q in fine.q])


def tool_paths(robot: Robot, trajectories: Mapping[str, Trajectory], ax: Any = None, dt: float = PLOT_DT,
               title: str | None = None) -> Any:
    """Fig. 9: the tool paths of several motions in 3-D (``{label: Trajectory}``), start and goal marked."""
    ax = _new_axes(ax, projection="3d", figsize=(6.0, 5.0))
    for label, traj in trajectories.items():
        p = tool_positions(robot, traj, dt)
        style = _METHOD_STYLES.get(label.split()[0], {})
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.8, label=label, **style)
    first = next(iter(trajectories.values()))
    p = tool_positions(robot, first, dt)
    ax.scatter(*p[0], color="k", marker="o", s=25, label="start")
    ax.scatter(*p[-1], color="k", marker="s", s=25, label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title or "tool path")
    ax.legend(fontsize=7)
    return ax


def cardan_angles(robot: Robot, trajectory: Trajectory, ax: Axes | None = None, dt: float = PLOT_DT,
                  title: str | None = None) -> Axes:
    """Fig. 10: the tool's Cardan angles ``(α, β, γ)`` over time (``R = Rx Ry Rz``), rad."""
    ax = _new_axes(ax)
    fine = _fine(trajectory, dt)
    ang = np.array([robot.pose(q)[3:6] for q in fine.q])
    ang = np.unwrap(ang, axis=0)
    for k, name in enumerate(("α", "β", "γ")):
        ax.plot(fine.t, ang[:, k], color=_colour(k), label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("Cardan angle [rad]")
    ax.set_title(title or "tool orientation")
    ax.legend(fontsize=7, ncol=3)
    return ax


def joint_angles(trajectory: Trajectory, ax: Axes | None = None, dt: float = PLOT_DT,
                 title: str | None = None) -> Axes:
    """Figs. 11 and 14: joint angles over time, rad."""
    ax = _new_axes(ax)
    fine = _fine(trajectory, dt)
    names = joint_labels(trajectory, None, fine.n_dof)
    for k in range(fine.n_dof):
        ax.plot(fine.t, fine.q[:, k], color=_colour(k), label=names[k])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint angle [rad]")
    ax.set_title(title or "joint angles")
    ax.legend(fontsize=7, ncol=3)
    return ax


def _limit_lines(ax: Axes) -> None:
    for y in (-1.0, 1.0):
        ax.axhline(y, color="k", lw=0.6)
    ax.set_ylim(-1.15, 1.15)


def normalised_speeds(robot: Robot, trajectory: Trajectory, ax: Axes | None = None, dt: float = PLOT_DT,
                      title: str | None = None) -> Axes:
    """Figs. 12 and 15: ``q̇_k / q̇_max,k`` over time."""
    ax = _new_axes(ax)
    fine = _fine(trajectory, dt)
    vmax = robot.limits.max_joint_speed
    names = joint_labels(trajectory, robot, fine.n_dof)
    for k in range(fine.n_dof):
        ax.plot(fine.t, fine.qd[:, k] / vmax[k], color=_colour(k), label=names[k])
    _limit_lines(ax)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint speed / limit")
    ax.set_title(title or "normalised joint speeds")
    ax.legend(fontsize=7, ncol=3)
    return ax


def normalised_torques(robot: Robot, trajectory: Trajectory, ax: Axes | None = None, dt: float = PLOT_DT,
                       title: str | None = None) -> Axes:
    """Figs. 13 and 16: ``τ_k / τ_max,k`` over time, ``τ`` recomputed by ``robot.rnea``."""
    ax = _new_axes(ax)
    fine = _fine(trajectory, dt)
    tau = np.array([robot.rnea(q, v, a) for q, v, a in zip(fine.q, fine.qd, fine.qdd)])
    tmax = robot.limits.max_torque
    names = joint_labels(trajectory, robot, fine.n_dof)
    for k in range(fine.n_dof):
        ax.plot(fine.t, tau[:, k] / tmax[k], color=_colour(k), label=names[k])
    _limit_lines(ax)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torque / limit")
    ax.set_title(title or "normalised torques")
    ax.legend(fontsize=7, ncol=3)
    return ax


def seed_figures(robot: Robot, initial: Trajectory, ptp: Trajectory, ocp: Trajectory | None,
                 folder: str | os.PathLike[str], prefix: str = "", dt: float = PLOT_DT) -> list[Path]:
    """Write seed 002's Figs. 9–16 for one task as PNG files; returns their paths.

    Parameters
    ----------
    robot : Robot
    initial, ptp, ocp : Trajectory
        The motion on the initial path, the PtP motion and the OCP motion
        (``ocp`` may be None: Figs. 14–16 are then skipped).
    folder : path
    prefix : str
        Put before every file name (e.g. the task's name and ``_``).
    """
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def save(ax: Any, name: str) -> None:
        fig = ax.figure
        fig.tight_layout()
        path = folder / f"{prefix}{name}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)

    paths = {"initial path": initial, "PtP optimised": ptp}
    if ocp is not None:
        paths["OCP"] = ocp
    save(tool_paths(robot, paths, dt=dt, title="Fig. 9: initial and optimised tool paths"), "fig09_tool_paths")
    if robot.task_dim == 6:
        save(cardan_angles(robot, ptp, dt=dt, title="Fig. 10: Cardan angles, PtP"), "fig10_cardan_angles")
    for number, label, traj in ((11, "PtP", ptp), (14, "OCP", ocp)):
        if traj is None:
            continue
        save(joint_angles(traj, dt=dt, title=f"Fig. {number}: joint angles, {label}"), f"fig{number}_joint_angles_{label.lower()}")
        save(normalised_speeds(robot, traj, dt=dt, title=f"Fig. {number + 1}: normalised joint speeds, {label}"),
             f"fig{number + 1}_speeds_{label.lower()}")
        save(normalised_torques(robot, traj, dt=dt, title=f"Fig. {number + 2}: normalised torques, {label}"),
             f"fig{number + 2}_torques_{label.lower()}")
    return written
