"""A planner's waypoint list as given: straight joint-space segments, corners blended in a tube.

:class:`WaypointPath` keeps the straight segments between the waypoints (the
ones a sampling planner checked for collisions) and rounds each corner with a
polynomial blend that stays within ``max_deviation`` of the polyline and meets
the segments ``C³``, so the DP (which needs ``q'`` and ``q''`` continuous, and
holds its limits between grid points best on smooth coefficients) can time
it.  Corners where the motion must stop (all of them with
``max_deviation = 0``, and the pinned waypoints) cut the path into
:attr:`WaypointPath.sections`, each timed rest to rest.

The blend (docs/paths.md, "Waypoint paths").  At waypoint ``W`` with incoming
and outgoing unit directions ``u₁, u₂`` (turning angle ``θ``) and blend
half-length ``l``, on ``σ ∈ [σ_W − l, σ_W + l]`` (``σ`` the polyline's arc
length, ``t = (σ − σ_W + l) / 2l ∈ [0, 1]``)::

    q(σ) = W + (σ − σ_W) u₁ + 2l h(t) (u₂ − u₁),     h(t) = t⁶ − 3t⁵ + 5t⁴/2

``h' = 10t³ − 15t⁴ + 6t⁵`` is the smootherstep from 0 to 1, and ``h''`` and
``h'''`` vanish at both ends, so ``q`` to ``q'''`` meet the straight segments'
(where ``q'' = q''' = 0``) exactly: the path is ``C³``, as a degree-4 spline
is (``q''''`` jumps at the blend's ends).  Against the polyline point at the
same ``σ`` the blend is displaced by ``δ (u₂ − u₁)`` with
``0 <= δ <= 2l h(1/2) = 5l/32``: ``δ = 2l h(t)`` rises to the middle,
``t = 1/2``, and ``δ = 2l (h(t) − t + 1/2)`` falls after it, as
``0 <= h' <= 1``.  Its distance to the leg's line is ``δ sin θ``, and the foot
of the perpendicular stays on the leg (at most ``l + 2δ < 2l`` from ``W``, and
each leg is at least ``2l`` long).  So the blend's distance to the polyline is
at most ``(5l/32) sin θ``, reached at its middle, and

    l = min(L_in / 2, L_out / 2, 32 max_deviation / (5 sin θ))

keeps it inside the tube; at most half of each adjacent segment, so blends of
neighbouring corners never overlap.  ``|q'|`` dips to ``cos(θ/2)`` of its
value on the segments at the middle (0 for a reversal, ``θ = π``: the joints
turn back there, which the DP handles as any point where ``q' = 0``, ``5l/16``
short of the waypoint and on the segment).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..errors import PathError
from ..keywords import checked_keywords
from .base import Path
from .spline import check_points, chordal_parameters

#: Grid points of :meth:`WaypointPath.grid` closer than this (in ``s``) are merged.
GRID_MERGE = 1e-9
#: Largest blend deviation per unit half-length and unit ``sin θ``: ``2 h(1/2) = 5/32``.
DEVIATION_PER_LENGTH = 5.0 / 32.0


def _blend_shape(t: NDArray[np.float64], order: int) -> NDArray[np.float64]:
    """``d^order h / dt^order`` of ``h(t) = t⁶ − 3t⁵ + 5t⁴/2``."""
    if order == 0:
        return t ** 4 * (2.5 - 3.0 * t + t * t)
    if order == 1:
        return t ** 3 * (10.0 - 15.0 * t + 6.0 * t * t)
    if order == 2:
        return 30.0 * t * t * (1.0 - t) ** 2
    if order == 3:
        return 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t)
    if order == 4:
        return 60.0 - 360.0 * t + 360.0 * t * t
    if order == 5:
        return 720.0 * t - 360.0
    return np.full_like(t, 720.0 if order == 6 else 0.0)


def _pinned_indices(pinned: object, n_points: int, names: tuple[str, ...] | None) -> tuple[int, ...]:
    """The pinned waypoints as sorted distinct indices; names looked up in ``names``."""
    items: Sequence[object]
    if isinstance(pinned, (str, int, np.integer)):
        items = [pinned]
    elif isinstance(pinned, (list, tuple, np.ndarray)):
        items = list(pinned)
    else:
        raise PathError(f"pinned = {check.describe(pinned)} must be a sequence of waypoint indices or names")
    indices = set()
    for k, item in enumerate(items):
        where = f"pinned[{k}]"
        if isinstance(item, str):
            if names is None or item not in names:
                known = ", ".join(repr(n) for n in names) if names else "none: pass names=..."
                raise PathError(f"{where} = {item!r} is not a waypoint name (names: {known})")
            indices.add(names.index(item))
            continue
        index = check.integer(where, item, error=PathError)
        if not -n_points <= index < n_points:
            raise PathError(f"{where} = {index} is out of range for {n_points} waypoints "
                            f"(indices 0 … {n_points - 1}, or negative from the end)")
        indices.add(index % n_points)
    return tuple(sorted(indices))


def _names(names: object, n_points: int) -> tuple[str, ...] | None:
    if names is None:
        return None
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        raise PathError(f"names = {check.describe(names)} must be a list of strings, one per waypoint")
    if len(names) != n_points:
        raise PathError(f"names has {len(names)} entries, waypoints has {n_points} rows")
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise PathError(f"names lists {twice!r} twice: each waypoint needs its own name")
    return tuple(names)


@checked_keywords
class WaypointPath(Path):
    """Straight joint-space segments between waypoints, each corner blended inside a tube.

    ``q(s)`` follows the polyline through the waypoints, parameterised by its
    arc length (``s = σ / σ_total``, so waypoint ``j`` sits at the chordal
    parameter ``s_waypoints[j]``, as for :class:`JointPath`), except near each
    interior corner, which a ``C³`` polynomial blend rounds off (module
    docstring): the path never comes further than ``max_deviation`` from the
    polyline (Euclidean in joint space, rad), and each blend uses at most half
    of each adjacent segment.  Along a blend ``|q'|`` dips to ``cos(θ/2)``
    times its value on the segments (``θ`` the turning angle).

    Where the motion must stop, the path is not blended: at every interior
    waypoint with ``max_deviation = 0``, and at each pinned waypoint, which is
    so passed exactly (at rest: passing a corner exactly at speed would need
    a curve through the corner that overshoots it).  A path with stops is only
    ``C⁰`` there and the DP refuses it whole; time its :attr:`sections`, each
    a ``C³`` WaypointPath from one stop to the next, rest to rest, one after
    the other.

    Parameters
    ----------
    waypoints : array, shape (m+1, n)
        Joint positions, rad; ``m >= 1``, consecutive waypoints distinct.
    max_deviation : float
        Radius of the tube around the polyline the path stays in, rad (>= 0;
        0 stops at every waypoint).
    pinned : sequence of int or str, optional
        Waypoints passed exactly (stops): indices (negative from the end) or
        names from ``names``.  The first and last waypoints are always passed
        exactly.
    names : sequence of str, optional
        One name per waypoint, for ``pinned``.

    Attributes
    ----------
    waypoints : ndarray, shape (m+1, n)
    max_deviation : float
    names : tuple of str or None
    pinned : tuple of int
        The pinned waypoints' indices (sorted, from 0).
    stops : tuple of int
        Interior waypoints where the path stops (sorted).
    s_waypoints : ndarray, shape (m+1,)
        The waypoints' parameters (chordal), ``0 … 1``.
    blend_lengths : ndarray, shape (m+1,)
        Each corner's blend half-length ``l`` along the polyline, rad (0 at the
        ends and at stops).
    deviations : ndarray, shape (m+1,)
        Each blend's largest distance to the polyline, ``(5 l / 32) sin θ``, rad.
    length : float
        The polyline's length ``σ_total``, rad (``|q'| = length`` on the segments).

    Examples
    --------
    >>> path = WaypointPath([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], max_deviation=0.05)
    >>> float(path.deviations.max()) <= 0.05
    True
    """

    def __init__(self, waypoints: ArrayLike, max_deviation: float, pinned: Sequence[int | str] = (),
                 names: Sequence[str] | None = None) -> None:
        points = check_points("waypoints", waypoints)
        self.waypoints = points
        self.max_deviation = check.nonnegative("max_deviation", max_deviation, unit="rad")
        self.names = _names(names, len(points))
        sigma_fraction = chordal_parameters(points, "waypoints")
        pinned_indices = _pinned_indices(pinned, len(points), self.names)
        self.pinned = pinned_indices
        m = len(points) - 1
        steps = np.diff(points, axis=0)
        seg_length = np.linalg.norm(steps, axis=1)
        self._units = steps / seg_length[:, None]                          # (m, n)
        self.length = float(seg_length.sum())
        self._sigma = np.concatenate([[0.0], np.cumsum(seg_length)])       # (m+1,)
        self._sigma[-1] = self.length
        self.s_waypoints = sigma_fraction
        interior = range(1, m)
        self.stops = tuple(range(1, m)) if self.max_deviation == 0.0 else \
            tuple(i for i in pinned_indices if 0 < i < m)
        self.blend_lengths = np.zeros(m + 1)
        self.deviations = np.zeros(m + 1)
        self._turns = np.zeros(m + 1, dtype=bool)         # corners where the direction changes
        for i in interior:
            u_in, u_out = self._units[i - 1], self._units[i]
            self._turns[i] = bool(np.any(u_in != u_out))
            if i in self.stops:
                continue
            # sin θ from |u₁ × u₂|² = 1 − (u₁·u₂)², written stably as |u₂ − u₁| |u₂ + u₁| / 2
            sin_turn = 0.5 * float(np.linalg.norm(u_out - u_in) * np.linalg.norm(u_out + u_in))
            half = 0.5 * min(seg_length[i - 1], seg_length[i])
            tube = self.max_deviation / (DEVIATION_PER_LENGTH * sin_turn) if sin_turn > 0.0 else math.inf
            self.blend_lengths[i] = min(half, tube)
            self.deviations[i] = DEVIATION_PER_LENGTH * self.blend_lengths[i] * sin_turn

    @property
    def n_dof(self) -> int:
        return self.waypoints.shape[1]

    @property
    def sections(self) -> tuple[WaypointPath, ...]:
        """The smooth pieces between consecutive stops, in order: ``(self,)`` without stops.

        Each is a WaypointPath over its slice of the waypoints with the same
        ``max_deviation`` (so the same blends); its parameter runs ``0 … 1``
        over that piece.  The motion through all of them, each rest to rest,
        is the motion along this path that stops at the stops.
        """
        if not self.stops:
            return (self,)
        cuts = (0, *self.stops, len(self.waypoints) - 1)
        return tuple(WaypointPath(self.waypoints[a:b + 1], self.max_deviation,
                                  names=None if self.names is None else list(self.names[a:b + 1]))
                     for a, b in zip(cuts[:-1], cuts[1:]))

    def grid(self, intervals: int = 1000, per_blend: int = 40) -> NDArray[np.float64]:
        """A DP grid that resolves the blends: ``intervals`` uniform intervals and ``per_blend`` in each blend.

        A small tube makes short blends of high curvature, which a uniform
        grid steps over (a blend of 0.02 rad on a 3 rad path spans 6 of
        1000 intervals), so the DP, holding its limits between grid points,
        either crawls through them or finds no motion.  This grid adds
        ``per_blend`` uniform intervals across each blend (its ends, the
        knots, included); :func:`cpptp.cp.solve_sections` times a
        WaypointPath on it.

        Parameters
        ----------
        intervals : int
            Uniform intervals over ``[0, 1]`` (>= 2).
        per_blend : int
            Intervals across each blend (>= 0).

        Returns
        -------
        ndarray, shape (K,)
            Increasing from 0 to 1; points closer than ``1e-9`` merged.
        """
        intervals = check.integer("intervals", intervals, lower=2, error=PathError)
        per_blend = check.integer("per_blend", per_blend, lower=0, error=PathError)
        pieces = [np.linspace(0.0, 1.0, intervals + 1)]
        for i in np.flatnonzero(self.blend_lengths > 0.0):
            half = self.blend_lengths[i] / self.length
            pieces.append(np.linspace(self.s_waypoints[i] - half, self.s_waypoints[i] + half, per_blend + 1))
        points = np.unique(np.clip(np.concatenate(pieces), 0.0, 1.0))
        keep = np.concatenate([[True], np.diff(points) > GRID_MERGE])
        points = points[keep]
        if points[-1] != 1.0:                  # the end merged into a point just before it
            points[-1] = 1.0
        return points

    @property
    def continuity_order(self) -> float:
        """3 with a blended corner (``q''''`` jumps at the blend ends), 0 with a stop (a corner or not)."""
        if self.stops:     # at rest there, even where the path runs straight on: cp.solve_sections
            return 0
        return 3 if bool(np.any(self._turns & (self.blend_lengths > 0.0))) else math.inf

    @property
    def interior_knots(self) -> NDArray[np.float64]:
        """The ends of each blend and the stops, as path parameters in ``(0, 1)``, shape ``(J,)``."""
        corner = self.blend_lengths > 0.0
        ends = np.concatenate([self._sigma[corner] - self.blend_lengths[corner],
                               self._sigma[corner] + self.blend_lengths[corner],
                               self._sigma[list(self.stops)]]) / self.length
        return np.unique(ends[(ends > 0.0) & (ends < 1.0)])

    def _derivatives(self, s: NDArray[np.float64], orders: tuple[int, ...]) -> list[NDArray[np.float64]]:
        sigma = s * self.length
        m = len(self.waypoints) - 1
        seg = np.clip(np.searchsorted(self._sigma, sigma, side="right") - 1, 0, m - 1)
        out = {}
        for k in orders:
            if k == 0:
                out[k] = self.waypoints[seg] + (sigma - self._sigma[seg])[:, None] * self._units[seg]
            elif k == 1:
                out[k] = self._units[seg].copy()
            else:
                out[k] = np.zeros((s.size, self.n_dof))
        # a sample on a blend lies on the segment it starts or ends; the blend replaces the line there
        for corner in (seg, seg + 1):
            half = self.blend_lengths[corner]
            inside = np.abs(sigma - self._sigma[corner]) < half
            if not inside.any():
                continue
            i, sg, l = corner[inside], sigma[inside], half[inside]
            u_in, turn = self._units[i - 1], self._units[i] - self._units[i - 1]
            t = (sg - self._sigma[i] + l) / (2.0 * l)
            for k in orders:
                shape = _blend_shape(t, k)[:, None] * turn
                if k == 0:
                    value = self.waypoints[i] + (sg - self._sigma[i])[:, None] * u_in + (2.0 * l)[:, None] * shape
                elif k == 1:
                    value = u_in + shape
                else:
                    value = shape / ((2.0 * l) ** (k - 1))[:, None]
                out[k][inside] = value
        # d/ds = length · d/dσ
        return [out[k] * self.length ** k for k in orders]

    def __repr__(self) -> str:
        return (f"WaypointPath(n_points={len(self.waypoints)}, n_dof={self.n_dof}, "
                f"max_deviation={self.max_deviation!r}, stops={list(self.stops)})")
