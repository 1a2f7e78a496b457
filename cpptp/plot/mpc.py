"""Figures of closed-loop runs (:mod:`cpptp.mpc`); matplotlib is imported only here.

Each function takes ``runs``: a dict ``label -> ClosedLoopResult`` (one run
is drawn per label, in the dict's order) and returns the matplotlib Axes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..mpc import ClosedLoopResult


def _axes(axes: Any, rows: int, figsize: tuple[float, float]) -> NDArray[Any]:
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(rows, 1, sharex=True, figsize=figsize)
    return np.atleast_1d(axes)


def closed_loop_states(runs: Mapping[str, ClosedLoopResult], target: NDArray[np.float64] | None = None,
                       axes: Any = None, speeds: bool = True) -> NDArray[Any]:
    """Joint positions (and speeds) of the plant over time, one line per run and joint.

    ``target``: a state ``(2n,)`` drawn as dashed lines.
    """
    first = next(iter(runs.values()))
    n = first.plant.n_dof
    axes = _axes(axes, 2 if speeds else 1, (8, 6 if speeds else 3.5))
    styles = ["-", "--", ":", "-."]
    names = first.plant.joint_names
    for i, (label, run) in enumerate(runs.items()):
        ls = styles[i % len(styles)]
        for k in range(n):
            axes[0].plot(run.t, run.x[:, k], ls, color=f"C{k}", lw=1.2, label=f"{label}: q {names[k]}")
            if speeds:
                axes[1].plot(run.t, run.x[:, n + k], ls, color=f"C{k}", lw=1.2, label=f"{label}: q̇ {names[k]}")
    if target is not None:
        for k in range(n):
            axes[0].axhline(target[k], color="k", lw=0.6, ls="--")
    axes[0].set_ylabel("joint angle [rad]")
    if speeds:
        axes[1].set_ylabel("joint speed [rad/s]")
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.legend(fontsize=7, ncol=2)
        ax.grid(alpha=0.3)
    return axes


def closed_loop_torques(runs: Mapping[str, ClosedLoopResult], axes: Any = None) -> NDArray[Any]:
    """Applied (held) torques over time, one panel per joint."""
    first = next(iter(runs.values()))
    n = first.plant.n_dof
    axes = _axes(axes, n, (8, 2.5 * n))
    for label, run in runs.items():
        for k in range(n):
            axes[k].step(run.t[:-1], run.u[:, k], where="post", lw=1.0, label=label)
    for k in range(n):
        lim = first.plant.limits.max_torque[k]
        axes[k].axhline(lim, color="k", lw=0.5)
        axes[k].axhline(-lim, color="k", lw=0.5)
        axes[k].set_ylabel(f"u {first.plant.joint_names[k]} [Nm]")
        axes[k].legend(fontsize=7)
        axes[k].grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return axes


def value_decrease(run: ClosedLoopResult, axes: Any = None) -> NDArray[Any]:
    """``V_N`` along a run (log scale) and the decrease ``V_N(x_{k+1}) − V_N(x_k)`` against ``−l(x_k, u_k)``."""
    axes = _axes(axes, 2, (8, 6))
    ok = np.isfinite(run.value)
    axes[0].semilogy(run.t[:-1][ok], run.value[ok], "C0-", lw=1.2, label="V_N(x_k)")
    axes[0].semilogy(run.t[:-1], run.stage_cost, "C1--", lw=1.0, label="l(x_k, u_k)")
    axes[0].set_ylabel("cost")
    dec = run.value_decrease()
    tk = run.t[:-2]
    axes[1].plot(tk, dec.excess, "C0.", ms=3, label="V_N(x_{k+1}) − V_N(x_k) + l(x_k, u_k)")
    axes[1].plot(tk, dec.tolerance, "k-", lw=0.8, label="tolerance (solver accuracy)")
    axes[1].set_yscale("symlog", linthresh=1e-9)
    axes[1].set_ylabel("decrease excess (≤ 0: holds)")
    axes[1].set_title(f"decrease {'holds' if dec.ok else 'fails'}: "
                      f"largest excess − tolerance {dec.worst:.2e}", fontsize=9)
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    return axes


def tracking_error(runs: Mapping[str, ClosedLoopResult], ax: Axes | None = None) -> Axes:
    """Largest joint-position error ``max_k |q_k − q_ref,k|`` over time, one line per run (log scale)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 3.5))
    for label, run in runs.items():
        n = run.plant.n_dof
        ax.semilogy(run.t, np.abs(run.error[:, :n]).max(axis=1), lw=1.2, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("max |q − q_ref| [rad]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return ax
