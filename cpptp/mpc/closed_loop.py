"""``simulate_closed_loop``: a controller, a plant, noise, and the record of what happened.

The plant is a robot (possibly with other parameters than the controller's
model), integrated by RK4 with substeps of at most ``substep`` under the
torque the controller returned, held over the period (zero-order hold).  The
controller sees the true state plus Gaussian noise ``N(0, noise_std² I)``
drawn from ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..interrupts import raise_if_interrupted, stop_on_interrupt
from ..keywords import checked_keywords
from ..memory import memory_guard
from ..result import Timing
from ..robots.base import Robot
from ..status import Status
from ..trajectory import SAMPLE_BYTES, SAMPLE_BYTES_PER_JOINT
from .checks import MPCValueError, full_state, nonnegative_number, positive_number
from .controller import Controller
from .result import ClosedLoopResult, StepInfo

#: Loops with at least this many steps show a tqdm bar when ``progress`` is None.
LONG_LOOP_STEPS = 1000
#: Default sampling period of the audit of the plant's motion at the end of a run, s
#: (``Trajectory.audit``'s own default): the NMPC bounds the speeds at its nodes only.
AUDIT_DT = 1e-3
#: Memory a run keeps per step (its record: times, states, torques, statuses), bytes, plus as
#: much per joint: measured 182 per step on the seed arm (2 joints) by
#: benchmarks/memory_estimates.py; with a margin.
STEP_RECORD_BYTES = 160
STEP_RECORD_BYTES_PER_JOINT = 64


def _advance(plant: Robot, x: NDArray[np.float64], u: NDArray[np.float64], period: float,
             substep: float) -> NDArray[np.float64]:
    """The plant's state one period after ``x`` under the held torque ``u`` (RK4, steps <= ``substep``)."""
    from ..ocp.sampler import HeldControlSampler

    sampler = HeldControlSampler(plant, np.array([0.0, period]), np.vstack([x, x]), u[None, :], max_step=substep)
    # one interval: the scalar replay, as fast here as the batched one is over many (benchmarks/bench_audit.py)
    q, qd, _, _ = sampler.sample_one_by_one(np.array([period]))
    return np.concatenate([q[0], qd[0]])


@checked_keywords
def simulate_closed_loop(controller: Controller, plant: Robot, x0: ArrayLike, duration: float, period: float = 0.02,
                         noise_std: float = 0.0, seed: int | None = None, substep: float = 1e-3,
                         progress: bool | None = None, prepare: bool = False,
                         audit_dt: float | None = AUDIT_DT) -> ClosedLoopResult:
    """Run ``controller`` on ``plant`` from ``x0`` for ``duration`` seconds.

    Parameters
    ----------
    controller : Controller
        :class:`NMPC`, :class:`FeedForward` or any object with their interface
        (:class:`cpptp.mpc.Controller`).  Reset at the start; ``step(x̂, t)``
        is called every ``period``.
    plant : Robot
        The simulated robot (e.g. ``Planar2DoF(b1=180, b2=45)`` for model error).
    x0 : array (n,) or (2n,)
        Start state (a joint vector: at rest).
    duration : float
        Length of the run, s; ``round(duration / period)`` steps.
    period : float
        Sampling period, s (seed: 20 ms); at most the controller's horizon.
    noise_std : float
        Standard deviation of the measurement noise on every state, rad and rad/s.
    seed : int, optional
        Seed of the noise.
    substep : float
        Largest RK4 step of the plant, s.
    progress : bool, optional
        Show a tqdm bar (None: for loops of at least ``LONG_LOOP_STEPS`` steps).
    prepare : bool
        Before the clock starts, let the controller solve at the (noise-free)
        start state to convergence (:meth:`NMPC.prepare`), so the first step
        is warm-started; its cost is not in the per-step times.
    audit_dt : float or None
        After the run, the plant's motion is audited at this sampling period,
        s (``ClosedLoopResult.audit``); a run whose every step solved but
        whose motion passes a limit has status LIMITS_EXCEEDED.  The NMPC
        bounds the speeds at its nodes only, so between samples the plant can
        pass them (``NMPC(speed_margin=)`` keeps a margin).  The audit costs
        about as much as a real-time-iteration loop (docs/mpc.md); None skips
        it, and the message then says that the limits were not audited.

    Returns
    -------
    ClosedLoopResult
        Always; a solver failure is a FALLBACK step, a diverging plant stops
        the run with status DIVERGED.
    """
    t_start = time.perf_counter()
    loop = _checked_loop(controller, plant, x0, duration, period, noise_std, substep, audit_dt)
    rng = np.random.default_rng(_seed(seed))
    record = _Record(loop.steps, plant.n_dof, loop.x0, loop.period)
    controller.reset()
    t_prepare = time.perf_counter()
    if prepare and hasattr(controller, "prepare"):
        controller.prepare(loop.x0.copy(), t=0.0)
    prepare_time = time.perf_counter() - t_prepare
    show = loop.steps >= LONG_LOOP_STEPS if progress is None else bool(progress)
    done = _run(controller, plant, loop, record, rng, show)
    record.reference[done] = controller.reference_state(record.t[done])
    status, message = _outcome(record, done, loop)
    cut = slice(0, done)
    run = ClosedLoopResult(status=status, message=message, t=record.t[:done + 1], x=record.x[:done + 1],
                            x_measured=record.x_measured[cut], u=record.u[cut], reference=record.reference[:done + 1],
                            solve_time=record.solve_time[cut], step_time=record.step_time[cut],
                            iterations=record.iterations[cut], step_status=record.step_status,
                            step_solver_status=record.step_solver_status,
                            value=record.value[cut], stage_cost=record.stage_cost[cut], plant=plant,
                            period=loop.period, noise_std=loop.noise_std, substep=loop.substep, seed=seed,
                            solve_cpu_time=record.solve_cpu_time[cut])
    run = _audited(run, loop.audit_dt)
    timing = Timing(build=0.0, setup=prepare_time, solve=float(np.sum(record.solve_time[cut])),
                    total=time.perf_counter() - t_start)
    return dataclasses.replace(run, timing=timing)


