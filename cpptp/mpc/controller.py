"""The receding-horizon controller :class:`NMPC` and the open-loop :class:`FeedForward`.

Both have the controller interface that :func:`cpptp.mpc.simulate_closed_loop`
drives: ``reset()``, ``step(x_measured, t) -> u`` (Nm, shape ``(n,)``),
``last_step`` (a :class:`StepInfo`), ``reference_state(t)`` and ``horizon``.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Protocol, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..keywords import checked_keywords
from ..ocp.dynamics import DEFAULT_COULOMB_EPSILON
from ..memory import memory_guard
from ..ocp.transcription import Integrator, MultipleShooting, interval_bytes
from ..robots.base import Robot
from ..status import Status
from .checks import MPCValueError, count, full_state, measured_state, nonnegative_number, positive_number, weight
from .horizon import build_horizon, stage_weights
from .solvers import Solver, check_solver
from .result import StepInfo
from .terminal import LQRTerminal, QuadraticTerminal, TerminalIngredients, lqr_ingredients

if TYPE_CHECKING:
    from ..trajectory import Trajectory

#: A warm start: the time of the iterate, the iterate ``z`` and the multipliers of ``g`` and of ``z``'s bounds.
_WarmStart = tuple[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
#: A start of the horizon NLP: ``z``, the multipliers of ``g`` and of ``z``'s bounds.
_Start = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]

#: Default state weight on ``(q1, q2, q̇1, q̇2) − x_e`` (rad⁻², (rad/s)⁻², per s); docs/mpc.md.
DEFAULT_POSITION_WEIGHT = 10.0
DEFAULT_SPEED_WEIGHT = 0.1
#: Default weight of the scaled torques ``w = u / max_torque`` (per s).
DEFAULT_TORQUE_WEIGHT = 1.0
#: ``StepInfo.solver_status`` of a :class:`FeedForward` step: no solve, the trajectory's torque.
OPEN_LOOP = "open-loop"
#: Peak memory of an NMPC per interval over the OCP's multiple shooting (``cpptp.ocp``'s
#: ``interval_bytes``, 140 kB per interval and cubed joint count with RK4): its horizon NLP and
#: its solver's objects.  Measured by benchmarks/memory_estimates.py: 142 k per cubed joint count
#: on the seed arm with Ipopt (intervals = 100 to 400), 88 k on the UR5 with the real-time
#: iteration (10 to 40); Ipopt's exact Hessian on the UR5 takes more (1.45 GB at 10 intervals).
#: A lower estimate, so that the guard never refuses a horizon that fits.
NMPC_BYTES_FACTOR = 1.0


class Controller(Protocol):
    """The controller interface :func:`cpptp.mpc.simulate_closed_loop` drives (:class:`NMPC`, :class:`FeedForward`).

    A controller may also have ``prepare(x_measured, t)``, which the loop
    calls before its clock starts where asked to (``prepare=True``), and a
    ``model`` (a :class:`cpptp.robots.Robot`), whose joints must be the plant's.
    """

    @property
    def horizon(self) -> float:
        """The prediction horizon, s (0: none, for a controller that does not predict)."""
        ...

    @property
    def last_step(self) -> StepInfo | None:
        """What the last :meth:`step` did (None before the first)."""
        ...

    def reset(self) -> None:
        """Forget what earlier steps left (the loop calls it before its first step)."""
        ...

    def step(self, x_measured: ArrayLike, t: float = 0.0) -> NDArray[np.float64]:
        """The torque to hold from ``t`` on, Nm, shape ``(n,)``, for the measured state ``(q, q̇)``."""
        ...

    def reference_state(self, t: float) -> NDArray[np.float64]:
        """The state the controller aims at, at ``t``, shape ``(2n,)``."""
        ...


def _transcription(transcription: MultipleShooting | Integrator | str | None, intervals: int) -> MultipleShooting:
    if transcription is None:
        return MultipleShooting(N=intervals, integrator=Integrator.RK4)
    if isinstance(transcription, (Integrator, str)):
        # MultipleShooting takes an integrator's name too (and names a bad one)
        return MultipleShooting(N=intervals, integrator=cast(Integrator, transcription))
    if not isinstance(transcription, MultipleShooting):
        raise MPCValueError(
            f"transcription = {transcription!r}: cpptp.mpc supports MultipleShooting(...) (or an Integrator) "
            "only; the real-time iteration and the shift of the warm start assume one state per node")
    if transcription.N != intervals:
        raise MPCValueError(f"transcription.N = {transcription.N} differs from intervals = {intervals}")
    return transcription


def _shift(rows: NDArray[np.float64], by: float) -> NDArray[np.float64]:
    """Rows ``j + by`` of ``rows`` (linear interpolation, the last row held past the end)."""
    last = rows.shape[0] - 1
    pos = np.clip(np.arange(rows.shape[0]) + by, 0.0, last)
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, last)
    frac = (pos - lo)[:, None]
    return (1.0 - frac) * rows[lo] + frac * rows[hi]


@checked_keywords
class NMPC:
    """Nonlinear model predictive control of a robot to a target state or along a reference.

    The horizon NLP (cpptp/mpc/horizon.py) is built once; each step solves it
    from the measured state, warm-started in primal and dual from the previous
    solution shifted by the elapsed time.  A failed solve applies the previous
    plan at the current time (status FALLBACK) and the loop goes on.

    Parameters
    ----------
    robot_model : Robot
        The model the controller predicts with (``Planar2DoF`` or a Pinocchio robot).
    horizon : float
        Prediction horizon ``T_h``, s (seed: 1).
    intervals : int
        Shooting intervals ``N`` (seed: 50, so ``h = 20 ms``).
    Q : array (2n, 2n), (2n,) or scalar, optional
        State weight on ``x − x_r``, positive semidefinite.  Default
        ``diag(10, 10, 0.1, 0.1)`` for 2 joints (10 on each position, 0.1 on each speed).
    R : array (n, n), (n,) or scalar, optional
        Weight of the scaled torques ``w − w_r``, positive definite (default identity).
    terminal : LQRTerminal or QuadraticTerminal, optional
        Terminal ingredients (default ``LQRTerminal()``: LQR terminal cost, region not enforced).
    solver : Ipopt, SQP or RealTimeIteration, optional
        Default ``Ipopt()``.
    transcription : MultipleShooting, Integrator or str, optional
        Default RK4 multiple shooting with one step per interval; an
        integrator (or its name, ``"rk4"``) is multiple shooting with it.
    target : array (n,) or (2n,), optional
        The state to regulate to (a joint vector: at rest).  Give this or ``reference``.
    reference : Trajectory, optional
        A motion to track: its states are the reference and its torques the
        feed-forward ``w_r``; past its end, its end state at rest and the
        model's holding torque there.
    control_scale : float or array (n,), optional
        ``u = control_scale * w`` (default: the torque limits).  Seed 001's
        unscaled weights are ``control_scale=1``.
    coulomb_epsilon : float
        Smoothing of the model's Coulomb friction, rad/s (cpptp.ocp).
    speed_margin : float
        The predicted speeds are bounded by ``(1 − speed_margin) q̇_max``, in
        ``[0, 1)``: speeds are imposed at the nodes only, and a plant with other
        parameters than the model passes a bound met exactly there.
    """

    def __init__(self, robot_model: Robot, horizon: float = 1.0, intervals: int = 50, Q: ArrayLike | None = None,
                 R: ArrayLike | None = None, terminal: LQRTerminal | QuadraticTerminal | None = None,
                 solver: Solver | None = None, transcription: MultipleShooting | Integrator | str | None = None, *,
                 target: ArrayLike | None = None, reference: Trajectory | None = None,
                 control_scale: ArrayLike | None = None, coulomb_epsilon: float = DEFAULT_COULOMB_EPSILON,
                 speed_margin: float = 0.0) -> None:
        if not (hasattr(robot_model, "n_dof") and hasattr(robot_model, "limits")):
            raise MPCValueError(f"robot_model = {robot_model!r} must be a cpptp Robot")
        self.model = robot_model
        n = robot_model.n_dof
        self.horizon = positive_number("horizon", horizon)
        self.intervals = count("intervals", intervals, 1)
        self.method = _transcription(transcription, self.intervals)
        memory_guard("intervals", intervals, self.intervals, NMPC_BYTES_FACTOR * interval_bytes(self.method, n),
                     f"shooting intervals on {n} joints (CasADi's graph, the solver's objects)", error=MPCValueError)
        self.interval = self.horizon / self.intervals
        if Q is None:
            Q = np.r_[np.full(n, DEFAULT_POSITION_WEIGHT), np.full(n, DEFAULT_SPEED_WEIGHT)]
        self.Q = weight("Q", Q, 2 * n, definite=False)
        self.R = weight("R", DEFAULT_TORQUE_WEIGHT if R is None else R, n, definite=True)
        if control_scale is None:
            control_scale = robot_model.limits.max_torque
        scale = np.broadcast_to(np.asarray(control_scale, dtype=float), (n,)).copy()
        for k, v in enumerate(scale):
            positive_number(f"control_scale[{k}] (joint {k})", v)
        self.control_scale = scale
        self.solver = check_solver(solver)
        margin = nonnegative_number("speed_margin", speed_margin)
        if margin >= 1.0:
            raise MPCValueError(f"speed_margin = {speed_margin!r} must be < 1")
        self.speed_margin = margin
        if (target is None) == (reference is None):
            raise MPCValueError("give exactly one of target= (a state) and reference= (a Trajectory)")
        self.reference = None
        if reference is not None:
            from ..trajectory import Trajectory

            if not isinstance(reference, Trajectory):
                raise MPCValueError(f"reference = {reference!r} must be a cpptp.Trajectory")
            if reference.n_dof != n:
                raise MPCValueError(f"reference has {reference.n_dof} joints, robot_model has {n}")
            self.reference = reference
            q_end = reference.q[-1]
            self.terminal_state = np.r_[q_end, np.zeros(n)]
        else:
            self.terminal_state = full_state("target", target, n)
        self.terminal_torque = np.asarray(robot_model.rnea(self.terminal_state[:n], self.terminal_state[n:],
                                                           np.zeros(n)), dtype=float)
        self.stage_weights = stage_weights(self.Q, self.R, self.interval)

        terminal = LQRTerminal() if terminal is None else terminal
        # the one-interval map first (no terminal cost) for the LQR, then the real NLP
        probe = build_horizon(robot_model, self.method, self.horizon, self.Q, self.R,
                              np.zeros((2 * n, 2 * n)), None, scale, coulomb_epsilon)
        if isinstance(terminal, LQRTerminal):
            ing = lqr_ingredients(terminal, probe.step, self.terminal_state, self.terminal_torque, scale,
                                  *self.stage_weights, robot_model)
        elif isinstance(terminal, QuadraticTerminal):
            ing = TerminalIngredients(weight("terminal.P", terminal.P, 2 * n, definite=False), None, None, False)
        else:
            raise MPCValueError(f"terminal = {terminal!r} must be LQRTerminal(...) or QuadraticTerminal(...)")
        self.terminal_ingredients = ing
        self.nlp = build_horizon(robot_model, self.method, self.horizon, self.Q, self.R, ing.P,
                                 ing.level if ing.enforce_region else None, scale, coulomb_epsilon, margin)
        self.backend = self.solver.backend(self.nlp, robot_model)
        self.reset()

    # -- reference ---------------------------------------------------------------------------
    def reference_window(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Reference states ``(N+1, 2n)`` at ``t + j h`` and torques ``(N, n)`` (Nm) on the intervals."""
        big_n, n = self.intervals, self.model.n_dof
        if self.reference is None:
            return (np.tile(self.terminal_state, (big_n + 1, 1)), np.tile(self.terminal_torque, (big_n, 1)))
        times = t + self.interval * np.arange(big_n + 1)
        end = self.reference.duration
        sampler = self.reference.sampler
        assert sampler is not None                 # Trajectory.__post_init__ gives every trajectory one
        q, qd, _, tau = sampler.sample(np.minimum(times, end))
        states = np.hstack([q, qd])
        past = times >= end
        states[past] = self.terminal_state
        torques = tau[:-1].copy()
        torques[past[:-1]] = self.terminal_torque
        return states, torques.reshape(big_n, n)

    def reference_state(self, t: float) -> NDArray[np.float64]:
        """The reference state at ``t``, shape ``(2n,)``."""
        return self.reference_window(t)[0][0]

    # -- the loop ----------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the warm start and the last plan (the next step starts cold)."""
        self._warm: _WarmStart | None = None      # (t, z, lam_g, lam_z) of the last accepted iterate
        self.last_step: StepInfo | None = None

    def _shifted(self, t: float) -> _Start:
        assert self._warm is not None              # called once warm
        t_last, z, lam_g, lam_z = self._warm
        by = (t - t_last) / self.interval
        nlp = self.nlp
        n2, big_n = 2 * self.model.n_dof, self.intervals
        X, W = nlp.unpack(z)
        zx, zw = nlp.unpack(lam_z)
        gap = lam_g[:n2 * (big_n + 1)].reshape(big_n + 1, n2)
        tail = lam_g[n2 * (big_n + 1):]
        z_s = nlp.pack(_shift(X, by), _shift(W, by))
        lam_z_s = nlp.pack(_shift(zx, by), _shift(zw, by))
        lam_g_s = np.concatenate([_shift(gap, by).ravel(), tail])
        return z_s, lam_g_s, lam_z_s

    def _cold(self, x_hat: NDArray[np.float64], X_ref: NDArray[np.float64], W_ref: NDArray[np.float64]) -> _Start:
        z = self.nlp.pack(np.tile(x_hat, (self.intervals + 1, 1)), W_ref)
        return z, np.zeros(self.nlp.lbg.size), np.zeros(self.nlp.n_z)

    def prepare(self, x_measured: ArrayLike, t: float = 0.0) -> StepInfo:
        """Solve the horizon problem at ``x_measured`` to convergence *before* the loop starts.

        Nothing is applied; the solution becomes the warm start of the next
        :meth:`step`, so the first sample is not a cold start (the robot waits
        at rest while this runs).  The real-time iteration takes Gauss–Newton
        steps until they are negligible; IPOPT and SQP solve as in a step.

        Returns
        -------
        StepInfo
            Of the preparatory solve (its status, iterations and times).
        """
        t_start = time.perf_counter()
        n = self.model.n_dof
        x_hat = measured_state("x_measured", x_measured, n)
        X_ref, U_ref = self.reference_window(float(t))
        W_ref = U_ref / self.control_scale
        p = self.nlp.parameters(x_hat, X_ref, W_ref)
        z0, lam_g0, lam_z0 = self._cold(x_hat, X_ref, W_ref)
        converge = getattr(self.backend, "converge", None)
        out = converge(z0, lam_g0, lam_z0, p) if converge else self.backend.solve(z0, lam_g0, lam_z0, p, False)
        X = W = None
        if out.status.ok:
            self._warm = (float(t), out.z, out.lam_g, out.lam_z)
            X, W = self.nlp.unpack(out.z)
            W = W * self.control_scale
        return StepInfo(status=out.status, solver_status=out.solver_status, message=out.message,
                        iterations=out.iterations, solve_time=out.solve_time, step_time=time.perf_counter() - t_start,
                        value=out.value if out.status.ok else float("nan"), stage_cost=float("nan"),
                        plan_states=X, plan_torques=W, solve_cpu_time=out.solve_cpu_time)

    def step(self, x_measured: ArrayLike, t: float = 0.0) -> NDArray[np.float64]:
        """Solve the horizon problem from ``x_measured`` at time ``t`` and return the torque to apply.

        Parameters
        ----------
        x_measured : array (2n,)
            Measured state ``(q, q̇)``, rad and rad/s.
        t : float
            Time of the measurement, s (selects the reference; the warm start
            is shifted by the time since the previous step).

        Returns
        -------
        ndarray, shape (n,)
            Joint torque, Nm, to hold until the next step.  ``last_step`` has
            the status, timing, ``V_N`` and the predicted plan.
        """
        t_start = time.perf_counter()
        n = self.model.n_dof
        x_hat = measured_state("x_measured", x_measured, n)
        t = float(t)
        X_ref, U_ref = self.reference_window(t)
        W_ref = U_ref / self.control_scale
        p = self.nlp.parameters(x_hat, X_ref, W_ref)
        warm = self._warm is not None
        z0, lam_g0, lam_z0 = self._shifted(t) if warm else self._cold(x_hat, X_ref, W_ref)
        out = self.backend.solve(z0, lam_g0, lam_z0, p, warm)
        if out.status.ok:
            X, W = self.nlp.unpack(out.z)
            self._warm = (t, out.z, out.lam_g, out.lam_z)
            value, message = out.value, out.message
        else:
            # apply the previous plan at this time (or the reference torque if there is none)
            # and keep warm-starting from it, not from the failed iterate
            if warm:
                X, W = self.nlp.unpack(z0)
            else:
                X, W = np.tile(x_hat, (self.intervals + 1, 1)), W_ref
            value, message = float("nan"), f"{out.message}: applied the shifted previous plan"
        # IPOPT relaxes bounds by its bound_relax_factor (1e-8 of the scaled torque): clip
        tmax = self.model.limits.max_torque
        torques = np.clip(W * self.control_scale, -tmax, tmax)
        u = torques[0].copy()
        qh, rh = self.stage_weights
        dx, dw = x_hat - X_ref[0], u / self.control_scale - W_ref[0]
        stage = float(dx @ qh @ dx + dw @ rh @ dw)
        self.last_step = StepInfo(status=out.status, solver_status=out.solver_status, message=message,
                                  iterations=out.iterations, solve_time=out.solve_time,
                                  step_time=time.perf_counter() - t_start, value=float(value), stage_cost=stage,
                                  plan_states=X.copy(), plan_torques=torques, solve_cpu_time=out.solve_cpu_time)
        return u


