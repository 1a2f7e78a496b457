"""``cpptp.ocp.solve``: build the NLP, run IPOPT (MUMPS), wrap the result."""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import CpptpValueError
from ..interrupts import raise_if_interrupted, stop_on_interrupt
from ..keywords import checked_keywords
from ..memory import memory_guard
from ..runge_kutta import rk4_step
from ..result import Timing
from ..robots.base import Robot, check_robot
from ..status import Status
from .attempts import Attempt, Chosen, Tally, node_trajectory
from .boundaries import BoundaryInfeasibility
from .dynamics import SymbolicDynamics, symbolic_dynamics
from .guess import Guess, GuessEvaluator
from .options import (EXACT_HESSIAN_TOL, GUESS_WARM_START, LIMITED_MEMORY_TOL, Hessian,  # noqa: F401
                      MuStrategy, SolverOptions)
from .problems import Problem, check_problem
from .result import CONVERGED, MotionCheck, OCPResult, OptimumSignature, classify, judge_motion, rate_status
from .scene_arguments import checked_safety_distance, collision_model
from .refine import Bounds, interval_extremes, limit_rows, tighten, worst_excess
from .transcription import Collocation, Method, check_method, interval_bytes

if TYPE_CHECKING:
    import casadi as ca

    from ..scene import Scene
    from .collision import CollisionModel
    from .nlp import NLP

#: IPOPT options of a restart from the previous solution and its multipliers:
#: a small barrier parameter and bound pushes, so the iterate stays where it is.
MULTIPLIER_WARM_START = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
                         "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                         "ipopt.warm_start_slack_bound_push": 1e-9, "ipopt.mu_strategy": "monotone"}
#: Each next Coulomb smoothing width of the homotopy is smaller by half a decade.
HOMOTOPY_FACTOR = math.sqrt(10.0)
#: A width within this relative distance of the target is the target (no extra solve for round-off).
HOMOTOPY_RTOL = 1e-9


@checked_keywords
def solve(robot: Robot, problem: Problem, method: Method, guess: Guess = None,
          options: SolverOptions | None = None, *, scene: Scene | None = None,
          safety_distance: float = 0.0) -> OCPResult:
    """Solve an optimal control problem by a direct transcription with IPOPT.

    Parameters
    ----------
    robot : Robot
        A :class:`cpptp.robots.Planar2DoF` or a Pinocchio robot (``cpptp.robots.load``).
    problem : MinimumEnergy, Quadratic, MinimumTime, Compromise or TimeEnergy
    method : MultipleShooting, Collocation or HermiteSimpson
    guess : None, LinearGuess, Trajectory, or a result with a ``trajectory``
        Initial guess (default: :class:`LinearGuess`, linear interpolation).
        A :class:`cpptp.Trajectory` (a DP, PtP or OCP motion) gives the
        states, torques and duration (where free) at the nodes; an
        ``OCPResult``, a ``cpptp.ptp.PtPResult`` or a ``cpptp.cp.CPResult``
        stands for its ``trajectory`` (the hybrid: the OCP starts in the basin
        the path search found).  With a ``scene`` the default straight line
        usually runs through an obstacle, where IPOPT may not find its way
        out: pass a collision-free guess, ``LinearGuess(via=[q_clear])``
        through clear middle points, or the motion of a search that avoided
        the obstacles (``ptp.solve(..., scene=scene)``, or ``cp.solve`` along
        a path ``scene.check_path`` passes).
    options : SolverOptions, optional
    scene : cpptp.scene.Scene, optional
        Obstacles every link must keep ``safety_distance`` from (URDF robots
        only).  The NLP keeps spheres that hold the links' collision geometry
        clear of smooth, conservative versions of the obstacles, with a margin
        for the motion between nodes (docs/ocp.md, "Obstacles"); the result is
        then checked with coal's exact distances
        (:meth:`cpptp.scene.Scene.audit`, ``result.clearance``).  Self-collision
        pairs are not constrained, only checked.
    safety_distance : float
        m, >= 0; only with a ``scene``.

    Returns
    -------
    OCPResult
        Always, whatever IPOPT's outcome: an infeasible problem gives
        ``status`` ``INFEASIBLE`` (or another failure) with IPOPT's message,
        never an exception.  A start or goal that no motion can have (a position
        outside the joint range, a speed above ``max_joint_speed``) gives
        ``cpptp.Status.INFEASIBLE_POSITION`` or ``INFEASIBLE_SPEED`` at once,
        naming the joint, the value and the range, without building the NLP
        (``duration`` and ``cost`` NaN, ``trajectory`` None).  With a ``scene``,
        a converged motion that the exact check finds closer than
        ``safety_distance`` to an obstacle (or colliding) is
        ``cpptp.Status.CONSTRAINT_VIOLATED``, its message naming the pair, the
        time and the depth.  Bad input (wrong types or shapes, NaN, a scene for
        a robot without a Pinocchio model, a negative ``safety_distance``)
        raises :class:`cpptp.errors.CpptpValueError`.
    """
    return PreparedOCP(robot, problem, method, options, scene=scene, safety_distance=safety_distance).solve(guess)


