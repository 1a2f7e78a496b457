"""The jerk and torque-rate checks of :meth:`cpptp.Trajectory.audit`.

The jerk is the rate of the joint acceleration ``q̈``, the torque rate that of
the torque ``tau = rnea(q, q̇, q̈)`` (the robot's own inverse dynamics,
friction included, not the solver's torques).  The robot stands still before
and after the motion: ``q̈ = 0`` and ``tau = rnea(q, 0, 0)`` (gravity) outside
``[0, t_e]``, so a motion that starts or ends with ``q̈ ≠ 0`` steps there.

Two views, chosen by ``period``:

- ``period = T`` (a controller that reads the motion every ``T`` s): the rate
  is the difference over one period, ``(q̈(t + T) − q̈(t)) / T``, taken for
  every window ``[t, t + T]`` that starts or ends at an audit sample or on
  either side of a breakpoint (where the sup over all phases lies, since each
  jump enters or leaves a window there).  A jump ``Δq̈`` at a breakpoint counts
  as ``Δq̈ / T``, several jumps inside one period together, as a controller
  that differentiates its samples sees them.
- ``period = None`` (continuous time): the derivative itself, by finite
  differences of the trajectory's exact sampler inside each interval between
  breakpoints (never across one); a jump of ``q̈`` (or of the torque: also a
  Coulomb friction that starts, stops or reverses) is an infinite rate, so a
  motion whose acceleration jumps fails a jerk limit.  A trajectory without an
  exact sampler (a loaded file) is differentiated between its stored samples.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple, cast

import numpy as np
from numpy.typing import NDArray

from .robots.base import Robot

if TYPE_CHECKING:
    from .trajectory import Sampler, Trajectory

#: Largest finite-difference step for the derivative inside an interval, s (at most a
#: quarter of the interval): the round-off of ``q̈ ~ 10`` over it is ~1e-9 rad/s³, and
#: the mean over it differs from the derivative by ``h/2 |q⁽⁴⁾|``, ~1e-5 relative.
DERIVATIVE_STEP = 1e-6
#: A jump of ``q̈`` or ``tau`` at a breakpoint smaller than this fraction of the joint's
#: largest sampled value (plus ``JUMP_ATOL``) is round-off of a continuous motion (both
#: sides evaluated by different formulas), not a jump.
JUMP_RTOL = 1e-9
JUMP_ATOL = 1e-12

#: The names of the two checks (:attr:`cpptp.audit.LimitCheck.limit`).
JERK, TORQUE_RATE = "jerk", "torque rate"

class WorstRate(NamedTuple):
    """The worst rate of one quantity on one joint: the fields of a :class:`cpptp.audit.LimitCheck`."""

    limit: str
    joint: int
    ratio: float
    time: float
    value: float
    bound: float


#: The quantities whose rate is checked: from ``q, q̇, q̈`` (K, n) at rest or in motion.
_Quantity = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]


class RateSamples(NamedTuple):
    """The rate of one quantity at the audit's windows or differences, before the worst is taken.

    Attributes
    ----------
    limit : str
        ``"jerk"`` (rad/s³) or ``"torque rate"`` (Nm/s).
    bound : ndarray, shape (n,)
        The limit per joint.
    t : ndarray, shape (M,)
        The start of each window ``[t, t + T]`` (may be below 0 or beyond
        ``t_e``: the robot at rest there), of each finite difference, or the
        time of each jump, s; in no particular order.
    rate : ndarray, shape (M, n)
        The signed rate there.
    jump : ndarray of bool, shape (M,)
        The rows that check a jump (continuous time: at a breakpoint, at the
        start and end, at a Coulomb reversal) rather than give a rate: ``±inf``
        where it jumps, 0 where it does not (not a rate of 0 there).
    """

    limit: str
    bound: NDArray[np.float64]
    t: NDArray[np.float64]
    rate: NDArray[np.float64]
    jump: NDArray[np.bool_]


def rate_samples(trajectory: Trajectory, robot: Robot, times: NDArray[np.float64], period: float | None,
                 exact: bool) -> list[RateSamples]:
    """The jerk and torque-rate samples that :func:`rate_checks` takes the worst of (a figure draws them).

    Parameters as :func:`rate_checks`.  Returns one :class:`RateSamples` per
    rate limit the robot sets, ``"jerk"`` first; empty where neither is set.
    """
    lim = robot.limits
    wanted: list[tuple[str, NDArray[np.float64], _Quantity]] = []
    if lim.max_joint_jerk is not None:
        wanted.append((JERK, lim.max_joint_jerk, lambda q, qd, qdd: qdd))
    if lim.max_torque_rate is not None:
        wanted.append((TORQUE_RATE, lim.max_torque_rate, robot.rnea_batch))
    if not wanted:
        return []
    sampler = cast("Sampler", trajectory.sampler)     # set by Trajectory.__post_init__
    t_end = float(trajectory.t[-1])
    times = np.unique(np.clip(np.asarray(times, dtype=float), 0.0, t_end))
    q_start, q_end = trajectory.q[0], trajectory.q[-1]
    out = []
    for name, bound, quantity in wanted:
        if period is not None:
            t, rate = _windowed_rates(sampler, quantity, times, float(period), t_end, q_start, q_end)
            jumps = 0
        elif exact:
            t, rate, jumps = _derivatives(trajectory, sampler, quantity, name == TORQUE_RATE, robot, times,
                                          t_end, q_start, q_end)
        else:
            t, rate = _stored_differences(trajectory, quantity, q_start, q_end)
            jumps = 2
        jump = np.zeros(t.size, dtype=bool)
        jump[t.size - jumps:] = True
        out.append(RateSamples(name, bound, t, rate, jump))
    return out


def rate_checks(trajectory: Trajectory, robot: Robot, times: NDArray[np.float64], period: float | None,
                exact: bool) -> list[WorstRate]:
    """One :class:`WorstRate` per joint for each rate limit the robot sets (the audit's ``LimitCheck``).

    Parameters
    ----------
    trajectory : Trajectory
        The motion, ``n`` joints, ``t_e = trajectory.t[-1]``.
    robot : Robot
        Its ``limits.max_joint_jerk`` (rad/s³) and ``limits.max_torque_rate``
        (Nm/s), None where a limit is off, and its inverse dynamics.
    times : ndarray, shape (K,)
        The audit's samples in ``[0, t_e]`` (any order; breakpoint sides included), s.
    period : float or None
        Controller period ``T``, s; None: continuous time (module docstring).
    exact : bool
        Whether the sampler evaluates the motion exactly between samples.

    Returns
    -------
    list of WorstRate
        ``"jerk"`` for joints ``0 … n−1`` where a jerk limit is set, then
        ``"torque rate"`` likewise.  ``value`` is the signed rate (rad/s³, Nm/s;
        ``±inf`` for a jump in continuous time) and ``time`` the start of its
        window ``[time, time + T]`` (clipped to 0 for the step into the
        motion), or of the finite difference, or the jump's time.
    """
    t_end = float(trajectory.t[-1])
    checks = []
    for samples in rate_samples(trajectory, robot, times, period, exact):
        ratios = np.abs(samples.rate) / samples.bound
        ratios = np.where(np.isnan(ratios), np.inf, ratios)
        for k in range(samples.rate.shape[1]):
            i = int(np.argmax(ratios[:, k]))
            checks.append(WorstRate(samples.limit, k, float(ratios[i, k]),
                                    float(min(max(samples.t[i], 0.0), t_end)), float(samples.rate[i, k]),
                                    float(samples.bound[k])))
    return checks


def _values(sampler: Sampler, quantity: _Quantity, t: NDArray[np.float64], t_end: float,
            q_start: NDArray[np.float64], q_end: NDArray[np.float64]) -> NDArray[np.float64]:
    """``quantity`` at times ``t`` (M,), shape (M, n): the motion's inside ``[0, t_e]``, at rest outside."""
    inside = (t >= 0.0) & (t <= t_end)
    n = q_start.size
    out = np.empty((t.size, n))
    if inside.any():
        q, qd, qdd, _ = sampler.sample(t[inside])
        out[inside] = quantity(q, qd, qdd)
    zero = np.zeros((1, n))
    for side, q_rest in ((t < 0.0, q_start), (t > t_end, q_end)):
        if side.any():
            out[side] = quantity(q_rest[None, :], zero, zero)[0]
    return out


def _windowed_rates(sampler: Sampler, quantity: _Quantity, times: NDArray[np.float64], period: float,
                    t_end: float, q_start: NDArray[np.float64], q_end: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(f(t + T) − f(t)) / T`` for the windows that start or end at ``times``: their starts (M,) and rates (M, n).

    The window ending at a time is built from that time itself (not ``(t − T) + T``),
    so that a window ending on one side of a breakpoint stays on that side.
    """
    starts = np.concatenate([times, times - period])
    ends = np.concatenate([times + period, times])
    f0 = _values(sampler, quantity, starts, t_end, q_start, q_end)
    f1 = _values(sampler, quantity, ends, t_end, q_start, q_end)
    return starts, (f1 - f0) / period


def _derivatives(trajectory: Trajectory, sampler: Sampler, quantity: _Quantity, coulomb_steps: bool,
                 robot: Robot, times: NDArray[np.float64], t_end: float, q_start: NDArray[np.float64],
                 q_end: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """The derivative at ``times`` inside the sampler's intervals, and ±inf at every jump (continuous time):
    times (M,), rates (M, n) and the count of jump rows, which come last.

    One-sided differences (forward where the interval leaves room, else
    backward) over a step of at most :data:`DERIVATIVE_STEP` and a quarter of
    the interval, so that none crosses a breakpoint: the mean rate over that
    step, never beyond the largest rate within it (a higher-order stencil
    overshoots where the jerk itself switches between samples).  The jumps: at each
    breakpoint (the right limit against the left one), at the start and the end
    (against rest), and, for the torque (``coulomb_steps``), wherever a joint with
    Coulomb friction changes the sign of its speed between two samples; the
    friction torque is kept out of the differences (it is constant in between).
    """
    breaks = getattr(sampler, "breakpoints", None)
    b = np.array([0.0, t_end]) if breaks is None else np.unique(np.clip(np.asarray(breaks, dtype=float), 0.0, t_end))
    if b[0] > 0.0:
        b = np.insert(b, 0, 0.0)
    if b[-1] < t_end:
        b = np.append(b, t_end)
    coulomb = robot.friction.coulomb if coulomb_steps else np.zeros(trajectory.n_dof)

    def smooth(q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64]) -> NDArray[np.float64]:
        return quantity(q, qd, qdd) - coulomb * np.sign(qd)

    i = np.clip(np.searchsorted(b, times, side="right") - 1, 0, b.size - 2)
    left, right = b[i], b[i + 1]
    h = np.minimum(DERIVATIVE_STEP, 0.25 * (right - left))
    forward = times + h < right
    sign = np.where(forward, 1.0, -1.0)
    usable = h > 0.0
    t0, hs = times[usable], (sign * h)[usable]
    f0, f1 = (_values(sampler, smooth, t0 + j * hs, t_end, q_start, q_end) for j in range(2))
    rate = (f1 - f0) / hs[:, None]
    jump_t, jump_rate = _jumps(sampler, quantity, b, t_end, q_start, q_end, coulomb, times)
    return np.concatenate([t0, jump_t]), np.vstack([rate, jump_rate]), jump_t.size


def _jumps(sampler: Sampler, quantity: _Quantity, b: NDArray[np.float64], t_end: float,
           q_start: NDArray[np.float64], q_end: NDArray[np.float64], coulomb: NDArray[np.float64],
           times: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``±inf`` where ``quantity`` jumps (beyond round-off): times (J,) and rates (J, n), 0 where it does not."""
    right_side = _values(sampler, quantity, b, t_end, q_start, q_end)          # b_M: at rest after the end
    right_side[-1] = quantity(q_end[None, :], np.zeros((1, q_end.size)), np.zeros((1, q_end.size)))[0]
    before = np.nextafter(b, -np.inf)
    left_side = _values(sampler, quantity, before, t_end, q_start, q_end)      # b_0: at rest before the start
    left_side[-1] = _values(sampler, quantity, b[-1:], t_end, q_start, q_end)[0]   # the motion at t_e
    step = right_side - left_side
    scale = np.max(np.abs(np.vstack([right_side, left_side])), axis=0)
    jumped = np.abs(step) > JUMP_RTOL * scale + JUMP_ATOL
    rate = np.where(jumped, np.copysign(np.inf, step), 0.0)
    if not coulomb.any():
        return b, rate
    # a Coulomb friction steps by r where the speed leaves zero, reaches it or reverses
    _, qd, _, _ = sampler.sample(times)
    flips = (np.sign(qd[:-1]) != np.sign(qd[1:])) & (coulomb > 0.0)[None, :]
    flips = np.vstack([flips, np.zeros((1, qd.shape[1]), dtype=bool)])
    return np.concatenate([b, times]), np.vstack([rate, np.where(flips, np.inf, 0.0)])


def _stored_differences(trajectory: Trajectory, quantity: _Quantity, q_start: NDArray[np.float64],
                        q_end: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The rate between stored samples (the derivative of their linear interpolation), and ±inf
    for a step from or to rest at the ends: times (K+1,) and rates (K+1, n), the two end checks last."""
    t = trajectory.t
    f = quantity(trajectory.q, trajectory.qd, trajectory.qdd)
    zero = np.zeros((1, q_start.size))
    rest = np.vstack([quantity(q_start[None, :], zero, zero), quantity(q_end[None, :], zero, zero)])
    ends = np.vstack([f[0] - rest[0], rest[1] - f[-1]])
    scale = np.max(np.abs(f), axis=0)
    end_rate = np.where(np.abs(ends) > JUMP_RTOL * scale + JUMP_ATOL, np.copysign(np.inf, ends), 0.0)
    inner = np.diff(f, axis=0) / np.diff(t)[:, None]
    return np.concatenate([t[:-1], [t[0], t[-1]]]), np.vstack([inner, end_rate])


#: Sampling period of :func:`worst_rate`, s: the audit's default ``dt``.
CHECK_DT = 1e-3
#: Relative excess over a rate limit that :func:`rate_refusal` lets pass (the audit's default tolerance).
RATE_TOLERANCE = 1e-6


def worst_rate(trajectory: Trajectory, robot: Robot, period: float | None, exact: bool = True) -> WorstRate | None:
    """The largest ratio of the robot's jerk and torque-rate checks on ``trajectory``, None where neither is set.

    Samples as :meth:`cpptp.Trajectory.audit` at ``dt = CHECK_DT``: every
    ``CHECK_DT`` and both sides of each breakpoint of the sampler.
    """
    lim = robot.limits
    if lim.max_joint_jerk is None and lim.max_torque_rate is None:
        return None
    t_end = float(trajectory.t[-1])
    if period is None and exact:
        # in continuous time a step from or to rest settles it (every DP profile starts
        # with s̈ > 0): four evaluations instead of the whole check
        step = _end_step(trajectory, robot, t_end)
        if step is not None:
            return step
    times = np.append(CHECK_DT * np.arange(int(np.floor(t_end / CHECK_DT)) + 1), t_end)
    breaks = getattr(trajectory.sampler, "breakpoints", None)
    if breaks is not None:
        b = np.asarray(breaks, dtype=float).ravel()
        times = np.concatenate([times, b, np.nextafter(b, -np.inf)])
    checks = rate_checks(trajectory, robot, times, period, exact)
    return max(checks, key=lambda c: c.ratio)


def _end_step(trajectory: Trajectory, robot: Robot, t_end: float) -> WorstRate | None:
    """The first joint whose ``q̈`` (or torque, where a torque-rate limit is set) steps at the start or the
    end of the motion (an infinite rate in continuous time), None where none does."""
    lim = robot.limits
    sampler = cast("Sampler", trajectory.sampler)     # set by Trajectory.__post_init__
    q, qd, qdd, _ = sampler.sample(np.array([0.0, t_end]))
    rest_q = np.vstack([trajectory.q[0], trajectory.q[-1]])
    zero = np.zeros_like(rest_q)
    pairs: list[tuple[str, NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.float64]]] = [
        (JERK, lim.max_joint_jerk, qdd, zero)]
    if lim.max_torque_rate is not None:
        pairs.append((TORQUE_RATE, lim.max_torque_rate, robot.rnea_batch(q, qd, qdd),
                      robot.rnea_batch(rest_q, zero, zero)))
    for name, bound, moving, resting in pairs:
        if bound is None:
            continue
        step = moving - resting
        scale = np.maximum(np.abs(moving), np.abs(resting)).max(axis=0)
        jumped = np.abs(step) > JUMP_RTOL * scale + JUMP_ATOL
        if jumped.any():
            i, k = (int(v) for v in np.argwhere(jumped)[0])
            return WorstRate(name, k, float("inf"), (0.0, t_end)[i], float(np.copysign(np.inf, step[i, k])),
                             float(bound[k]))
    return None


def rate_refusal(trajectory: Trajectory, robot: Robot, period: float | None, solver: str) -> str | None:
    """Why ``trajectory`` fails the robot's jerk or torque-rate limit, in one sentence; None where it does not.

    ``solver`` names what produced it (for the hint that it does not plan with these limits).
    """
    worst = worst_rate(trajectory, robot, period)
    if worst is None or worst.ratio <= 1.0 + RATE_TOLERANCE:
        return None
    name = robot.joint_names[worst.joint]
    unit, key = ("rad/s³", "max_joint_jerk") if worst.limit == JERK else ("Nm/s", "max_torque_rate")
    seen = ("in continuous time (a jump of the acceleration or torque is an infinite rate; give a controller "
            "period to see it as one)" if period is None else f"at a controller period of {period:g} s")
    size = "a jump" if np.isinf(worst.ratio) else f"{worst.ratio:.4g} x the limit"
    return (f"the motion passes the {worst.limit} limit of joint {worst.joint} ({name!r}): {size} "
            f"({worst.value:.6g} {unit} against {key} = {worst.bound:g}) at t = {worst.time:.6g} s, {seen}; "
            f"{solver} does not plan with jerk or torque-rate limits (a robot loaded with {key}=None "
            f"has no such limit)")
