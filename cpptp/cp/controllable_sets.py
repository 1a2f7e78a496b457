"""Numba kernels of the backward half of the DP: the maximum velocity curve and the controllable sets.

Built on the rows and the one-interval transition of :mod:`cpptp.cp.kernels`
(its docstring says how the constraints are stored); arrays and scalars only.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .kernels import (_BISECTION_RTOL, _BISECTION_STEPS, _HALVING_STEPS, _TINY_X, _ZERO_X_RTOL, LOWER, ROW_C,
                      ROW_D, UPPER, _entry, _larger, _left_u_interval, _smaller, _step, transition_interval)

if TYPE_CHECKING:
    from numpy.typing import NDArray

#: Relative step inside a controllable set's top found by bisection (far above the
#: bisection's own 1e-13 and the ulp, far below any duration the tests resolve).
_PINCH_RTOL = 1e-12


def rest_intervals(rows: NDArray[np.float64], bounds: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Intervals on which holding still is admissible, shape (N+1,) (the last entry False).

    ``i`` is flagged where every row's ``C`` (its value at ``x = 0, u = 0``: gravity
    and the Coulomb term) lies within its bounds at ``s_i`` and ``s_{i+1}`` and no
    row at ``s_{i+1}`` has a viscous term (``D``): :func:`controllable_sets` then
    knows that ``x_i = 0`` can enter a ``K_{i+1}`` that holds 0.
    """
    c = rows[ROW_C]
    still = np.all((bounds[LOWER] <= c) & (c <= bounds[UPPER]), axis=1)
    inviscid = ~np.any(rows[ROW_D] != 0.0, axis=1)
    out = np.zeros(c.shape[0], dtype=np.bool_)
    out[:-1] = still[:-1] & still[1:] & inviscid[1:]
    return out


@_entry
def maximum_velocity_curve(rows: NDArray[np.float64], bounds: NDArray[np.float64], xcap: NDArray[np.float64],
                           mvc: NDArray[np.float64]) -> None:
    """MVC into ``mvc`` (N+1,): the largest ``x`` with an admissible ``u`` and within ``xcap``.

    -1 where no ``x`` at all is admissible.  Per grid point: ``xcap`` itself,
    else a halving scan down to the first feasible x and a bisection between
    it and the infeasible one above it (the searches here and in
    :func:`controllable_sets` are written out in one kernel each: every
    kernel level costs compile time of its own on a first run).
    """
    n_grid = rows.shape[1]
    for i in range(n_grid):
        x_cap = xcap[i]
        ulo, uhi = _left_u_interval(rows, bounds, i, x_cap)
        if ulo <= uhi:
            mvc[i] = x_cap
            continue
        found = -1.0
        upper = x_cap
        x = x_cap
        for _ in range(_HALVING_STEPS):
            x = x * 0.5 if x > _TINY_X else 0.0
            if x < _ZERO_X_RTOL * x_cap:
                x = 0.0
            ulo, uhi = _left_u_interval(rows, bounds, i, x)
            if ulo <= uhi:
                found = x
                break
            upper = x
            if x == 0.0:
                break
        if found < 0.0:
            mvc[i] = -1.0
            continue
        lower = found
        for _ in range(_BISECTION_STEPS):
            if upper - lower <= _BISECTION_RTOL * upper:
                break
            mid = 0.5 * (lower + upper)
            ulo, uhi = _left_u_interval(rows, bounds, i, mid)
            if ulo <= uhi:
                lower = mid
            else:
                upper = mid
        mvc[i] = lower


@_step
def _bisect(rows: NDArray[np.float64], bounds: NDArray[np.float64], s: NDArray[np.float64], i: int, good: float,
            bad: float, n_lo: float, n_hi: float, work: NDArray[np.float64]) -> float:
    """The edge between ``good`` (an ``x_i`` that can enter ``[n_lo, n_hi]``) and ``bad`` (one that cannot).

    Bisection to a relative width of ``_BISECTION_RTOL`` of the larger end;
    returns the last ``x`` on the side of ``good``, whichever side of ``bad`` it lies.
    """
    for _ in range(_BISECTION_STEPS):
        upper = bad if bad > good else good
        if abs(bad - good) <= _BISECTION_RTOL * upper:
            break
        mid = 0.5 * (good + bad)
        y0, y1 = transition_interval(rows, bounds, s, i, mid, n_lo, n_hi, work)
        if y0 <= y1:
            good = mid
        else:
            bad = mid
    return good


