"""How the NMPC solves its horizon NLP: solver objects and their backends.

Three choices, passed to :class:`cpptp.mpc.NMPC` as ``solver=``:

* :class:`Ipopt`: interior point (MUMPS) with cpptp.ocp's IPOPT settings,
  solved to convergence each sample, warm-started in primal and dual.
* :class:`SQP`: CasADi's ``sqpmethod`` with the ``qrqp`` active-set QP solver
  and a Gauss–Newton Hessian (the objective's, which is exact for the
  quadratic cost; the curvature of the dynamics is left out), to convergence.
* :class:`RealTimeIteration`: one Gauss–Newton SQP step per sample, full step,
  no line search (Diehl's real-time iteration), the QP solved by ``qrqp``.
  The iterate is not converged at any one sample; it converges over the
  samples while the system moves.

Each object builds a *backend* once for the NLP; the backend's ``solve``
returns a :class:`SolveOutcome` and never raises on a solver failure.  Its
``status`` is a :class:`cpptp.Status` (``OK``, ``ACCEPTABLE`` or
``FALLBACK``), its ``solver_status`` what the solver itself said (IPOPT's
return status, ``sqpmethod``'s, :data:`REAL_TIME_ITERATION` or ``qrqp``'s).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..keywords import checked_keywords
from ..ocp.ipopt_options import check_ipopt_options
from ..robots.base import Robot
from ..status import Status
from .checks import MPCValueError, count, positive_number
from .horizon import HorizonNLP


#: Gauss–Newton steps allowed to :meth:`NMPC.prepare` with the real-time iteration.
PREPARE_MAX_ITERATIONS = 100
#: ``max |dz|`` (scaled torques, rad, rad/s) below which the prepared iterate counts as converged.
PREPARE_STEP_TOL = 1e-9
#: Floor of IPOPT's ``acceptable_tol`` in :class:`Ipopt` (``max(tolerance, this)``): a sample
#: whose iterate stalls just above a tight ``tolerance`` is still used, marked ACCEPTABLE.
ACCEPTABLE_TOL_FLOOR = 1e-6


#: ``solver_status`` of a real-time iteration whose QPs all solved: one SQP step by design,
#: not a convergence claim (its ``status`` is ``OK``).
REAL_TIME_ITERATION = "real-time iteration"


@dataclass
class SolveOutcome:
    """What a backend returns for one horizon problem.

    Attributes
    ----------
    z, lam_g, lam_z : ndarray
        Primal iterate and the multipliers of ``g`` and of the bounds of ``z``.
    value : float
        Objective at ``z`` (V_N when converged).
    status : cpptp.Status
        ``OK`` (converged, or a real-time iteration) or ``ACCEPTABLE`` (IPOPT's
        acceptable tolerance); ``FALLBACK`` when the solver failed or its
        iterate is not finite.
    solver_status : str
        The solver's own return status: IPOPT's (``"Solve_Succeeded"``, ...),
        ``sqpmethod``'s, :data:`REAL_TIME_ITERATION`, or ``"qrqp: "`` and the
        QP solver's where a real-time iteration's QP failed.
    message : str
        In words: IPOPT's EXIT message with its return status, ``sqpmethod``'s
        return status, or ``"qp solved"`` (the real-time iteration; on a QP
        failure, its ``solver_status``).
    iterations : int
        Solver iterations (QP solves for the SQP modes).
    solve_time : float
        Wall time of the solver call, s.
    solve_cpu_time : float
        CPU time of this thread in the solver call, s (less sensitive than the
        wall time to other processes on a shared machine).
    """

    z: NDArray[np.float64]
    lam_g: NDArray[np.float64]
    lam_z: NDArray[np.float64]
    value: float
    status: Status
    solver_status: str
    message: str
    iterations: int
    solve_time: float
    solve_cpu_time: float = float("nan")


class Backend(Protocol):
    """A solver object's backend for one horizon NLP (built once by its ``backend`` method)."""

    def solve(self, z0: NDArray[np.float64], lam_g0: NDArray[np.float64], lam_z0: NDArray[np.float64],
              p: NDArray[np.float64], warm: bool) -> SolveOutcome:
        """Solve from ``z0`` and the multipliers ``lam_g0``, ``lam_z0`` at the parameters ``p``.

        ``warm``: the start is the previous solution shifted (not a cold start).
        Never raises on a solver failure: the outcome's status says it.
        """
        ...


