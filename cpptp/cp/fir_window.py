"""The window of :mod:`cpptp.cp.fir`'s moving average, and the DP's lowered limits tried for short moves.

:func:`choose_window` finds the shortest window whose rates, estimated on the
DP's grid (:class:`~cpptp.cp.filtered_sampler.RateTables`), are at the limits;
:func:`slower_phases` tries DPs with lower acceleration and speed limits
where the DP's phases are shorter than that window.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..status import Status
from ..trajectory import Trajectory
from .filtered_sampler import FilteredProfileSampler, RateTables
from .projection import PathDynamics

if TYPE_CHECKING:
    from ..paths.base import Path
    from ..robots.base import Robot
    from ..robots.limits import JointLimits
    from .profile import ProfileSampler

#: Relative precision of the window: the estimated ratio within this fraction under the target (or the
#: bracket this narrow); a window up to 0.1 % long costs microseconds.
WINDOW_RTOL = 1e-3
#: Fixed-point steps of the window on the estimated rates per round.
WINDOW_STEPS = 30
#: The estimated worst rate ratio the window aims at: a little below 1, for the
#: linear interpolation of eq. (9) on the DP's grid (an ``O(Δs²)`` error).
TARGET_RATIO = 1.0 - 1e-3
#: The times (s) of a motion with window ``w`` that a window's estimate looks at.
Span = Callable[[float], tuple[float, float]]
#: Re-solves the DP with its limits times the factors given (the keys of
#: :data:`TIGHTENED`; per joint, or one for a tool limit): the DP's trajectory, or
#: ``(status, message)`` where the tightened DP found none.
Resolve = Callable[[dict[str, NDArray[np.float64]]], "Trajectory | tuple[Status, str]"]


def _on_grid(pd: PathDynamics, s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``q'`` and ``a`` (each (K, n)) at the grid ``s`` (K,) of a profile: ``pd``'s own where the grids are one,
    else interpolated linearly (a DP solved again with tightened limits may have refined its grid)."""
    if pd.s.shape == s.shape and np.array_equal(pd.s, s):
        return pd.dq, pd.a
    i = np.clip(np.searchsorted(pd.s, s, side="right") - 1, 0, pd.s.size - 2)
    f = ((s - pd.s[i]) / (pd.s[i + 1] - pd.s[i]))[:, None]
    return pd.dq[i] * (1.0 - f) + pd.dq[i + 1] * f, pd.a[i] * (1.0 - f) + pd.a[i + 1] * f


def _rate_window(pd: PathDynamics, limits: JointLimits, profile: ProfileSampler, step: NDArray[np.float64]) -> float:
    """The time, s, that steps ``step`` (K, 1) of ``s̈`` at ``profile``'s grid points take as ``q' Δs̈`` at the
    jerk limit and ``a Δs̈`` at the torque-rate limit (at least 1 µs)."""
    dq, a = _on_grid(pd, profile.s)
    window = 1e-6
    if limits.max_joint_jerk is not None:
        window = max(window, float(np.max(np.abs(dq) * step / limits.max_joint_jerk)))
    if limits.max_torque_rate is not None:
        window = max(window, float(np.max(np.abs(a) * step / limits.max_torque_rate)))
    return window


def initial_window(pd: PathDynamics, limits: JointLimits, profile: ProfileSampler) -> float:
    """A first window, s: the time the largest step of the DP's ``q̈`` (and torque) takes at the rate limits."""
    u = np.concatenate([[0.0], profile.u, [0.0]])
    return _rate_window(pd, limits, profile, np.abs(np.diff(u))[:, None])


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
    return _rate_window(pd, limits, profile, np.abs(np.append(profile.u, profile.u[-1]))[:, None])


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
        base = dict(best_scale)    # the sweep's own: best_scale changes at its end, the trials must not

        def trial(sigma: float, keys: tuple[str, ...] = keys, base: dict[str, NDArray[np.float64]] = base
                  ) -> dict[str, NDArray[np.float64]]:
            out = dict(base)
            for key in keys:
                out[key] = base[key] * sigma
            return out

        lo, hi = np.log(SMALLEST_SCALE), 0.0
        golden = (np.sqrt(5.0) - 1.0) / 2.0
        a, b = hi - golden * (hi - lo), lo + golden * (hi - lo)
        fa, sa = duration(trial(float(np.exp(a))))
        fb, sb = duration(trial(float(np.exp(b))))
        for _ in range(SCALE_STEPS):
            # both infeasible says nothing of the side: go up, towards σ = 1, which the DP solved
            if fa < fb or (fa == fb and np.isfinite(fa)):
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
