"""The DP's time-optimal sweeps as they were before issue 18's solve-step work (commit 904834d), in plain Python.

A reference for ``tests/test_dp_reference.py``: the compiled kernels of
:mod:`cpptp.cp.kernels`, :mod:`cpptp.cp.controllable_sets` and
:mod:`cpptp.cp.value_kernels` were restructured for speed (no array argument
to a helper that is not inlined, the admissible set's single piece in
scalars, a sweep that skips evaluations whose outcome it knows, a forward pass
that reuses the sweep's evaluations) and must give the same numbers, bit for
bit.  This is the code of that commit, decorators, annotations and
docstrings removed (``ast.unparse``), the forward pass cut to its
time-optimal branch; Python's floats are IEEE doubles as Numba's are, and
LLVM contracts no multiply-add without fastmath, so the two agree to the bit.
Slow (tens of microseconds a transition): for grids of a few hundred points.
"""

import math

import numpy as np

OK = 0
NUMERICAL_FAILURE = 4
_MAX_PIECES = 8
_INF = np.inf
_ROOT_NUDGE_RTOL = 1e-15
_SMALLEST_STEP = 4.9e-324
_HALVING_STEPS = 100
_TINY_X = 1e-300
_ZERO_X_RTOL = 1e-14
_BISECTION_RTOL = 1e-13
_BISECTION_STEPS = 200
_PINCH_RTOL = 1e-12
ROW_A, ROW_B, ROW_C, ROW_D = 0, 1, 2, 3
LOWER, UPPER = 0, 1
_CUR_LO, _CUR_HI, _ROW_LO, _ROW_HI, _TMP_LO, _TMP_HI = range(6)


def _larger(a, b):
    return a if a >= b else b


def _smaller(a, b):
    return a if a <= b else b


def _left_u_interval(rows, bounds, i, x):
    sx = math.sqrt(x)
    ulo = -_INF
    uhi = _INF
    for r in range(rows.shape[2]):
        a = rows[ROW_A, i, r]
        rest = rows[ROW_B, i, r] * x + rows[ROW_C, i, r] + rows[ROW_D, i, r] * sx
        if a == 0.0:
            if rest < bounds[LOWER, i, r] or rest > bounds[UPPER, i, r]:
                return (1.0, 0.0)
        elif a > 0.0:
            v = (bounds[LOWER, i, r] - rest) / a
            if v > ulo:
                ulo = v
            v = (bounds[UPPER, i, r] - rest) / a
            if v < uhi:
                uhi = v
        else:
            v = (bounds[UPPER, i, r] - rest) / a
            if v > ulo:
                ulo = v
            v = (bounds[LOWER, i, r] - rest) / a
            if v < uhi:
                uhi = v
    return (ulo, uhi)


def _root_in(alpha, beta, gamma, level, w0, w1):
    g = gamma - level
    if alpha == 0.0:
        r = -g / beta
    else:
        disc = beta * beta - 4.0 * alpha * g
        if disc < 0.0:
            disc = 0.0
        sq = math.sqrt(disc)
        if beta >= 0.0:
            t = -0.5 * (beta + sq)
        else:
            t = -0.5 * (beta - sq)
        r1 = t / alpha
        r2 = g / t if t != 0.0 else r1
        mid = 0.5 * (w0 + w1)
        r = r1 if abs(r1 - mid) <= abs(r2 - mid) else r2
    if r < w0:
        r = w0
    if r > w1:
        r = w1
    return r


def _monotone_piece(alpha, beta, gamma, lo, hi, w0, w1, work, count):
    p0 = (alpha * w0 + beta) * w0 + gamma
    p1 = (alpha * w1 + beta) * w1 + gamma
    increasing = p1 >= p0
    pmin = p0 if increasing else p1
    pmax = p1 if increasing else p0
    if pmax < lo or pmin > hi:
        return count
    level_a = lo if increasing else hi
    level_b = hi if increasing else lo
    a = w0
    b = w1
    if p0 < lo if increasing else p0 > hi:
        a = _root_in(alpha, beta, gamma, level_a, w0, w1)
        while a < w1:
            pa = (alpha * a + beta) * a + gamma
            if not (pa < lo if increasing else pa > hi):
                break
            a = _smaller(w1, a + _ROOT_NUDGE_RTOL * _larger(1.0, abs(a)) + _SMALLEST_STEP)
    if p1 > hi if increasing else p1 < lo:
        b = _root_in(alpha, beta, gamma, level_b, w0, w1)
        while b > a:
            pb = (alpha * b + beta) * b + gamma
            if not (pb > hi if increasing else pb < lo):
                break
            b = _larger(a, b - _ROOT_NUDGE_RTOL * _larger(1.0, abs(b)) - _SMALLEST_STEP)
    pa = (alpha * a + beta) * a + gamma
    pb = (alpha * b + beta) * b + gamma
    if a > b or pa < lo or pa > hi or (pb < lo) or (pb > hi):
        return count
    if count < _MAX_PIECES:
        work[_ROW_LO, count] = a
        work[_ROW_HI, count] = b
        count += 1
    return count


