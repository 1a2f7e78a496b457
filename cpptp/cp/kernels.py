"""Numba kernels of the phase-plane dynamic programme (docs/theory.md section 4).

Only arrays and scalars cross this boundary.  Constraints are rows

    lo[i, r] <= A[i, r] u + B[i, r] x + C[i, r] + D[i, r] sqrt(x) <= hi[i, r]

at grid point ``i`` (bounds per grid point, so that a margin can tighten them
where a limit would be exceeded between grid points) (torques with viscous
friction in ``D``, accelerations with ``D = 0``), plus an upper bound
``xcap[i]`` on ``x`` from the joint speeds.  The kernels take them stacked:
``rows`` (4, N+1, R) with the planes ``ROW_A … ROW_D`` and ``bounds``
(2, N+1, R) with ``LOWER``, ``UPPER`` (:func:`stack_rows`): every array
argument is unboxed by a kernel's CPython wrapper and passed on at every call
of a helper, which a first run pays for in compile time.

A transition ``x_i -> x_{i+1}`` over interval ``i`` uses the constant
``u = (x_{i+1} − x_i) / (2 Δs_i)`` and must satisfy every row at *both* ends:
at ``(s_i, x_i)`` and at ``(s_{i+1}, x_{i+1})``.  At the left end the rows are
linear in ``u``; at the right end, in ``w = sqrt(x_{i+1})``, each row is a
quadratic ``α w² + β w + γ`` (β from viscous friction), whose admissible set
is found exactly from its roots.

This module holds the rows, the transition over one interval
(:func:`transition_interval`) and the shared constants and compile options;
the sweeps built on them are in :mod:`cpptp.cp.controllable_sets` (the MVC,
the backward controllable sets), :mod:`cpptp.cp.value_kernels` (the forward
pass, the value function) and :mod:`cpptp.cp.interval_kernels`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..jit import kernel

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..jit import _Jit

# Status codes shared with the Python layer (mapped to cpptp.Status in cpptp.cp.solve).
OK = 0
INFEASIBLE_PATH = 1      # no admissible x at some s (e.g. gravity beyond the torque limits)
INFEASIBLE_START = 2     # start speed above the MVC or not controllable
INFEASIBLE_END = 3       # end speed above the MVC or unreachable
NUMERICAL_FAILURE = 4    # the forward pass found an empty transition inside a controllable set

_MAX_PIECES = 8
_INF = np.inf

#: Relative step that moves a root found by the quadratic formula back inside
#: the feasible side when rounding left it just outside (a few ulps).
_ROOT_NUDGE_RTOL = 1e-15
#: Smallest positive double (subnormal): the nudge still moves a root at 0.
_SMALLEST_STEP = 4.9e-324
#: Halvings of ``x`` from the cap when searching for any admissible speed:
#: 100 halvings take 1e12 below 1e-18, after which ``x`` is set to 0.
_HALVING_STEPS = 100
#: Below this ``x`` a halving goes straight to 0 (no underflow into subnormals).
_TINY_X = 1e-300
#: ``x`` below this fraction of the cap counts as standing still (x = 0 is tried next).
_ZERO_X_RTOL = 1e-14
#: Bisection for the edge of an admissible set: stop at this relative width
#: (a few hundred ulps, far below the DP's grid error) ...
_BISECTION_RTOL = 1e-13
#: ... or after this many halvings (a relative width of 1e-13 needs about 43).
_BISECTION_STEPS = 200

#: Kernels called only from other kernels get no CPython or C wrapper: a
#: wrapper that unboxes a dozen arrays is larger than most of these kernels,
#: and every caller links it in and optimises it again, so a cold first solve
#: spent most of its time compiling them (benchmarks/cold_start.py, docs/cp.md).
#: NumPy's error model: no zero-division checks (and the code raising from
#: them) around every division; every division here is guarded or by a
#: validated positive limit, so the results are the same, with less to compile.
#: (:func:`cpptp.jit.kernel`: ``njit(cache=True)`` that falls back to another cache folder, or none.)
_helper: _Jit = kernel(no_cpython_wrapper=True, no_cfunc_wrapper=True, error_model="numpy")
#: The kernels that Python calls.  They write into arrays the caller allocates
#: (``mvc``, ``k_lo``, ``work``, ...): ``np.empty`` inside a kernel compiles an
#: implementation of its own for each rank on a first run.  They release the GIL
#: (``nogil``): a long DP then keeps no other thread waiting, the command's
#: main thread answering Ctrl-C included (:mod:`cpptp.cli.main`).
_entry: _Jit = kernel(no_cfunc_wrapper=True, error_model="numpy", nogil=True)
#: Steps of a kernel, named and written apart for reading, typed and compiled inside each
#: kernel that calls them (Numba's inlining): a helper of its own would link and compile
#: :func:`transition_interval` once more on a first run.
_step: _Jit = kernel(inline="always", no_cpython_wrapper=True, no_cfunc_wrapper=True, error_model="numpy")

#: Planes of ``rows``: the coefficients A, B, C, D of every constraint row.
ROW_A, ROW_B, ROW_C, ROW_D = 0, 1, 2, 3
#: Planes of ``bounds``: each row's lower and upper bound at each grid point.
LOWER, UPPER = 0, 1


@_helper
def _larger(a: float, b: float) -> float:
    """``max(a, b)`` of two floats that are not NaN (with a NaN the two differ; the kernels'
    inputs are validated finite).

    The builtins ``max`` and ``min`` are typed through an overload that Numba
    compiles again for each argument count and each kernel that calls it (seven
    extra compiles on a first run, benchmarks/compile_work.py); one helper per
    operation compiles once.  Integer arguments would compile a second version:
    those keep the builtins.
    """
    return a if a >= b else b


@_helper
def _smaller(a: float, b: float) -> float:
    """``min(a, b)`` of two floats (see :func:`_larger`)."""
    return a if a <= b else b


def stack_rows(A: NDArray[np.float64], B: NDArray[np.float64], C: NDArray[np.float64], D: NDArray[np.float64],
               lo: NDArray[np.float64], hi: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``rows`` (4, N+1, R) and ``bounds`` (2, N+1, R), C-contiguous, from the rows' arrays (N+1, R)."""
    return np.ascontiguousarray(np.stack([A, B, C, D])), np.ascontiguousarray(np.stack([lo, hi]))


