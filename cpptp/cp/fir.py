"""The jerk- and torque-rate-limited motion of :func:`cpptp.cp.solve`: a moving average of the DP's profile in time.

With ``s(t)`` the DP's exact profile on ``[0, T]`` (piecewise-constant ``s̈``,
:class:`~cpptp.cp.ProfileSampler`), at rest before and after it (``s = 0`` for
``t < 0``, ``s = 1`` for ``t > T``), the motion is its moving average over a
window of ``w`` seconds, for ``t ∈ [0, T + w]``::

    s_w(t) = (1/w) ∫_{t−w}^{t} s(τ) dτ,          ṡ_w = (s(t) − s(t − w)) / w,
    s̈_w = (ṡ(t) − ṡ(t − w)) / w,                s⃛_w = (s̈(t) − s̈(t − w)) / w,

all exact (the integral of the DP's piecewise-quadratic ``s`` is piecewise
cubic).  ``s_w`` rises from 0 to 1, ``ṡ_w >= 0``, ``s̈_w`` is continuous (so is
``q̈ = q' s̈ + q'' ṡ²`` and the torque) and zero at both ends, and ``s⃛_w`` is
piecewise constant, switching at the DP's breakpoints and ``w`` after them.
The duration is ``T + w``.  On a straight line whose profile saturates the
acceleration and cruises for at least ``w`` between the two ramps, the window
``w = a_max / j_max`` gives the time-optimal jerk-limited S-curve exactly.

:func:`filtered_profile` chooses ``w`` from the rates of eq. (9) of
docs/theory.md (interpolated on the DP's grid, :meth:`~cpptp.cp.filtered_sampler.RateTables.ratio`), then lets
:meth:`cpptp.Trajectory.audit` judge the motion at the controller period: a
rate limit that still fails widens the window by its ratio; a speed,
acceleration, torque or tool limit that the averaging pushes over tightens
that limit of the DP by its ratio and solves it again.  A motion that still
fails after :data:`ROUNDS` is ``LIMITS_EXCEEDED`` with the limit, joint and
time named.  Rest to rest only (the padding is rest): other boundary speeds
take the NLP of :mod:`cpptp.cp.jerk`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..status import Status
from ..trajectory import Trajectory
from .filtered_sampler import BREAK_RTOL, FilteredProfileSampler, RateTables, SplicedProfileSampler
from .projection import PathDynamics

if TYPE_CHECKING:
    from ..paths.base import Path
    from ..robots.base import JointLimits, Robot
    from ..tool_audit import ToolLimits
    from .profile import ProfileSampler

#: Audits (and DP re-solves where a limit of the DP is tightened) before a motion is given up.
ROUNDS = 6
#: Relative precision of the window: the estimated ratio within this fraction under the target (or the
#: bracket this narrow); a window up to 0.1 % long costs microseconds.
WINDOW_RTOL = 1e-3
#: Fixed-point steps of the window on the estimated rates per round.
WINDOW_STEPS = 30
#: The estimated worst rate ratio the window aims at: a little below 1, for the
#: linear interpolation of eq. (9) on the DP's grid (an ``O(Δs²)`` error).
TARGET_RATIO = 1.0 - 1e-3
#: Relative margin put under a limit that the audit saw passed, per round.
TIGHTENING_MARGIN = 1e-4
#: The limits of the DP that the averaging can push over, as the audit names them.
TIGHTENED = ("speed", "acceleration", "torque", "tool speed", "tool acceleration", "tool angular speed")
#: The rate limits the window answers to.
RATES = ("jerk", "torque rate")

#: The times (s) of a motion with window ``w`` that a window's estimate looks at.
Span = Callable[[float], tuple[float, float]]
#: A join of two windows (:func:`splice`) is tried where it saves at least this fraction of the duration.
SPLICE_GAIN = 1e-4

#: Re-solves the DP with its limits times the factors given (the keys of
#: :data:`TIGHTENED`; per joint, or one for a tool limit): the DP's trajectory, or
#: ``(status, message)`` where the tightened DP found none.
Resolve = Callable[[dict[str, NDArray[np.float64]]], "Trajectory | tuple[Status, str]"]


def initial_window(pd: PathDynamics, limits: JointLimits, profile: ProfileSampler) -> float:
    """A first window, s: the time the largest step of the DP's ``q̈`` (and torque) takes at the rate limits."""
    u = np.concatenate([[0.0], profile.u, [0.0]])
    du = np.abs(np.diff(u))[:, None]
    window = 1e-6
    if limits.max_joint_jerk is not None:
        window = max(window, float(np.max(np.abs(pd.dq) * du / limits.max_joint_jerk)))
    if limits.max_torque_rate is not None:
        window = max(window, float(np.max(np.abs(pd.a) * du / limits.max_torque_rate)))
    return window


