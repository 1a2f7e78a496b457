"""Numba kernels of the DP's value function and of its forward pass (docs/theory.md §4).

The rows and the transition interval are those of :mod:`cpptp.cp.kernels`.
The value function is what only ``energy_weight > 0`` (or ``levels > 0``)
needs; :func:`forward_pass` serves both problems, and its time-optimal
specialisation (``value=None``) compiles none of the value-function code.
Arrays and scalars only.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from ..jit import kernel
from .kernels import (_BISECTION_RTOL, _BISECTION_STEPS, _INF, _MAX_PIECES, NUMERICAL_FAILURE, OK, ROW_A,
                      ROW_B, ROW_C, ROW_D, _entry, _larger, _smaller, _step, transition_interval)

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..jit import _Jit

#: Numba's defaults (Python's error model), cached (:func:`cpptp.jit.kernel`).
_kernel: _Jit = kernel()
_SIXTH = 1.0 / 6.0
#: Floor of ``w = sqrt(y)`` in the golden-section stop test: a bracket at w -> 0
#: ends at an absolute width of tol * 1e-12 rather than never.
_W_FLOOR = 1e-12
#: Golden-section steps at most (0.618^300 ~ 1e-63: the tolerance stops it first).
_GOLDEN_STEPS = 300


@_kernel
def _stage_cost(rows: NDArray[np.float64], tau_max: NDArray[np.float64], n_torque: int, s: NDArray[np.float64],
                i: int, x: float, y: float, energy_weight: float) -> float:
    """``Δt (1 + k_E e)``, e the mean over both ends of ``Σ (tau_k / tau_max,k)²``."""
    ds = s[i + 1] - s[i]
    sx = math.sqrt(x)
    sy = math.sqrt(y)
    den = sx + sy
    if den <= 0.0:
        return _INF
    dt = 2.0 * ds / den
    if energy_weight == 0.0:
        return dt
    u = (y - x) / (2.0 * ds)
    e = 0.0
    for k in range(n_torque):
        j = i + 1
        t0 = rows[ROW_A, i, k] * u + rows[ROW_B, i, k] * x + rows[ROW_C, i, k] + rows[ROW_D, i, k] * sx
        t1 = rows[ROW_A, j, k] * u + rows[ROW_B, j, k] * y + rows[ROW_C, j, k] + rows[ROW_D, j, k] * sy
        e += 0.5 * ((t0 / tau_max[k]) ** 2 + (t1 / tau_max[k]) ** 2)
    return dt * (1.0 + energy_weight * e)


@_kernel
def _level_w(w_lo: float, w_hi: float, n_levels: int, j: int) -> float:
    """``w = sqrt(x)`` of level ``j`` of ``n_levels`` on ``[w_lo, w_hi]``, dense at both ends.

    ``w = w_lo + (w_hi − w_lo) g(t)``, ``t = j/(M−1)``, with two parabolas
    ``g = 2t²`` (``t < ½``) and ``1 − 2(1−t)²``: levels ``O(1/M²)`` apart at
    the ends.  The value function has a boundary layer at the top of the
    controllable set (braking just in time is dear), where evenly spaced
    levels put no point, so a time–energy optimum just below the top was
    rounded to a whole level below it; in ``t`` a square-root-like edge
    becomes smooth, which the cubic interpolation needs.  (Cosine spacing
    did about as well, but its ``acos`` made a solve about twice as slow.)
    """
    t = j / (n_levels - 1)
    g = 2.0 * t * t if t < 0.5 else 1.0 - 2.0 * (1.0 - t) * (1.0 - t)
    return w_lo + (w_hi - w_lo) * g


@_kernel
def _level_position(w_lo: float, w_hi: float, n_levels: int, w: float) -> float:
    """Fractional level index of ``w`` (the inverse of :func:`_level_w`), in ``[0, n_levels − 1]``."""
    r = (w - w_lo) / (w_hi - w_lo)
    if r <= 0.0:
        return 0.0
    if r >= 1.0:
        return n_levels - 1.0
    t = math.sqrt(0.5 * r) if r < 0.5 else 1.0 - math.sqrt(0.5 - 0.5 * r)
    return t * (n_levels - 1)


@_kernel
def _interp_value(value: NDArray[np.float64], w_lo: float, w_hi: float, n_levels: int, w: float, cubic: bool) -> float:
    """A stage's value at ``x = w²``, interpolated in the level index (see :func:`_level_w`).

    ``cubic``: through the four nearest levels (third order: evenly spaced
    linear interpolation left the DP up to 0.2 % above the convex optimum at
    40 levels, benchmarks/convex_gap.py); linear next to a level that cannot
    reach the end, and with fewer than four levels.  Otherwise linear, which
    keeps monotone levels monotone: the time-optimal minimiser is then the
    upper end of the reachable interval, as it must be (a cubic can dip
    below the top level next to the steep top of the controllable set).
    """
    if n_levels == 1 or w_hi <= w_lo:
        return value[0]
    pos = _level_position(w_lo, w_hi, n_levels, w)
    if pos <= 0.0:
        return value[0]
    if pos >= n_levels - 1:
        return value[n_levels - 1]
    j = int(pos)
    f = pos - j
    v0 = value[j]
    v1 = value[j + 1]
    if f == 0.0:
        return v0
    if v0 == _INF or v1 == _INF:
        # a level that cannot reach the end: do not trust the segment next to it
        return _INF
    if cubic and n_levels >= 4:
        k0 = min(max(j - 1, 0), n_levels - 4)
        p0 = value[k0]
        p1 = value[k0 + 1]
        p2 = value[k0 + 2]
        p3 = value[k0 + 3]
        if p0 < _INF and p1 < _INF and p2 < _INF and p3 < _INF:
            # Newton's forward differences on the nodes 0, 1, 2, 3 of t = pos − k0
            t = pos - k0
            d1 = p1 - p0
            d2 = p2 - 2.0 * p1 + p0
            d3 = p3 - 3.0 * (p2 - p1) - p0
            return p0 + t * (d1 + (t - 1.0) * (0.5 * d2 + (t - 2.0) * (d3 * _SIXTH)))
    return v0 + f * (v1 - v0)


@_kernel
def _best_next(rows: NDArray[np.float64], tau_max: NDArray[np.float64], n_torque: int, s: NDArray[np.float64],
               i: int, x: float, y_lo: float, y_hi: float, value_next: NDArray[np.float64], w_lo: float,
               w_hi: float, n_levels: int, energy_weight: float, tol: float) -> tuple[float, float, int]:
    """Minimise stage cost + interpolated value over ``y ∈ [y_lo, y_hi]``.

    Golden-section search in ``w = sqrt(y)``, then the two ends are compared
    too, so a monotone objective (the time-optimal case) lands exactly on an end.
    Returns ``(y, cost, evaluations)``.
    """
    a = math.sqrt(y_lo)
    b = math.sqrt(y_hi)
    cubic = energy_weight > 0.0
    evals = 0
    best_y = y_hi
    best = _stage_cost(rows, tau_max, n_torque, s, i, x, y_hi, energy_weight) + \
        _interp_value(value_next, w_lo, w_hi, n_levels, b, cubic)
    evals += 1
    if b - a <= tol * _larger(b, _W_FLOOR):
        return best_y, best, evals
    c_lo = _stage_cost(rows, tau_max, n_torque, s, i, x, y_lo, energy_weight) + \
        _interp_value(value_next, w_lo, w_hi, n_levels, a, cubic)
    evals += 1
    if c_lo < best:
        best = c_lo
        best_y = y_lo
    if energy_weight == 0.0:
        # Δt and the time-to-go both decrease in y: the minimum is at an end.
        return best_y, best, evals
    invphi = 0.6180339887498949
    c = b - invphi * (b - a)
    d = a + invphi * (b - a)
    fc = _stage_cost(rows, tau_max, n_torque, s, i, x, c * c, energy_weight) + \
        _interp_value(value_next, w_lo, w_hi, n_levels, c, cubic)
    fd = _stage_cost(rows, tau_max, n_torque, s, i, x, d * d, energy_weight) + \
        _interp_value(value_next, w_lo, w_hi, n_levels, d, cubic)
    evals += 2
    for _ in range(_GOLDEN_STEPS):
        if b - a <= tol * _larger(b, _W_FLOOR):
            break
        if fc < fd:
            b = d
            d = c
            fd = fc
            c = b - invphi * (b - a)
            fc = _stage_cost(rows, tau_max, n_torque, s, i, x, c * c, energy_weight) + \
                _interp_value(value_next, w_lo, w_hi, n_levels, c, cubic)
        else:
            a = c
            c = d
            fc = fd
            d = a + invphi * (b - a)
            fd = _stage_cost(rows, tau_max, n_torque, s, i, x, d * d, energy_weight) + \
                _interp_value(value_next, w_lo, w_hi, n_levels, d, cubic)
        evals += 1
    if fc < best:
        best = fc
        best_y = c * c
    if fd < best:
        best = fd
        best_y = d * d
    return _smaller(_larger(best_y, y_lo), y_hi), best, evals


@_kernel
def value_function(rows: NDArray[np.float64], bounds: NDArray[np.float64], tau_max: NDArray[np.float64],
                   n_torque: int, s: NDArray[np.float64], k_lo: NDArray[np.float64], k_hi: NDArray[np.float64],
                   n_levels: int, energy_weight: float, tol: float) -> tuple[NDArray[np.float64], int]:
    """Backward Bellman recursion (eq. 7) on ``n_levels`` levels per stage.

    Returns ``(value (N+1, M), evaluations)``; ``value[i, j]`` belongs to
    ``x = _level_w(w_lo, w_hi, M, j)²`` with ``w = sqrt(k)``: levels in
    ``sqrt(x)``, dense at both ends of the controllable set.
    """
    n_grid = rows.shape[1]
    value = np.full((n_grid, n_levels), _INF)
    value[n_grid - 1, :] = 0.0
    work = np.empty((6, _MAX_PIECES))
    evals = 0
    for i in range(n_grid - 2, -1, -1):
        w_lo = math.sqrt(k_lo[i])
        w_hi = math.sqrt(k_hi[i])
        nw_lo = math.sqrt(k_lo[i + 1])
        nw_hi = math.sqrt(k_hi[i + 1])
        m_next = n_levels if nw_hi > nw_lo else 1
        for j in range(n_levels):
            w = _level_w(w_lo, w_hi, n_levels, j) if n_levels > 1 else w_hi
            x = _smaller(_larger(w * w, k_lo[i]), k_hi[i])
            y0, y1 = transition_interval(rows, bounds, s, i, x, k_lo[i + 1], k_hi[i + 1], work)
            if y0 > y1:
                continue
            y, cost, ev = _best_next(rows, tau_max, n_torque, s, i, x, y0, y1, value[i + 1],
                                     nw_lo, nw_hi, m_next, energy_weight, tol)
            evals += ev
            value[i, j] = cost
    return value, evals


@_kernel
def _bellman_next(rows: NDArray[np.float64], tau_max: NDArray[np.float64], n_torque: int, s: NDArray[np.float64],
                  i: int, x: float, y0: float, y1: float, value_next: NDArray[np.float64], next_lo: float,
                  next_hi: float, n_levels: int, energy_weight: float, tol: float) -> tuple[float, int]:
    """The Bellman minimiser ``x_{i+1}`` over the reachable interval ``[y0, y1]`` from ``x_i = x``.

    ``value_next``: the value function at grid point ``i + 1`` on the levels of
    its controllable set ``[next_lo, next_hi]``.  Where no level is reachable
    (an infinite cost) the top ``y1``.  Returns ``(x_{i+1}, evaluations)``.
    """
    nw_lo = math.sqrt(next_lo)
    nw_hi = math.sqrt(next_hi)
    m_next = n_levels if nw_hi > nw_lo else 1
    y, cost, ev = _best_next(rows, tau_max, n_torque, s, i, x, y0, y1, value_next,
                             nw_lo, nw_hi, m_next, energy_weight, tol)
    if not cost < _INF:
        y = y1
    return y, ev


@_step
def _lowered(rows: NDArray[np.float64], bounds: NDArray[np.float64], s: NDArray[np.float64], i: int, y: float,
             lowest: float, n_lo: float, n_hi: float, work: NDArray[np.float64]) -> tuple[float, float, float]:
    """The highest ``x_i`` in ``[lowest, y]`` whose reachable interval meets ``[n_lo, n_hi]``,
    for an ``x_i = y`` whose interval does not.

    A scan of 64 points even in ``sqrt(x)`` down from ``y``, then a
    bisection between the first that can go on and the one above it.
    Returns ``(x_i, y0, y1)``, ``[y0, y1]`` its reachable interval;
    ``x_i = -1`` where none of the 64 can go on.
    """
    w_lo = math.sqrt(lowest)
    w_hi = math.sqrt(y)
    above = y
    for j in range(1, 65):
        w = w_hi - (w_hi - w_lo) * j / 64.0
        z = _larger(w * w, lowest)
        y0, y1 = transition_interval(rows, bounds, s, i, z, n_lo, n_hi, work)
        if y0 <= y1:
            # kernels._bisect written out: a step inlined into an inlined step costs the first run
            # more compilation (benchmarks/compile_work.py)
            lower = z
            upper = above
            for _ in range(_BISECTION_STEPS):
                if upper - lower <= _BISECTION_RTOL * upper:
                    break
                mid = 0.5 * (lower + upper)
                y0, y1 = transition_interval(rows, bounds, s, i, mid, n_lo, n_hi, work)
                if y0 <= y1:
                    lower = mid
                else:
                    upper = mid
            y0, y1 = transition_interval(rows, bounds, s, i, lower, n_lo, n_hi, work)
            return lower, y0, y1
        above = z
    return -1.0, 1.0, 0.0


@_entry
def forward_pass(rows: NDArray[np.float64], bounds: NDArray[np.float64], tau_max: NDArray[np.float64],
                 n_torque: int, s: NDArray[np.float64], k_lo: NDArray[np.float64], k_hi: NDArray[np.float64],
                 top_next: NDArray[np.float64], value: NDArray[np.float64] | None, n_levels: int,
                 energy_weight: float, x_start: float, tol: float, xs: NDArray[np.float64],
                 work: NDArray[np.float64]) -> tuple[int, int, int]:
    """Forward pass from ``x_start`` repeating the minimisation at the actual x (docs/theory.md §4).

    ``value=None`` is the time-optimal pass (``energy_weight == 0``): stage
    time and time-to-go both fall as ``x_{i+1}`` rises, so the Bellman
    minimiser is the top of the reachable interval and no value function is
    needed.  ``value is None`` is decided from the argument's type when Numba
    compiles (its dead-branch pruning), so that specialisation does not
    compile the value-function code (:func:`_bellman_next`): a time-optimal
    first solve is mostly compilation (docs/cp.md, "First run").

    A chosen ``x_{i+1} = y`` that cannot make the following step (possible
    where a controllable set is not an interval, with strong viscous
    friction: its hull then contains states that cannot go on) is lowered to
    the highest one in ``[y0, y]`` that can (:func:`_lowered`, inlined at
    Numba's IR level: a helper of its own that calls
    :func:`transition_interval` would be one more module for LLVM to optimise
    with all of it linked in).  ``top_next`` (2, N+1): the intervals that the
    tops of the sets reach, as :func:`~cpptp.cp.controllable_sets.controllable_sets`
    left them; a step to ``x_{i+1} = k_hi[i+1]`` takes the interval from there
    where it is not empty (the same call, so the same numbers) rather than
    evaluating it again.  The profile goes into ``xs`` (N+1,); ``work``: scratch of
    :data:`~cpptp.cp.kernels.WORK_SHAPE`.  Returns ``(status, fail_index, evaluations)``.
    """
    n_grid = rows.shape[1]
    xs[0] = x_start
    evals = 0
    y0 = 1.0
    y1 = 0.0
    for i in range(n_grid - 1):
        if i == 0:
            # inside the loop, so that i is not a literal (a literal compiles its own specialisation)
            y0, y1 = transition_interval(rows, bounds, s, i, x_start, k_lo[1], k_hi[1], work)
        if y0 > y1:
            return NUMERICAL_FAILURE, i, evals
        if value is None:
            y = y1
            evals += 1
        else:
            y, ev = _bellman_next(rows, tau_max, n_torque, s, i, xs[i], y0, y1, value[i + 1],
                                  k_lo[i + 1], k_hi[i + 1], n_levels, energy_weight, tol)
            evals += ev
        xs[i + 1] = y
        if i + 2 >= n_grid:
            break
        # the interval reachable from y; lower y where it is empty
        n_lo = k_lo[i + 2]
        n_hi = k_hi[i + 2]
        lowest = y0
        if y == k_hi[i + 1]:
            y0 = top_next[0, i + 1]
            y1 = top_next[1, i + 1]
            if y0 <= y1:
                continue
        y0, y1 = transition_interval(rows, bounds, s, i + 1, y, n_lo, n_hi, work)
        if y0 <= y1:
            continue
        lower, y0, y1 = _lowered(rows, bounds, s, i + 1, y, lowest, n_lo, n_hi, work)
        if lower < 0.0:
            return NUMERICAL_FAILURE, i + 1, evals
        xs[i + 1] = lower
    return OK, -1, evals
