"""The DP's compiled sweeps against the code they replaced (``tests/dp_reference.py``), bit for bit.

Issue 18's solve step made the MVC, controllable-set and forward-pass kernels
faster without changing a number: ``_monotone_piece`` takes and returns
scalars, ``transition_interval`` keeps a single admissible piece in scalars,
the backward sweep knows without evaluating it that ``x_i = 0`` enters
``K_{i+1}`` where holding still is admissible, and the forward pass takes the
interval that the top of a set reaches from the sweep.  Each case here runs
the compiled kernels and the Python transcription of the old ones on the same
rows, and asserts equal bits in every set, profile and status: seeded random
problems (seed arm and UR5, viscous and Coulomb friction, acceleration
limits, start and end speeds), rows tightened at random per grid point (as
the margins of the check between grid points do), and rows made up so that
the right end's quadratics have their vertex inside (several pieces).
"""

from __future__ import annotations

import numpy as np
import pytest

import dp_reference as ref
from numba import njit

from cpptp.cp import controllable_sets, kernels, project, value_kernels
from cpptp.cp.projection import X_CAP

from robustness_cases import problem

#: Problems of tests/robustness_cases.py's suite (seed 18) that the cases below draw.
SUITE_SEED = 18
#: Grids small enough for the Python reference (tens of microseconds a transition).
GRID = 60


def _bits(a):
    return np.asarray(a, dtype=float).view(np.int64)


_transition = kernels.transition_interval


@njit(cache=False)
def _transitions(rows, bounds, s, x, y_min, y_max, out):
    """``transition_interval`` over interval 0 of case ``c``'s rows ``rows[c]`` (4, 2, R), into ``out[c]``."""
    work = np.empty((6, 8))
    for c in range(x.size):
        out[c, 0], out[c, 1] = _transition(rows[c], bounds[c], s, 0, x[c], y_min[c], y_max[c], work)


def _random_intervals(rng, n, n_rows=4, ds=0.05):
    """``n`` one-interval cases: rows (n, 4, 2, R), bounds (n, 2, 2, R), ``s``, ``x``, ``y_min``, ``y_max``.

    At the right end most rows are quadratics in ``w = sqrt(x_{i+1})`` whose vertex lies
    inside the window and whose value there passes a bound (below it where ``α > 0``,
    above where ``α < 0``): their admissible sets are two pieces, and the running
    intersection holds several.
    """
    k = 1.0 / (2.0 * ds)
    rows = np.empty((n, 4, 2, n_rows))
    rows[:, 0] = rng.normal(0.0, 0.1, (n, 2, n_rows)) * (rng.random((n, 2, n_rows)) > 0.1)
    rows[:, 1] = rng.normal(0.0, 1.0, (n, 2, n_rows))
    rows[:, 2] = rng.normal(0.0, 1.0, (n, 2, n_rows))
    rows[:, 3] = rng.normal(0.0, 1.0, (n, 2, n_rows)) * (rng.random((n, 2, n_rows)) > 0.3)
    x = rng.uniform(0.0, 2.0, n) * (rng.random(n) > 0.1)
    bounds = np.empty((n, 2, 2, n_rows))
    bounds[:, 0], bounds[:, 1] = -20.0, 20.0
    A, B, C, D = rows[:, 0, 1], rows[:, 1, 1], rows[:, 2, 1], rows[:, 3, 1]
    alpha = A * k + B
    vertex = rng.uniform(0.2, 1.5, (n, n_rows))
    D[:] = np.where(rng.random((n, n_rows)) < 0.6, -2.0 * alpha * vertex, D)
    gamma = C - A * k * x[:, None]
    at_vertex = gamma - D ** 2 / (4.0 * alpha)
    past = rng.uniform(0.0, 0.3, (n, n_rows)) * np.abs(alpha) * vertex ** 2
    bounds[:, 0, 1] = np.minimum(np.where(alpha > 0, at_vertex + past, -20.0), gamma - 1e-3)
    bounds[:, 1, 1] = np.maximum(np.where(alpha < 0, at_vertex - past, 20.0), gamma + 1e-3)
    y_min = rng.uniform(0.0, 0.5, n) * (rng.random(n) > 0.5)
    y_max = y_min + rng.uniform(0.5, 4.0, n)
    return np.ascontiguousarray(rows), np.ascontiguousarray(bounds), np.array([0.0, ds]), x, y_min, y_max