def _audited(run: ClosedLoopResult, audit_dt: float | None) -> ClosedLoopResult:
    """``run`` with the audit of its plant's motion, its status and message saying what it found."""
    if audit_dt is None:
        return dataclasses.replace(run, message=f"{run.message}; the plant's motion not audited (audit_dt=None)")
    trajectory = run.trajectory
    if trajectory is None:
        return run
    audit = trajectory.audit(run.plant, dt=audit_dt)
    if audit.ok:
        return dataclasses.replace(run, audit=audit)
    worst = audit.worst()
    names = getattr(run.plant, "joint_names", None)
    joint = f"{worst.joint} ({names[worst.joint]})" if names else f"{worst.joint}"
    if audit.worst_ratio > 1.0 + audit.tolerance:
        found = (f"the plant's motion exceeds a limit: {worst.limit} of joint {joint} reaches "
                 f"{worst.ratio:.6g} x its bound {worst.bound:.6g} at t = {worst.time:.4f} s (audit at "
                 f"{audit_dt:g} s; the NMPC bounds speeds at its nodes only: raise NMPC's speed_margin)")
    else:
        found = (f"the plant's torques differ from its inverse dynamics by {audit.torque_mismatch:.3g} x the "
                 f"torque limit (audit at {audit_dt:g} s)")
    status = Status.LIMITS_EXCEEDED if run.status is Status.OK else run.status
    message = found + "; " + run.message if status is Status.LIMITS_EXCEEDED else run.message + "; " + found
    return dataclasses.replace(run, status=status, message=message, audit=audit)


@dataclass(frozen=True, eq=False)
class _Loop:
    """The checked arguments of :func:`simulate_closed_loop`: start state, times and noise."""

    x0: NDArray[np.float64]
    period: float
    noise_std: float
    substep: float
    #: Sampling period of the final audit, s (None: no audit).
    audit_dt: float | None
    #: ``round(duration / period)``, at least 1.
    steps: int


def _seed(seed: object) -> int | None:
    """The noise's seed: None or an integer >= 0 (``numpy.random.default_rng`` raised its own TypeError)."""
    return check.integer("seed", seed, lower=0, allow_none=True, error=MPCValueError)


