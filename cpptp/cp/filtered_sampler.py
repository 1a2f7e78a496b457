"""The exact motion of a DP profile averaged over a time window, and its rates estimated on the DP's grid.

The motion of :mod:`cpptp.cp.fir` (its docstring has the formulas): with ``s(t)``
the DP's profile, at rest before 0 and after ``T``, ``s_w(t) = (1/w) ∫_{t−w}^{t}
s(τ) dτ`` and its derivatives, sampled exactly.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..samplers import Samples
from .projection import PathDynamics, path_motion

if TYPE_CHECKING:
    from ..paths.base import Path
    from ..robots.base import Robot
    from ..robots.limits import JointLimits
    from .profile import ProfileSampler

#: A change of the DP's ``s̈`` below this fraction of its largest ``|s̈|`` is round-off of
#: a constant ``s̈`` (an acceleration-limited phase of a straight line), not a breakpoint.
BREAK_RTOL = 1e-9


@checked_keywords
class FilteredProfileSampler:
    """Exact motion of the moving average of a DP profile over a window ``w`` (module docstring).

    Parameters
    ----------
    robot, path
        The robot (torques by its ``rnea``) and the path ``q(s)``.
    profile : ProfileSampler
        The DP's motion, ``T`` s long, rest to rest.
    window : float
        ``w > 0``, s.

    Attributes
    ----------
    duration : float
        ``T + w``, s.
    breakpoints : ndarray
        The times where ``s⃛`` switches, s: the DP's breakpoints where its ``s̈``
        changes (beyond :data:`BREAK_RTOL`), and ``w`` after them, with 0 and ``T + w``.
    """

    def __init__(self, robot: Robot, path: Path, profile: ProfileSampler, window: float) -> None:
        from .profile import ProfileSampler

        if not isinstance(profile, ProfileSampler):
            raise CpptpValueError(f"profile = {check.describe(profile)} must be a cpptp.cp.ProfileSampler "
                                  f"(a DP result's trajectory.sampler)")
        self.robot, self.path, self.profile = robot, path, profile
        self.window = check.positive("window", window, unit="s")
        t, s, u = profile.t, profile.s, profile.u
        self._t, self._s, self._v, self._u = t, s, np.sqrt(profile.x), u
        self._T = float(t[-1])
        h = np.diff(t)
        # ∫_0^{t_i} s dτ at the DP's breakpoints
        pieces = s[:-1] * h + self._v[:-1] * h ** 2 / 2 + u * h ** 3 / 6
        self._integral = np.concatenate([[0.0], np.cumsum(pieces)])
        self.duration = self._T + self.window
        padded = np.concatenate([[0.0], u, [0.0]])
        steps = np.abs(np.diff(padded)) > BREAK_RTOL * max(float(np.max(np.abs(u))), 1e-300)
        jumps = t[steps]
        self.breakpoints = np.unique(np.concatenate([[0.0, self.duration], jumps, jumps + self.window]))

    def _dp(self, tau: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """The DP's ``∫_0^τ s, s, ṡ, s̈`` at ``tau`` (K,), at rest before 0 and after ``T``."""
        t, T = self._t, self._T
        i = np.clip(np.searchsorted(t, tau, side="right") - 1, 0, self._u.size - 1)
        d = np.clip(tau, 0.0, T) - t[i]
        s0, v0, u0 = self._s[i], self._v[i], self._u[i]
        inside = (tau >= 0.0) & (tau < T)
        s = np.where(tau < 0.0, 0.0, np.where(tau >= T, 1.0, s0 + v0 * d + u0 * d * d / 2))
        sd = np.where(inside, np.maximum(v0 + u0 * d, 0.0), 0.0)
        sdd = np.where(inside, u0, 0.0)
        integral = np.where(tau <= 0.0, 0.0, self._integral[i] + s0 * d + v0 * d * d / 2 + u0 * d ** 3 / 6)
        integral = np.where(tau > T, self._integral[-1] + (tau - T), integral)
        return integral, s, sd, sdd

    def path_state(self, times: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``s, ṡ, s̈`` at ``times`` (K,), each (K,)."""
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        w = self.window
        i1, s1, v1, _ = self._dp(t)
        i0, s0, v0, _ = self._dp(t - w)
        return np.clip((i1 - i0) / w, 0.0, 1.0), np.maximum((s1 - s0) / w, 0.0), (v1 - v0) / w

    def path_jerk(self, times: ArrayLike) -> NDArray[np.float64]:
        """``s⃛`` at ``times`` (K,), 1/s³: the right limit at a breakpoint."""
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        return (self._dp(t)[3] - self._dp(t - self.window)[3]) / self.window

    def sample(self, times: ArrayLike) -> Samples:
        return path_motion(self.robot, self.path, *self.path_state(times))


class RateTables:
    """The tables of eq. (9) on the DP's grid, stacked for one interpolation, and the rate estimate they give.

    Parameters
    ----------
    pd : PathDynamics
        The projection: ``q', q'', a, b, c, d`` interpolated linearly between
        its grid points, ``q''', a', b', c', d'`` their slopes along ``s``
        (``numpy.gradient``).
    limits : JointLimits
        The robot's jerk and torque-rate limits (either may be None).
    """

    def __init__(self, pd: PathDynamics, limits: JointLimits) -> None:
        self.s, self.limits, self._n = pd.s, limits, pd.n_dof

        def slope(y: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.gradient(y, pd.s, axis=0)

        parts: list[NDArray[np.float64]] = []
        if limits.max_joint_jerk is not None:
            parts += [pd.dq, pd.ddq, slope(pd.ddq)]
        if limits.max_torque_rate is not None:
            parts += [pd.a, pd.b, pd.viscous, slope(pd.a), slope(pd.b), slope(pd.c), slope(pd.viscous)]
        self._table = np.hstack(parts) if parts else np.zeros((pd.s.size, 0))

    def _at(self, s: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """The stacked tables at ``s`` (K,), split back into (K, n) blocks."""
        grid = self.s
        i = np.clip(np.searchsorted(grid, s, side="right") - 1, 0, grid.size - 2)
        f = ((s - grid[i]) / (grid[i + 1] - grid[i]))[:, None]
        values = self._table[i] * (1.0 - f) + self._table[i + 1] * f
        return np.split(values, values.shape[1] // self._n, axis=1) if values.shape[1] else []

    def ratio(self, sampler: FilteredProfileSampler, span: tuple[float, float] | None = None) -> float:
        """The largest ``|rate| / limit`` of the jerk and torque rate of eq. (9) along ``sampler``'s motion.

        Evaluated at both ends of every piece between the sampler's
        breakpoints (``s⃛`` is constant on each), those inside ``span``
        (times, s) only where given.  The Coulomb friction is constant
        between its reversals and left out.
        """
        b = sampler.breakpoints
        if span is not None:
            b = np.unique(np.concatenate([b[(b > span[0]) & (b < span[1])], np.clip(span, 0.0, sampler.duration)]))
        mid = 0.5 * (b[:-1] + b[1:])
        jerk = np.repeat(sampler.path_jerk(mid), 2)[:, None]
        s, sd, sdd = sampler.path_state(np.column_stack([b[:-1], b[1:]]).ravel())
        sd, sdd = sd[:, None], sdd[:, None]
        blocks = self._at(s)
        limits, worst = self.limits, 0.0
        if limits.max_joint_jerk is not None:
            dq, ddq, dddq = blocks[:3]
            blocks = blocks[3:]
            rate = dq * jerk + 3.0 * ddq * sd * sdd + dddq * sd ** 3
            worst = max(worst, float(np.max(np.abs(rate) / limits.max_joint_jerk)))
        if limits.max_torque_rate is not None:
            a, bb, d, da, db, dc, dd = blocks
            rate = (da * sdd + db * sd ** 2 + dc + dd * sd) * sd + a * jerk + 2.0 * bb * sd * sdd + d * sdd
            worst = max(worst, float(np.max(np.abs(rate) / limits.max_torque_rate)))
        return worst


class SplicedProfileSampler:
    """Two moving averages of one DP profile, joined inside a stretch where the DP cruises (``s̈ = 0``).

    Where the window ``[t − w, t]`` lies in a cruise at speed ``v``, the average
    is the DP's motion delayed by ``w / 2`` (``s_w(t) = s(t − w/2)``), whatever
    ``w``: so the average with ``w₁`` up to the join and that with ``w₂`` after
    it, shifted by ``(w₂ − w₁) / 2`` in time, meet with every derivative
    equal.  The motion lasts ``T + (w₁ + w₂) / 2``: each half ramps its own
    steps of ``s̈``.

    Parameters
    ----------
    first, second : FilteredProfileSampler
        The averages of the same profile with ``w₁`` and ``w₂``.
    join : float
        The time of the join in ``first``'s time, s (``second``'s is ``join + (w₂ − w₁) / 2``).
    """

    def __init__(self, first: FilteredProfileSampler, second: FilteredProfileSampler, join: float) -> None:
        self.first, self.second, self.join = first, second, float(join)
        self.robot, self.path, self.profile = first.robot, first.path, first.profile
        self.shift = 0.5 * (second.window - first.window)
        #: The mean of the two windows: how much longer than the DP's the motion is, s.
        self.window = 0.5 * (first.window + second.window)
        self.duration = second.duration - self.shift
        b1 = first.breakpoints[first.breakpoints < self.join]
        b2 = second.breakpoints[second.breakpoints > self.join + self.shift] - self.shift
        self.breakpoints = np.unique(np.concatenate([b1, [self.join], b2, [self.duration]]))

    def _split(self, times: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        t = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        return t, t <= self.join

    def path_state(self, times: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``s, ṡ, s̈`` at ``times`` (K,), each (K,)."""
        t, early = self._split(times)
        one, two = self.first.path_state(t), self.second.path_state(t + self.shift)
        s, sd, sdd = (np.where(early, a, b) for a, b in zip(one, two))
        return s, sd, sdd

    def path_jerk(self, times: ArrayLike) -> NDArray[np.float64]:
        """``s⃛`` at ``times`` (K,), 1/s³."""
        t, early = self._split(times)
        return np.where(early, self.first.path_jerk(t), self.second.path_jerk(t + self.shift))

    def sample(self, times: ArrayLike) -> Samples:
        return path_motion(self.robot, self.path, *self.path_state(times))