#: Shape of the scratch array ``work`` of :func:`transition_interval` (allocate with ``np.empty``):
#: the pieces (lower and upper ends) of the admissible set so far, of the current row, and of their
#: intersection, in these rows.
WORK_SHAPE = (6, _MAX_PIECES)
_CUR_LO, _CUR_HI, _ROW_LO, _ROW_HI, _TMP_LO, _TMP_HI = range(6)


@_helper
def _left_u_interval(rows: NDArray[np.float64], bounds: NDArray[np.float64], i: int, x: float) -> tuple[float, float]:
    """Admissible ``u`` at ``(s_i, x)``: returns ``(u_lo, u_hi)``; empty if ``u_lo > u_hi``."""
    sx = math.sqrt(x)
    ulo = -_INF
    uhi = _INF
    for r in range(rows.shape[2]):
        a = rows[ROW_A, i, r]
        rest = rows[ROW_B, i, r] * x + rows[ROW_C, i, r] + rows[ROW_D, i, r] * sx
        if a == 0.0:
            if rest < bounds[LOWER, i, r] or rest > bounds[UPPER, i, r]:
                return 1.0, 0.0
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
    return ulo, uhi


@_helper
def _root_in(alpha: float, beta: float, gamma: float, level: float, w0: float, w1: float) -> float:
    """The root of ``α w² + β w + γ = level`` in ``[w0, w1]`` where the quadratic is monotone."""
    g = gamma - level
    if alpha == 0.0:
        r = -g / beta
    else:
        disc = beta * beta - 4.0 * alpha * g
        if disc < 0.0:
            disc = 0.0
        sq = math.sqrt(disc)
        # Numerically stable pair of roots.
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


@_helper
def _monotone_piece(alpha: float, beta: float, gamma: float, lo: float, hi: float, w0: float,
                    w1: float) -> tuple[bool, float, float]:
    """``{w in [w0, w1] : lo <= p(w) <= hi}`` (p monotone there): returns ``(found, a, b)``, the piece ``[a, b]``.

    ``p(w) = (α w + β) w + γ``, written out rather than called: every call is
    compiled code of its own.  Scalars only, in and out: an array argument
    (the caller's ``work``) costs a helper that is not inlined an atomic
    reference-count increment and decrement per call, which took half of a
    UR5 transition's time (benchmarks/RESULTS.md, "The DP's solve step").
    """
    p0 = (alpha * w0 + beta) * w0 + gamma
    p1 = (alpha * w1 + beta) * w1 + gamma
    increasing = p1 >= p0
    pmin = p0 if increasing else p1
    pmax = p1 if increasing else p0
    if pmax < lo or pmin > hi:
        return False, w0, w1
    # the bound that the left (right) end can be beyond: lo (hi) where p increases, else hi (lo)
    level_a = lo if increasing else hi
    level_b = hi if increasing else lo
    a = w0
    b = w1
    if (p0 < lo) if increasing else (p0 > hi):
        a = _root_in(alpha, beta, gamma, level_a, w0, w1)
        # step inside if rounding left the root slightly infeasible
        while a < w1:
            pa = (alpha * a + beta) * a + gamma
            if not ((pa < lo) if increasing else (pa > hi)):
                break
            a = _smaller(w1, a + _ROOT_NUDGE_RTOL * _larger(1.0, abs(a)) + _SMALLEST_STEP)
    if (p1 > hi) if increasing else (p1 < lo):
        b = _root_in(alpha, beta, gamma, level_b, w0, w1)
        while b > a:
            pb = (alpha * b + beta) * b + gamma
            if not ((pb > hi) if increasing else (pb < lo)):
                break
            b = _larger(a, b - _ROOT_NUDGE_RTOL * _larger(1.0, abs(b)) - _SMALLEST_STEP)
    pa = (alpha * a + beta) * a + gamma
    pb = (alpha * b + beta) * b + gamma
    if a > b or pa < lo or pa > hi or pb < lo or pb > hi:
        return False, a, b
    return True, a, b