def transition_interval(rows, bounds, s, i, x, y_min, y_max, work):
    ds = s[i + 1] - s[i]
    ulo, uhi = _left_u_interval(rows, bounds, i, x)
    if ulo > uhi:
        return (1.0, 0.0)
    y_lo = _larger(_larger(x + 2.0 * ds * ulo, y_min), 0.0)
    y_hi = _smaller(x + 2.0 * ds * uhi, y_max)
    if y_lo > y_hi:
        return (1.0, 0.0)
    n_cur = 1
    work[_CUR_LO, 0] = math.sqrt(y_lo)
    work[_CUR_HI, 0] = math.sqrt(y_hi)
    j = i + 1
    k = 1.0 / (2.0 * ds)
    for r in range(rows.shape[2]):
        alpha = rows[ROW_A, j, r] * k + rows[ROW_B, j, r]
        beta = rows[ROW_D, j, r]
        gamma = rows[ROW_C, j, r] - rows[ROW_A, j, r] * k * x
        r_lo = bounds[LOWER, j, r]
        r_hi = bounds[UPPER, j, r]
        w0 = work[_CUR_LO, 0]
        w1 = work[_CUR_HI, n_cur - 1]
        n_row = 0
        if alpha == 0.0 and beta == 0.0:
            if r_lo <= gamma <= r_hi:
                work[_ROW_LO, 0] = w0
                work[_ROW_HI, 0] = w1
                n_row = 1
        else:
            wv = -beta / (2.0 * alpha) if alpha != 0.0 else w0
            if alpha != 0.0 and w0 < wv < w1:
                n_row = _monotone_piece(alpha, beta, gamma, r_lo, r_hi, w0, wv, work, n_row)
                n_row = _monotone_piece(alpha, beta, gamma, r_lo, r_hi, wv, w1, work, n_row)
                if n_row == 2 and work[_ROW_HI, 0] >= work[_ROW_LO, 1]:
                    work[_ROW_HI, 0] = work[_ROW_HI, 1]
                    n_row = 1
            else:
                n_row = _monotone_piece(alpha, beta, gamma, r_lo, r_hi, w0, w1, work, n_row)
        n_new = 0
        for p in range(n_cur):
            for q in range(n_row):
                a = _larger(work[_CUR_LO, p], work[_ROW_LO, q])
                b = _smaller(work[_CUR_HI, p], work[_ROW_HI, q])
                if a <= b and n_new < _MAX_PIECES:
                    work[_TMP_LO, n_new] = a
                    work[_TMP_HI, n_new] = b
                    n_new += 1
        if n_new == 0:
            return (1.0, 0.0)
        for p in range(n_new):
            work[_CUR_LO, p] = work[_TMP_LO, p]
            work[_CUR_HI, p] = work[_TMP_HI, p]
        n_cur = n_new
    w_lo = work[_CUR_LO, n_cur - 1]
    w_hi = work[_CUR_HI, n_cur - 1]
    y_a = _larger(w_lo * w_lo, y_lo)
    y_b = _smaller(w_hi * w_hi, y_hi)
    if y_a > y_b:
        y_a = y_b
    return (y_a, y_b)


def maximum_velocity_curve(rows, bounds, xcap, mvc):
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


def _bisect(rows, bounds, s, i, good, bad, n_lo, n_hi, work):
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


def _backward_candidate(rows, bounds, s, i, x_cap, n_lo, n_hi, work):
    found = -1.0
    ds = s[i + 1] - s[i]
    w_lo = math.sqrt(n_lo)
    w_hi = math.sqrt(n_hi)
    for j in range(5):
        w = w_hi - (w_hi - w_lo) * j / 4.0
        y = _smaller(_larger(w * w, n_lo), n_hi)
        ulo, uhi = _left_u_interval(rows, bounds, i + 1, y)
        if ulo > uhi:
            continue
        for c in range(3):
            u = ulo if c == 0 else uhi if c == 1 else 0.5 * (ulo + uhi)
            if not math.isfinite(u):
                continue
            x = y - 2.0 * ds * u
            if x < 0.0 or x > x_cap or (not x > found):
                continue
            y0, y1 = transition_interval(rows, bounds, s, i, x, n_lo, n_hi, work)
            if y0 <= y1:
                found = x
    return found


