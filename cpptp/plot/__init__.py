"""Matplotlib figures (matplotlib is imported only here).

``phase_plane`` draws seed 002's Figs. 3 and 5: the limit curves in the
``(s, ṡ)`` plane and the optimal profile; ``normalised_motion`` the joint
speeds and torques over time, each divided by its limit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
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
    for k in range(pd.n_dof):
        ax.plot(s, speed[:, k], ":", lw=1, label=f"speed limit joint {k + 1}")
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


def normalised_motion(trajectory: Trajectory, robot: Robot, dt: float = 1e-3,
                      axes: Any = None) -> Any:
    """Joint speeds and torques over time divided by their limits (two stacked Axes)."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    fine = trajectory.resample(dt)
    tau = robot.rnea_batch(fine.q, fine.qd, fine.qdd)
    for k in range(robot.n_dof):
        axes[0].plot(fine.t, fine.qd[:, k] / robot.limits.max_joint_speed[k], label=f"joint {k + 1}")
        axes[1].plot(fine.t, tau[:, k] / robot.limits.max_torque[k], label=f"joint {k + 1}")
    for ax, name in zip(axes, ("speed / limit", "torque / limit")):
        ax.axhline(1, color="k", lw=0.5)
        ax.axhline(-1, color="k", lw=0.5)
        ax.set_ylabel(name)
        ax.legend(fontsize=7, ncol=3)
    axes[1].set_xlabel("time [s]")
    return axes