def _old_transitions(rows, bounds, s, x, y_min, y_max):
    out, work = np.empty((x.size, 2)), np.empty(kernels.WORK_SHAPE)
    with np.errstate(all="ignore"):
        for c in range(x.size):
            out[c] = ref.transition_interval(rows[c], bounds[c], s, 0, x[c], y_min[c], y_max[c], work)
    return out


def test_transition_interval_equals_the_old_code_on_sets_of_several_pieces():
    rows, bounds, s, x, y_min, y_max = _random_intervals(np.random.default_rng((SUITE_SEED, 1)), 3000)
    mine = np.empty((x.size, 2))
    _transitions(rows, bounds, s, x, y_min, y_max, mine)
    old = _old_transitions(rows, bounds, s, x, y_min, y_max)
    assert np.array_equal(_bits(mine), _bits(old)), np.flatnonzero((_bits(mine) != _bits(old)).any(axis=1))[:5]
    assert np.count_nonzero(mine[:, 0] <= mine[:, 1]) > x.size // 2      # most cases have a motion


def test_holding_still_enters_the_next_set_where_the_sweep_assumes_it():
    """The backward sweep sets ``k_lo[i] = 0`` without evaluating the transition from ``x_i = 0`` where
    ``0 ∈ K_{i+1}``, every row's ``C`` lies within its bounds at both ends and no row at ``i + 1`` is
    viscous: the transition from rest is then never empty (the old code's evaluation and the new one)."""
    rng = np.random.default_rng((SUITE_SEED, 2))
    rows, bounds, s, _, _, y_max = _random_intervals(rng, 3000)
    rows[:, 3, 1] = 0.0                                                 # no viscous row at i + 1
    C = rows[:, 2]
    width = rng.uniform(0.0, 2.0, bounds.shape)
    width[rng.random(bounds.shape) < 0.1] = 0.0                         # holding still right at a bound
    bounds = np.ascontiguousarray(np.stack([C - width[:, 0], C + width[:, 1]], axis=1))
    x, y_min = np.zeros(y_max.size), np.zeros(y_max.size)
    mine = np.empty((x.size, 2))
    _transitions(rows, bounds, s, x, y_min, y_max, mine)
    old = _old_transitions(rows, bounds, s, x, y_min, y_max)
    assert np.all(mine[:, 0] <= mine[:, 1]) and np.all(old[:, 0] <= old[:, 1])


def _both(rows, bounds, s, xcap, x_end, x_start):
    """MVC, sets and profile from the compiled kernels and from the reference: two tuples of arrays and codes."""
    n_grid = s.size
    out = []
    for compiled in (True, False):
        mvc, k_lo, k_hi, x = np.empty(n_grid), np.empty(n_grid), np.empty(n_grid), np.full(n_grid, np.nan)
        work = np.empty(kernels.WORK_SHAPE)
        none = (np.zeros(0), np.zeros(0), np.zeros(0, dtype=np.bool_))
        with np.errstate(all="ignore"):
            if compiled:
                controllable_sets.maximum_velocity_curve(rows, bounds, xcap, mvc)
            else:
                ref.maximum_velocity_curve(rows, bounds, xcap, mvc)
            if np.any(mvc < 0):
                out.append((mvc, None, None, None, -2, -2))
                continue
            end = min(x_end, mvc[-1])
            if compiled:
                top_next = np.empty((2, n_grid))
                fail = controllable_sets.controllable_sets(rows, bounds, s, mvc, end, *none, k_lo, k_hi, top_next,
                                                           controllable_sets.rest_intervals(rows, bounds), work)
            else:
                fail = ref.controllable_sets(rows, bounds, s, mvc, end, *none, k_lo, k_hi, work)
            code = -1
            if fail < 0 and k_lo[0] <= x_start <= k_hi[0]:
                if compiled:
                    code, _, _ = value_kernels.forward_pass(rows, bounds, np.ones(1), 0, s, k_lo, k_hi, top_next,
                                                            None, 0, 0.0, x_start, 1e-8, x, work)
                else:
                    code, _, _ = ref.forward_pass(rows, bounds, s, k_lo, k_hi, x_start, x, work)
        out.append((mvc, k_lo, k_hi, x, int(fail), int(code)))
    return out