#: A step of the DP's ``s̈`` at least this fraction of its largest step starts a phase (:func:`short_phase`).
PHASE_STEP = 0.1


def short_phase(profile: ProfileSampler, window: float) -> bool:
    """Whether the DP holds an ``s̈`` for less than ``window``: two of its large steps of ``s̈`` (from rest and
    back to it included) of opposite signs closer than that (steps of one sign in a row are one change of
    phase spread over grid intervals)."""
    u = np.concatenate([[0.0], profile.u, [0.0]])
    du = np.diff(u)
    large = np.abs(du) >= PHASE_STEP * np.abs(du).max()
    starts, signs = profile.t[large], np.sign(du[large])
    turns = signs[1:] != signs[:-1]
    return bool(np.any(np.diff(starts)[turns] < window))


def ramp_window(pd: PathDynamics, limits: JointLimits, profile: ProfileSampler) -> float:
    """The window a ramp of the DP's largest ``q̈ = q' s̈`` (and ``a s̈``) from zero takes at the rate limits, s:
    the window a profile whose phases each last longer than it needs."""
    u = np.abs(np.append(profile.u, profile.u[-1]))[:, None]
    window = 1e-6
    if limits.max_joint_jerk is not None:
        window = max(window, float(np.max(np.abs(pd.dq) * u / limits.max_joint_jerk)))
    if limits.max_torque_rate is not None:
        window = max(window, float(np.max(np.abs(pd.a) * u / limits.max_torque_rate)))
    return window


def choose_window(robot: Robot, path: Path, tables: RateTables, profile: ProfileSampler, window: float,
                  target: float = TARGET_RATIO, span: Span | None = None) -> tuple[FilteredProfileSampler, float]:
    """The shortest window from ``window`` on whose estimated rate ratio ``ρ(w)`` (:meth:`~cpptp.cp.filtered_sampler.RateTables.ratio`) is at most
    ``target`` (:data:`TARGET_RATIO`; lower where the audit found the estimate short), on the times
    ``span(w)`` of the motion only where given.

    Steps ``w ← w ρ(w) / target`` first (exact in one step where the
    rates fall as ``1/w``), then bisects between the longest window found
    too short and the shortest found long enough (ramps that overlap inside
    one window do not fall as ``1/w``).  Returns the sampler of the window
    chosen and its estimated ratio (above the target where no window up to
    the motion's duration is long enough: the path's curvature alone passes a
    rate limit at the DP's speed).
    """
    def ratio_at(w: float) -> tuple[FilteredProfileSampler, float]:
        sampler = FilteredProfileSampler(robot, path, profile, w)
        return sampler, tables.ratio(sampler, None if span is None else span(w))

    short, long_enough = 0.0, None
    sampler, ratio = ratio_at(window)
    for _ in range(WINDOW_STEPS):
        if ratio <= target:
            long_enough = sampler if long_enough is None or window < long_enough.window else long_enough
            if ratio >= target * (1.0 - WINDOW_RTOL):
                break
        else:
            short = max(short, window)
        step = window * ratio / target
        if long_enough is not None and not (short < step < long_enough.window):
            step = 0.5 * (short + long_enough.window)
        elif long_enough is None and step <= short:
            step = 2.0 * short
        if long_enough is not None and long_enough.window - short <= WINDOW_RTOL * long_enough.window:
            break
        if step > 10.0 * profile.duration + 1.0:
            break
        window = step
        sampler, ratio = ratio_at(window)
    if long_enough is None:
        return sampler, ratio
    return long_enough, tables.ratio(long_enough, None if span is None else span(long_enough.window))


#: Golden-section steps per scale factor of :func:`slower_phases`.
SCALE_STEPS = 10
#: Sweeps over the two factors (coordinate descent: the optimum of a short move lowers both).
SWEEPS = 2
#: Smallest scale factor it tries.
SMALLEST_SCALE = 0.02
#: :func:`slower_phases` runs only where the window is longer than this fraction of the DP's duration:
#: the DP's ``T`` is at most the jerk-limited optimum, so ``T + w`` is then within this fraction of it anyway.
SEARCH_FRACTION = 0.03
#: A window this much longer than the one a single step of ``q̈`` needs means ramps overlap.
OVERLAP = 1.01


