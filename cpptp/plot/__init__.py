"""Matplotlib figures (matplotlib is imported only here).

``phase_plane`` draws seed 002's Figs. 3 and 5: the limit curves in the
``(s, ṡ)`` plane and the optimal profile; ``normalised_motion`` the joint
speeds, accelerations (where the robot limits them) and torques over time,
each divided by its limit.  Lines are labelled by the joints' names (the
trajectory's, else the robot's: :func:`joint_labels`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import CpptpValueError

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes

    from ..cp import CPResult, PathDynamics
    from ..robots.base import Robot
    from ..trajectory import Trajectory


def _axes(ax: Axes | None, **kwargs: Any) -> Axes:
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(**kwargs)
    return ax


def torque_limit_curve(dynamics: PathDynamics) -> NDArray[np.float64]:
    """Largest ``x`` admissible under the torque rows alone (friction included), shape (N+1,)."""
    from ..cp import controllable_sets, kernels

    A, B, C, D, lo, hi = dynamics.constraint_rows()
    n = dynamics.n_dof
    cap = np.full(dynamics.n_grid, 1e12)
    rows = [np.ascontiguousarray(m[:, :n]) for m in (A, B, C, D)]
    bounds = [np.ascontiguousarray(np.broadcast_to(b[:n], (dynamics.n_grid, n))) for b in (lo, hi)]
    mvc = np.empty(dynamics.n_grid)
    controllable_sets.maximum_velocity_curve(*kernels.stack_rows(*rows, *bounds), cap, mvc)
    return mvc


def phase_plane(result: CPResult, ax: Axes | None = None, title: str | None = None) -> Axes:
    """Limit curves, MVC, controllable set and the optimal profile of a ``CPResult`` in (s, ṡ).

    Returns the matplotlib Axes.
    """
    ax = _axes(ax, figsize=(7, 4))
    pd = result.dynamics
    s = result.s
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = pd.max_joint_speed / np.abs(pd.dq)
    names = joint_labels(result.trajectory, None, pd.n_dof)
    for k in range(pd.n_dof):
        ax.plot(s, speed[:, k], ":", lw=1, label=f"speed limit {names[k]}")
    torque = torque_limit_curve(pd)
    ax.plot(s, np.sqrt(np.clip(torque, 0, None)), "--", lw=1.2, label="torque limit (with friction)")
    ax.plot(s, np.sqrt(np.clip(result.mvc, 0, None)), "k-", lw=1, alpha=0.6, label="MVC")
    upper = result.controllable[:, 1]
    if np.all(upper >= 0):
        ax.plot(s, np.sqrt(upper), "-", color="0.6", lw=1, label="controllable set (upper)")
    if result.ok:
        ax.plot(s, np.sqrt(result.x), "r-", lw=2, label=f"optimal profile, t_e = {result.duration:.4g} s")
    finite = np.sqrt(np.clip(result.mvc[result.mvc > 0], 0, None))
    top = 1.3 * finite.max() if finite.size else 1.0
    ax.set_ylim(0, top)
    ax.set_xlim(0, 1)
    ax.set_xlabel("path parameter s")
    ax.set_ylabel("path speed ds/dt [1/s]")
    if title:
        ax.set_title(title)
    ax.legend(fontsize=7, loc="best")
    return ax


def joint_labels(trajectory: Trajectory | None, robot: Robot | None, n: int) -> list[str]:
    """The ``n`` joints' names for a legend: the trajectory's, else the robot's, else ``joint 0`` ...

    Numbered from 0, as the audit's messages number them.
    """
    names: Sequence[str] | None = trajectory.joint_names if trajectory is not None else None
    if names is None and robot is not None:
        names = robot.joint_names
    return list(names) if names is not None and len(names) == n else [f"joint {k}" for k in range(n)]


def motion_panels(robot: Robot) -> tuple[str, ...]:
    """The panels :func:`normalised_motion` draws for ``robot``, top to bottom.

    ``"speed"``, ``"acceleration"`` (where ``robot.limits.max_joint_acceleration``
    is set) and ``"torque"``: create that many Axes to pass it.
    """
    if robot.limits.max_joint_acceleration is None:
        return ("speed", "torque")
    return ("speed", "acceleration", "torque")


def normalised_motion(trajectory: Trajectory, robot: Robot, dt: float = 1e-3,
                      axes: Any = None) -> Any:
    """Joint speeds, accelerations and torques over time divided by their limits (stacked Axes).

    One panel per entry of :func:`motion_panels` (``|q̇|/max_joint_speed``,
    ``|q̈|/max_joint_acceleration`` where the robot limits it, ``τ/max_torque``
    with ``τ`` recomputed by ``robot.rnea``), sampled every ``dt`` s
    (:meth:`cpptp.Trajectory.resample`: the end is held at rest).  ``axes``:
    as many Axes as panels, or None for a new figure.  Returns the Axes.

    Raises
    ------
    cpptp.errors.CpptpValueError
        ``axes`` of another count than the panels.
    """
    import matplotlib.pyplot as plt

    panels = motion_panels(robot)
    if axes is None:
        _, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7, 2.3 * len(panels)))
    axes = list(np.atleast_1d(axes))
    if len(axes) != len(panels):
        raise CpptpValueError(f"axes has {len(axes)} Axes, but normalised_motion draws {len(panels)} panels "
                              f"{list(panels)} for {robot.name}: create plot.motion_panels(robot) Axes")
    fine = trajectory.resample(dt)
    lim = robot.limits
    values = {"speed": (fine.qd, lim.max_joint_speed, "speed / limit"),
              "acceleration": (fine.qdd, lim.max_joint_acceleration, "acceleration / limit"),
              "torque": (robot.rnea_batch(fine.q, fine.qd, fine.qdd), lim.max_torque, "torque / limit")}
    names = joint_labels(trajectory, robot, robot.n_dof)
    for ax, panel in zip(axes, panels):
        value, bound, label = values[panel]
        assert bound is not None       # motion_panels draws acceleration only where it is limited
        for k in range(robot.n_dof):
            ax.plot(fine.t, value[:, k] / bound[k], label=names[k])
        ax.axhline(1, color="k", lw=0.5)
        ax.axhline(-1, color="k", lw=0.5)
        ax.set_ylabel(label)
        ax.legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    return axes
