"""The clearance between samples: a Lipschitz bound on each pair's distance, refined by bisection.

Along a curve ``q(x)`` (a path's ``s``, or a motion's time ``t``) each point
of a geometry object ``g`` moves at most at ``Σ_k C[g, k] |dq_k/dx|``
(:func:`cpptp.scene.links.speed_bounds`), so a pair's signed distance
``d(x)`` changes at most at ``L = Σ_k (C[a, k] + C[b, k]) U_k`` over an
interval where ``|dq_k/dx| ≤ U_k``.  On ``[x_a, x_b]`` (length ``h``)
``d ≥ max(d_a − L (x − x_a), d_b − L (x_b − x))``, whose smallest value is

    lower = (d_a + d_b − L h) / 2.

:func:`refine` bisects every interval whose lower bound is more than
``tolerance`` below the smallest sampled distance (or below a floor such as
a safety distance that the samples keep), until none is: then the true
minimum lies within ``tolerance`` under the smallest sample, and the bound
itself is a proved lower bound of every distance along the curve.

A broad phase first (``sphere_bounds``, :meth:`cpptp.scene.cell.Cell.sphere_bounds`):
each pair's bounding-sphere distance ``b(x) <= d(x)`` (where positive) moves
no faster than ``d`` itself, so the same interval bound holds for it.  A
pair whose sphere bound stays above ``u = max(0, d_p*(x*))`` over every
interval of the first points (``p*, x*``: the pair and point of the
smallest sphere bound, whose exact distance is an upper bound of the
minimum) is proved farther than every later smallest sample: it can never
be the minimum, never makes an interval need bisection, and keeps any
floor the samples keep.  coal evaluates only the other pairs, and the
result is the one every pair would give.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Refined", "refine"]


@dataclass(frozen=True)
class Refined:
    """What :func:`refine` found.

    Attributes
    ----------
    x : ndarray, shape (K,)
        The evaluated points, increasing.
    distances : ndarray, shape (K, Q)
        The signed distance, m, at each point of each pair in ``pairs``.
    lower : float
        A lower bound of every pair's distance along the whole curve, m.
    converged : bool
        Whether every interval's bound is within the tolerance (else the sample budget ran out).
    pairs : ndarray of int, shape (Q,)
        The pair of each column of ``distances``: the pairs evaluated; every
        other pair is proved farther than ``lower`` along the whole curve.
    """

    x: NDArray[np.float64]
    distances: NDArray[np.float64]
    lower: float
    converged: bool
    pairs: NDArray[np.intp]


def refine(distances: Callable[[NDArray[np.float64], NDArray[np.intp]], NDArray[np.float64]],
           speeds: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]],
           pair_bounds: NDArray[np.float64], x: NDArray[np.float64], tolerance: float,
           floor: float | None, max_samples: int,
           sphere_bounds: Callable[[NDArray[np.float64]], NDArray[np.float64] | None] | None = None) -> Refined:
    """Bisect ``x`` until the interval bound proves the minimum distance within ``tolerance``.

    Parameters
    ----------
    distances : callable
        ``(x (K,), pairs (Q,)) -> (K, Q)``: those pairs' signed distances, m.
    speeds : callable
        ``(x_a (I,), x_b (I,)) -> (I, n)``: bounds of ``|dq_k/dx|`` over each interval.
    pair_bounds : ndarray, shape (P, n)
        ``C[a] + C[b]`` per pair, m per unit joint motion.
    x : ndarray, shape (K,)
        The first points, increasing, K >= 2.
    tolerance : float
        How far, m, the proved bound may stay under the smallest sample.
    floor : float or None
        Also bisect intervals whose bound is under ``floor`` while every sample keeps it.
    max_samples : int
        Stop (``converged = False``) before more points than this are evaluated.
    sphere_bounds : callable, optional
        ``x (K,) -> (K, P)``: lower bounds of each pair's distance, valid
        where positive, or ``None``; the pairs they prove far are left out
        (see the module).  Default: every pair evaluated.
    """
    x = np.asarray(x, dtype=float)
    joint_speeds = speeds(x[:-1], x[1:])                     # (I, n), kept for the intervals not split
    pairs, far = _near_pairs(distances, joint_speeds, pair_bounds, x, sphere_bounds)
    pair_bounds = pair_bounds[pairs]
    values = distances(x, pairs)
    while True:
        lower = _interval_bounds(values, joint_speeds, pair_bounds, np.diff(x)).min(axis=1)
        smallest = float(values.min())
        refine_mask = lower < smallest - tolerance
        if floor is not None and smallest >= floor:
            refine_mask |= lower < floor
        refine_mask &= np.diff(x) > 1e-12 * max(1.0, float(abs(x[-1])))     # no splitting of a float's ulp
        count = int(refine_mask.sum())
        if count == 0 or x.size + count > max_samples:
            bound = min(smallest, float(lower.min()) if lower.size else smallest, far)
            return Refined(x, values, bound, count == 0, pairs)
        starts, ends = x[:-1][refine_mask], x[1:][refine_mask]
        middles = 0.5 * (starts + ends)
        new_values = distances(middles, pairs)
        # a split interval's halves in its place: the first at its old index shifted by the splits before it
        at = np.arange(refine_mask.size) + np.cumsum(refine_mask) - refine_mask
        split_speeds = np.empty((joint_speeds.shape[0] + count, joint_speeds.shape[1]))
        split_speeds[at[~refine_mask]] = joint_speeds[~refine_mask]
        halves = speeds(np.concatenate((starts, middles)), np.concatenate((middles, ends)))   # one call
        split_speeds[at[refine_mask]] = halves[:count]
        split_speeds[at[refine_mask] + 1] = halves[count:]
        joint_speeds = split_speeds
        order = np.argsort(np.concatenate((x, middles)), kind="stable")
        x = np.concatenate((x, middles))[order]
        values = np.concatenate((values, new_values))[order]


def _near_pairs(distances: Callable[[NDArray[np.float64], NDArray[np.intp]], NDArray[np.float64]],
                joint_speeds: NDArray[np.float64], pair_bounds: NDArray[np.float64], x: NDArray[np.float64],
                sphere_bounds: Callable[[NDArray[np.float64]], NDArray[np.float64] | None] | None,
                ) -> tuple[NDArray[np.intp], float]:
    """The pairs the broad phase cannot prove far (see the module), and the smallest bound of the others, m."""
    every = np.arange(pair_bounds.shape[0])
    spheres = None if sphere_bounds is None else sphere_bounds(x)
    if spheres is None:
        return every, np.inf
    row, column = np.unravel_index(int(np.argmin(spheres)), spheres.shape)
    # an upper bound of the minimum along the curve: one pair's exact distance at one point
    upper = max(0.0, float(distances(x[[row]], every[[column]])[0, 0]))
    proved = _interval_bounds(spheres, joint_speeds, pair_bounds, np.diff(x)).min(axis=0)
    far = proved > upper
    return every[~far], float(proved[far].min()) if far.any() else np.inf


def _interval_bounds(values: NDArray[np.float64], joint_speeds: NDArray[np.float64],
                     pair_bounds: NDArray[np.float64], h: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest distance each interval can hold, per pair, m: shape (I, P)."""
    rates = joint_speeds @ pair_bounds.T                     # (I, P): m per unit x
    start, end = values[:-1], values[1:]
    return np.minimum(0.5 * (start + end - rates * h[:, None]), np.minimum(start, end))