def _assert_same(label, rows, bounds, s, xcap, x_end=0.0, x_start=0.0):
    mine, old = _both(rows, bounds, s, xcap, x_end, x_start)
    assert mine[4:] == old[4:], (label, mine[4:], old[4:])
    for name, a, b in zip(("mvc", "k_lo", "k_hi", "x"), mine[:4], old[:4]):
        if a is None:
            continue
        assert np.array_equal(_bits(a), _bits(b)), (label, name, np.flatnonzero(_bits(a) != _bits(b))[:5])
    return mine


def _rows(pd):
    A, B, C, D, lo, hi = pd.constraint_rows()
    n_grid = pd.s.size
    lo = np.ascontiguousarray(np.broadcast_to(lo, (n_grid, lo.size)))
    hi = np.ascontiguousarray(np.broadcast_to(hi, (n_grid, hi.size)))
    return A, B, C, D, lo, hi


@pytest.mark.parametrize("k", range(8))
def test_sweeps_equal_the_old_code_on_random_problems(k):
    p = problem(SUITE_SEED, k, grids=(GRID,))
    pd = project(p.robot, p.path, p.grid)
    A, B, C, D, lo, hi = _rows(pd)
    xcap = np.minimum(pd.speed_bound(), X_CAP)
    speeds = (p.end_speed ** 2, p.start_speed ** 2)
    rows, bounds = kernels.stack_rows(A, B, C, D, lo, hi)
    _assert_same(p.label, rows, bounds, pd.s, xcap, *speeds)
    # the bounds tightened at random grid points, by up to a fifth of their width (the check's margins)
    rng = np.random.default_rng((SUITE_SEED, k, 1))
    tight = rng.random(lo.shape) < 0.3
    width = hi - lo
    lo_t = lo + np.where(tight, rng.uniform(0.0, 0.2, lo.shape) * width, 0.0)
    hi_t = hi - np.where(tight, rng.uniform(0.0, 0.2, lo.shape) * width, 0.0)
    rows, bounds = kernels.stack_rows(A, B, C, D, lo_t, hi_t)
    _assert_same(p.label + ", tightened", rows, bounds, pd.s, xcap * rng.uniform(0.5, 1.0, xcap.size), *speeds)


@pytest.mark.parametrize("seed", range(4))
def test_sweeps_equal_the_old_code_where_sets_have_several_pieces(seed):
    """Strong viscous rows of either sign and accelerations of mixed signs: quadratics in
    ``w = sqrt(x)`` with their vertex inside the interval, rows with ``A = 0``, gravity at the limit."""
    rng = np.random.default_rng((SUITE_SEED, 100 + seed))
    n_grid, n_rows = GRID + 1, 5
    s = np.linspace(0.0, 1.0, n_grid)
    phase = rng.uniform(0, 2 * np.pi, n_rows)
    smooth = np.sin(3.0 * s[:, None] + phase[None, :])
    A = 2.0 * smooth + rng.normal(0.0, 0.05, (n_grid, n_rows))
    A[:, 0] = 0.0                                            # a row without u
    B = rng.normal(0.0, 1.0, n_rows)[None, :] * np.cos(2.0 * s[:, None] + phase[None, :])
    C = 0.3 * rng.normal(0.0, 1.0, n_rows)[None, :] * np.cos(s[:, None] + phase[None, :])
    D = rng.normal(0.0, 3.0, n_rows)[None, :] * np.ones((n_grid, 1))
    D[:, -1] = 0.0                                           # a row without viscous term
    D[: n_grid // 3, :] = 0.0                                # the shortcut of x = 0 applies on part of the path
    hi = np.ones((n_grid, n_rows)) * rng.uniform(1.0, 3.0, n_rows)
    lo = -hi
    lo[n_grid // 2, 1] = C[n_grid // 2, 1]                   # holding still exactly at a bound
    rows, bounds = kernels.stack_rows(A, B, C, D, lo, hi)
    xcap = np.full(n_grid, 5.0)
    for x_end, x_start in ((0.0, 0.0), (0.3, 0.1)):
        _assert_same(f"made-up rows {seed}, ends {x_start}/{x_end}", rows, bounds, s, xcap, x_end, x_start)