@checked_keywords
def prepare(robot: Robot, problem: Problem, method: Method, options: SolverOptions | None = None, *,
            scene: Scene | None = None, safety_distance: float = 0.0) -> PreparedOCP:
    """Build the NLP and IPOPT's solver object once, to solve it from several guesses.

    ``prepare(robot, problem, method).solve(guess)`` is ``solve(robot, problem,
    method, guess)``; the CasADi set-up (seconds for a UR5) is paid once.
    Each result's ``timing.build`` includes that shared set-up.  Where the
    start or goal cannot be a boundary of any motion (see :func:`solve`)
    nothing is built (``infeasibility`` says why, ``build_time`` is 0) and
    every ``solve`` returns that status.  ``scene`` and ``safety_distance``
    as for :func:`solve`.
    """
    return PreparedOCP(robot, problem, method, options, scene=scene, safety_distance=safety_distance)


@checked_keywords
class PreparedOCP:
    """One NLP and IPOPT solver object, reusable for several initial guesses (see :func:`prepare`).

    Attributes
    ----------
    build_time : float
        Wall time to build the NLP and IPOPT's solver object, s (each result's
        ``timing.build`` includes it; 0 where nothing was built).
    infeasibility : BoundaryInfeasibility or None
        Why no motion can start or end at the problem's boundaries (then
        the NLP is not built and ``nlp`` and ``solver`` are None), or None.
    collision : CollisionModel or None
        The obstacle constraints of ``scene`` (None without one).
    """

    def __init__(self, robot: Robot, problem: Problem, method: Method, options: SolverOptions | None, *,
                 scene: Scene | None = None, safety_distance: float = 0.0) -> None:
        from .ipopt_objects import IpoptObjects
        from .nlp import build
        from .stop_callback import with_stop_callback

        self.problem = check_problem(problem)
        self.method = check_method(method)
        self.options = SolverOptions() if options is None else options
        if not isinstance(self.options, SolverOptions):
            raise CpptpValueError(f"options = {options!r} must be a SolverOptions")
        check_robot("robot", robot)
        #: Whether the torque is a state and its rate the control (SolverOptions.torque_state resolved).
        self.torque_state = self.options.resolved_torque_state(robot)
        if isinstance(self.method, Collocation) and self.method.implicit is None and hasattr(robot, "n_dof"):
            # resolve the default here so that the result names the form actually solved
            self.method = dataclasses.replace(self.method, implicit=robot.n_dof > 2)
        memory_guard("N", self.method.N, self.method.N, interval_bytes(self.method, robot.n_dof),
                     f"intervals of {self.method.label} on {robot.n_dof} joints (CasADi's graph, IPOPT's matrices)")
        self.robot = robot
        t0 = time.perf_counter()
        self.scene, self.safety_distance = scene, checked_safety_distance(scene, safety_distance)
        self.collision: CollisionModel | None = collision_model(robot, scene, self.safety_distance)
        self.terms = self.problem.terms(robot)
        self._warm: ca.Function | None = None
        self._guess_warm: ca.Function | None = None
        self._objects: IpoptObjects | None = None     # the solver objects' shared functions
        self.infeasibility: BoundaryInfeasibility | None = self.problem.infeasibility(robot)
        self.dyn: SymbolicDynamics | None
        self.nlp: NLP | None
        self.solver: ca.Function | None
        if self.infeasibility is not None:
            # an impossible task is a status, answered before the (seconds of) CasADi set-up
            self.dyn = self.nlp = self.solver = None
            self.build_time = 0.0
            return
        self.dyn = symbolic_dynamics(robot, self.options.coulomb_epsilon)
        self.nlp = build(robot, self.dyn, self.terms, self.method, self.collision, self.torque_state)
        self._objects = IpoptObjects(self.nlp.nlp)
        self.solver = self._objects.solver("ocp", with_stop_callback(self.options.casadi_options(robot)))
        self.hessian, self.mu_strategy = self.options.resolved(robot)
        self.build_time = time.perf_counter() - t0

    def _built(self) -> tuple[SymbolicDynamics, NLP, ca.Function]:
        """The dynamics, the NLP and IPOPT's solver object (built wherever the boundaries are feasible)."""
        assert self.dyn is not None and self.nlp is not None and self.solver is not None, self.infeasibility
        return self.dyn, self.nlp, self.solver

    def guess_solver(self, kind: str) -> tuple[ca.Function, float]:
        """IPOPT object for the first solve from a guess of ``kind``, and the time spent building it now.

        A trajectory guess gets one with :data:`GUESS_WARM_START` where
        ``SolverOptions.warm_start_guess`` resolves to True (built once, on demand).
        """
        from .stop_callback import with_stop_callback

        _, _, solver = self._built()
        warm = self.options.resolved_warm_start_guess(self.robot)
        if self.options.warm_start_guess is None and self.collision is not None and self.collision.active:
            # near the obstacles a small first barrier parameter stalls IPOPT: from the DP motion on
            # the fixture cell 1000 iterations without convergence, re-centred 350 (docs/ocp.md)
            warm = False
        if kind != "trajectory" or not warm:
            return solver, 0.0
        if self._guess_warm is not None:
            return self._guess_warm, 0.0
        t0 = time.perf_counter()
        opts = with_stop_callback(self.options.casadi_options(self.robot))
        # raw IPOPT options the user set (SolverOptions.ipopt) win
        opts.update({k: v for k, v in GUESS_WARM_START.items() if k not in opts})
        assert self._objects is not None, self.infeasibility      # built with the solver
        self._guess_warm = self._objects.solver("ocp_guess", opts)
        return self._guess_warm, time.perf_counter() - t0

    def warm_solver(self) -> tuple[ca.Function, float]:
        """A second IPOPT object that starts from given multipliers (built once, on demand).

        Returns the solver and the time spent building it now (0 after the first call).
        """
        from .stop_callback import with_stop_callback

        if self._warm is not None:
            return self._warm, 0.0
        t0 = time.perf_counter()
        opts = with_stop_callback(self.options.casadi_options(self.robot))
        opts.update(MULTIPLIER_WARM_START)
        assert self._objects is not None, self.infeasibility      # built with the solver
        self._warm = self._objects.solver("ocp_warm", opts)
        return self._warm, time.perf_counter() - t0

    def homotopy(self) -> list[float]:
        """Coulomb smoothing widths solved before the target one (warm-starting each next)."""
        start, target = self.options.coulomb_homotopy, self.options.coulomb_epsilon
        if not self._built()[0].has_coulomb or start is None or start <= target:
            return []
        out, e = [], float(start)
        while e > target * (1 + HOMOTOPY_RTOL):
            out.append(e)
            e /= HOMOTOPY_FACTOR
        return out

    def replay_functions(self, columns: int) -> tuple[ca.Function, ca.Function]:
        """CasADi RK4 step and forward dynamics of the planning model, mapped over ``columns``.

        With the torque as a state the step's state is ``(q, q̇, τ)`` and its
        control the torque rate (the acceleration then takes the state alone
        and ignores its second input).
        """
        import casadi as ca

        if getattr(self, "_replay", (None,))[0] != columns:
            dyn = self._built()[0]
            n = self.robot.n_dof
            x, u, h = ca.SX.sym("x", (3 if self.torque_state else 2) * n), ca.SX.sym("u", n), ca.SX.sym("h")
            if self.torque_state:
                def ode(xx: ca.SX, rate: ca.SX) -> ca.SX:
                    return ca.vertcat(dyn.ode(xx[:2 * n], xx[2 * n:]), rate)

                step = ca.Function("rk4", [x, u, h], [rk4_step(ode, x, h, u)])
                acc = ca.Function("acc", [x, u], [dyn.forward_dynamics(x[:n], x[n:2 * n], x[2 * n:])])
            else:
                step = ca.Function("rk4", [x, u, h], [rk4_step(dyn.ode, x, h, u)])
                acc = ca.Function("acc", [x, u], [dyn.forward_dynamics(x[:n], x[n:], u)])
            self._replay = (columns, step.map(columns), acc.map(columns))
        return self._replay[1:]

    def solve(self, guess: Guess = None) -> OCPResult:
        """Solve from ``guess`` (as for :func:`cpptp.ocp.solve`); Ctrl-C stops IPOPT within an iteration."""
        with stop_on_interrupt():
            return self._solve(guess)

    def _solve(self, guess: Guess) -> OCPResult:
        t0 = time.perf_counter()
        guess_eval = GuessEvaluator(self.robot, self.terms, guess)     # a bad guess raises here too
        if self.infeasibility is not None:
            return self._infeasible_result(self.infeasibility, guess_eval.kind, t0)
        nlp = self._built()[1]
        x0 = nlp.initial(guess_eval)
        bounds = dict(lbx=nlp.lbx.copy(), ubx=nlp.ubx.copy(), lbg=nlp.lbg.copy(), ubg=nlp.ubg.copy())
        # the solver objects built on demand later count as build time, like the shared set-up
        tally = Tally(build_time=self.build_time, guess_time=time.perf_counter() - t0, started=t0)
        notes: list[str] = []
        x0 = self._coulomb_homotopy(x0, bounds, tally, notes)
        chosen, restarts = self._solve_and_refine(x0, bounds, guess_eval.kind, tally, notes)
        return self._result(chosen, restarts, notes, tally, guess_eval.kind)

    def _infeasible_result(self, infeasibility: BoundaryInfeasibility, guess_kind: str,
                           started: float) -> OCPResult:
        """The result of a problem whose start or goal no motion can have: its status, no NLP, no motion."""
        n, nan = self.robot.n_dof, float("nan")
        status = infeasibility.status
        elapsed = time.perf_counter() - started
        return OCPResult(status=status, message=infeasibility.message, duration=nan, cost=nan,
                         trajectory=None, iterations=0, timing=Timing(setup=elapsed, total=elapsed),
                         method=self.method, problem=self.problem, t_nodes=np.empty(0),
                         x_nodes=np.empty((0, 2 * n)), u=np.empty((0, n)), guess=guess_kind)

    def _ipopt(self, solver: ca.Function, tally: Tally, x0: NDArray[np.float64], eps: float, bounds: Bounds,
               lam: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
               ) -> tuple[dict[str, ca.DM], Status, str, NDArray[np.float64], str]:
        """One IPOPT call, its time and iterations added to ``tally``: (sol, verdict, message, x, return status).

        ``verdict`` is IPOPT's return status as a :class:`cpptp.Status` (:func:`classify`).
        """
        warm = {} if lam is None else dict(lam_x0=lam[0], lam_g0=lam[1])
        t1 = time.perf_counter()
        sol = solver(x0=x0, p=eps, **warm, **bounds)
        raise_if_interrupted()     # IPOPT stopped by Ctrl-C (User_Requested_Stop) is no result
        tally.solve_time += time.perf_counter() - t1
        stats = solver.stats()
        tally.iterations += int(stats.get("iter_count", 0))
        return_status = str(stats.get("return_status", "unknown"))
        verdict, message = classify(return_status)
        return sol, verdict, message, np.asarray(sol["x"], dtype=float).ravel(), return_status

    def _coulomb_homotopy(self, x0: NDArray[np.float64], bounds: Bounds, tally: Tally,
                          notes: list[str]) -> NDArray[np.float64]:
        """Solve at each width of :meth:`homotopy` in turn; the start point of the target solve."""
        solver = self._built()[2]
        for eps_k in self.homotopy():
            _, verdict_k, message_k, xk, _ = self._ipopt(solver, tally, x0, eps_k, bounds)
            if verdict_k in CONVERGED and np.all(np.isfinite(xk)):
                x0 = xk
            else:
                notes.append(f"Coulomb homotopy at eps = {eps_k:.3g} rad/s ended with {message_k}; "
                             "continued from its start point")
        return x0

    def _attempt(self, x0: NDArray[np.float64], bounds: Bounds,
                 lam: tuple[NDArray[np.float64], NDArray[np.float64]] | None, guess_kind: str, tally: Tally,
                 restart: int) -> Attempt:
        """One solve at the target width: cold (or guess-warm) first, multiplier-warm on restarts."""
        if lam is None:
            solver, build_time = self.guess_solver(guess_kind)
        else:
            solver, build_time = self.warm_solver()
        tally.build_time += build_time
        sol, verdict, message, xv, return_status = self._ipopt(solver, tally, x0, self.options.coulomb_epsilon,
                                                               bounds, lam)
        parts = self._built()[1].unpack(xv)
        finite = bool(np.all(np.isfinite(xv))) and parts["T"] > 0
        return Attempt(sol, xv, parts, verdict, return_status, message, finite, restart)

    def _solve_and_refine(self, x0: NDArray[np.float64], bounds: Bounds, guess_kind: str, tally: Tally,
                          notes: list[str]) -> tuple[Chosen, int]:
        """Solve, check the limits between nodes on the replay, tighten and re-solve while they are exceeded.

        Returns the chosen attempt (the converged one with the smallest excess) and the restart count.
        """
        rows = limit_rows(self.robot, self._built()[1])
        tol = self.options.limit_tolerance
        lam, restarts = None, 0
        best = None
        while True:
            attempt = self._attempt(x0, bounds, lam, guess_kind, tally, restarts)
            if not attempt.converged:
                if best is not None:
                    notes.append(f"restart {restarts} after tightening limits between nodes ended with "
                                 f"{attempt.message}; returned the solution of restart {best.attempt.restart}")
                else:
                    best = Chosen(attempt)
                break
            t1 = time.perf_counter()
            t_nodes = np.linspace(0.0, attempt.parts["T"], self.method.N + 1)
            rates = attempt.parts["Rate"].T if self.torque_state else None
            extremes = interval_extremes(self, t_nodes, attempt.parts["X"].T, attempt.parts["U"].T, rates)
            if extremes is None:
                tally.solve_time += time.perf_counter() - t1
                if best is not None:
                    notes.append(f"the replay of restart {restarts} between nodes diverged; returned the "
                                 f"solution of restart {best.attempt.restart}")
                else:
                    notes.append("the replay of the held torques between nodes diverged; limits there not checked")
                    best = Chosen(attempt)
                break
            excess, where = worst_excess(rows, extremes)
            if best is None or not excess >= best.excess:
                best = Chosen(attempt, excess, where)
            done = excess <= 1.0 + tol or restarts >= self.options.limit_refinements
            values = {"lbx": attempt.x, "lbg": np.asarray(attempt.sol["g"], dtype=float).ravel()}
            tightened = False if done else tighten(rows, bounds, extremes, tol, values)
            tally.solve_time += time.perf_counter() - t1
            if not tightened:
                break
            restarts += 1
            x0 = attempt.x
            if self.hessian is Hessian.LIMITED_MEMORY:
                # L-BFGS forgets its curvature on a cold restart; restart warm instead
                lam = (np.asarray(attempt.sol["lam_x"]).ravel(), np.asarray(attempt.sol["lam_g"]).ravel())
        return best, restarts

    def _result(self, chosen: Chosen, restarts: int, notes: list[str], tally: Tally, guess_kind: str) -> OCPResult:
        """The OCPResult of the chosen attempt: nodes, objective, violation, trajectory and replay gap."""
        robot, opts = self.robot, self.options
        dyn, nlp, _ = self._built()
        attempt = chosen.attempt
        message = attempt.message
        if chosen.attempt.restart != restarts and not any(
                f"solution of restart {attempt.restart}" in note for note in notes):
            notes.append(f"returned the solution of restart {attempt.restart} of {restarts}, the one with the "
                         "smallest excess between nodes")
        limit_status_tol = opts.limit_status_tolerance(dyn.has_coulomb)
        if 1.0 + opts.limit_tolerance < chosen.excess <= 1.0 + limit_status_tol:
            # above the tightening's target, within the status's promise: said, not a failure
            notes.append(f"between nodes the {chosen.where} reaches {chosen.excess:.9g} x its limit "
                         f"(after {restarts} tightening restart{'s' if restarts != 1 else ''}), within "
                         f"{limit_status_tol:g}")
        if notes:
            message += " (" + "; ".join(notes) + ")"
        xv = attempt.x
        parts = nlp.unpack(xv)
        duration = parts["T"]
        t_nodes = np.linspace(0.0, duration, self.method.N + 1)
        x_nodes = parts["X"].T.copy()
        u = parts["U"].T.copy()
        torque_rate = parts["Rate"].T.copy() if self.torque_state else None
        cost = float(nlp.objective(xv, opts.coulomb_epsilon))
        gv = np.asarray(attempt.sol["g"], dtype=float).ravel()
        # violation of the original NLP (not the tightened bounds)
        viol = max(float(np.max(np.maximum(nlp.lbg - gv, gv - nlp.ubg), initial=0.0)),
                   float(np.max(np.maximum(nlp.lbx - xv, xv - nlp.ubx), initial=0.0)))
        trajectory, gaps, optimum = None, None, None
        if attempt.finite:
            trajectory, gaps = node_trajectory(robot, t_nodes, x_nodes, u, opts, torque_rate)
            optimum = OptimumSignature.from_solution(u, x_nodes[:, robot.n_dof:], robot.limits.max_torque,
                                                     robot.limits.max_joint_speed)
        gap = float(gaps.max()) if gaps is not None else float("nan")
        check = MotionCheck(limit_excess=chosen.excess, limit_where=chosen.where, gaps=gaps,
                            refinements=restarts, coulomb=dyn.has_coulomb)
        status, found = judge_motion(attempt.verdict, check, opts, self.method.N)
        # the audit's jerk and torque-rate checks at the controller period (held torques jump at every node)
        refusal = (None if trajectory is None else
                   rate_status(trajectory, robot, opts, self.torque_state, self.method.N))
        if refusal is not None and status in CONVERGED:
            status, found = Status.LIMITS_EXCEEDED, refusal
        elif refusal is not None:
            found = "; ".join(filter(None, [found, refusal]))
        clearance = None
        if self.scene is not None and trajectory is not None:
            # the exact check, coal's distances along the replayed motion, not the NLP's spheres
            clearance = self.scene.audit(trajectory, robot, safety_distance=self.safety_distance)
            if not clearance.ok:
                words = f"the exact check of the obstacles finds {clearance.message}"
                if status in CONVERGED:
                    status, found = Status.CONSTRAINT_VIOLATED, "; ".join(filter(None, [words, found]))
                else:
                    found = "; ".join(filter(None, [found, words]))
        if found:
            message = f"{found}; solver: {message}"
        timing = Timing(build=tally.build_time, setup=tally.guess_time, solve=tally.solve_time,
                        total=self.build_time + (time.perf_counter() - tally.started))
        return OCPResult(status=status, solver_status=attempt.return_status, message=message, duration=duration,
                         cost=cost, trajectory=trajectory, iterations=tally.iterations, timing=timing, method=self.method,
                         problem=self.problem, t_nodes=t_nodes,
                         x_nodes=x_nodes, u=u, constraint_violation=viol, replay_gap=gap,
                         optimum=optimum, guess=guess_kind, refinements=restarts,
                         limit_excess=chosen.excess, clearance=clearance, torque_rate=torque_rate)