@checked_keywords
class FeedForward:
    """Open loop: applies a trajectory's torques, whatever the state (the comparison for NMPC).

    Parameters
    ----------
    trajectory : Trajectory
        Its torque at ``t`` is applied (held over the period by the loop).
    robot_model : Robot
        Past the trajectory's end, the model's holding torque at its end pose is applied.
    """

    horizon = 0.0

    def __init__(self, trajectory: Trajectory, robot_model: Robot) -> None:
        from ..trajectory import Trajectory

        if not isinstance(trajectory, Trajectory):
            raise MPCValueError(f"trajectory = {trajectory!r} must be a cpptp.Trajectory")
        if robot_model.n_dof != trajectory.n_dof:
            raise MPCValueError(f"robot_model has {robot_model.n_dof} joints, trajectory has {trajectory.n_dof}")
        self.trajectory, self.model = trajectory, robot_model
        sampler = trajectory.sampler
        assert sampler is not None                 # Trajectory.__post_init__ gives every trajectory one
        self._sampler = sampler
        n = robot_model.n_dof
        self.terminal_state = np.r_[trajectory.q[-1], np.zeros(n)]
        self.hold = np.asarray(robot_model.rnea(trajectory.q[-1], np.zeros(n), np.zeros(n)), dtype=float)
        self.reset()

    def reset(self) -> None:
        """Forget the last step (a feed-forward keeps nothing else)."""
        self.last_step: StepInfo | None = None

    def reference_state(self, t: float) -> NDArray[np.float64]:
        """The trajectory's state at ``t``, shape ``(2n,)``; past its end, its end at rest."""
        if t >= self.trajectory.duration:
            return self.terminal_state.copy()
        q, qd, _, _ = self._sampler.sample(np.array([t]))
        return np.r_[q[0], qd[0]]

    def step(self, x_measured: ArrayLike, t: float = 0.0) -> NDArray[np.float64]:
        """The trajectory's torque at ``t`` (the holding torque at its end pose past its end), Nm."""
        t0 = time.perf_counter()
        measured_state("x_measured", x_measured, self.model.n_dof)
        if t >= self.trajectory.duration:
            u = self.hold.copy()
        else:
            u = self._sampler.sample(np.array([float(t)]))[3][0]
        self.last_step = StepInfo(status=Status.OK, solver_status=OPEN_LOOP, message="feed-forward", iterations=0,
                                  solve_time=0.0, step_time=time.perf_counter() - t0, value=float("nan"),
                                  stage_cost=float("nan"), plan_states=None, plan_torques=None)
        return u
