"""Limits between grid points: a check inside every interval and margins where it fails.

The DP meets every limit at both ends of every interval.  Between them, with
``u`` constant, ``x = ṡ²`` is linear in ``s`` while ``q'(s)``, the projected
coefficients and the Coulomb signs are not, so a limit can be exceeded inside
an interval by ``O(Δs²)`` (0.1 % in joint speed on UR5 paths at ``N = 1000``,
8 % at ``N = 100``).  :class:`IntervalCheck` samples every limit of a profile at
the ends and the midpoint of each interval (the midpoint dynamics are
projected exactly, not interpolated), models each limit's use as the parabola
through the three samples and, where the parabola's extremum with its bulge
inflated by :data:`CHECK_SAFETY` goes past the limit, tightens the limit at
both ends of that interval by :data:`TIGHTEN_SAFETY` times the bulge.  The DP
is then run again with the tightened bounds until every interval passes.

The margin is local and ``O(Δs²)``, so the time it costs shrinks as ``1/N²``;
the Coulomb term, piecewise constant, is kept out of the parabola and a joint
that reverses inside an interval gets the full jump ``2 r`` as margin there;
the viscous term ``d sqrt(x)``, which behaves as ``sqrt(θ)`` in an interval
that starts from rest, is bounded by linear bounds on ``sqrt(x)`` first.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .interval_kernels import check_intervals
from .projection import PathDynamics


class LimitEnforcement(enum.Enum):
    """Where :func:`cpptp.cp.solve` makes the limits hold."""

    #: At both ends of every grid interval only (toppra's interpolation scheme);
    #: between grid points a limit can be exceeded by O(Δs²).
    GRID_POINTS = "grid_points"
    #: Also everywhere inside every interval: margins where the check of
    #: :class:`IntervalCheck` fails, then the DP again (the default).
    THROUGHOUT = "throughout"


#: The check inflates the bulge of each sampled parabola by this factor: slack for
#: the part of a limit's use that a parabola through three samples does not model
#: (its third derivative, of relative size O(Δs) against the bulge).
CHECK_SAFETY = 1.25
#: A failing interval's ends are tightened by this many bulges, more than the check
#: asks for, so that the profile of the next round (which moves) passes it.
TIGHTEN_SAFETY = 1.5
#: Relative excess over a limit that the check accepts (round-off of the grid values).
CHECK_RTOL = 1e-9
#: Rounds of check-and-tighten before giving up (most profiles pass after one or two).
MAX_ROUNDS = 8


def midpoints(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Midpoints of the intervals of grid ``s``, shape (N,)."""
    return 0.5 * (s[:-1] + s[1:])


@dataclass(frozen=True)
class CheckOutcome:
    """One round of the check.

    Attributes
    ----------
    failed : int
        Number of (interval, limit) pairs whose estimated extremum exceeds the limit.
    worst_ratio : float
        Largest estimated ``|value| / limit`` inside any interval (speeds as ``|q̇|``).
    """

    failed: int
    worst_ratio: float


class IntervalCheck:
    """Checks a profile between grid points and keeps the margins it has asked for.

    Parameters
    ----------
    grid : PathDynamics
        The projection at the grid points ``s_0 … s_N``.
    middle : PathDynamics
        The projection at the midpoints of the intervals (:func:`midpoints`).

    Attributes
    ----------
    margin_lo, margin_hi : ndarray, shape (N+1, R)
        How far each row's lower and upper bound is tightened at each grid point.
    margin_speed : ndarray, shape (N+1, n+m)
        How far ``v_max,k²`` is lowered at each grid point, rad²/s² (the joint
        speeds, then the ``m`` speed-type rows of ``PathDynamics.extra``).
    """

    def __init__(self, grid: PathDynamics, middle: PathDynamics) -> None:
        self.grid, self.middle = grid, middle
        A, B, C, D, lo, hi = grid.constraint_rows()
        self._rows = (A, B, C - grid.coulomb_rows(), D)
        self._coulomb = grid.coulomb_rows()
        mA, mB, mC, mD, _, _ = middle.constraint_rows()
        self._coulomb_mid = middle.coulomb_rows()
        self._rows_mid = (mA, mB, mC - self._coulomb_mid, mD)
        self.lo, self.hi = lo, hi
        self._scale = np.maximum(np.abs(lo), np.abs(hi))
        n_grid, n_rows = A.shape
        self.margin_lo = np.zeros((n_grid, n_rows))
        self.margin_hi = np.zeros((n_grid, n_rows))
        self._speed, self._max_speed = grid.speed_rows()
        self._speed_mid = middle.speed_rows()[0]
        self.margin_speed = np.zeros((n_grid, self._speed.shape[1]))

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Row bounds and speed cap with the margins: ``lo, hi`` (N+1, R) and ``xcap`` (N+1,)."""
        lo = np.ascontiguousarray(self.lo[None, :] + self.margin_lo)
        hi = np.ascontiguousarray(self.hi[None, :] - self.margin_hi)
        vmax2 = np.maximum(self._max_speed ** 2 - self.margin_speed, 0.0)
        with np.errstate(divide="ignore"):
            cap = (vmax2 / self._speed ** 2).min(axis=1)
        return lo, hi, cap

    def check(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> CheckOutcome:
        """Check the profile ``x`` (N+1,), ``u`` (N,) inside every interval; tighten where it fails.

        For each interval and torque or acceleration row: the rigid part
        ``A u + B x + C`` and the viscous part with ``sqrt(x)`` replaced by its
        tangent at the midpoint (upper side) or its chord (lower side) at the
        ends and the midpoint; the parabola through them, bulge inflated by
        ``CHECK_SAFETY``, plus the largest (smallest) Coulomb value of the
        three points must stay within the row's bounds.  Where it does not,
        both ends get ``TIGHTEN_SAFETY`` bulges plus the bound's excess over the
        true value at that end plus the Coulomb jump.  Joint speeds: the same
        with ``x q'²`` against ``v_max²``.
        """
        A, B, Cs, D = self._rows
        mA, mB, mCs, mD = self._rows_mid
        failed, worst = check_intervals(
            A, B, Cs, D, self._coulomb, mA, mB, mCs, mD, self._coulomb_mid, self.lo, self.hi,
            self._scale, self._speed, self._speed_mid, self._max_speed ** 2,
            np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(u, dtype=float),
            CHECK_SAFETY, TIGHTEN_SAFETY, CHECK_RTOL, self.margin_lo, self.margin_hi, self.margin_speed)
        return CheckOutcome(int(failed), float(worst))
