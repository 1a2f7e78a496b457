"""The DP's own discretised time–energy problem solved exactly as a convex programme.

A reference for :func:`cpptp.cp.solve` with ``energy_weight > 0`` (test extra:
cvxpy and Clarabel; imported lazily, like toppra in :mod:`cpptp.reference.toppra`).

Without viscous friction the torques of eq. (4) are affine in ``(x, u)``, and
the DP's problem on a grid ``s_0 … s_N`` is, in the ``N + 1`` unknowns ``x_i``
(``u_i = (x_{i+1} − x_i) / (2 Δs_i)``)::

    min  Σ_i Δt_i (1 + k_E e_i)
         Δt_i = 2 Δs_i / σ_i,   σ_i = sqrt(x_i) + sqrt(x_{i+1})
         e_i  = ½ (|τ(s_i, x_i, u_i) / τ_max|² + |τ(s_{i+1}, x_{i+1}, u_i) / τ_max|²)
    s.t. every torque and acceleration row at (s_i, x_i, u_i) and at (s_{i+1}, x_{i+1}, u_i),
         0 <= x_i <= xcap_i,  x_0 = x_start,  x_N = x_end,

which is exactly what the DP kernels evaluate (``value_kernels._stage_cost``,
``kernels.transition_interval``) with the limits at the grid points (margins that make
limits hold between grid points as well tighten the DP's problem: compare
with that scheme).  Every term is convex: ``σ_i`` is concave,
``1/σ`` and ``|v|²/σ`` are convex and decreasing in ``σ``, and ``v`` (the
stacked normalised torques of both ends) is affine in ``x``.  With
``c_i <= sqrt(x_i)`` (``c_i² <= x_i``), ``T_i σ_i >= 2 Δs_i`` and
``E_i σ_i >= |v_i|²`` as second-order cones, and ``σ_i = c_i + c_{i+1}``, the
cost ``Σ T_i + k_E Σ Δs_i E_i`` is an SOCP (Verscheure et al., IEEE TAC 2009)
whose optimum is the DP problem's, not an approximation of it: the
objective falls as each ``σ_i`` rises, so every relaxed cone is tight at the
optimum.  Coulomb friction only shifts the affine torques and is kept;
viscous friction (``d sqrt(x)`` in a torque row) makes the feasible set
non-convex and is refused.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..cp.profile import interval_accelerations, interval_energy, interval_times, profile_trajectory
from ..cp.projection import X_CAP, PathDynamics, project
from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..paths.base import Path
from ..result import Timing
from ..robots.base import Robot
from ..status import Status
from ..trajectory import Trajectory

if TYPE_CHECKING:
    import cvxpy


#: Clarabel's gap and feasibility tolerances.  It often stops at its reduced
#: accuracy ("AlmostSolved", Status.INACCURATE) all the same; its primal cost
#: and dual bound were then still at most 4.1e-6 apart (relative) on the cases of
#: benchmarks/convex_gap.py, far below the DP gaps measured against it.
SOLVER_TOLERANCE = 1e-9

#: Clarabel's iteration cap; it converges in 20–40 on the cases of benchmarks/convex_gap.py.
MAX_ITERATIONS = 400


@checked_keywords
@dataclass(frozen=True, eq=False)
class ConvexResult:
    """A convex reference solve on the DP's grid (the result protocol of :mod:`cpptp.result`).

    Attributes
    ----------
    status : cpptp.Status
        ``OK`` (optimal), ``INACCURATE`` (Clarabel's reduced accuracy: not
        ``ok``, but it still has ``x``, ``cost`` and ``dual_cost``),
        ``INFEASIBLE`` (also a boundary speed above the joint-speed bound,
        found before any solve) or ``NUMERICAL_FAILURE`` (any other outcome,
        a solver error included).
    message : str
    solver_status : str
        cvxpy's status of the Clarabel solve (``"optimal"``,
        ``"optimal_inaccurate"``, ``"infeasible"``, ...) or the solver's error;
        ``""`` where the problem was refused before any solve.
    cost : float
        Eq. (6) of the solver's ``x``, recomputed by :func:`profile_cost`, s.
    solver_cost : float
        The SOCP's objective as Clarabel reports it, s.
    dual_cost : float
        Clarabel's dual objective: a lower bound on the optimum, up to the
        solver's dual residual, s.
    duration : float
        ``t_e = Σ Δt_i`` of the solver's ``x``, s.
    x : ndarray, shape (N+1,)
        ``ṡ²`` on the grid, 1/s².
    u : ndarray, shape (N,)
        ``s̈`` per interval, 1/s².
    s : ndarray, shape (N+1,)
        The grid.
    violation : float
        Largest violation of a limit by ``x``, relative to the limit (0: none).
    timing : cpptp.Timing
        ``setup``: validation, the projection (unless ``dynamics`` was
        given), the cvxpy model and cvxpy's reduction of it to Clarabel's
        conic form; ``solve``: Clarabel's solve and unpacking its solution;
        ``total``: the whole call; ``build`` is 0 (the model holds this
        problem's numbers and is not reused).  Building :attr:`trajectory` is
        not included.
    """

    status: Status
    message: str
    solver_status: str
    cost: float
    solver_cost: float
    dual_cost: float
    duration: float
    x: NDArray[np.float64]
    u: NDArray[np.float64]
    s: NDArray[np.float64]
    violation: float
    timing: Timing
    #: robot and path of the solve, for :attr:`trajectory` (None without them)
    _motion: tuple[Robot, Path] | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.status.ok

    @functools.cached_property
    def trajectory(self) -> Trajectory | None:
        """The motion of ``x`` (:func:`cpptp.cp.profile.profile_trajectory`), built on first use.

        None when the solve has no ``x`` (infeasible, failed) and when
        :func:`convex_solve` was given only ``dynamics``: a
        :class:`PathDynamics` holds the path's derivatives at the grid points
        only, and the exact motion between them needs the path and the robot.
        """
        if self._motion is None or not np.all(np.isfinite(self.x)):
            return None
        robot, path = self._motion
        return profile_trajectory(robot, path, self.s, self.x, "convex")


def _rows_without_viscous(pd: PathDynamics) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                                     NDArray[np.float64], NDArray[np.float64]]:
    """``A, B, C, lo, hi`` of :meth:`PathDynamics.constraint_rows`; refuses a ``D`` (viscous friction)."""
    A, B, C, D, lo, hi = pd.constraint_rows()
    if np.any(D != 0.0):
        raise CpptpValueError("dynamics has viscous friction: its torque rows are not convex in "
                              "(x, u), so the convex reference does not apply (use friction without "
                              "a viscous part)")
    return A, B, C, lo, hi


def _x_upper(pd: PathDynamics) -> NDArray[np.float64]:
    """The joint-speed bound on ``x`` at each grid point, capped at ``X_CAP``, 1/s²."""
    return np.minimum(pd.speed_bound(), X_CAP)


@checked_keywords
def profile_cost(dynamics: PathDynamics, x: ArrayLike, energy_weight: float) -> tuple[float, float]:
    """Eq. (6) of a profile, evaluated as the DP evaluates it, in NumPy.

    Parameters
    ----------
    dynamics : PathDynamics
        Projection on the grid of ``x`` (viscous friction included if present).
    x : array_like, shape (N+1,)
        ``ṡ²`` at the grid points, 1/s².
    energy_weight : float
        ``k_E`` (``k_T = 1``).

    Returns
    -------
    cost, duration : float
        ``Σ Δt_i (1 + k_E e_i)`` and ``Σ Δt_i``, s; ``inf`` if some interval
        has ``ṡ = 0`` at both ends.
    """
    pd = dynamics
    x = np.maximum(np.asarray(x, dtype=float), 0.0)
    dt = interval_times(pd.s, x)
    if not np.all(np.isfinite(dt)):
        return float("inf"), float("inf")
    u = interval_accelerations(pd.s, x)
    e = interval_energy(pd, x, u)
    return float(np.sum(dt * (1.0 + energy_weight * e))), float(np.sum(dt))


@checked_keywords
def limit_violation(dynamics: PathDynamics, x: ArrayLike) -> float:
    """Largest relative excess of a limit by a profile, with the rows at both ends of each interval.

    Returns 0 when every torque, acceleration and speed limit holds.
    """
    pd = dynamics
    A, B, C, D, lo, hi = pd.constraint_rows()
    x = np.maximum(np.asarray(x, dtype=float), 0.0)
    u = interval_accelerations(pd.s, x)
    worst = 0.0
    for sl, xs in ((slice(0, -1), x[:-1]), (slice(1, None), x[1:])):
        rows = A[sl] * u[:, None] + B[sl] * xs[:, None] + C[sl] + D[sl] * np.sqrt(xs)[:, None]
        worst = max(worst, float(np.max(np.maximum(rows - hi, lo - rows) / hi)))
    cap = _x_upper(pd)
    finite = np.isfinite(cap)
    if finite.any():
        # speeds, not x: sqrt(x / cap) - 1 is the relative joint-speed excess
        worst = max(worst, float(np.max(np.sqrt(x[finite] / cap[finite]) - 1.0)))
    return max(worst, 0.0)


def _nonnegative_real(name: str, value: object) -> float:
    return check.nonnegative(name, value)


def _failed(status: Status, message: str, solver_status: str, s: NDArray[np.float64], timing: Timing) -> ConvexResult:
    nan = float("nan")
    return ConvexResult(status=status, message=message, solver_status=solver_status, cost=nan, solver_cost=nan,
                        dual_cost=nan, duration=nan, x=np.full(s.size, nan), u=np.full(s.size - 1, nan), s=s,
                        violation=nan, timing=timing)


def _build_socp(pd: PathDynamics, energy_weight: float, start_speed: float,
                end_speed: float) -> tuple[cvxpy.Problem, cvxpy.Expression]:
    """The SOCP of the module docstring; returns ``(problem, x)``, ``x`` the (N+1,) expression of ``ṡ²``."""
    import cvxpy as cp

    A, B, C, lo, hi = _rows_without_viscous(pd)
    n = pd.n_grid - 1
    ds = np.diff(pd.s)
    cap = _x_upper(pd)
    # The end speeds are constants, not variables: x_0 = 0 would pin its cone
    # c_0² <= x_0 to the boundary, leave the problem without an interior point
    # and stall the interior-point method.
    x_inner = cp.Variable(n - 1, nonneg=True)
    c_inner = cp.Variable(n - 1, nonneg=True)  # c <= sqrt(x)
    x = cp.hstack([np.array([start_speed ** 2]), x_inner, np.array([end_speed ** 2])])
    c = cp.hstack([np.array([start_speed]), c_inner, np.array([end_speed])])
    time_up = cp.Variable(n, nonneg=True)     # T_i >= 2 Δs_i / σ_i
    energy_up = cp.Variable(n, nonneg=True)   # E_i >= |v_i|² / σ_i
    u = cp.multiply(1.0 / (2.0 * ds), x[1:] - x[:-1])
    sigma = c[:-1] + c[1:]

    # Rows divided by their bound (lo = −hi): every limit becomes |row| <= 1, which
    # conditions the problem, and the torque rows are the normalised torques of eq. (6).
    bound = np.maximum(np.abs(lo), np.abs(hi))[:, None]

    def rows(sl: slice, xs: cvxpy.Expression) -> cvxpy.Expression:
        # (R, N) expressions: row r of (A u + B x + C) / bound_r at the grid points of slice sl
        return (cp.multiply(A[sl].T / bound, cp.reshape(u, (1, n), order="C"))
                + cp.multiply(B[sl].T / bound, cp.reshape(xs, (1, n), order="C")) + C[sl].T / bound)

    def row_of(expr: cvxpy.Expression) -> cvxpy.Expression:
        return cp.reshape(expr, (1, n), order="C")

    left, right = rows(slice(0, -1), x[:-1]), rows(slice(1, None), x[1:])
    cons: list[cvxpy.Constraint] = [cp.SOC(x_inner + 1.0, cp.vstack([2.0 * c_inner, x_inner - 1.0]), axis=0),
            cp.SOC(time_up + sigma, cp.vstack([np.full((1, n), 2.0 * np.sqrt(2.0 * ds)),
                                               row_of(time_up - sigma)]), axis=0)]
    for side in (left, right):
        cons += [side >= lo[:, None] / bound, side <= hi[:, None] / bound]
    inner_capped = np.flatnonzero(np.isfinite(cap[1:-1]))
    if inner_capped.size:
        cons.append(x_inner[inner_capped] <= cap[1:-1][inner_capped])
    objective = cp.sum(time_up)
    if energy_weight > 0:
        torques = cp.vstack([left[:pd.n_dof], right[:pd.n_dof]])
        cons.append(cp.SOC(energy_up + sigma, cp.vstack([2.0 * torques, row_of(energy_up - sigma)]), axis=0))
        objective = objective + energy_weight * cp.sum(cp.multiply(ds, energy_up))
    return cp.Problem(cp.Minimize(objective), cons), x


@dataclass(frozen=True)
class _ClarabelRun:
    """What :func:`_run_clarabel` found, and when its two steps ended (``time.perf_counter``)."""

    status: Status
    text: str            # cvxpy's status, or the solver error
    dual_cost: float
    reduced_at: float    # cvxpy's reduction to Clarabel's conic form done
    solved_at: float


def _run_clarabel(problem: cvxpy.Problem, tolerance: float) -> _ClarabelRun:
    """Solve with Clarabel, keeping its dual objective."""
    import cvxpy as cp

    dual_cost = float("nan")
    reduced_at = None
    try:
        # cvxpy's own three steps instead of problem.solve(), to keep Clarabel's raw
        # solution: its dual objective bounds the optimum from below.
        options = dict(tol_gap_abs=tolerance, tol_gap_rel=tolerance, tol_feas=tolerance,
                       max_iter=MAX_ITERATIONS)
        data, chain, inverse_data = problem.get_problem_data(cp.CLARABEL, solver_opts=options)
        reduced_at = time.perf_counter()
        raw = chain.solver.solve_via_data(data, False, False, options)
        problem.unpack_results(raw, chain, inverse_data)
        text = problem.status
        if problem.value is not None and np.isfinite(problem.value):
            dual_cost = float(raw.obj_val_dual + (problem.value - raw.obj_val))
    except cp.error.SolverError as exc:
        text = f"solver error: {exc}"
    solved_at = time.perf_counter()
    status = {cp.OPTIMAL: Status.OK, cp.OPTIMAL_INACCURATE: Status.INACCURATE, cp.INFEASIBLE: Status.INFEASIBLE,
              cp.INFEASIBLE_INACCURATE: Status.INFEASIBLE}.get(text, Status.NUMERICAL_FAILURE)
    return _ClarabelRun(status=status, text=text, dual_cost=dual_cost,
                        reduced_at=solved_at if reduced_at is None else reduced_at, solved_at=solved_at)


@checked_keywords
def convex_solve(robot: Robot | None, path: Path | None, grid: ArrayLike = 1000, energy_weight: float = 0.0,
                 start_speed: float = 0.0, end_speed: float = 0.0, dynamics: PathDynamics | None = None,
                 tolerance: float = SOLVER_TOLERANCE) -> ConvexResult:
    """The exact optimum of the DP's discretised time–energy problem (SOCP, Clarabel).

    Parameters
    ----------
    robot : cpptp.robots.Robot or None
        Without viscous friction (Coulomb friction is allowed).  With
        ``dynamics`` given, used only for the result's ``trajectory`` (then
        the robot the dynamics were projected from; None: no trajectory).
    path : cpptp.paths.Path or None
        As ``robot``: with ``dynamics`` given, only for the ``trajectory``.
    grid : int or array_like
        As for :func:`cpptp.cp.solve`; ignored when ``dynamics`` is given.
    energy_weight : float
        ``k_E`` of eq. (6), ``k_T = 1``.
    start_speed, end_speed : float
        Path speeds ``ṡ`` at ``s = 0`` and ``s = 1``, 1/s.
    dynamics : PathDynamics, optional
        A projection to re-use (e.g. ``CPResult.dynamics``), so both solvers
        see the same arrays.
    tolerance : float
        Clarabel's gap and feasibility tolerances, in (0, 1).

    Returns
    -------
    ConvexResult
        An infeasible problem gives ``Status.INFEASIBLE``, not an
        exception.  Its ``trajectory`` needs ``robot`` and ``path`` (None
        with ``dynamics`` alone).
    """
    t0 = time.perf_counter()
    energy_weight = _nonnegative_real("energy_weight", energy_weight)
    start_speed = _nonnegative_real("start_speed", start_speed)
    end_speed = _nonnegative_real("end_speed", end_speed)
    tolerance = _nonnegative_real("tolerance", tolerance)
    if not 0.0 < tolerance < 1.0:
        raise CpptpValueError(f"tolerance = {tolerance!r} must lie in (0, 1)")
    if dynamics is None:
        # project refuses a None robot or path, naming it
        pd = project(cast(Robot, robot), cast(Path, path), grid)
    elif isinstance(dynamics, PathDynamics):
        pd = dynamics
    else:
        raise CpptpValueError(f"dynamics must be a PathDynamics, got {type(dynamics).__name__}")
    n = pd.n_grid - 1
    cap = _x_upper(pd)
    for name, speed, k in (("start_speed", start_speed, 0), ("end_speed", end_speed, n)):
        if speed ** 2 > cap[k]:
            elapsed = time.perf_counter() - t0
            return _failed(Status.INFEASIBLE, f"{name} = {speed!r} 1/s is above the joint-speed "
                           f"bound {np.sqrt(cap[k]):.6g} 1/s at s = {pd.s[k]:g}", "", pd.s,
                           Timing(setup=elapsed, total=elapsed))
    problem, x = _build_socp(pd, energy_weight, start_speed, end_speed)
    run = _run_clarabel(problem, tolerance)
    if run.status in (Status.INFEASIBLE, Status.NUMERICAL_FAILURE) or x.value is None:
        return _failed(run.status, f"Clarabel: {run.text}", run.text, pd.s,
                       Timing(setup=run.reduced_at - t0, solve=run.solved_at - run.reduced_at,
                              total=time.perf_counter() - t0))
    xv = np.maximum(np.asarray(x.value, dtype=float), 0.0)
    cost, duration = profile_cost(pd, xv, energy_weight)
    motion = None if robot is None or path is None else (robot, path)
    return ConvexResult(status=run.status, message=f"Clarabel: {run.text}", solver_status=run.text, cost=cost,
                        solver_cost=float(problem.value), dual_cost=run.dual_cost, duration=duration, x=xv,
                        u=interval_accelerations(pd.s, xv), s=pd.s, violation=limit_violation(pd, xv),
                        timing=Timing(setup=run.reduced_at - t0, solve=run.solved_at - run.reduced_at,
                                      total=time.perf_counter() - t0), _motion=motion)