@_step
def _backward_candidate(rows: NDArray[np.float64], bounds: NDArray[np.float64], s: NDArray[np.float64], i: int,
                        x_cap: float, n_lo: float, n_hi: float, work: NDArray[np.float64]) -> float:
    """The highest ``x_i <= x_cap`` found by running the right-end rows backwards from points of
    ``[n_lo, n_hi]`` that enters it; -1 if none does.

    ``x = y − 2 Δs u`` with ``u`` at the ends and the middle of the admissible
    interval at ``(s_{i+1}, y)``, for 5 points ``y`` even in ``sqrt(x)``: a
    narrow window of x that reaches a narrow target (a nonzero end speed) is
    not jumped over.
    """
    found = -1.0
    ds = s[i + 1] - s[i]
    w_lo = math.sqrt(n_lo)
    w_hi = math.sqrt(n_hi)
    for j in range(5):
        # from the top of the next set down, so later (lower) candidates are rarely tested
        w = w_hi - (w_hi - w_lo) * j / 4.0
        y = _smaller(_larger(w * w, n_lo), n_hi)
        ulo, uhi = _left_u_interval(rows, bounds, i + 1, y)
        if ulo > uhi:
            continue
        for c in range(3):
            u = ulo if c == 0 else (uhi if c == 1 else 0.5 * (ulo + uhi))
            if not math.isfinite(u):
                continue
            x = y - 2.0 * ds * u
            if x < 0.0 or x > x_cap or not x > found:
                continue
            y0, y1 = transition_interval(rows, bounds, s, i, x, n_lo, n_hi, work)
            if y0 <= y1:
                found = x
    return found


@_step
def _halving_scan(rows: NDArray[np.float64], bounds: NDArray[np.float64], s: NDArray[np.float64], i: int,
                  x_cap: float, n_lo: float, n_hi: float, work: NDArray[np.float64]) -> tuple[float, float]:
    """The first ``x_i`` of ``x_cap / 2, x_cap / 4, …, 0`` that enters ``[n_lo, n_hi]`` (-1 if none),
    and the one before it, which does not: returns ``(found, upper)``."""
    upper = x_cap
    x = x_cap
    for _ in range(_HALVING_STEPS):
        x = x * 0.5 if x > _TINY_X else 0.0
        if x < _ZERO_X_RTOL * x_cap:
            x = 0.0
        y0, y1 = transition_interval(rows, bounds, s, i, x, n_lo, n_hi, work)
        if y0 <= y1:
            return x, upper
        upper = x
        if x == 0.0:
            break
    return -1.0, upper


