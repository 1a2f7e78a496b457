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

Three samples model an interval only where the path is smooth on the scale
of ``Δs``.  A path through dense samples (a motion resampled at 1 ms) can turn
inside one interval; there the margins neither vanish with ``N`` nor hold.
:func:`resolved_grid` halves such intervals first (near the path's pieces
shorter than :data:`SHORT_PIECE` intervals: more than :data:`MAX_KNOTS_INSIDE`
knots inside, or ``q', q''`` at the quarter points off the parabola by more
than a tolerance that falls as ``1/N``), and every interval that overlaps
such a piece (those it made among them) is also checked at
:data:`DENSE_SUBINTERVALS` sub-intervals.  Where the margins
make a problem infeasible that is feasible at the grid points,
:meth:`IntervalCheck.halved_where_tightened` gives the grid with the
intervals that have a margin halved, on which :func:`cpptp.cp.solve` runs
again (:data:`MAX_MARGIN_REFINEMENTS`).
"""

from __future__ import annotations

import enum
import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..paths.base import Path
from .interval_kernels import check_dense, check_intervals
from .projection import PathDynamics, row_min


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
#: An interval is resolved when ``q'`` and ``q''`` at its quarter points lie within a
#: fraction ``RESOLUTION_RTOL · RESOLUTION_GRID / N`` (at most :data:`RESOLUTION_RTOL_MAX`) of
#: their size on the interval (plus :data:`RESOLUTION_FLOOR` of their size on the whole grid)
#: of the parabola through its ends and midpoint; else it is halved.  The tolerance falls with
#: the grid's ``N`` so that the refined intervals, and their margins, shrink as ``N`` grows.
RESOLUTION_RTOL = 0.01
#: The ``N`` at which the tolerance is :data:`RESOLUTION_RTOL`.
RESOLUTION_GRID = 1000
#: The tolerance on coarse grids at most.
RESOLUTION_RTOL_MAX = 0.05
#: Fraction of a joint's largest ``|q'|`` (``|q''|``) over the grid below which a deviation
#: never splits an interval (a joint whose ``q''`` is nearly zero has no feature worth a point).
RESOLUTION_FLOOR = 1e-6
#: Halvings of one interval of the given grid at most (``Δs / 2¹⁶``).
MAX_SPLIT_DEPTH = 16
#: A path's pieces (between its knots) are smooth: it can turn faster than the grid
#: resolves only where a piece is shorter than this many grid intervals, and only the
#: intervals that overlap such a piece are tested.
SHORT_PIECE = 4
#: An interval with more of the path's knots than this inside it is halved whatever its samples
#: say: its pieces are too short for five samples to see each.
MAX_KNOTS_INSIDE = 1
#: The refinement adds at most ``MAX_ADDED_FRACTION · N + MAX_ADDED_POINTS`` points.
MAX_ADDED_FRACTION = 1.0
#: (the part of that budget that does not scale with ``N``: a coarse grid on a path that
#: turns often needs more points than it has).
MAX_ADDED_POINTS = 4096
#: Times the intervals with a margin are halved where the margins made a problem infeasible.
MAX_MARGIN_REFINEMENTS = 3
#: Sub-intervals of each interval near a short piece in the dense check (its parabolas through
#: ``2 DENSE_SUBINTERVALS + 1`` projected points): where the path turns, a parabola through
#: three samples misses peaks of third order that the margins' safety does not cover.
DENSE_SUBINTERVALS = 4


def midpoints(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Midpoints of the intervals of grid ``s``, shape (N,)."""
    return 0.5 * (s[:-1] + s[1:])


def _unresolved(ends: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
                quarters: tuple[NDArray[np.float64], NDArray[np.float64]],
                floor: NDArray[np.float64], rtol: float) -> NDArray[np.bool_]:
    """Which intervals a parabola through their ends and midpoint does not model, shape (K,).

    ``ends``: a quantity at the left ends, midpoints and right ends, each (K, n);
    ``quarters``: at the quarter and three-quarter points; ``floor`` (n,): the
    deviation always accepted, ``rtol`` the one relative to the interval's size.  The parabola's values at θ = ¼ and ¾ are
    ``(3 v0 + 6 vm − v1) / 8`` and ``(−v0 + 6 vm + 3 v1) / 8``.
    """
    v0, vm, v1 = ends
    q1, q3 = quarters
    size = np.maximum.reduce([np.abs(v0), np.abs(vm), np.abs(v1), np.abs(q1), np.abs(q3)])
    deviation = np.maximum(np.abs(q1 - (3.0 * v0 + 6.0 * vm - v1) / 8.0),
                           np.abs(q3 - (-v0 + 6.0 * vm + 3.0 * v1) / 8.0))
    return np.any(deviation > rtol * size + floor, axis=1)


