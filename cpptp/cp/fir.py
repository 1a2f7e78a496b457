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
docs/theory.md (interpolated on the DP's grid, :mod:`cpptp.cp.fir_window`;
where the DP's phases are shorter than ``w``, DPs with lower acceleration
and speed limits are tried too), then lets
:meth:`cpptp.Trajectory.audit` judge the motion at the controller period: a
rate limit that still fails widens the window by its ratio; a speed,
acceleration, torque or tool limit that the averaging pushes over tightens
that limit of the DP by its ratio and solves it again.  A motion that still
fails after :data:`ROUNDS` is ``LIMITS_EXCEEDED`` with the limit, joint and
time named.  A motion that passes is shortened where the DP cruises: its
two halves are averaged with their own windows and joined mid-cruise
(:func:`splice`).  Rest to rest only (the padding is rest): other boundary
speeds take the NLP of :mod:`cpptp.cp.jerk`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..status import Status
from ..trajectory import Trajectory
from .filtered_sampler import BREAK_RTOL, FilteredProfileSampler, RateTables, SplicedProfileSampler
from .fir_window import (OVERLAP, SEARCH_FRACTION, TARGET_RATIO, WINDOW_RTOL, Resolve, choose_window, initial_window,
                         ramp_window, short_phase, slower_phases)
from .projection import PathDynamics

if TYPE_CHECKING:
    from ..paths.base import Path
    from ..robots.base import Robot
    from ..tool_audit import ToolLimits
    from .profile import ProfileSampler

#: Audits (and DP re-solves where a limit of the DP is tightened) before a motion is given up.
ROUNDS = 6
#: Relative margin put under a limit that the audit saw passed, per round.
TIGHTENING_MARGIN = 1e-4
#: The limits of the DP that the averaging can push over, as the audit names them.
TIGHTENED = ("speed", "acceleration", "torque", "tool speed", "tool acceleration", "tool angular speed")
#: The rate limits the window answers to.
RATES = ("jerk", "torque rate")

#: A join of two windows (:func:`splice`) is tried where it saves at least this fraction of the duration.
SPLICE_GAIN = 1e-4



def splice(robot: Robot, path: Path, tables: RateTables, found: FilteredProfileSampler, aim: float
           ) -> tuple[SplicedProfileSampler, Trajectory] | None:
    """The average ``found`` with a shorter window before or after the DP's longest cruise, where that saves time.

    One window serves every step of ``s̈``, so the largest step (a torque step
    where the torque rate binds, often in the braking half) sets it for all.
    Where the DP cruises (``s̈ = 0``) for longer than both windows, the two
    halves are averaged apart, each with the shortest window its own steps
    allow (:class:`~cpptp.cp.filtered_sampler.SplicedProfileSampler`), and
    joined in the middle of the cruise.  Returned with its trajectory (for
    the audit to judge) where it saves :data:`SPLICE_GAIN` of the duration; else None.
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
    aim, spliced_from = TARGET_RATIO, None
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
        # the join of two windows first (once per DP profile): where its audit passes, the single window's
        # is not needed
        spliced = splice(robot, path, tables, sampler, aim) if profile is not spliced_from else None
        spliced_from = profile
        if spliced is not None:
            joined, trajectory = spliced
            if trajectory.audit(robot, period=period, tool_limits=tool_limits).ok:
                return FilteredProfile(Status.OK, f"jerk-limited profile found: t_e = {joined.duration:.6g} s (the "
                                       f"DP's {profile.duration:.6g} s averaged over {1e3 * joined.first.window:.4g} "
                                       f"ms up to the middle of its cruise, {1e3 * joined.second.window:.4g} ms "
                                       f"after it)", trajectory, joined.duration, joined.window, rounds,
                                       time.perf_counter() - started)
        times = np.linspace(0.0, sampler.duration, 2 * (profile.t.size - 1) + 1)
        trajectory = Trajectory(times, *sampler.sample(times), source="dp_filtered", sampler=sampler,
                                joint_names=robot.joint_names, robot_name=robot.name)
        audit = trajectory.audit(robot, period=period, tool_limits=tool_limits)
        result = FilteredProfile(Status.OK, f"jerk-limited profile found: t_e = {sampler.duration:.6g} s "
                                 f"(the DP's {profile.duration:.6g} s averaged over {1e3 * window:.4g} ms)",
                                 trajectory, sampler.duration, window, rounds, time.perf_counter() - started)
        if audit.ok:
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
                # the problem has a motion (the DP's, and this averaged one that passes a limit): say which
                # limit it passes, with that motion to look at, rather than the tightened DP's infeasibility
                _, why = again
                return FilteredProfile(Status.LIMITS_EXCEEDED, f"{message}; with those limits tightened the DP "
                                       f"found no motion ({why})", result.trajectory, result.duration, window,
                                       rounds, time.perf_counter() - started)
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