@_entry
def controllable_sets(rows: NDArray[np.float64], bounds: NDArray[np.float64], s: NDArray[np.float64],
                      mvc: NDArray[np.float64], x_end: float, prev_lo: NDArray[np.float64],
                      prev_hi: NDArray[np.float64], unchanged: NDArray[np.bool_], k_lo: NDArray[np.float64],
                      k_hi: NDArray[np.float64], top_next: NDArray[np.float64], rests: NDArray[np.bool_],
                      work: NDArray[np.float64]) -> int:
    """Backward sweep into ``k_lo, k_hi`` (N+1,): ``K_i = [k_lo[i], k_hi[i]]``, the x that can reach ``x_end``.

    ``prev_lo, prev_hi`` (N+1,) are the sets of an earlier sweep on the same rows
    and ``unchanged`` (N+1,) flags the grid points whose bounds and MVC are the
    same as then: ``K_i`` depends only on those at ``i, i+1`` and on ``K_{i+1}``,
    so where all of them are unchanged the earlier ``K_i`` is reused exactly.
    Pass empty arrays for a sweep from scratch.  ``top_next`` (2, N+1) receives
    ``transition_interval(i, k_hi[i], k_lo[i+1], k_hi[i+1])`` where the sweep
    evaluated it (the interval the top of ``K_i`` reaches in ``K_{i+1}``), else
    the empty ``(1, 0)``: the forward pass, which rides the top of the sets on
    most of a path, takes it from there (:func:`cpptp.cp.value_kernels.forward_pass`).
    ``work``: scratch of :data:`WORK_SHAPE`.  Returns ``fail = -1`` on success,
    else the first (largest) index whose set is empty (-1 in ``k_lo, k_hi`` from
    there down).

    The top of ``K_i``: the MVC if it can enter ``K_{i+1}``; else the highest
    backward candidate (:func:`_backward_candidate`), else the first point of
    a halving scan (:func:`_halving_scan`); then a bisection up to the lowest
    ``x`` above it that cannot (:func:`_bisect`).  The bottom: 0 if it can
    enter, else a bisection between 0 and the top.  The steps are inlined at
    Numba's IR level (``_step``); a step that itself called another step
    would cost the first run more compilation.

    ``rests`` (N+1,) flags the intervals ``i`` on which holding still is
    admissible (:func:`rest_intervals`): there ``x_i = 0`` enters ``K_{i+1}``
    where ``0 ∈ K_{i+1}``, and the sweep sets ``k_lo[i] = 0`` without
    evaluating the transition.  ``u = 0, x_{i+1} = 0`` is admissible, and
    :func:`~cpptp.cp.kernels.transition_interval` finds it too, in floating
    point: at ``x = 0`` the left end's ``u`` interval holds 0 exactly (each
    bound minus ``C`` keeps its sign), and each right-end row is ``α w² + C``
    on ``[0, w1]`` (no viscous term), whose piece starts at ``w = 0`` (its
    value there is ``C``, inside the bounds; rounding keeps ``α w² + C`` on
    the side of ``C`` that the sign of ``α`` says), so the set is never empty.
    """
    n_grid = rows.shape[1]
    for i in range(n_grid):
        # not np.full: that would compile an implementation of its own on a first run
        k_lo[i] = -1.0
        k_hi[i] = -1.0
        top_next[0, i] = 1.0
        top_next[1, i] = 0.0
    k_lo[n_grid - 1] = x_end
    k_hi[n_grid - 1] = x_end
    reuse = prev_lo.size == n_grid
    for i in range(n_grid - 2, -1, -1):
        if mvc[i] < 0.0:
            return i
        if reuse and unchanged[i] and unchanged[i + 1] and k_lo[i + 1] == prev_lo[i + 1] \
                and k_hi[i + 1] == prev_hi[i + 1]:
            k_lo[i] = prev_lo[i]
            k_hi[i] = prev_hi[i]
            continue
        n_lo = k_lo[i + 1]
        n_hi = k_hi[i + 1]
        x_cap = mvc[i]
        y0, y1 = transition_interval(rows, bounds, s, i, x_cap, n_lo, n_hi, work)
        if y0 <= y1:
            top = x_cap
            top_next[0, i] = y0
            top_next[1, i] = y1
        else:
            upper = x_cap
            found = _backward_candidate(rows, bounds, s, i, x_cap, n_lo, n_hi, work)
            if found < 0.0:
                found, upper = _halving_scan(rows, bounds, s, i, x_cap, n_lo, n_hi, work)
                if found < 0.0:
                    return i
            top = _bisect(rows, bounds, s, i, found, upper, n_lo, n_hi, work)
            # The edge found is where the reachable interval shrinks to one point: a
            # forward pass that lands an ulp off it finds no step.  A top a little inside,
            # where that interval has width, keeps the sets robust to round-off.
            inside = top * (1.0 - _PINCH_RTOL)
            y0, y1 = transition_interval(rows, bounds, s, i, inside, n_lo, n_hi, work)
            if y0 <= y1:
                top = inside
                top_next[0, i] = y0
                top_next[1, i] = y1
        k_hi[i] = top
        if rests[i] and n_lo == 0.0 and n_hi >= 0.0:
            k_lo[i] = 0.0
            continue
        y0, y1 = transition_interval(rows, bounds, s, i, 0.0, n_lo, n_hi, work)
        k_lo[i] = 0.0 if y0 <= y1 else _bisect(rows, bounds, s, i, top, 0.0, n_lo, n_hi, work)
    return -1
