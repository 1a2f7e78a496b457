"""Matplotlib figures (matplotlib is imported only here).

``phase_plane`` draws seed 002's Figs. 3 and 5: the limit curves in the
``(s, ṡ)`` plane and the optimal profile; ``normalised_motion`` the joint
speeds, accelerations (where the robot limits them), torques, jerks and
torque rates (where limited) and the tool's motion (where tool limits are
given) over time, each divided by its limit.  Lines are labelled by the joints' names (the
trajectory's, else the robot's: :func:`joint_labels`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from .. import validation as check
from ..audit import reversal_subsamples
from ..errors import CpptpValueError
from ..rate_audit import JERK, RateSamples, rate_samples
from ..tool_audit import TOOL_CHECKS, ToolLimits, check_tool_limits, tool_kinematics, tool_motion
from ..samplers import LinearSampler

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes

    from ..cp import CPResult, PathDynamics
    from ..robots.base import Robot, ToolKinematics
    from ..trajectory import Sampler, Trajectory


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


#: The y-axis label of each panel of :func:`normalised_motion`: its share of the limit.
PANEL_LABELS = {"speed": "speed / limit", "acceleration": "acceleration / limit", "torque": "torque / limit",
                "jerk": "|jerk| / limit", "torque rate": "|torque rate| / limit", "tool": "tool / limit"}


def motion_panels(robot: Robot, tool_limits: ToolLimits | None = None, period: float | None = None
                  ) -> tuple[str, ...]:
    """The panels :func:`normalised_motion` draws for ``robot``, top to bottom.

    ``"speed"``, ``"acceleration"`` (where ``robot.limits.max_joint_acceleration``
    is set), ``"torque"``, ``"jerk"`` (where ``max_joint_jerk`` is set),
    ``"torque rate"`` (where ``max_torque_rate`` is set) and ``"tool"``
    (where ``tool_limits`` sets a limit): create that many Axes to pass it.
    ``period`` (s) does not change the panels; it is taken, and checked, so
    that both functions take the same keywords.

    Raises
    ------
    cpptp.errors.CpptpValueError
        ``tool_limits`` that is not None or a :class:`cpptp.cp.ToolLimits`, a non-positive ``period``.
    """
    tool_limits = check_tool_limits("tool_limits", tool_limits)
    check.positive("period", period, allow_none=True, unit="s")
    lim = robot.limits
    panels = ["speed"]
    if lim.max_joint_acceleration is not None:
        panels.append("acceleration")
    panels.append("torque")
    if lim.max_joint_jerk is not None:
        panels.append("jerk")
    if lim.max_torque_rate is not None:
        panels.append("torque rate")
    if tool_limits is not None and tool_limits.any:
        panels.append("tool")
    return tuple(panels)


def normalised_motion(trajectory: Trajectory, robot: Robot, dt: float = 1e-3, axes: Any = None,
                      tool_limits: ToolLimits | None = None, period: float | None = None) -> Any:
    """Joint speeds, accelerations, torques, their rates and the tool's motion over time, each divided by its limit.

    One panel per entry of :func:`motion_panels`, its y axis the share of the
    limit (dashed at 1): ``q̇/max_joint_speed``, ``q̈/max_joint_acceleration``,
    ``τ/max_torque`` (``τ`` recomputed by ``robot.rnea``, signed, dashed at
    ±1), ``|q⃛|/max_joint_jerk`` and ``|τ̇|/max_torque_rate`` (as the audit
    computes them: :func:`cpptp.rate_audit.rate_samples`), and the tool's
    ``|v|/max_speed``, ``|ω|/max_angular_speed`` and ``|a|/max_acceleration``
    (:func:`cpptp.tool_audit.tool_motion`), whichever are set.  Sampled where
    :meth:`cpptp.Trajectory.audit` samples at ``dt``: every ``dt`` s
    (:meth:`cpptp.Trajectory.resample`: the end is held at rest), both sides of
    each breakpoint and more where a joint with Coulomb friction reverses; so
    each curve's maximum is the audit's ratio for that limit and joint.

    Parameters
    ----------
    trajectory : Trajectory
        The motion, ``n`` joints.
    robot : Robot
        Its limits and inverse dynamics, ``n`` joints.
    dt : float
        Sampling period, s.
    axes : sequence of Axes, optional
        As many as panels; None: a new figure.
    tool_limits : cpptp.cp.ToolLimits, optional
        The tool limits to draw (its frame: None for the robot's tool frame).
    period : float, optional
        Controller period ``T`` of the rates, s: the change of ``q̈`` and ``τ``
        over each window of one period (a jump ``Δq̈`` is ``Δq̈ / T``).  None:
        the derivative in continuous time, where a jump is an infinite rate:
        the panel draws the rates between the jumps and says how many there are.

    Returns
    -------
    list of Axes

    Raises
    ------
    cpptp.errors.CpptpValueError
        ``axes`` of another count than the panels, ``tool_limits`` of
        another type, a frame the robot does not have, a non-positive ``period``.
    """
    import matplotlib.pyplot as plt

    panels = motion_panels(robot, tool_limits, period)
    # a frame the robot lacks: refused before any drawing
    kinematics = None if tool_limits is None else tool_kinematics(robot, tool_limits)
    if axes is None:
        _, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7, 2.3 * len(panels)))
    axes = list(np.atleast_1d(axes))
    if len(axes) != len(panels):
        raise CpptpValueError(f"axes has {len(axes)} Axes, but normalised_motion draws {len(panels)} panels "
                              f"{list(panels)} for {robot.name}: create plot.motion_panels(robot, tool_limits) "
                              f"Axes")
    exact = not isinstance(trajectory.sampler, LinearSampler)
    t, q, qd, qdd = _audit_states(trajectory, robot, dt, exact)
    names = joint_labels(trajectory, robot, robot.n_dof)
    lim = robot.limits
    signed = {"speed": (qd, lim.max_joint_speed), "acceleration": (qdd, lim.max_joint_acceleration),
              "torque": (robot.rnea_batch(q, qd, qdd), lim.max_torque)}
    rates = {r.limit: r for r in rate_samples(trajectory, robot, t, period, exact)}
    for ax, panel in zip(axes, panels):
        if panel in signed:
            value, bound = signed[panel]
            assert bound is not None       # motion_panels draws acceleration only where it is limited
            for k in range(robot.n_dof):
                ax.plot(t, value[:, k] / bound[k], label=names[k])
            ax.axhline(-1, color="k", lw=0.7, ls="--")
        elif panel == "tool":
            _tool_panel(ax, kinematics, tool_limits, t, q, qd, qdd)
        else:
            _rate_panel(ax, rates[panel], names, float(trajectory.t[-1]), period)
        ax.axhline(1, color="k", lw=0.7, ls="--")
        ax.set_ylabel(PANEL_LABELS[panel])
        ax.legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    return axes


def _audit_states(trajectory: Trajectory, robot: Robot, dt: float, exact: bool
                  ) -> tuple[NDArray[np.float64], ...]:
    """The times (K,) and states ``q, q̇, q̈`` (K, n) that :meth:`cpptp.Trajectory.audit` checks at
    ``dt``, sorted in time: every ``dt``, both sides of each breakpoint, the Coulomb reversals' subsamples."""
    fine = trajectory.resample(dt)
    parts = [(fine.t, fine.q, fine.qd, fine.qdd)]
    sampler = cast("Sampler", trajectory.sampler)       # set by Trajectory.__post_init__
    breaks = getattr(sampler, "breakpoints", None)
    extra: list[NDArray[np.float64]] = []
    if breaks is not None and np.size(breaks) >= 2:
        b = np.clip(np.asarray(breaks, dtype=float).ravel(), 0.0, trajectory.t[-1])
        extra.append(np.concatenate([b[:-1], np.nextafter(b[1:], -np.inf)]))
    if exact:
        extra.append(reversal_subsamples(fine.t, fine.qd, robot.friction.coulomb))
    more = np.concatenate(extra) if extra else np.empty(0)
    if more.size:
        parts.append((more, *sampler.sample(more)[:3]))
    t, q, qd, qdd = (np.concatenate(arrays) for arrays in zip(*parts))
    order = np.argsort(t, kind="stable")
    return t[order], q[order], qd[order], qdd[order]


def _rate_panel(ax: Axes, rates: RateSamples, names: Sequence[str], t_end: float, period: float | None) -> None:
    """``|rate| / bound`` per joint, at the start of each window (clipped into ``[0, t_e]``) or difference."""
    inner = ~rates.jump
    t = np.clip(rates.t[inner], 0.0, t_end)
    order = np.argsort(t, kind="stable")
    share = np.abs(rates.rate[inner][order]) / rates.bound
    for k in range(share.shape[1]):
        ax.plot(t[order], share[:, k], label=names[k])
    jumped = rates.jump[:, None] & np.isinf(rates.rate)
    if jumped.any():
        count = int(np.count_nonzero(jumped.any(axis=1)))
        quantity = "acceleration" if rates.limit == JERK else "torque"
        times = "1 time" if count == 1 else f"{count} times"
        ax.text(0.01, 0.97, f"the {quantity} jumps at {times}: an infinite {rates.limit} in continuous time "
                f"(give a controller period)", transform=ax.transAxes, fontsize=7, va="top")
    if period is not None:
        ax.set_title(f"{rates.limit} at a controller period of {period:g} s", fontsize=8)


def _tool_panel(ax: Axes, kinematics: ToolKinematics | None, limits: ToolLimits | None, t: NDArray[np.float64],
                q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64]) -> None:
    """The tool's linear speed, angular speed and linear acceleration over their limits, those set."""
    assert limits is not None and kinematics is not None     # motion_panels draws it only where a limit is set
    motion = tool_motion(kinematics, q, qd, qdd)
    curves = (("max_speed", motion.velocity), ("max_angular_speed", motion.angular_velocity),
              ("max_acceleration", motion.acceleration))
    for field, vectors in curves:
        bound = getattr(limits, field)
        if bound is not None:
            ax.plot(t, np.linalg.norm(vectors, axis=1) / bound, label=TOOL_CHECKS[field])
