"""One run of the DP on given bounds (:func:`run_dp`): the maximum velocity curve, the controllable
sets, the value function and the forward pass (:mod:`cpptp.cp.kernels`), and the refusals that say
where and why a run found no motion."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..status import Status
from . import controllable_sets, kernels, value_kernels
from .profile import interval_times
from .projection import X_CAP, PathDynamics, row_all
from .result import _Profile, _Refusal

#: The kernels' integer status codes (:mod:`cpptp.cp.kernels`) as a :class:`cpptp.Status`.
_KERNEL_STATUS = {
    kernels.OK: Status.OK,
    kernels.INFEASIBLE_PATH: Status.INFEASIBLE,
    kernels.INFEASIBLE_START: Status.INFEASIBLE_START,
    kernels.INFEASIBLE_END: Status.INFEASIBLE_END,
    kernels.NUMERICAL_FAILURE: Status.NUMERICAL_FAILURE,
}


#: Relative slack when a boundary speed is compared with the MVC or the
#: controllable set: those come out of a bisection to 1e-13 (cp/kernels.py),
#: so a speed requested right at the edge is not refused for round-off.
BOUNDARY_RTOL = 1e-12


def run_dp(pd: PathDynamics, lo: NDArray[np.float64], hi: NDArray[np.float64], xcap: NDArray[np.float64],
           levels: int, energy_weight: float, x_start: float, x_end: float, start_speed: float, end_speed: float,
           tolerance: float, earlier: _Profile | None = None,
           stacked: NDArray[np.float64] | None = None, stacked_bounds: NDArray[np.float64] | None = None) -> _Profile:
    """MVC, controllable sets, value function and forward pass on the bounds ``lo, hi`` (N+1, R).

    ``xcap`` (N+1,): the path-speed bound ``ṡ²`` of the joint speeds, 1/s²;
    ``x_start, x_end``: the boundary ``ṡ²``, 1/s² (``start_speed, end_speed``
    as given, 1/s, for the messages).  ``earlier``: the profile of a previous
    round on the same rows, whose controllable sets are reused where neither
    the bounds nor the MVC changed.  ``stacked``: ``pd``'s rows as
    :meth:`~cpptp.cp.projection.PathDynamics.dp_rows` gives them, where the caller runs several rounds on them;
    ``stacked_bounds``: ``lo, hi`` stacked (2, N+1, R), where the caller has them so.
    """
    n_grid = pd.s.size
    rows = pd.dp_rows() if stacked is None else stacked
    bounds = np.ascontiguousarray(np.stack([lo, hi])) if stacked_bounds is None else stacked_bounds
    mvc = np.empty(n_grid)
    controllable_sets.maximum_velocity_curve(rows, bounds, np.minimum(xcap, X_CAP), mvc)
    refusal = _mvc_refusal(pd, mvc, x_start, x_end, start_speed, end_speed)
    if refusal is not None:
        return refusal.profile(np.full(n_grid, np.nan), mvc, np.full(n_grid, -1.0), np.full(n_grid, -1.0))
    x_end = min(x_end, mvc[-1])
    k_lo, k_hi, top_next, work, fail_i = _controllable_sets(rows, bounds, pd.s, mvc, x_end, lo, hi, earlier)
    refusal = _controllable_refusal(pd.s, k_lo, k_hi, fail_i, x_start, start_speed, end_speed)
    if refusal is not None:
        return refusal.profile(np.full(n_grid, np.nan), mvc, k_lo, k_hi)
    x_start = min(max(x_start, k_lo[0]), k_hi[0])
    x, evaluations, refusal = _forward_pass(pd, rows, bounds, k_lo, k_hi, top_next, work, levels, energy_weight,
                                            x_start, tolerance)
    if refusal is not None:
        return refusal.profile(np.full(n_grid, np.nan), mvc, k_lo, k_hi, evaluations)
    return _Profile(Status.OK, "", None, x, mvc, k_lo, k_hi, evaluations, lo, hi)


def _mvc_refusal(pd: PathDynamics, mvc: NDArray[np.float64], x_start: float, x_end: float, start_speed: float,
                 end_speed: float) -> _Refusal | None:
    """A grid point without admissible speed, or a boundary speed above the MVC; None if neither."""
    s = pd.s
    bad = np.flatnonzero(mvc < 0)
    if bad.size:
        i = int(bad[0])
        tau0 = pd.torque(i, 0.0, 0.0)
        k = int(np.argmax(np.abs(tau0) / pd.max_torque))
        return _Refusal(Status.INFEASIBLE,
                        f"no admissible path speed at s = {s[i]:.6g} (grid point {i}): e.g. holding "
                        f"still needs |tau[{k}]| = {abs(tau0[k]):.6g} Nm against the limit "
                        f"{pd.max_torque[k]:.6g} Nm", float(s[i]))
    if x_end > mvc[-1] * (1 + BOUNDARY_RTOL):
        return _Refusal(Status.INFEASIBLE_END,
                        f"end_speed = {end_speed!r} 1/s is above the maximum velocity curve at s = 1 "
                        f"(largest admissible {np.sqrt(mvc[-1]):.6g} 1/s)", 1.0)
    if x_start > mvc[0] * (1 + BOUNDARY_RTOL):
        return _Refusal(Status.INFEASIBLE_START,
                        f"start_speed = {start_speed!r} 1/s is above the maximum velocity curve at "
                        f"s = 0 (largest admissible {np.sqrt(mvc[0]):.6g} 1/s)", 0.0)
    return None


def _controllable_sets(rows: NDArray[np.float64], bounds: NDArray[np.float64], s: NDArray[np.float64],
                       mvc: NDArray[np.float64], x_end: float, lo: NDArray[np.float64], hi: NDArray[np.float64],
                       earlier: _Profile | None
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                  int]:
    """The backward sweep: ``k_lo, k_hi`` (N+1,), the intervals the sets' tops reach (2, N+1),
    the kernels' scratch and the failing grid point (-1: none).

    Grid points whose rows' bounds and MVC equal those of ``earlier`` keep its sets.
    """
    if earlier is not None and earlier.lo is not None:
        # row_all, not np.all(axis=1): NumPy reduces along a short last axis element by element
        unchanged = row_all(lo == earlier.lo) & row_all(hi == earlier.hi) & (mvc == earlier.mvc)
        prev_lo, prev_hi = earlier.k_lo, earlier.k_hi
    else:
        unchanged = np.zeros(0, dtype=np.bool_)
        prev_lo = prev_hi = np.zeros(0)
    k_lo, k_hi, top_next = np.empty(s.size), np.empty(s.size), np.empty((2, s.size))
    work = np.empty(kernels.WORK_SHAPE)
    rests = controllable_sets.rest_intervals(rows, bounds)
    fail_i = controllable_sets.controllable_sets(rows, bounds, s, mvc, x_end, prev_lo, prev_hi, unchanged,
                                                 k_lo, k_hi, top_next, rests, work)
    return k_lo, k_hi, top_next, work, fail_i


def _controllable_refusal(s: NDArray[np.float64], k_lo: NDArray[np.float64], k_hi: NDArray[np.float64], fail_i: int,
                          x_start: float, start_speed: float, end_speed: float) -> _Refusal | None:
    """The end unreachable from grid point ``fail_i``, or a start speed outside ``K_0``; None if neither."""
    if fail_i >= 0:
        return _Refusal(Status.INFEASIBLE_END,
                        f"no admissible motion from s = {s[fail_i]:.6g} (grid point {fail_i}) reaches "
                        f"s = 1 with end_speed = {end_speed!r} 1/s: the limits cannot be met on the "
                        f"rest of the path", float(s[fail_i]))
    if not (k_lo[0] * (1 - BOUNDARY_RTOL) <= x_start <= k_hi[0] * (1 + BOUNDARY_RTOL)):
        return _Refusal(Status.INFEASIBLE_START,
                        f"start_speed = {start_speed!r} 1/s is outside the controllable set at s = 0, "
                        f"[{np.sqrt(k_lo[0]):.6g}, {np.sqrt(k_hi[0]):.6g}] 1/s: the path cannot be "
                        f"completed from it within the limits", 0.0)
    return None


def _forward_pass(pd: PathDynamics, rows: NDArray[np.float64], bounds: NDArray[np.float64],
                  k_lo: NDArray[np.float64], k_hi: NDArray[np.float64], top_next: NDArray[np.float64],
                  work: NDArray[np.float64], levels: int, energy_weight: float, x_start: float, tolerance: float
                  ) -> tuple[NDArray[np.float64], int, _Refusal | None]:
    """Value function (``levels > 0``) and forward pass inside the controllable sets.

    ``top_next`` (2, N+1): the intervals the sets' tops reach, from the backward sweep.

    Returns ``x`` (N+1,), 1/s², the value-function evaluations, and the
    refusal where no step was admissible or the profile stops (None: a motion).
    """
    s, n_torque = pd.s, pd.n_dof
    if levels:
        value, evaluations = value_kernels.value_function(rows, bounds, pd.max_torque, n_torque,
                                                          s, k_lo, k_hi, levels, energy_weight, tolerance)
    else:
        # value=None: the time-optimal specialisation, which does not compile the value-function code
        value, evaluations = None, 0
    x = np.empty(s.size)
    code, fail_i, ev = value_kernels.forward_pass(rows, bounds, pd.max_torque, n_torque, s, k_lo, k_hi, top_next,
                                                  value, levels, energy_weight, x_start, tolerance, x, work)
    evaluations = int(evaluations + ev)
    if code != kernels.OK:
        return x, evaluations, _Refusal(_KERNEL_STATUS[code], f"forward pass found no admissible step at "
                                        f"s = {s[fail_i]:.6g} (grid point {fail_i}) inside the "
                                        f"controllable set; refine the grid", float(s[fail_i]))
    dt = interval_times(s, x)
    if not np.all(np.isfinite(dt)):
        i = int(np.argmax(~np.isfinite(dt)))
        return x, evaluations, _Refusal(Status.INFEASIBLE, f"the profile stops at s = {s[i]:.6g}: ṡ = 0 "
                                        f"at both ends of interval {i}", float(s[i]))
    return x, evaluations, None