def slower_phases(robot: Robot, path: Path, pd: PathDynamics, tables: RateTables, resolve: Resolve,
                  scale: dict[str, NDArray[np.float64]], sampler: FilteredProfileSampler
                  ) -> tuple[FilteredProfileSampler, dict[str, NDArray[np.float64]]]:
    """Where the DP's phases are shorter than the window, a DP with lower acceleration, then speed, limits
    whose average is shorter: ``T_DP(σ) + w(σ)`` minimised by golden sections in ``σ``.

    The moving average is the time-optimal S-curve of a straight line where
    each phase of the DP's profile lasts at least ``w``; a short move's
    optimum ramps its acceleration up and down without holding it (or never
    cruises), which is the average of a DP whose acceleration (or speed)
    limit is lowered until its phases last ``w``.  The factor ``σ`` scales the
    acceleration and torque limits together (first), then the speed limits;
    the estimate of :meth:`~cpptp.cp.filtered_sampler.RateTables.ratio` picks each window, the audit of
    :func:`filtered_profile` judges the one chosen.
    """
    best, best_scale = sampler, scale

    def duration(trial: dict[str, NDArray[np.float64]]) -> tuple[float, FilteredProfileSampler | None]:
        again = resolve(trial)
        if not isinstance(again, Trajectory):
            return np.inf, None
        found, ratio = choose_window(robot, path, tables, again.sampler, initial_window(   # type: ignore[arg-type]
            pd, robot.limits, again.sampler))           # type: ignore[arg-type]
        return (found.duration, found) if ratio <= 1.0 else (np.inf, None)

    for keys in (("acceleration", "torque"), ("speed",)) * SWEEPS:
        def trial(sigma: float) -> dict[str, NDArray[np.float64]]:
            out = dict(best_scale)
            for key in keys:
                out[key] = best_scale[key] * sigma
            return out

        lo, hi = np.log(SMALLEST_SCALE), 0.0
        golden = (np.sqrt(5.0) - 1.0) / 2.0
        a, b = hi - golden * (hi - lo), lo + golden * (hi - lo)
        fa, sa = duration(trial(float(np.exp(a))))
        fb, sb = duration(trial(float(np.exp(b))))
        for _ in range(SCALE_STEPS):
            if fa <= fb:
                hi, b, fb, sb = b, a, fa, sa
                a = hi - golden * (hi - lo)
                fa, sa = duration(trial(float(np.exp(a))))
            else:
                lo, a, fa, sa = a, b, fb, sb
                b = lo + golden * (hi - lo)
                fb, sb = duration(trial(float(np.exp(b))))
        for f, s, x in ((fa, sa, a), (fb, sb, b)):
            if s is not None and f < best.duration:
                best, best_scale = s, trial(float(np.exp(x)))
    return best, best_scale


def splice(robot: Robot, path: Path, tables: RateTables, found: FilteredProfileSampler, aim: float,
           period: float | None, tool_limits: ToolLimits | None) -> tuple[SplicedProfileSampler, Trajectory] | None:
    """The average ``found`` with a shorter window before or after the DP's longest cruise, where that saves time.

    One window serves every step of ``s̈``, so the largest step (a torque step
    where the torque rate binds, often in the braking half) sets it for all.
    Where the DP cruises (``s̈ = 0``) for longer than both windows, the two
    halves are averaged apart, each with the shortest window its own steps
    allow (:class:`~cpptp.cp.filtered_sampler.SplicedProfileSampler`), and
    joined in the middle of the cruise.  Returned with its trajectory where
    it saves :data:`SPLICE_GAIN` of the duration and passes the audit; else None.
    """
    profile = found.profile
    u = np.abs(profile.u)
    cruising = np.flatnonzero(u <= BREAK_RTOL * max(float(u.max()), 1e-300))
    if cruising.size == 0:
        return None
    runs = np.split(cruising, np.flatnonzero(np.diff(cruising) > 1) + 1)
    run = max(runs, key=lambda r: profile.t[r[-1] + 1] - profile.t[r[0]])
    c0, c1 = float(profile.t[run[0]]), float(profile.t[run[-1] + 1])
    middle = 0.5 * (c0 + c1)
    w = found.window
    first, _ = choose_window(robot, path, tables, profile, w, aim, lambda v: (0.0, middle + v / 2))
    second, _ = choose_window(robot, path, tables, profile, w, aim, lambda v: (middle + v / 2, np.inf))
    if max(first.window, second.window) >= c1 - c0 or \
            w - 0.5 * (first.window + second.window) < SPLICE_GAIN * found.duration:
        return None
    spliced = SplicedProfileSampler(first, second, middle + first.window / 2)
    times = np.linspace(0.0, spliced.duration, 2 * (profile.t.size - 1) + 1)
    trajectory = Trajectory(times, *spliced.sample(times), source="dp_filtered", sampler=spliced,
                            joint_names=robot.joint_names, robot_name=robot.name)
    if not trajectory.audit(robot, period=period, tool_limits=tool_limits).ok:
        return None
    return spliced, trajectory