def _usable(z: NDArray[np.float64], value: float) -> bool:
    return bool(np.all(np.isfinite(z)) and np.isfinite(value))


@checked_keywords
@dataclass(frozen=True)
class Ipopt:
    """IPOPT to convergence each sample (cpptp.ocp's settings, exact Hessian).

    Attributes
    ----------
    tolerance : float
        IPOPT's ``tol``; its ``acceptable_tol`` is ``max(tolerance,``
        :data:`ACCEPTABLE_TOL_FLOOR` ``)``.
    max_iter : int
        Iteration limit per sample (a run past it is a failure: fallback).
    warm_start_duals : bool
        Start each sample from the shifted multipliers too (IPOPT's
        ``warm_start_init_point``), not only from the shifted primal plan.
    ipopt : dict
        Further raw IPOPT options, applied last; checked here against IPOPT's
        registry of options (:func:`cpptp.ocp.SolverOptions`'s ``ipopt``).
    """

    tolerance: float = 1e-8
    max_iter: int = 200
    warm_start_duals: bool = True
    ipopt: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        positive_number("Ipopt.tolerance", self.tolerance)
        count("Ipopt.max_iter", self.max_iter, 1)
        check_ipopt_options("Ipopt.ipopt", self.ipopt, error=MPCValueError)

    label = "ipopt"

    def backend(self, nlp: HorizonNLP, robot: Robot) -> Backend:
        """IPOPT's solver objects (cold and warm) for ``nlp``, with ``robot``'s cpptp.ocp settings."""
        return _IpoptBackend(self, nlp, robot)


class _IpoptBackend:
    def __init__(self, spec: Ipopt, nlp: HorizonNLP, robot: Robot) -> None:
        from ..ocp.solver import Hessian, SolverOptions
        from ..ocp.stop_callback import with_stop_callback

        base = SolverOptions(tolerance=spec.tolerance,
                             acceptable_tolerance=max(spec.tolerance, ACCEPTABLE_TOL_FLOOR),
                             max_iter=spec.max_iter, hessian=Hessian.EXACT, ipopt=dict(spec.ipopt))
        problem = {"x": nlp.z, "p": nlp.p, "f": nlp.objective, "g": nlp.constraints}
        cold = with_stop_callback(base.casadi_options(robot))
        self.cold = ca.nlpsol("nmpc_ipopt", "ipopt", problem, cold)
        self.warm = self.cold
        if spec.warm_start_duals:
            warm = dict(cold)
            # A warm start only helps if IPOPT does not push the iterate back into the
            # interior nor restart the barrier at its default mu = 0.1.
            warm.update({"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-4,
                         "ipopt.warm_start_bound_push": 1e-6, "ipopt.warm_start_mult_bound_push": 1e-6,
                         "ipopt.warm_start_slack_bound_push": 1e-6, "ipopt.mu_strategy": "monotone"})
            for key, val in spec.ipopt.items():
                warm[key if key.startswith("ipopt.") else "ipopt." + key] = val
            self.warm = ca.nlpsol("nmpc_ipopt_warm", "ipopt", problem, warm)
        self.nlp = nlp

    def solve(self, z0: NDArray[np.float64], lam_g0: NDArray[np.float64], lam_z0: NDArray[np.float64],
              p: NDArray[np.float64], warm: bool) -> SolveOutcome:
        from ..ocp.result import classify

        solver = self.warm if warm else self.cold
        nlp = self.nlp
        t0, c0 = time.perf_counter(), time.thread_time()
        sol = solver(x0=z0, p=p, lbx=nlp.lbz, ubx=nlp.ubz, lbg=nlp.lbg, ubg=nlp.ubg,
                     lam_x0=lam_z0, lam_g0=lam_g0)
        elapsed, cpu = time.perf_counter() - t0, time.thread_time() - c0
        stats = solver.stats()
        return_status = str(stats.get("return_status", "unknown"))
        verdict, message = classify(return_status)
        z = np.asarray(sol["x"], float).ravel()
        value = float(sol["f"])
        step = verdict if verdict in (Status.OK, Status.ACCEPTABLE) and _usable(z, value) else Status.FALLBACK
        return SolveOutcome(z=z, lam_g=np.asarray(sol["lam_g"], float).ravel(),
                            lam_z=np.asarray(sol["lam_x"], float).ravel(), value=value, status=step,
                            solver_status=return_status, message=message,
                            iterations=int(stats.get("iter_count", 0)), solve_time=elapsed, solve_cpu_time=cpu)