def _halving_scan(rows, bounds, s, i, x_cap, n_lo, n_hi, work):
    upper = x_cap
    x = x_cap
    for _ in range(_HALVING_STEPS):
        x = x * 0.5 if x > _TINY_X else 0.0
        if x < _ZERO_X_RTOL * x_cap:
            x = 0.0
        y0, y1 = transition_interval(rows, bounds, s, i, x, n_lo, n_hi, work)
        if y0 <= y1:
            return (x, upper)
        upper = x
        if x == 0.0:
            break
    return (-1.0, upper)


def controllable_sets(rows, bounds, s, mvc, x_end, prev_lo, prev_hi, unchanged, k_lo, k_hi, work):
    n_grid = rows.shape[1]
    for i in range(n_grid):
        k_lo[i] = -1.0
        k_hi[i] = -1.0
    k_lo[n_grid - 1] = x_end
    k_hi[n_grid - 1] = x_end
    reuse = prev_lo.size == n_grid
    for i in range(n_grid - 2, -1, -1):
        if mvc[i] < 0.0:
            return i
        if reuse and unchanged[i] and unchanged[i + 1] and (k_lo[i + 1] == prev_lo[i + 1]) and (k_hi[i + 1] == prev_hi[i + 1]):
            k_lo[i] = prev_lo[i]
            k_hi[i] = prev_hi[i]
            continue
        n_lo = k_lo[i + 1]
        n_hi = k_hi[i + 1]
        x_cap = mvc[i]
        y0, y1 = transition_interval(rows, bounds, s, i, x_cap, n_lo, n_hi, work)
        if y0 <= y1:
            top = x_cap
        else:
            upper = x_cap
            found = _backward_candidate(rows, bounds, s, i, x_cap, n_lo, n_hi, work)
            if found < 0.0:
                found, upper = _halving_scan(rows, bounds, s, i, x_cap, n_lo, n_hi, work)
                if found < 0.0:
                    return i
            top = _bisect(rows, bounds, s, i, found, upper, n_lo, n_hi, work)
            inside = top * (1.0 - _PINCH_RTOL)
            y0, y1 = transition_interval(rows, bounds, s, i, inside, n_lo, n_hi, work)
            if y0 <= y1:
                top = inside
        k_hi[i] = top
        y0, y1 = transition_interval(rows, bounds, s, i, 0.0, n_lo, n_hi, work)
        k_lo[i] = 0.0 if y0 <= y1 else _bisect(rows, bounds, s, i, top, 0.0, n_lo, n_hi, work)
    return -1


def _lowered(rows, bounds, s, i, y, lowest, n_lo, n_hi, work):
    w_lo = math.sqrt(lowest)
    w_hi = math.sqrt(y)
    above = y
    for j in range(1, 65):
        w = w_hi - (w_hi - w_lo) * j / 64.0
        z = _larger(w * w, lowest)
        y0, y1 = transition_interval(rows, bounds, s, i, z, n_lo, n_hi, work)
        if y0 <= y1:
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
            return (lower, y0, y1)
        above = z
    return (-1.0, 1.0, 0.0)


def forward_pass(rows, bounds, s, k_lo, k_hi, x_start, xs, work):
    """The time-optimal forward pass (``value=None``) into ``xs``: ``(status, fail_index, evaluations)``."""
    n_grid = rows.shape[1]
    xs[0] = x_start
    evals = 0
    y0 = 1.0
    y1 = 0.0
    for i in range(n_grid - 1):
        if i == 0:
            y0, y1 = transition_interval(rows, bounds, s, i, x_start, k_lo[1], k_hi[1], work)
        if y0 > y1:
            return (NUMERICAL_FAILURE, i, evals)
        y = y1
        evals += 1
        xs[i + 1] = y
        if i + 2 >= n_grid:
            break
        n_lo = k_lo[i + 2]
        n_hi = k_hi[i + 2]
        lowest = y0
        y0, y1 = transition_interval(rows, bounds, s, i + 1, y, n_lo, n_hi, work)
        if y0 <= y1:
            continue
        lower, y0, y1 = _lowered(rows, bounds, s, i + 1, y, lowest, n_lo, n_hi, work)
        if lower < 0.0:
            return (NUMERICAL_FAILURE, i + 1, evals)
        xs[i + 1] = lower
    return (OK, -1, evals)