def near_short_pieces(path: Path, s: NDArray[np.float64]) -> NDArray[np.intp]:
    """The intervals of grid ``s`` that overlap a piece of ``path`` (between consecutive knots,
    :attr:`~cpptp.paths.Path.interior_knots`) shorter than :data:`SHORT_PIECE` intervals."""
    knots = np.concatenate([[0.0], np.asarray(path.interior_knots, dtype=float), [1.0]])
    short = np.flatnonzero(np.diff(knots) < SHORT_PIECE * np.diff(s).max())
    if short.size == 0:
        return np.zeros(0, dtype=np.intp)
    n = s.size - 1
    first = np.clip(np.searchsorted(s, knots[short], side="right") - 1, 0, n - 1)
    last = np.clip(np.searchsorted(s, knots[short + 1], side="left") - 1, 0, n - 1)
    cover = np.zeros(n + 1, dtype=np.intp)
    np.add.at(cover, first, 1)
    np.add.at(cover, last + 1, -1)
    return np.flatnonzero(np.cumsum(cover[:-1]) > 0)


def _many_pieces(knots: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which intervals ``[lo, hi]`` (K,) hold more than :data:`MAX_KNOTS_INSIDE` of ``knots``
    strictly inside: a turn there can fall between any five samples."""
    inside = np.searchsorted(knots, hi, side="left") - np.searchsorted(knots, lo, side="right")
    return inside > MAX_KNOTS_INSIDE


def resolved_grid(path: Path, grid: PathDynamics, middle: PathDynamics,
                  near: NDArray[np.intp] | None = None) -> NDArray[np.float64] | None:
    """The grid ``grid.s`` with every interval that the path varies inside faster than it resolves halved.

    The check between grid points models each limit's use along an interval
    as a parabola through three samples; that holds, and its margins fall as
    ``Δs²``, only where the path itself is smooth on the scale of ``Δs``.  A
    path through dense samples (a motion resampled at 1 ms, whose ``q''``
    jumps where its solver's input did) can turn within a small part of one
    interval: there the three samples miss the peak, and the margins they ask
    for neither vanish with ``N`` nor are sound.  Such a turn needs pieces of
    the path (between its knots) shorter than the grid resolves
    (:data:`SHORT_PIECE`); each interval overlapping one that holds more
    than :data:`MAX_KNOTS_INSIDE` knots, or whose ``q'`` or ``q''`` at its
    quarter points is off the parabola through its ends and midpoint
    (:data:`RESOLUTION_RTOL`, :data:`RESOLUTION_FLOOR`), is halved,
    and the halves are tested the same way, at most :data:`MAX_SPLIT_DEPTH`
    times and within a budget of points (:data:`MAX_ADDED_FRACTION`,
    :data:`MAX_ADDED_POINTS`).

    Parameters
    ----------
    path : cpptp.paths.Path
    grid, middle : PathDynamics
        The projection at the grid points and at their midpoints (for ``q', q''``).
    near : ndarray of intp, optional
        :func:`near_short_pieces` of ``path`` on ``grid.s``, where the caller has it.

    Returns
    -------
    ndarray, shape (N' + 1,), or None
        The refined grid (the given points and the new ones, increasing);
        None where every interval is resolved.
    """
    s = grid.s
    n = s.size - 1
    if near is None:
        near = near_short_pieces(path, s)
    if near.size == 0:
        return None
    lo, hi = s[near], s[near + 1]
    rtol = min(RESOLUTION_RTOL * RESOLUTION_GRID / n, RESOLUTION_RTOL_MAX)
    floor_dq = RESOLUTION_FLOOR * np.abs(grid.dq).max(axis=0)
    floor_ddq = RESOLUTION_FLOOR * np.abs(grid.ddq).max(axis=0)
    _, dq_q, ddq_q = path.evaluate(np.concatenate([0.75 * lo + 0.25 * hi, 0.25 * lo + 0.75 * hi]))
    k = near.size
    knots = np.asarray(path.interior_knots, dtype=float)
    flagged = (_unresolved((grid.dq[near], middle.dq[near], grid.dq[near + 1]), (dq_q[:k], dq_q[k:]),
                           floor_dq, rtol)
               | _unresolved((grid.ddq[near], middle.ddq[near], grid.ddq[near + 1]), (ddq_q[:k], ddq_q[k:]),
                             floor_ddq, rtol)
               | _many_pieces(knots, lo, hi))
    if not flagged.any():
        return None
    added: list[NDArray[np.float64]] = []
    budget = int(MAX_ADDED_FRACTION * n) + MAX_ADDED_POINTS
    lo, hi = lo[flagged], hi[flagged]
    for _ in range(MAX_SPLIT_DEPTH):
        budget -= lo.size
        if budget < 0:      # a path unresolved almost everywhere: the margins of the grid as it is
            break
        mid = 0.5 * (lo + hi)
        added.append(mid)
        # the two halves of every flagged interval, each tested on its own five points
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
        k = lo.size
        theta = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
        _, dq5, ddq5 = path.evaluate((lo[None, :] + theta[:, None] * (hi - lo)[None, :]).ravel())
        dq5, ddq5 = dq5.reshape(5, k, -1), ddq5.reshape(5, k, -1)
        flagged = (_unresolved((dq5[0], dq5[2], dq5[4]), (dq5[1], dq5[3]), floor_dq, rtol)
                   | _unresolved((ddq5[0], ddq5[2], ddq5[4]), (ddq5[1], ddq5[3]), floor_ddq, rtol)
                   | _many_pieces(knots, lo, hi))
        if not flagged.any():
            break
        lo, hi = lo[flagged], hi[flagged]
    return np.unique(np.concatenate([s, *added])) if added else None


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
    dense : tuple of (ndarray, PathDynamics), optional
        Intervals ``i`` (K,) checked at :data:`DENSE_SUBINTERVALS` sub-intervals
        as well, and the projection at their ``2 DENSE_SUBINTERVALS + 1`` points
        ``s_i + θ_j Δs_i`` (interval after interval, ``θ_j = j / (2 DENSE_SUBINTERVALS)``):
        the intervals that overlap a short piece of the path (:func:`near_short_pieces`),
        those of a grid refined by :func:`resolved_grid` among them.

    Attributes
    ----------
    margin_lo, margin_hi : ndarray, shape (N+1, R)
        How far each row's lower and upper bound is tightened at each grid point.
    margin_speed : ndarray, shape (N+1, n+m)
        How far ``v_max,k²`` is lowered at each grid point, rad²/s² (the joint
        speeds, then the ``m`` speed-type rows of ``PathDynamics.extra``).
    """

    def __init__(self, grid: PathDynamics, middle: PathDynamics,
                 dense: tuple[NDArray[np.intp], PathDynamics] | None = None) -> None:
        self.grid, self.middle = grid, middle
        self._dense = dense
        # stacked as check_intervals takes them: A, B, C without the Coulomb part, D, the Coulomb part
        self._stacked = grid.interval_rows()
        self._stacked_mid = middle.interval_rows()
        lo, hi = grid.row_bounds()
        self.lo, self.hi = lo, hi
        self._scale = np.maximum(np.abs(lo), np.abs(hi))
        self._limits = np.ascontiguousarray(np.stack([lo, hi, self._scale]))
        _, n_grid, n_rows = self._stacked.shape
        # the lower and upper bounds' margins in one array (check_intervals raises both)
        self._margins = np.zeros((2, n_grid, n_rows))
        self.margin_lo, self.margin_hi = self._margins[0], self._margins[1]
        self._speed, self._max_speed = grid.speed_rows()
        self._speed_mid = middle.speed_rows()[0]
        self.margin_speed = np.zeros((n_grid, self._speed.shape[1]))
        # squared once for every round's bounds
        self._speed2, self._max_speed2 = self._speed ** 2, self._max_speed ** 2


    def dense_spans(self) -> NDArray[np.float64] | None:
        """The spans ``[s_i, s_i+1]`` (m, 2) of the intervals with the dense check, None where none has it."""
        if self._dense is None or self._dense[0].size == 0:
            return None
        s, dense = self.grid.s, self._dense[0]
        return np.column_stack([s[dense], s[dense + 1]])
    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Row bounds and speed cap with the margins: ``bounds`` (2, N+1, R), ``lo`` and ``hi`` stacked
        as the DP's kernels take them (:func:`cpptp.cp.kernels.stack_rows`), and ``xcap`` (N+1,)."""
        bounds = np.empty((2,) + self.margin_lo.shape)      # filled in place: no stacking of lo and hi after
        np.add(self.lo, self.margin_lo, out=bounds[0])
        np.subtract(self.hi, self.margin_hi, out=bounds[1])
        vmax2 = np.maximum(self._max_speed2 - self.margin_speed, 0.0)
        with np.errstate(divide="ignore"):
            cap = row_min(vmax2 / self._speed2)
        return bounds, cap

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
        failed, worst = check_intervals(
            self._stacked, self._stacked_mid, self._limits, self._speed, self._speed_mid, self._max_speed2,
            np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(u, dtype=float),
            CHECK_SAFETY, TIGHTEN_SAFETY, CHECK_RTOL, self._margins, self.margin_speed)
        if self._dense is not None:
            more, dense_worst = self._check_dense(np.asarray(x, dtype=float), np.asarray(u, dtype=float))
            failed, worst = failed + more, max(worst, dense_worst)
        return CheckOutcome(int(failed), float(worst))

    def halved_where_tightened(self, after: float | None = None) -> NDArray[np.float64] | None:
        """The grid with every interval that has a margin at either end halved, shape (N' + 1,).

        ``after``: only the intervals that end after this ``s`` (where the rest of
        the path could not be completed from it).  None where no interval qualifies,
        or where the halving would add more than ``MAX_ADDED_FRACTION · N +
        MAX_ADDED_POINTS`` points.
        """
        s = self.grid.s
        tight: NDArray[np.bool_] = np.asarray((self.margin_lo > 0.0).any(axis=1) | (self.margin_hi > 0.0).any(axis=1)
                                              | (self.margin_speed > 0.0).any(axis=1), dtype=bool)
        halve: NDArray[np.bool_] = tight[:-1] | tight[1:]
        if after is not None:
            halve &= s[1:] > after
        count = int(halve.sum())
        if count == 0 or count > MAX_ADDED_FRACTION * (s.size - 1) + MAX_ADDED_POINTS:
            return None
        return np.unique(np.concatenate([s, midpoints(s)[halve]]))

    @functools.cached_property
    def _dense_arrays(self) -> tuple[NDArray[np.intp], NDArray[np.float64], tuple[NDArray[np.float64], ...],
                                     NDArray[np.float64], NDArray[np.float64]]:
        """What :func:`~cpptp.cp.interval_kernels.check_dense` takes of the dense intervals, made once
        for every round: ``index`` (K,), ``theta`` (P,), the rows ``A, B, C, D`` (K P, R) each,
        the speed rows (K P, S) and their limits squared (S,)."""
        assert self._dense is not None
        index, sub = self._dense
        A, B, C, D, _, _ = sub.constraint_rows()
        speed, max_speed = sub.speed_rows()
        rows = tuple(np.ascontiguousarray(r, dtype=float) for r in (A, B, C, D))
        return (np.ascontiguousarray(index, dtype=np.intp), np.linspace(0.0, 1.0, 2 * DENSE_SUBINTERVALS + 1),
                rows, np.ascontiguousarray(speed, dtype=float), np.ascontiguousarray(max_speed ** 2, dtype=float))

    def _check_dense(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> tuple[int, float]:
        """The dense check of the intervals near the path's short pieces: the largest (smallest)
        inflated parabola through consecutive triples of their ``2 M + 1`` points against the
        limits; where it passes one by ``e``, both ends' margins grow by ``TIGHTEN_SAFETY e``
        (:func:`~cpptp.cp.interval_kernels.check_dense`)."""
        index, theta, (A, B, C, D), speed, vmax2 = self._dense_arrays
        failed, worst = check_dense(index, theta, A, B, C, D, self._limits, speed, vmax2,
                                    np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(u, dtype=float),
                                    CHECK_SAFETY, TIGHTEN_SAFETY, CHECK_RTOL, self._margins, self.margin_speed)
        return int(failed), float(worst)
