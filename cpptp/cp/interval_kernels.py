"""Numba kernel of the check between grid points (:mod:`cpptp.cp.intervals`).

Arrays and scalars only, as in :mod:`cpptp.cp.kernels`; one pass over the
intervals without temporaries (the NumPy version spent as long as a DP run on
N = 5000 grids, mostly in memory traffic).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..jit import kernel
from .kernels import _larger, _smaller

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..jit import _Jit

#: As in :mod:`cpptp.cp.kernels`: no CPython or C wrapper where only Numba calls, NumPy's
#: error model (no zero-division checks: the divisors are validated positive limits or guarded).
#: (:func:`cpptp.jit.kernel`: ``njit(cache=True)`` that falls back to another cache folder, or none.)
_helper: _Jit = kernel(no_cpython_wrapper=True, no_cfunc_wrapper=True, error_model="numpy")
_entry: _Jit = kernel(no_cfunc_wrapper=True, error_model="numpy", nogil=True)


@_helper
def _parabola_max(v0: float, vm: float, v1: float, inflate: float) -> tuple[float, float]:
    """Largest value on [0, 1] of the parabola through (0, v0), (½, vm), (1, v1), its bulge
    ``vm − (v0 + v1)/2`` multiplied by ``inflate`` first; returns it and the bulge."""
    bulge = vm - 0.5 * (v0 + v1)
    curv = 4.0 * inflate * bulge          # p(θ) = v0 + (Δ + curv) θ − curv θ²
    slope = (v1 - v0) + curv
    top = _larger(v0, v1)
    if curv > 0.0:
        theta = slope / (2.0 * curv)
        if 0.0 < theta < 1.0:
            top = _larger(top, v0 + slope * slope / (4.0 * curv))
    return top, bulge


@_helper
def _viscous_sides(p: float, d: float, w_high: float, w_low: float) -> tuple[float, float]:
    """``p + d sqrt(x)`` with ``sqrt(x)`` replaced by its upper (``w_high``) or lower (``w_low``)
    bound, whichever makes the value larger, and then smaller: returns ``(upper, lower)``."""
    if d >= 0.0:
        return p + d * w_high, p + d * w_low
    return p + d * w_low, p + d * w_high


#: Planes of the stacked rows of :func:`check_intervals`: ``A, B, C`` without the Coulomb part,
#: ``D``, and the Coulomb part.
_A, _B, _CS, _D, _COULOMB = range(5)
#: Planes of its stacked limits: each row's lower and upper bound and its scale.
_LO, _HI, _SCALE = range(3)


@_entry
def check_intervals(rows: NDArray[np.float64], rows_mid: NDArray[np.float64], limits: NDArray[np.float64],
                    dq: NDArray[np.float64], dqm: NDArray[np.float64], vmax2: NDArray[np.float64],
                    x: NDArray[np.float64], u: NDArray[np.float64], check_safety: float, tighten_safety: float,
                    rtol: float, margins: NDArray[np.float64], margin_speed: NDArray[np.float64]) -> tuple[int, float]:
    """Check a profile inside every interval and raise the margins where it fails.

    Rows ``A u + B x + Cs + D sqrt(x) + coul`` at the grid points (``rows``,
    shape (5, N+1, R), planes ``A, B, Cs, D, coul``) and at the midpoints
    (``rows_mid``, (5, N, R)); ``Cs`` is ``C`` without the Coulomb part
    ``coul``.  ``limits`` (3, R): each row's lower and upper bound and its scale.
    Speeds ``x q'²`` against ``vmax2`` (n,) with ``dq`` (N+1, n) and ``dqm``
    (N, n).  ``x`` (N+1,), ``u`` (N,) the profile.  ``margins`` (2, N+1, R):
    the lower and upper bounds' margins, and ``margin_speed`` (N+1, n), raised
    in place, never lowered.  Returns ``(failed, worst)``: the number of
    failing (interval, limit) pairs and the largest estimated ratio.  (The
    arrays come stacked: a kernel's CPython wrapper unboxes each array
    argument, compiled code of its own on a first run.)
    """
    n_int = u.size
    n_rows = rows.shape[2]
    n_dof = dq.shape[1]
    failed = 0
    worst = 0.0
    for i in range(n_int):
        x0 = x[i]
        x1 = x[i + 1]
        xm = 0.5 * (x0 + x1)
        uu = u[i]
        w0 = math.sqrt(x0)
        w1 = math.sqrt(x1)
        wm = math.sqrt(xm)
        # sqrt(x) lies below its tangent at the midpoint and above its chord (concave)
        slope = 0.5 / wm if wm > 0.0 else 0.0
        tan0 = wm + (x0 - xm) * slope
        tan1 = wm + (x1 - xm) * slope
        chord_m = 0.5 * (w0 + w1)
        for r in range(n_rows):
            p0 = rows[_A, i, r] * uu + rows[_B, i, r] * x0 + rows[_CS, i, r]
            p1 = rows[_A, i + 1, r] * uu + rows[_B, i + 1, r] * x1 + rows[_CS, i + 1, r]
            pm = rows_mid[_A, i, r] * uu + rows_mid[_B, i, r] * xm + rows_mid[_CS, i, r]
            d0 = rows[_D, i, r]
            d1 = rows[_D, i + 1, r]
            dm = rows_mid[_D, i, r]
            true0 = p0 + d0 * w0
            true1 = p1 + d1 * w1
            up0, dn0 = _viscous_sides(p0, d0, tan0, w0)
            up1, dn1 = _viscous_sides(p1, d1, tan1, w1)
            upm, dnm = _viscous_sides(pm, dm, wm, chord_m)
            r0 = rows[_COULOMB, i, r]
            r1 = rows[_COULOMB, i + 1, r]
            rm = rows_mid[_COULOMB, i, r]
            r_top = _larger(_larger(r0, r1), rm)
            r_bottom = _smaller(_smaller(r0, r1), rm)
            top, bulge_up = _parabola_max(up0, upm, up1, check_safety)
            neg_bottom, bulge_dn = _parabola_max(-dn0, -dnm, -dn1, check_safety)
            high = top + r_top
            low = -neg_bottom + r_bottom
            worst = _larger(_larger(worst, high / limits[_SCALE, r]), -low / limits[_SCALE, r])
            slack = rtol * limits[_SCALE, r]
            if high > limits[_HI, r] + slack:
                failed += 1
                extra = tighten_safety * _larger(bulge_up, 0.0)
                margins[1, i, r] = _larger(margins[1, i, r], extra + (up0 - true0) + (r_top - r0))
                margins[1, i + 1, r] = _larger(margins[1, i + 1, r], extra + (up1 - true1) + (r_top - r1))
            if low < limits[_LO, r] - slack:
                failed += 1
                extra = tighten_safety * _larger(bulge_dn, 0.0)
                margins[0, i, r] = _larger(margins[0, i, r], extra + (true0 - dn0) + (r0 - r_bottom))
                margins[0, i + 1, r] = _larger(margins[0, i + 1, r], extra + (true1 - dn1) + (r1 - r_bottom))
        for k in range(n_dof):
            f_top, f_bulge = _parabola_max(x0 * (dq[i, k] * dq[i, k]), xm * (dqm[i, k] * dqm[i, k]),
                                           x1 * (dq[i + 1, k] * dq[i + 1, k]), check_safety)
            worst = _larger(worst, math.sqrt(_larger(f_top, 0.0) / vmax2[k]))
            if f_top > vmax2[k] * (1.0 + rtol):
                failed += 1
                extra = tighten_safety * _larger(f_bulge, 0.0)
                margin_speed[i, k] = _larger(margin_speed[i, k], extra)
                margin_speed[i + 1, k] = _larger(margin_speed[i + 1, k], extra)
    return failed, worst


@_helper
def _triple_max(v0: float, vm: float, v1: float, inflate: float) -> float:
    """Largest value on [0, 1] of the parabola through (0, v0), (½, vm), (1, v1), its bulge
    multiplied by ``inflate`` (the dense check's test: its peak counts where ``0 < slope < 2 curv``)."""
    curv = 4.0 * inflate * (vm - 0.5 * (v0 + v1))
    slope = (v1 - v0) + curv
    top = _larger(v0, v1)
    if curv > 0.0 and slope > 0.0 and slope < 2.0 * curv:
        top = _larger(top, v0 + slope * slope / (4.0 * curv))
    return top


@_entry
def check_dense(index: NDArray[np.intp], theta: NDArray[np.float64], rows_a: NDArray[np.float64],
                rows_b: NDArray[np.float64], rows_c: NDArray[np.float64], rows_d: NDArray[np.float64],
                limits: NDArray[np.float64], speed: NDArray[np.float64], vmax2: NDArray[np.float64],
                x: NDArray[np.float64], u: NDArray[np.float64], check_safety: float, tighten_safety: float,
                rtol: float, margins: NDArray[np.float64], margin_speed: NDArray[np.float64]) -> tuple[int, float]:
    """The dense check of the intervals ``index`` (K,): each at ``P = theta.size`` points ``θ_j``.

    ``rows_a, rows_b, rows_c, rows_d`` (K P, R): ``A, B, C, D`` of the rows at
    the points (interval after interval), ``limits`` (3, R) each row's lower and upper bound and
    scale, ``speed`` (K P, S) the speed rows' ``c`` and ``vmax2`` (S,) their
    limits squared.  On the profile ``x`` (N+1,), ``u`` (N,): the largest
    (smallest) value of the parabolas through the triples ``2j, 2j+1, 2j+2``
    of each row, bulges inflated by ``check_safety``, against the bounds;
    where one passes by ``e``, both ends of the interval get
    ``tighten_safety e`` more margin (``margins`` (2, N+1, R): lower and upper;
    ``margin_speed`` (N+1, S)), the left ends of all intervals first, then
    the right ends, as sums.  Returns ``(failed, worst)``: the failing
    (interval, limit) pairs and the largest estimated ratio.
    """
    n_points = theta.size
    n_intervals = index.size
    n_rows = rows_a.shape[1]
    n_speed = speed.shape[1]
    raise_hi = np.zeros((n_intervals, n_rows))
    raise_lo = np.zeros((n_intervals, n_rows))
    raise_speed = np.zeros((n_intervals, n_speed))
    xs = np.empty(n_points)
    values = np.empty(n_points)
    failed = 0
    worst = -np.inf
    for k in range(n_intervals):
        i = index[k]
        for j in range(n_points):
            xs[j] = x[i] + theta[j] * (x[i + 1] - x[i])
        base = k * n_points
        for r in range(n_rows):
            for j in range(n_points):
                p = base + j
                values[j] = (rows_a[p, r] * u[i] + rows_b[p, r] * xs[j] + rows_c[p, r]
                             + rows_d[p, r] * math.sqrt(_larger(xs[j], 0.0)))
            top = -np.inf
            neg_bottom = -np.inf
            for t in range(0, n_points - 2, 2):
                top = _larger(top, _triple_max(values[t], values[t + 1], values[t + 2], check_safety))
                neg_bottom = _larger(neg_bottom, _triple_max(-values[t], -values[t + 1], -values[t + 2],
                                                             check_safety))
            scale = limits[2, r]
            worst = _larger(worst, _larger(top, neg_bottom) / scale)
            excess = top - limits[1, r]
            if excess > rtol * scale:
                failed += 1
                raise_hi[k, r] = tighten_safety * excess
            excess = limits[0, r] + neg_bottom
            if excess > rtol * scale:
                failed += 1
                raise_lo[k, r] = tighten_safety * excess
        for c in range(n_speed):
            for j in range(n_points):
                v = speed[base + j, c]
                values[j] = xs[j] * (v * v)
            top = -np.inf
            for t in range(0, n_points - 2, 2):
                top = _larger(top, _triple_max(values[t], values[t + 1], values[t + 2], check_safety))
            worst = _larger(worst, math.sqrt(_larger(top, 0.0) / vmax2[c]))
            excess = top - vmax2[c]
            if excess > rtol * vmax2[c]:
                failed += 1
                raise_speed[k, c] = tighten_safety * excess
    for end in range(2):
        for k in range(n_intervals):
            i = index[k] + end
            for r in range(n_rows):
                margins[1, i, r] = margins[1, i, r] + raise_hi[k, r]
                margins[0, i, r] = margins[0, i, r] + raise_lo[k, r]
            for c in range(n_speed):
                margin_speed[i, c] = margin_speed[i, c] + raise_speed[k, c]
    return failed, worst
