"""What the closed loop records: each controller step (:class:`StepInfo`) and the run (:class:`ClosedLoopResult`).

:class:`ClosedLoopResult` speaks the result protocol of every cpptp result
(``status``, ``message``, ``duration``, ``cost``, ``timing``,
``trajectory``); :class:`ValueDecrease` is its check of the NMPC value
function's decrease along the run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..keywords import checked_keywords
from ..result import Timing
from ..robots.base import Robot
from ..status import Status

if TYPE_CHECKING:
    from ..audit import Audit
    from ..trajectory import Trajectory

#: Sample times within this of ``t_from`` count as at or after it, s (``k period`` round-off).
SAMPLE_TIME_ATOL = 1e-12
#: Relative slack of the V_N decrease test: IPOPT's ``tol`` is on the scaled KKT
#: conditions, so V_N is only known to about this fraction of itself.
VALUE_DECREASE_RTOL = 1e-6
#: Absolute slack of the V_N decrease test, in V_N's units: where V_N itself nears 0 at the
#: target, the relative slack vanishes while IPOPT's round-off does not.
VALUE_DECREASE_ATOL = 1e-9


@checked_keywords
@dataclass(frozen=True, eq=False)
class StepInfo:
    """What one controller step did.

    Attributes
    ----------
    status : cpptp.Status
        ``OK`` (the solver converged, a real-time iteration, or a
        feed-forward step), ``ACCEPTABLE`` (IPOPT's acceptable tolerance
        only) or ``FALLBACK`` (the solve failed: the shifted previous plan was
        applied).
    solver_status : str
        What the solver itself said: IPOPT's return status
        (``"Solve_Succeeded"``, ...), ``sqpmethod``'s,
        ``"real-time iteration"`` (:data:`cpptp.mpc.solvers.REAL_TIME_ITERATION`),
        ``"qrqp: "`` and the QP solver's, or ``"open-loop"`` (:class:`FeedForward`: no solve).
    message : str
        The solver's message (or why the fallback was used).
    iterations : int
    solve_time : float
        Wall time of the solver call, s.
    step_time : float
        Wall time of the whole ``step`` (reference, shift, solve, unpack), s.
    value : float
        ``V_N`` of the horizon problem at the returned iterate (NaN for a fallback).
    stage_cost : float
        ``l(x̂, u)`` of the applied control at the measured state (the first stage cost).
    plan_states : ndarray, shape (N+1, 2n) or None
        Predicted states at ``t + j h``.
    plan_torques : ndarray, shape (N, n) or None
        Planned torques, Nm.
    solve_cpu_time : float
        CPU time of the solver call, s.
    """

    status: Status
    solver_status: str
    message: str
    iterations: int
    solve_time: float
    step_time: float
    value: float
    stage_cost: float
    plan_states: NDArray[np.float64] | None
    plan_torques: NDArray[np.float64] | None
    solve_cpu_time: float = 0.0


@checked_keywords
@dataclass(frozen=True)
class ValueDecrease:
    """``V_N(x_{k+1}) − V_N(x_k) + l(x_k, u_k)`` along a run (≤ 0 where the Lyapunov decrease holds).

    Attributes
    ----------
    excess : ndarray, shape (K−1,)
        The left-hand side per step pair (NaN where a step fell back).
    tolerance : ndarray, shape (K−1,)
        ``VALUE_DECREASE_RTOL · V_N(x_k)`` plus ``absolute_tolerance``.
    ok : bool
        ``excess <= tolerance`` at every step pair where both steps solved
        (as ``TerminalDecreaseCheck.ok``).
    worst : float
        Largest ``excess − tolerance``.
    """

    excess: NDArray[np.float64]
    tolerance: NDArray[np.float64]
    ok: bool
    worst: float


@checked_keywords
@dataclass(frozen=True, eq=False)
class ClosedLoopResult:
    """Record of a closed-loop run with ``K`` steps.

    Attributes
    ----------
    status : cpptp.Status
        ``OK``: every step's control came from its own solve, and the plant's
        motion holds; ``FALLBACK``: the loop completed, some steps applied the
        previous plan; ``DIVERGED``: the plant's state became non-finite, the
        run stops there; ``LIMITS_EXCEEDED``: every control from its own
        solve, but the plant's motion passes a limit between or at samples.
    message : str
    solver_status : str
        ``""``: the loop is cpptp's own (each step's solver speaks in
        ``step_solver_status``).
    t : ndarray, shape (K+1,)
        Sample times, s (``t[K]`` is the end of the run).
    x : ndarray, shape (K+1, 2n)
        True plant states ``(q, q̇)`` at the sample times.
    x_measured : ndarray, shape (K, 2n)
        What the controller saw.
    u : ndarray, shape (K, n)
        Applied torques, Nm, held over ``[t_k, t_{k+1})``.
    reference : ndarray, shape (K+1, 2n)
        The controller's reference state at each sample time.
    solve_time, step_time : ndarray, shape (K,)
        Solver call and whole controller step, wall time, s.
    solve_cpu_time : ndarray, shape (K,)
        CPU time of the solver call, s.
    iterations : ndarray of int, shape (K,)
    step_status : list of cpptp.Status, length K
        ``StepInfo.status`` of each step (``OK``, ``ACCEPTABLE`` or ``FALLBACK``).
    step_solver_status : list of str, length K
        ``StepInfo.solver_status`` of each step: the solver's own return status.
    value : ndarray, shape (K,)
        ``V_N`` per step (NaN for fallbacks and feed-forward).
    stage_cost : ndarray, shape (K,)
        ``l(x̂_k, u_k)``, the first stage cost of each step.
    plant : Robot
    period, noise_std, substep : float
    seed : int or None
    timing : cpptp.Timing
        ``setup``: the controller's preparation at the start state
        (``prepare=True``); ``solve``: the sum of the solver calls; ``total``:
        the whole run, plant integration and audit included, s (``build`` is 0).
    audit : cpptp.trajectory.Audit or None
        ``trajectory.audit(plant, dt=audit_dt)`` of the plant's motion, the
        check behind ``LIMITS_EXCEEDED`` (None where ``audit_dt`` was None or
        there is no motion).

    ``duration`` is the length of the run, s, and ``cost`` the sum of the
    stage costs ``Σ_k l(x̂_k, u_k)`` (NaN where a step has none).
    """

    status: Status
    message: str
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    x_measured: NDArray[np.float64]
    u: NDArray[np.float64]
    reference: NDArray[np.float64]
    solve_time: NDArray[np.float64]
    step_time: NDArray[np.float64]
    iterations: NDArray[np.int_]
    step_status: list[Status]
    step_solver_status: list[str]
    value: NDArray[np.float64]
    stage_cost: NDArray[np.float64]
    plant: Robot = field(repr=False)
    period: float = 0.02
    noise_std: float = 0.0
    substep: float = 1e-3
    seed: int | None = None
    solve_cpu_time: NDArray[np.float64] | None = None
    timing: Timing = field(default_factory=Timing)
    audit: Audit | None = field(default=None, repr=False)
    solver_status: str = ""

    @property
    def ok(self) -> bool:
        """Whether the outcome is a success."""
        return self.status.ok

    @property
    def duration(self) -> float:
        """Length of the run, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def cost(self) -> float:
        """``Σ_k l(x̂_k, u_k)``, the closed loop's sum of stage costs."""
        return float(np.sum(self.stage_cost))

    @property
    def fallbacks(self) -> int:
        """Number of steps that applied the previous plan."""
        return sum(s is Status.FALLBACK for s in self.step_status)

    @property
    def error(self) -> NDArray[np.float64]:
        """``x − reference`` at the sample times, ``(K+1, 2n)``."""
        return self.x - self.reference

    def final_error(self) -> float:
        """``max_k |x_k(t_end) − x_ref,k(t_end)|`` over positions and speeds."""
        return float(np.abs(self.error[-1]).max())

    def max_error_after(self, t_from: float) -> float:
        """Largest ``|x − x_ref|`` (any state) at sample times ``>= t_from``."""
        mask = self.t >= t_from - SAMPLE_TIME_ATOL
        return float(np.abs(self.error[mask]).max())

    @property
    def trajectory(self) -> Trajectory | None:
        """The plant's motion as a :class:`cpptp.Trajectory` (exact between samples).

        Sampled by :class:`cpptp.ocp.HeldControlSampler` on the plant with the
        loop's substep, so audit, energy, export and replay see what the plant did.
        For a DIVERGED run, the motion up to the last finite state (None if
        the run diverged in its first step: there is no motion).
        """
        from ..ocp.sampler import HeldControlSampler
        from ..trajectory import Trajectory

        n = self.plant.n_dof
        finite = np.all(np.isfinite(self.x), axis=1)
        end = self.x.shape[0] if finite.all() else int(np.argmin(finite))
        if end < 2:
            return None
        t = self.t[:end] - self.t[0]
        x, u = self.x[:end], self.u[:end - 1]
        sampler = HeldControlSampler(self.plant, t, x, u, max_step=self.substep)
        qdd = np.array([self.plant.forward_dynamics(xk[:n], xk[n:], uk) for xk, uk in zip(x[:-1], u)]
                       + [sampler.sample(t[-1:])[2][0]])
        tau = np.vstack([u, u[-1:]])
        return Trajectory(t, x[:, :n], x[:, n:], qdd, tau, "nmpc", sampler, joint_names=self.plant.joint_names,
                          robot_name=self.plant.name)

    def value_decrease(self, absolute_tolerance: float = VALUE_DECREASE_ATOL) -> ValueDecrease:
        """The Lyapunov decrease ``V_N(x_{k+1}) − V_N(x_k) ≤ −l(x_k, u_k)`` of docs/theory.md section 8.

        ``absolute_tolerance`` (in ``V_N``'s units) is added to the relative
        slack ``VALUE_DECREASE_RTOL · V_N(x_k)``.
        """
        v, l = self.value, self.stage_cost
        excess = v[1:] - v[:-1] + l[:-1]
        tol = VALUE_DECREASE_RTOL * np.abs(v[:-1]) + absolute_tolerance
        valid = np.isfinite(excess)
        gap = np.where(valid, excess - tol, -np.inf)
        worst = float(gap.max()) if valid.any() else float("nan")
        return ValueDecrease(excess, tol, bool(valid.any() and np.all(gap <= 0)), worst)