@checked_keywords
@dataclass(frozen=True)
class SQP:
    """CasADi ``sqpmethod`` with ``qrqp`` and a Gauss–Newton Hessian, to convergence.

    Attributes
    ----------
    tolerance : float
        Primal and dual infeasibility tolerance (``sqpmethod``'s ``tol_pr``
        and ``tol_du``).
    max_iter : int
        SQP iterations per sample (a run past it is a failure: fallback).
    """

    tolerance: float = 1e-6
    max_iter: int = 50

    def __post_init__(self) -> None:
        positive_number("SQP.tolerance", self.tolerance)
        count("SQP.max_iter", self.max_iter, 1)

    label = "sqp-qrqp-gn"

    def backend(self, nlp: HorizonNLP, robot: Robot) -> Backend:
        """CasADi's ``sqpmethod`` for ``nlp`` (``robot`` is not needed)."""
        return _SQPBackend(self, nlp)


_QRQP_QUIET = {"print_iter": False, "print_header": False, "print_info": False, "error_on_fail": False}


class _SQPBackend:
    def __init__(self, spec: SQP, nlp: HorizonNLP) -> None:
        lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", nlp.constraints.numel())
        # Gauss–Newton: the Lagrangian's Hessian without the constraints' curvature,
        # i.e. lam_f times the objective's (constant) Hessian.
        hess = lam_f * ca.hessian(nlp.objective, nlp.z)[0]
        hess_lag = ca.Function("nlp_hess_l", [nlp.z, nlp.p, lam_f, lam_g], [hess],
                               ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        problem = {"x": nlp.z, "p": nlp.p, "f": nlp.objective, "g": nlp.constraints}
        opts: dict[str, Any] = {"qpsol": "qrqp", "qpsol_options": dict(_QRQP_QUIET), "hess_lag": hess_lag,
                "max_iter": int(spec.max_iter), "tol_pr": float(spec.tolerance),
                "tol_du": float(spec.tolerance),
                "print_header": False, "print_iteration": False, "print_status": False,
                "print_time": False, "error_on_fail": False}
        self.solver = ca.nlpsol("nmpc_sqp", "sqpmethod", problem, opts)
        self.nlp = nlp

    def solve(self, z0: NDArray[np.float64], lam_g0: NDArray[np.float64], lam_z0: NDArray[np.float64],
              p: NDArray[np.float64], warm: bool) -> SolveOutcome:
        nlp = self.nlp
        t0, c0 = time.perf_counter(), time.thread_time()
        sol = self.solver(x0=z0, p=p, lbx=nlp.lbz, ubx=nlp.ubz, lbg=nlp.lbg, ubg=nlp.ubg,
                          lam_x0=lam_z0, lam_g0=lam_g0)
        elapsed, cpu = time.perf_counter() - t0, time.thread_time() - c0
        stats = self.solver.stats()
        z = np.asarray(sol["x"], float).ravel()
        value = float(sol["f"])
        ok = bool(stats.get("success", False)) and _usable(z, value)
        return_status = str(stats.get("return_status", "unknown"))
        return SolveOutcome(z=z, lam_g=np.asarray(sol["lam_g"], float).ravel(),
                            lam_z=np.asarray(sol["lam_x"], float).ravel(), value=value,
                            status=Status.OK if ok else Status.FALLBACK, solver_status=return_status,
                            message=return_status, iterations=int(stats.get("iter_count", 0)), solve_time=elapsed,
                            solve_cpu_time=cpu)


@checked_keywords
@dataclass(frozen=True)
class RealTimeIteration:
    """One full Gauss–Newton SQP step per sample (``qrqp``), from the shifted iterate.

    Attributes
    ----------
    iterations : int
        QP solves per sample (1: the real-time iteration proper).
    """

    iterations: int = 1

    def __post_init__(self) -> None:
        count("RealTimeIteration.iterations", self.iterations, 1)

    label = "rti-qrqp-gn"

    def backend(self, nlp: HorizonNLP, robot: Robot) -> Backend:
        """The linearisation and the QP of a Gauss–Newton step for ``nlp`` (``robot`` is not needed)."""
        return _RTIBackend(self, nlp)


class _RTIBackend:
    def __init__(self, spec: RealTimeIteration, nlp: HorizonNLP) -> None:
        z, p, f, g = nlp.z, nlp.p, nlp.objective, nlp.constraints
        grad = ca.gradient(f, z)
        jac = ca.jacobian(g, z)
        hess = ca.hessian(f, z)[0]  # constant: the cost is quadratic in z
        self.linearise = ca.Function("rti_linearise", [z, p], [f, grad, g, jac])
        h0 = ca.Function("H", [z, p], [hess])(np.zeros(z.numel()), np.zeros(p.numel()))
        self.hessian = ca.DM(h0)
        self._hessian_np = np.asarray(h0, dtype=float)
        self.qp = ca.conic("rti_qp", "qrqp", {"h": self.hessian.sparsity(), "a": jac.sparsity()},
                           dict(_QRQP_QUIET))
        self.iterations = spec.iterations
        self.nlp = nlp

    def solve(self, z0: NDArray[np.float64], lam_g0: NDArray[np.float64], lam_z0: NDArray[np.float64],
              p: NDArray[np.float64], warm: bool, iterations: int | None = None,
              step_tolerance: float | None = None) -> SolveOutcome:
        """``iterations`` full Gauss–Newton steps (default: the spec's), stopping early once
        ``max |dz| <= step_tolerance`` (None: never early)."""
        nlp = self.nlp
        z = np.asarray(z0, float).copy()
        lam_g, lam_z = np.asarray(lam_g0, float).copy(), np.asarray(lam_z0, float).copy()
        t0, c0 = time.perf_counter(), time.thread_time()
        ok, message, solver_status = True, "qp solved", REAL_TIME_ITERATION
        value = float("nan")
        done = 0
        for _ in range(self.iterations if iterations is None else iterations):
            f0, grad, g, jac = self.linearise(z, p)
            g = np.asarray(g, float).ravel()
            sol = self.qp(h=self.hessian, g=grad, a=jac, lba=nlp.lbg - g, uba=nlp.ubg - g,
                          lbx=nlp.lbz - z, ubx=nlp.ubz - z, lam_x0=lam_z, lam_a0=lam_g)
            stats = self.qp.stats()
            if not stats.get("success", False):
                ok, message = False, f"qrqp: {stats.get('return_status', 'failed')}"
                solver_status = message
                break
            dz = np.asarray(sol["x"], float).ravel()
            z = z + dz
            lam_g = np.asarray(sol["lam_a"], float).ravel()
            lam_z = np.asarray(sol["lam_x"], float).ravel()
            # the cost is quadratic in z: its value after the step is exact from f, ∇f and H
            value = float(f0) + float(np.asarray(grad, float).ravel() @ dz) + 0.5 * float(dz @ self._hessian_np @ dz)
            done += 1
            if step_tolerance is not None and np.abs(dz).max() <= step_tolerance:
                break
        elapsed, cpu = time.perf_counter() - t0, time.thread_time() - c0
        status = Status.OK if ok and _usable(z, value) else Status.FALLBACK
        return SolveOutcome(z=z, lam_g=lam_g, lam_z=lam_z, value=value, status=status, solver_status=solver_status,
                            message=message, iterations=done, solve_time=elapsed, solve_cpu_time=cpu)

    def converge(self, z0: NDArray[np.float64], lam_g0: NDArray[np.float64], lam_z0: NDArray[np.float64],
                 p: NDArray[np.float64]) -> SolveOutcome:
        """Gauss–Newton steps until the step is negligible (for :meth:`NMPC.prepare`)."""
        return self.solve(z0, lam_g0, lam_z0, p, False, PREPARE_MAX_ITERATIONS, PREPARE_STEP_TOL)


Solver = Ipopt | SQP | RealTimeIteration


def check_solver(solver: object) -> Solver:
    """``solver`` if it is one of the solver objects (None: ``Ipopt()``), else :class:`MPCValueError`."""
    if solver is None:
        return Ipopt()
    if not isinstance(solver, (Ipopt, SQP, RealTimeIteration)):
        raise MPCValueError(f"solver = {solver!r} must be Ipopt(...), SQP(...) or RealTimeIteration(...)")
    return solver