@dataclass(frozen=True)
class FilteredProfile:
    """What :func:`filtered_profile` found: a status, a sentence and the motion (None where the DP found none)."""

    status: Status
    message: str
    trajectory: Trajectory | None
    duration: float
    window: float
    rounds: int
    solve_time: float = 0.0


def filtered_profile(robot: Robot, path: Path, pd: PathDynamics, dp: Trajectory, period: float | None,
                     resolve: Resolve, tool_limits: ToolLimits | None = None) -> FilteredProfile:
    """The moving average of the DP's motion that keeps the robot's jerk and torque-rate limits (module docstring).

    Parameters
    ----------
    robot, path, pd
        The robot, the path and its projection on the DP's grid.
    dp : Trajectory
        The DP's motion (its sampler a :class:`~cpptp.cp.ProfileSampler`), rest to rest.
    period : float or None
        The controller period of the audit that judges the result, s (None: continuous time).
    resolve : callable
        The DP again with some of its limits tightened (:data:`Resolve`).
    tool_limits : ToolLimits, optional
        Tool limits the audit checks as well.

    Returns
    -------
    FilteredProfile
        ``OK`` where the audit at ``period`` passes; else ``LIMITS_EXCEEDED``
        with the motion kept and the failing limit named, or the status of a
        tightened DP that found no motion.
    """
    started = time.perf_counter()
    scale = {key: np.ones(1 if key.startswith("tool") else robot.n_dof) for key in TIGHTENED}
    profile: ProfileSampler = dp.sampler       # type: ignore[assignment]
    window = initial_window(pd, robot.limits, profile)
    message, result = "", None
    tables = RateTables(pd, robot.limits)
    aim = TARGET_RATIO
    sampler, estimate = choose_window(robot, path, tables, profile, window)
    phases_short = sampler.window > OVERLAP * ramp_window(pd, robot.limits, profile) \
        or short_phase(profile, sampler.window)
    if phases_short and sampler.window > SEARCH_FRACTION * profile.duration:
        sampler, scale = slower_phases(robot, path, pd, tables, resolve, scale, sampler)
        profile, estimate = sampler.profile, tables.ratio(sampler)
    window = sampler.window
    for rounds in range(1, ROUNDS + 1):
        if rounds > 1:
            sampler, estimate = choose_window(robot, path, tables, profile, window, aim)
            window = sampler.window
        times = np.linspace(0.0, sampler.duration, 2 * (profile.t.size - 1) + 1)
        trajectory = Trajectory(times, *sampler.sample(times), source="dp_filtered", sampler=sampler,
                                joint_names=robot.joint_names, robot_name=robot.name)
        audit = trajectory.audit(robot, period=period, tool_limits=tool_limits)
        result = FilteredProfile(Status.OK, f"jerk-limited profile found: t_e = {sampler.duration:.6g} s "
                                 f"(the DP's {profile.duration:.6g} s averaged over {1e3 * window:.4g} ms)",
                                 trajectory, sampler.duration, window, rounds, time.perf_counter() - started)
        if audit.ok:
            spliced = splice(robot, path, tables, sampler, aim, period, tool_limits) \
                if isinstance(sampler, FilteredProfileSampler) else None
            if spliced is not None:
                joined, trajectory = spliced
                return FilteredProfile(Status.OK, f"jerk-limited profile found: t_e = {joined.duration:.6g} s (the "
                                       f"DP's {profile.duration:.6g} s averaged over {1e3 * joined.first.window:.4g} "
                                       f"ms up to the middle of its cruise, {1e3 * joined.second.window:.4g} ms "
                                       f"after it)", trajectory, joined.duration, joined.window, rounds,
                                       time.perf_counter() - started)
            return result
        failing = [c for c in audit.checks if c.ratio > 1.0 + audit.tolerance]
        worst = max(failing, key=lambda c: c.ratio) if failing else audit.worst()
        where = "the tool" if worst.joint < 0 else f"joint {worst.joint} ({robot.joint_names[worst.joint]!r})"
        message = (f"the jerk-limited profile (the DP averaged over {1e3 * window:.4g} ms) passes the "
                   f"{worst.limit} limit of {where}: {worst.ratio:.7g} x ({worst.value:.6g} against "
                   f"{worst.bound:g}) at t = {worst.time:.6g} s after {rounds} round{'s' if rounds > 1 else ''}")
        if not audit.continuous or not failing or not np.all(np.isfinite([c.ratio for c in failing])):
            break
        if estimate > 1.0:
            message += "; the path's curvature alone passes a rate limit at the DP's speed"
            break
        rates = [c.ratio for c in failing if c.limit in RATES]
        if rates:
            # the estimate fell short of the audit by this much: aim lower from now on
            aim /= max(rates) * (1.0 + WINDOW_RTOL)
            window *= max(rates) / TARGET_RATIO
        tightened = [c for c in failing if c.limit in TIGHTENED]
        for c in tightened:
            scale[c.limit][max(c.joint, 0)] *= (1.0 - TIGHTENING_MARGIN) / c.ratio
        if tightened:
            again = resolve(scale)
            if not isinstance(again, Trajectory):
                status, why = again
                return FilteredProfile(status, f"{message}; with those limits tightened the DP found no motion: "
                                       f"{why}", None, float("nan"), window, rounds, time.perf_counter() - started)
            profile = again.sampler      # type: ignore[assignment]
    assert result is not None
    return FilteredProfile(Status.LIMITS_EXCEEDED, message, result.trajectory, result.duration, result.window,
                           result.rounds, time.perf_counter() - started)