def _checked_loop(controller: Controller, plant: Robot, x0: ArrayLike, duration: float, period: float,
                  noise_std: float, substep: float, audit_dt: float | None) -> _Loop:
    """The :class:`_Loop` of these arguments, each checked (raises :class:`MPCValueError` naming it)."""
    if not hasattr(plant, "forward_dynamics"):
        raise MPCValueError(f"plant = {plant!r} must be a cpptp Robot")
    if not (hasattr(controller, "step") and hasattr(controller, "reset")):
        raise MPCValueError(f"controller = {controller!r} must have step() and reset() (NMPC, FeedForward)")
    n = plant.n_dof
    model = getattr(controller, "model", plant)
    if model.n_dof != n:
        raise MPCValueError(f"plant has {n} joints, the controller's model has {model.n_dof}")
    x = full_state("x0", x0, n)
    duration = positive_number("duration", duration)
    period = positive_number("period", period)
    horizon = getattr(controller, "horizon", 0.0)
    if horizon and period > horizon:
        raise MPCValueError(f"period = {period!r} s is larger than the controller's horizon = {horizon!r} s")
    if period > duration:
        raise MPCValueError(f"period = {period!r} s is larger than duration = {duration!r} s")
    noise_std = nonnegative_number("noise_std", noise_std)
    substep = positive_number("substep", substep)
    audit_dt = None if audit_dt is None else positive_number("audit_dt", audit_dt)
    steps = max(round(duration / period), 1)
    # the record of every step, and the audit's samples of the plant's motion at the end
    per_step = float(STEP_RECORD_BYTES + STEP_RECORD_BYTES_PER_JOINT * n)
    if audit_dt is not None:
        per_step += period / audit_dt * (SAMPLE_BYTES + SAMPLE_BYTES_PER_JOINT * n)
    memory_guard("duration", duration, float(steps), per_step,
                 f"steps of {period:g} s (the record of each step and the final audit)", error=MPCValueError)
    return _Loop(x0=x, period=period, noise_std=noise_std, substep=substep, audit_dt=audit_dt, steps=steps)


class _Record:
    """What a run records at each step, allocated for the whole run (NaN where it stopped early)."""

    def __init__(self, steps: int, n: int, x0: NDArray[np.float64], period: float) -> None:
        self.t = period * np.arange(steps + 1, dtype=float)
        self.x = np.full((steps + 1, 2 * n), np.nan)
        self.x[0] = x0
        self.x_measured = np.full((steps, 2 * n), np.nan)
        self.u = np.full((steps, n), np.nan)
        self.reference = np.full((steps + 1, 2 * n), np.nan)
        self.solve_time, self.step_time, self.solve_cpu_time = np.zeros(steps), np.zeros(steps), np.zeros(steps)
        self.iterations = np.zeros(steps, dtype=int)
        self.value, self.stage_cost = np.full(steps, np.nan), np.full(steps, np.nan)
        self.step_status: list[Status] = []
        self.step_solver_status: list[str] = []

    def store(self, k: int, x_hat: NDArray[np.float64], reference: NDArray[np.float64], u: NDArray[np.float64],
              info: StepInfo) -> None:
        """Step ``k``: what the controller saw, its reference, the torque and its ``last_step`` record."""
        self.x_measured[k] = x_hat
        self.reference[k] = reference
        self.u[k] = u
        self.step_status.append(info.status)
        self.step_solver_status.append(info.solver_status)
        self.solve_time[k], self.step_time[k], self.iterations[k] = info.solve_time, info.step_time, info.iterations
        self.solve_cpu_time[k] = info.solve_cpu_time
        self.value[k], self.stage_cost[k] = info.value, info.stage_cost


def _run(controller: Controller, plant: Robot, loop: _Loop, record: _Record, rng: np.random.Generator,
         show: bool) -> int:
    """Step the loop into ``record``; the steps done (fewer than ``loop.steps`` where the plant diverged)."""
    n = plant.n_dof
    x = loop.x0
    steps: Iterable[int] = range(loop.steps)
    if show:
        from tqdm import tqdm

        steps = tqdm(steps, desc="closed loop", unit="step")
    for k in steps:
        x_hat = x + loop.noise_std * rng.standard_normal(2 * n) if loop.noise_std > 0 else x.copy()
        reference = controller.reference_state(record.t[k])
        with stop_on_interrupt():      # raises a Ctrl-C that the step's solver took for a failed step
            u = np.asarray(controller.step(x_hat, t=record.t[k]), dtype=float)
        raise_if_interrupted()         # the same, where the command's main thread took the signal
        info = controller.last_step
        assert info is not None                    # step() records it
        record.store(k, x_hat, reference, u, info)
        x = _advance(plant, x, u, loop.period, loop.substep)
        record.x[k + 1] = x
        if not np.all(np.isfinite(x)):
            return k + 1
    return loop.steps


def _outcome(record: _Record, done: int, loop: _Loop) -> tuple[Status, str]:
    """``(status, message)`` of a run that made ``done`` of ``loop.steps`` steps."""
    statuses = record.step_status
    fallbacks = sum(s is Status.FALLBACK for s in statuses)
    if done < loop.steps:
        return (Status.DIVERGED,
                f"the plant state became non-finite at t = {record.t[done]:.4g} s after {done} steps")
    if fallbacks:
        first = next(i for i, s in enumerate(statuses) if s is Status.FALLBACK)
        return (Status.FALLBACK,
                f"{fallbacks} of {loop.steps} steps applied the shifted previous plan (solver failure), "
                f"the first at t = {record.t[first]:.4g} s")
    return Status.OK, f"{loop.steps} steps of {loop.period:g} s, every control from its own solve"
