"""Limits between the nodes: replay each interval under its held torque, measure, tighten.

A transcription imposes the limits at its nodes and collocation points only;
between them the held torque can carry a joint position, speed or
acceleration past its limit.  After a successful solve, :func:`solve`
replays every interval (:func:`interval_extremes`), measures the worst excess
(:func:`worst_excess`) and, where it is above ``SolverOptions.limit_tolerance``,
tightens the bounds of the state variables near it, moves the acceleration
bounds at the interval ends by what the NLP's model misses there against the
replay (:func:`tighten`), and restarts IPOPT from the solution.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..audit import reversal_subsamples
from ..errors import CpptpValueError
from ..robots.base import Robot
from .sampler import HeldControlSampler

if TYPE_CHECKING:
    from .nlp import NLP, Index
    from .solver import PreparedOCP

#: Per interval and joint ``(N, n)``: the largest and the smallest value of one quantity.
Extremes = dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]
#: The NLP's bounds by key (``"lbx"``, ``"ubx"``, ``"lbg"``, ``"ubg"``), tightened in place.
Bounds = dict[str, NDArray[np.float64]]


@dataclass(frozen=True)
class LimitRows:
    """One limit of the robot as the NLP imposes it (internal).

    ``values - center`` is compared with ``±bound``; ``index (N, n, m)`` holds
    the rows of interval ``i``'s variables in ``bounds[lo_key]`` and
    ``bounds[hi_key]``, whose entries are ``value / unit``.
    """

    name: str
    center: NDArray[np.float64]
    bound: NDArray[np.float64]
    index: Index
    lo_key: str
    hi_key: str
    unit: NDArray[np.float64]


def limit_rows(robot: Robot, nlp: NLP) -> list[LimitRows]:
    """The position, speed and acceleration limits that :func:`tighten` can act on."""
    lim = robot.limits
    n = robot.n_dof
    ones, zeros = np.ones(n), np.zeros(n)
    rows = [LimitRows("speed", zeros, np.asarray(lim.max_joint_speed, dtype=float), nlp.speed_index,
                      "lbx", "ubx", ones)]
    if lim.max_joint_acceleration is not None:
        amax = np.asarray(lim.max_joint_acceleration, dtype=float)
        if nlp.acc_index is not None:
            rows.append(LimitRows("acceleration", zeros, amax, nlp.acc_index, "lbg", "ubg", ones))
        elif nlp.acc_in_x is not None:
            rows.append(LimitRows("acceleration", zeros, amax, nlp.acc_in_x, "lbx", "ubx", nlp.acc_scale))
    if nlp.jerk_index is not None and nlp.jerk_scale is not None:
        rows.append(LimitRows(JERK, zeros, np.asarray(lim.max_joint_jerk, dtype=float), nlp.jerk_index,
                              "lbg", "ubg", nlp.jerk_scale))
    if lim.lower_position is not None:
        lo, hi = np.asarray(lim.lower_position, dtype=float), np.asarray(lim.upper_position, dtype=float)
        rows.append(LimitRows("position", 0.5 * (lo + hi), 0.5 * (hi - lo), nlp.position_index,
                              "lbx", "ubx", ones))
    return rows


def interval_extremes(prep: PreparedOCP, t_nodes: NDArray[np.float64], x_nodes: NDArray[np.float64],
                      u: NDArray[np.float64], torque_rates: NDArray[np.float64] | None = None) -> Extremes | None:
    """Per interval and joint, the largest and smallest ``q``, ``q̇`` and ``q̈`` of the held-control replay.

    With ``torque_rates (N, n)`` (the torque a state, ``u`` its value at each
    interval's start) the replay carries the torque along, and the extremes
    include ``"jerk"``: the change of ``q̈`` over each replay step divided by
    the step (the mean jerk over at most ``replay_step``), its peak refined
    by the parabola as the others, and at each interval's end the jerk there
    plus the step of ``q̈`` to the next node (or to rest after ``t_e``) over
    ``SolverOptions.period``, as a controller of that period sees it.

    Each interval is replayed from its start node under its held torque with
    ``m = max(8, h / replay_step)`` RK4 steps and (without Coulomb friction)
    each interior extremum is refined by a parabola through its neighbours.  Without Coulomb friction
    the steps are the planning model's (CasADi, all intervals at once), which
    is the robot's own dynamics (tested to 1e-9).  With Coulomb friction they
    are the robot's ``forward_dynamics`` with the exact ``sign``, as the
    sampler and ``Trajectory.audit`` see it: near zero speed of any joint it
    differs from the smoothed model by ``M⁻¹ r (sign v − tanh(v/eps))`` in
    acceleration, on every joint (docs/ocp.md).

    Returns
    -------
    dict or None
        ``{"position" | "speed" | "acceleration" (| "jerk"): (top, bottom)}``, each
        ``(N, n)``, and ``ENDS: (start, end)``, each ``(N, n)``: the replay's
        ``q̈`` at each interval's start (the node state under the held torque,
        the sampler's right limit there) and end (its left limit at the next
        node); None if the replay is not finite (the dynamics diverged).
    """
    n, big_n = prep.robot.n_dof, u.shape[0]
    dyn = prep.dyn
    assert dyn is not None                     # solved, so built
    h = float(t_nodes[1] - t_nodes[0])
    m = max(8, int(np.ceil(h / prep.options.replay_step)))
    y = np.empty((3, big_n, m + 1, n))             # q, q̇, q̈
    try:
        with np.errstate(all="ignore"):
            if dyn.has_coulomb:
                # the sampler replays the robot itself, one RK4 step of h/m between these times;
                # each interval's end is its left limit (still under its own torque)
                frac = np.arange(m + 1) / m
                t = (t_nodes[:-1, None] + h * frac[None, :])
                t[:, -1] = np.nextafter(t_nodes[1:], -np.inf)
                sampler = HeldControlSampler(prep.robot, t_nodes, x_nodes, u, max_step=h / m,
                                             torque_rates=torque_rates)
                q, qd, qdd, _ = sampler.sample(t.ravel())
                for k, z in enumerate((q, qd, qdd)):
                    y[k] = z.reshape(big_n, m + 1, n)
            else:
                step, acc = prep.replay_functions(big_n)
                x = x_nodes[:-1].T
                ut = u.T
                if torque_rates is not None:
                    # the torque rides along as a state under its held rate
                    x, ut = np.vstack([x, ut]), torque_rates.T
                for j in range(m + 1):
                    y[0, :, j, :], y[1, :, j, :] = x[:n].T, x[n:2 * n].T
                    y[2, :, j, :] = np.asarray(acc(x, ut)).T
                    if j < m:
                        x = np.asarray(step(x, ut, h / m))
    except (CpptpValueError, FloatingPointError, np.linalg.LinAlgError, OverflowError):
        return None
    if not np.all(np.isfinite(y)):
        return None
    # the exact sign(v) puts kinks and jumps into q̈, where a parabola overshoots: raw maxima there
    peak = (lambda z: z.max(axis=1)) if dyn.has_coulomb else _peak
    out = {name: (peak(y[k]), -peak(-y[k])) for k, name in enumerate(("position", "speed", "acceleration"))}
    if torque_rates is not None:
        jerk = np.diff(y[2], axis=1) / (h / m)                      # (N, m, n)
        top, bottom = peak(jerk), -peak(-jerk)
        # the replay of interval i ends a replay gap away from node i+1, so q̈ steps there (and at t_e,
        # to rest): a controller of period T sees the step over T on top of the jerk beside it
        after = np.concatenate([y[2, 1:, 0, :], np.zeros((1, n))])   # q̈ right of each interval's end
        seen = jerk[:, -1, :] + (after - y[2, :, -1, :]) / prep.options.period
        out[JERK] = (np.maximum(top, seen), np.minimum(bottom, seen))
    if dyn.has_coulomb:
        _add_reversals(out, sampler, t, y, prep.robot.friction.coulomb)
    out[ENDS] = (y[2, :, 0, :], y[2, :, -1, :])
    return out


def _add_reversals(out: Extremes, sampler: HeldControlSampler, t: NDArray[np.float64], y: NDArray[np.float64],
                   coulomb: NDArray[np.float64]) -> None:
    """Widen the extremes of ``out`` by samples inside every gap where a joint with Coulomb friction
    reverses: its friction flips there (the replay's exact ``sign``, no sticking, can flip it many
    times near rest) and a peak can be shorter than the replay's step, as in the audit
    (:func:`cpptp.audit.reversal_subsamples`, the same subdivision)."""
    big_n, samples = t.shape
    times = t.ravel()
    speeds = y[1].reshape(big_n * samples, -1)
    # gaps of one interval only: the last sample of an interval and the first of the next differ
    inside = np.ones(big_n * samples - 1, dtype=bool)
    inside[samples - 1::samples] = False
    extra = reversal_subsamples(times, speeds, coulomb, within=inside)
    if extra.size == 0:
        return
    lanes = sampler.interval(extra)
    q, qd, qdd, _ = sampler.sample(extra)
    for name, values in zip(("position", "speed", "acceleration"), (q, qd, qdd)):
        top, bottom = out[name]
        np.maximum.at(top, lanes, values)
        np.minimum.at(bottom, lanes, values)


#: Key of :func:`interval_extremes`'s replayed accelerations at both ends of each interval.
ENDS = "acceleration at interval ends"
#: Key and limit name of the jerk (torque as a state only).
JERK = "jerk"


def _peak(y: NDArray[np.float64]) -> NDArray[np.float64]:
    """Max over axis 1 of samples ``y (N, m+1, n)``, refined by a parabola at interior maxima."""
    j = np.argmax(y, axis=1)                                   # (N, n)
    best = np.take_along_axis(y, j[:, None, :], axis=1)[:, 0, :]
    inner = (j > 0) & (j < y.shape[1] - 1)
    jm, jp = np.clip(j - 1, 0, None), np.clip(j + 1, None, y.shape[1] - 1)
    ym = np.take_along_axis(y, jm[:, None, :], axis=1)[:, 0, :]
    yp = np.take_along_axis(y, jp[:, None, :], axis=1)[:, 0, :]
    curv = 2.0 * best - ym - yp
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = best + (yp - ym) ** 2 / (8.0 * curv)
    return np.where(inner & (curv > 0), np.maximum(vertex, best), best)


def _ratios(row: LimitRows, extremes: Extremes) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    top, bottom = extremes[row.name]
    return (top - row.center) / row.bound, (row.center - bottom) / row.bound


def worst_excess(rows: list[LimitRows], extremes: Extremes) -> tuple[float, str]:
    """Largest ``|value − center| / bound`` between the nodes and where it is (0 and "" if none)."""
    worst, where = 0.0, ""
    for row in rows:
        for ratio in _ratios(row, extremes):
            i, k = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            if ratio[i, k] > worst:
                worst, where = float(ratio[i, k]), f"{row.name} of joint {k} in interval {i}"
    return worst, where


def tighten(rows: list[LimitRows], bounds: Bounds, extremes: Extremes, tol: float,
            values: Bounds | None = None) -> bool:
    """Tighten the bounds near every excess over ``1 + tol``; True if any bound changed.

    ``values`` (``{"lbx": x, "lbg": g}``, the solution's variables and
    constraint values) also moves the acceleration bounds at the interval
    ends by the replay's offset from the NLP there (:func:`_shift_end_bounds`).
    """
    shifted = {} if values is None else _shift_end_bounds(rows, bounds, extremes, values, tol)
    changed = any(idx.size for idx in shifted.values())
    for row in rows:
        lo, hi = bounds[row.lo_key], bounds[row.hi_key]
        for ratio, side in zip(_ratios(row, extremes), (+1, -1)):
            over = (ratio - (1.0 + tol)) * row.bound       # (N, n), in the limit's units
            for k in np.nonzero((over > 0).any(axis=0))[0]:
                # tighten by twice the worst excess of this joint, on every interval that comes
                # that close to the limit (so the bulge cannot just move to a neighbour)
                delta = 2.0 * over[:, k].max() + tol * row.bound[k]
                near = np.nonzero(ratio[:, k] * row.bound[k] > row.bound[k] - 2.0 * delta)[0]
                idx = row.index[near, k].ravel()
                idx = idx[lo[idx] < hi[idx]]               # leave the fixed start and goal alone
                # a bound shifted to the replay already holds it there: no margin on top
                idx = idx[~np.isin(idx, shifted.get((row.hi_key if side > 0 else row.lo_key), ()))]
                if side > 0:
                    hi[idx] = np.maximum(hi[idx] - delta / row.unit[k], lo[idx])
                else:
                    lo[idx] = np.minimum(lo[idx] + delta / row.unit[k], hi[idx])
                changed = changed or idx.size > 0
    return changed


def _shift_end_bounds(rows: list[LimitRows], bounds: Bounds, extremes: Extremes, values: Bounds,
                      tol: float) -> dict[str, Index]:
    """Move the acceleration bounds at both ends of every interval by what the NLP there misses.

    Every transcription bounds ``q̈`` at each interval's start (the node state
    under the held torque) and end, which is also what the replay computes
    there, but through the planning model: with Coulomb friction its
    ``tanh(v/eps)`` differs from the exact ``sign(v)`` of the replay by up to
    the whole friction torque at speeds near ``eps``, so the NLP's value
    ``a_nlp`` and the replay's ``a`` differ by ``m = a − a_nlp`` (0.49 rad/s²,
    1.2 % of the limit, at the start of the last interval of the UR5 ``short``
    task from the DP guess).  A bound tightened by a multiple of the excess
    then stays inactive until it has passed ``m``.  Here the bound on ``a_nlp``
    becomes ``a_max − m`` (less ``tol``) on the side ``m`` points to, where
    that is tighter than the current one: it holds the replay at its limit as
    long as ``m`` changes little from one restart to the next (the status is
    the replay's check either way), and :func:`tighten` adds no margin to a
    bound moved here.  Ends where ``|m|`` is below ``tol`` times the limit
    keep their bounds.

    Returns
    -------
    dict
        ``{bound key: indices}`` of the bounds moved (``"ubx"``, ``"lbg"``, ...).
    """
    starts, ends = extremes[ENDS]
    moved: dict[str, Index] = {}
    for row in rows:
        if row.name != "acceleration":
            continue
        lo, hi = bounds[row.lo_key], bounds[row.hi_key]
        for j, replay in ((0, starts), (1, ends)):      # index[:, :, 0] starts, [:, :, 1] ends
            idx = row.index[:, :, j]                     # (N, n)
            offset = replay - values[row.lo_key][idx] * row.unit
            # where the two agree to within tol (no Coulomb friction: round-off) nothing moves
            free = (lo[idx] < hi[idx]) & (np.abs(offset) > tol * row.bound)
            top = (row.center + row.bound * (1.0 - tol) - offset) / row.unit
            bottom = (row.center - row.bound * (1.0 - tol) - offset) / row.unit
            new_hi = np.where(free & (offset > 0), np.maximum(np.minimum(hi[idx], top), lo[idx]), hi[idx])
            new_lo = np.where(free & (offset < 0), np.minimum(np.maximum(lo[idx], bottom), new_hi), lo[idx])
            for key, new, old in ((row.hi_key, new_hi, hi[idx]), (row.lo_key, new_lo, lo[idx])):
                moved[key] = np.union1d(moved.get(key, np.empty(0, dtype=int)), idx[new != old])
            hi[idx], lo[idx] = new_hi, new_lo
    return moved