def filtered_cost(trajectory: Trajectory, robot: Robot, energy_weight: float) -> float:
    """``∫ (1 + k_E Σ (τ_k / τ_max,k)²) dt`` of eq. (6) along the motion, by Simpson's rule on each piece
    between breakpoints (the duration where ``energy_weight = 0``)."""
    duration = float(trajectory.t[-1])
    if energy_weight == 0.0:
        return duration
    b = trajectory.sampler.breakpoints       # type: ignore[union-attr]
    nodes = np.concatenate([b, 0.5 * (b[:-1] + b[1:])])
    tau = trajectory.sampler.sample(nodes)[3]       # type: ignore[union-attr]
    e = np.sum((tau / robot.limits.max_torque) ** 2, axis=1)
    m = b.size
    ends, middle = e[:m], e[m:]
    h = np.diff(b)
    return duration + energy_weight * float(np.sum(h * (ends[:-1] + 4.0 * middle + ends[1:]) / 6.0))


def filtered(robot: Robot, path: Path, pd: PathDynamics, dp: Trajectory, period: float | None, resolve: Resolve,
             energy_weight: float, tool_limits: ToolLimits | None = None) -> dict[str, Any]:
    """:func:`filtered_profile` as the ``CPResult`` fields it replaces (status, message, duration, cost, trajectory)."""
    found = filtered_profile(robot, path, pd, dp, period, resolve, tool_limits)
    cost = float("nan") if found.trajectory is None else filtered_cost(found.trajectory, robot, energy_weight)
    return dict(status=found.status, message=found.message + f" (moving average, {found.rounds} "
                f"round{'s' if found.rounds != 1 else ''})", duration=found.duration, cost=cost,
                trajectory=found.trajectory)


def surely_fails(dp: Trajectory, robot: Robot, period: float | None) -> bool:
    """Whether the DP's motion passes a rate limit for certain, from its steps out of and back to rest alone.

    The audit's window ``[−T, 0]`` sees the step ``q̈(0⁺) − 0`` as ``q̈(0⁺) / T``
    (and the torque's from ``rnea(q_0, 0, 0)``), the window ``[t_e, t_e + T]``
    the step back; in continuous time (``period`` None) any such step is an
    infinite rate.  False means: the whole check decides
    (:func:`cpptp.rate_audit.rate_refusal`).
    """
    lim = robot.limits
    zero = np.zeros((2, dp.n_dof))
    rest_q = dp.q[[0, -1]]
    steps = [(dp.qdd[[0, -1]], lim.max_joint_jerk)]
    if lim.max_torque_rate is not None:
        # the robot's own torques at both ends, as the audit takes them (not the projection's, whose Coulomb
        # term assumes ṡ > 0)
        ends = robot.rnea_batch(rest_q, dp.qd[[0, -1]], dp.qdd[[0, -1]])
        steps.append((ends - robot.rnea_batch(rest_q, zero, zero), lim.max_torque_rate))
    for step, bound in steps:
        if bound is None:
            continue
        if period is None:
            if np.any(np.abs(step) > 1e-6 * bound):
                return True
        elif np.any(np.abs(step) / period > (1.0 + 1e-3) * bound):
            return True
    return False