@_helper
def transition_interval(rows: NDArray[np.float64], bounds: NDArray[np.float64], s: NDArray[np.float64], i: int,
                        x: float, y_min: float, y_max: float, work: NDArray[np.float64]) -> tuple[float, float]:
    """Interval ``[y_lo, y_hi]`` of admissible ``x_{i+1}`` reached from ``x_i = x``.

    Intersected with ``[y_min, y_max]`` (the next controllable set).  Returns
    ``(y_lo, y_hi)``; the interval is empty when ``y_lo > y_hi``.  If the
    admissible set has several components, the one reaching highest is kept
    (a subset of the admissible set, never more).  ``work``: scratch of
    :data:`WORK_SHAPE`.
    """
    ds = s[i + 1] - s[i]
    ulo, uhi = _left_u_interval(rows, bounds, i, x)
    if ulo > uhi:
        return 1.0, 0.0
    y_lo = _larger(_larger(x + 2.0 * ds * ulo, y_min), 0.0)
    y_hi = _smaller(x + 2.0 * ds * uhi, y_max)
    if y_lo > y_hi:
        return 1.0, 0.0
    # The admissible set so far: one piece [c_lo, c_hi] in scalars (the common case), or
    # n_cur > 1 pieces in work.  Rows of work are indexed in place, not taken as views: a view
    # is an array (with its reference counting) for Numba to type, lower and optimise.
    n_cur = 1
    c_lo = math.sqrt(y_lo)
    c_hi = math.sqrt(y_hi)
    j = i + 1
    k = 1.0 / (2.0 * ds)
    for r in range(rows.shape[2]):
        # the row at the right end is the quadratic (αw + β)w + γ in w = sqrt(x_{i+1}) on
        # [w0, w1]; its admissible set is up to two intervals, one per monotone piece
        alpha = rows[ROW_A, j, r] * k + rows[ROW_B, j, r]
        beta = rows[ROW_D, j, r]
        gamma = rows[ROW_C, j, r] - rows[ROW_A, j, r] * k * x
        r_lo = bounds[LOWER, j, r]
        r_hi = bounds[UPPER, j, r]
        if n_cur == 1:
            w0 = c_lo
            w1 = c_hi
        else:
            w0 = work[_CUR_LO, 0]
            w1 = work[_CUR_HI, n_cur - 1]
        # the row's pieces [a0, b0] and [a1, b1] (n_row of them)
        n_row = 0
        a0 = b0 = a1 = b1 = 0.0
        if alpha == 0.0 and beta == 0.0:
            if r_lo <= gamma <= r_hi:
                a0 = w0
                b0 = w1
                n_row = 1
        else:
            wv = -beta / (2.0 * alpha) if alpha != 0.0 else w0
            if alpha != 0.0 and w0 < wv < w1:
                found, a, b = _monotone_piece(alpha, beta, gamma, r_lo, r_hi, w0, wv)
                if found:
                    a0 = a
                    b0 = b
                    n_row = 1
                found, a, b = _monotone_piece(alpha, beta, gamma, r_lo, r_hi, wv, w1)
                if found:
                    if n_row == 0:
                        a0 = a
                        b0 = b
                        n_row = 1
                    elif b0 >= a:
                        b0 = b          # the two pieces touch at the vertex: one
                    else:
                        a1 = a
                        b1 = b
                        n_row = 2
            else:
                found, a, b = _monotone_piece(alpha, beta, gamma, r_lo, r_hi, w0, w1)
                if found:
                    a0 = a
                    b0 = b
                    n_row = 1
        if n_row == 0:
            return 1.0, 0.0
        if n_cur == 1 and n_row == 1:
            a = _larger(c_lo, a0)
            b = _smaller(c_hi, b0)
            if not a <= b:
                return 1.0, 0.0
            c_lo = a
            c_hi = b
            continue
        # intersect the current pieces with the row's pieces
        if n_cur == 1:
            work[_CUR_LO, 0] = c_lo
            work[_CUR_HI, 0] = c_hi
        work[_ROW_LO, 0] = a0
        work[_ROW_HI, 0] = b0
        work[_ROW_LO, 1] = a1
        work[_ROW_HI, 1] = b1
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
            return 1.0, 0.0
        for p in range(n_new):
            work[_CUR_LO, p] = work[_TMP_LO, p]
            work[_CUR_HI, p] = work[_TMP_HI, p]
        n_cur = n_new
        c_lo = work[_CUR_LO, 0]
        c_hi = work[_CUR_HI, 0]
    # pieces stay sorted; keep the top one
    if n_cur == 1:
        w_lo = c_lo
        w_hi = c_hi
    else:
        w_lo = work[_CUR_LO, n_cur - 1]
        w_hi = work[_CUR_HI, n_cur - 1]
    y_a = _larger(w_lo * w_lo, y_lo)
    y_b = _smaller(w_hi * w_hi, y_hi)
    if y_a > y_b:
        # squaring moved the ends past each other by rounding: a single point
        y_a = y_b
    return y_a, y_b
