"""Independent verification: replay a trajectory's feed-forward torques
through the robot's forward dynamics."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import validation as check
from .keywords import checked_keywords
from .memory import memory_guard
from .errors import CpptpValueError
from .robots.base import check_robot, forward_dynamics_of
from .runge_kutta import STEP_COUNT_SLACK, rk4_step
from .status import Status

if TYPE_CHECKING:
    from .robots.base import Robot
    from .trajectory import Sampler, Trajectory

#: Grid times this close (relative to the motion, at least 1 s) to a breakpoint are
#: that breakpoint: round-off of ``k dt`` against node times, far below any step.
BREAKPOINT_RTOL = 1e-12
#: Peak memory per RK4 step, per joint, bytes: the stage torques and reference
#: samples (3 stages of q, qd, qdd, tau), the state history and the error arrays;
#: measured 433 (seed arm) and 288 (UR5) by benchmarks/memory_estimates.py.
STEP_BYTES_PER_JOINT = 60 * 8
#: The same per step for the time grid and index arrays, bytes.
STEP_BYTES = 12 * 8
#: Fewest steps of ``dt`` a replay may have: with fewer, one RK4 step (or one held
#: torque) spans more than a tenth of the motion, far above its time scale.
MIN_REPLAY_STEPS = 10
#: Stability limit of classical RK4 on the negative real axis, ``|h λ| <= 2.785``:
#: a viscous mode ``λ`` (an eigenvalue of ``M⁻¹ D``) decays under RK4 only there.
RK4_REAL_STABILITY = 2.785
#: Fraction of that limit a suggested step uses: Coulomb friction and the
#: configuration's change of ``M`` along the motion move the eigenvalues.
STABLE_STEP_SAFETY = 0.5
#: Most trajectory samples at which ``M(q)`` is evaluated for the suggested step.
STIFFNESS_SAMPLES = 50
#: What a non-finite state raises inside a step: the robot refuses it as input
#: (CpptpValueError), or the arithmetic overflows.
DIVERGENCE_ERRORS = (CpptpValueError, FloatingPointError, OverflowError, np.linalg.LinAlgError)


@checked_keywords
@dataclass(frozen=True)
class SimulationResult:
    """Open-loop replay of a trajectory.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Times, s.
    q, qd : ndarray, shape (K, n)
        Simulated joint positions (rad) and speeds (rad/s).
    final_position_error : float
        ``max_k |q_sim,k(t_e) − q_ref,k(t_e)|``, rad.
    final_speed_error : float
        ``max_k |qd_sim,k(t_e) − qd_ref,k(t_e)|``, rad/s.
    max_position_error : float
        Largest ``|q_sim − q_ref|`` over the whole run, rad.
    status : cpptp.Status
        ``OK``, or ``DIVERGED``: the state became non-finite (RK4 unstable at
        this step for a stiff robot); then ``t, q, qd`` end at the last finite
        state and the three errors are ``inf`` (the run never reached ``t_e``).
    solver_status : str
        ``""``: the replay is cpptp's own RK4, whose outcome ``status`` says in full.
    message : str
        For ``DIVERGED``: the step and time where it happened and a step to try.
    suggested_dt : float
        For ``DIVERGED``: a step to try, s (see :func:`stable_step`); NaN otherwise.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    final_position_error: float
    final_speed_error: float
    max_position_error: float
    status: Status = Status.OK
    solver_status: str = ""
    message: str = ""
    suggested_dt: float = float("nan")

    @property
    def ok(self) -> bool:
        """The replay reached ``t_e`` with a finite state."""
        return self.status.ok


def stable_step(robot: Robot, q_samples: ArrayLike) -> tuple[float, int, float]:
    """The largest RK4 step that keeps the robot's stiffest viscous mode stable, with a margin.

    ``λ`` is the largest eigenvalue of ``M(q)⁻¹ D`` (``D = diag(viscous)``) over
    ``q_samples`` (shape (K, n), rad); the step is ``STABLE_STEP_SAFETY · RK4_REAL_STABILITY / λ``.

    Returns
    -------
    step : float
        s; ``inf`` without viscous friction.
    joint : int
        The joint moving most in that mode (-1 without viscous friction).
    rate : float
        ``λ``, 1/s (0 without viscous friction).
    """
    from scipy.linalg import eigh

    damping = np.diag(robot.friction.viscous)
    if not damping.any():
        return float("inf"), -1, 0.0
    q_samples = np.asarray(q_samples, dtype=float)
    pick = np.unique(np.linspace(0, len(q_samples) - 1, min(len(q_samples), STIFFNESS_SAMPLES)).astype(int))
    rate, joint = 0.0, -1
    for q in q_samples[pick]:
        values, vectors = eigh(damping, robot.mass_matrix(q))
        if values[-1] > rate:
            rate, joint = float(values[-1]), int(np.argmax(np.abs(vectors[:, -1])))
    return STABLE_STEP_SAFETY * RK4_REAL_STABILITY / rate, joint, rate


@checked_keywords
def simulate(robot: Robot, trajectory: Trajectory, dt: float = 1e-4, torque_hold: bool = False) -> SimulationResult:
    """Integrate ``M q̈ = tau_ff(t) − C q̇ − g − tau_f`` by RK4 from the trajectory's start state.

    Parameters
    ----------
    robot : Robot
        The plant (may differ from the model that planned the trajectory).
    trajectory : Trajectory
        Supplies the start state, the reference and the feed-forward ``tau(t)``,
        evaluated at the RK4 stage times by its exact sampler.  If the sampler
        has ``breakpoints`` (times where the torque may jump), steps end there.
    dt : float
        Largest RK4 step, s, finite and > 0. The last step is shortened to end
        exactly at ``t_e``.  Steps longer than a tenth of the motion are refused
        (``MIN_REPLAY_STEPS``), as is a ``dt`` whose arrays cannot fit in memory.
    torque_hold : bool
        If True, hold the torque of the step's start over the step (zero-order
        hold, as a digital controller does) instead of sampling stage times.

    Returns
    -------
    SimulationResult
        The simulated states at the step times, shape ``(K, n)``, and the
        end and largest position errors against the trajectory (rad, rad/s).
        A replay whose state becomes non-finite (RK4 unstable at ``dt`` for a
        stiff robot, such as the shipped UR5's light wrist under viscous
        friction) is a result with status ``DIVERGED``, not an exception: its
        arrays stop at the last finite state, its errors are ``inf`` and its
        message names the step and suggests a ``dt``.

    Raises
    ------
    cpptp.errors.CpptpValueError
        Bad arguments, a ``dt`` far above the motion's time scale or too small
        to fit in memory; the message names the argument and the value.
    """
    from .trajectory import Trajectory

    check_robot("robot", robot)
    check.instance("trajectory", trajectory, Trajectory, "a cpptp Trajectory")
    dt = check.positive("dt", dt, unit="s")
    torque_hold = check.boolean("torque_hold", torque_hold)
    if robot.n_dof != trajectory.n_dof:
        raise CpptpValueError(f"robot has {robot.n_dof} joints, trajectory has {trajectory.n_dof}")
    t_end = trajectory.duration
    memory_guard("dt", dt, t_end / dt, STEP_BYTES + STEP_BYTES_PER_JOINT * robot.n_dof,
                       f"RK4 steps over the {t_end:.6g} s motion")
    times = _step_times(trajectory, dt, torque_hold)
    q_ref, qd_ref, tau = _stage_samples(trajectory, times, torque_hold)
    x0 = np.concatenate([trajectory.q[0], trajectory.qd[0]])
    out, failed = _integrate(robot, x0, times, tau)
    if failed is not None:
        return _diverged(robot, trajectory, times, out, failed, dt)
    n = robot.n_dof
    # the reference at the step times: each step's first stage, and the last step's end
    err = np.abs(out[:, :n] - np.vstack([q_ref[:, 0], q_ref[-1:, 2]]))
    return SimulationResult(t=times, q=out[:, :n], qd=out[:, n:], final_position_error=float(err[-1].max()),
                            final_speed_error=float(np.abs(out[-1, n:] - qd_ref[-1, 2]).max()),
                            max_position_error=float(err.max()))


def _step_times(trajectory: Trajectory, dt: float, torque_hold: bool) -> NDArray[np.float64]:
    """The RK4 step ends ``t_0 = 0 < … < t_K = t_e``, s, shape (K+1,): every ``dt`` and,
    unless the torque is held, at the sampler's breakpoints.

    Raises :class:`~cpptp.errors.CpptpValueError` where a step would span more
    than ``1 / MIN_REPLAY_STEPS`` of the motion.
    """
    t_end = trajectory.duration
    steps = max(int(np.ceil(t_end / dt - STEP_COUNT_SLACK)), 1)
    times = np.minimum(dt * np.arange(steps + 1), t_end)
    # Steps end at the sampler's breakpoints (where the torque jumps), so that RK4
    # integrates a smooth right-hand side and keeps its order.
    breaks = getattr(trajectory.sampler, "breakpoints", None)
    if breaks is not None and np.size(breaks) and not torque_hold:
        times = _with_breakpoints(times, breaks, t_end)
    longest = float(np.max(np.diff(times)))
    if longest * MIN_REPLAY_STEPS > t_end:
        raise CpptpValueError(
            f"dt = {dt!r} s is far above the time scale of the {t_end:.6g} s motion: steps of up to "
            f"{longest:.6g} s{' holding one torque' if torque_hold else ''} would span more than "
            f"1/{MIN_REPLAY_STEPS} of it; use dt <= {t_end / MIN_REPLAY_STEPS:.3g} s")
    return times


def _with_breakpoints(times: NDArray[np.float64], breaks: ArrayLike, t_end: float) -> NDArray[np.float64]:
    """The step ends ``times`` (K+1,), s, with the breakpoints ``breaks`` (any order, s) among them.

    A grid time a rounding error (``BREAKPOINT_RTOL``) away from a breakpoint
    gives way to the breakpoint itself: kept instead, a time just before it
    would start the next step on the old torque (an O(dt) error where the node
    times are multiples of dt).
    """
    breaks = np.sort(np.clip(np.asarray(breaks, dtype=float), 0.0, t_end))
    tol = BREAKPOINT_RTOL * max(t_end, 1.0)
    j = np.searchsorted(breaks, times)
    left, right = breaks[np.maximum(j - 1, 0)], breaks[np.minimum(j, breaks.size - 1)]
    near = np.minimum(np.abs(times - left), np.abs(times - right)) <= tol
    times = np.union1d(times[~near], breaks)
    times = times[np.concatenate([[True], np.diff(times) > tol])]
    times[0], times[-1] = 0.0, t_end
    return times


def _stage_samples(trajectory: Trajectory, times: NDArray[np.float64], torque_hold: bool
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The reference ``q`` (rad), ``qd`` (rad/s) and the torques (Nm) at the three RK4 stage
    times of every step between ``times`` (K+1,), each of shape (K, 3, n).

    Fetched in one vectorised call to the sampler.  The last stage of a step
    takes the left limit at the step's end (one ulp before), so a torque jump
    at a breakpoint belongs to the next step.  ``torque_hold``: every stage
    takes the torque of its step's start.
    """
    steps, n = times.size - 1, trajectory.n_dof
    ends = np.nextafter(times[1:], -np.inf)
    stage = np.concatenate([times[:-1, None], (times[:-1] + times[1:])[:, None] / 2, ends[:, None]], axis=1)
    sampler = cast("Sampler", trajectory.sampler)     # set by Trajectory.__post_init__
    q_ref, qd_ref, _, tau = sampler.sample(stage.ravel())
    tau = tau.reshape(steps, 3, n)
    if torque_hold:
        tau[:] = tau[:, :1]
    if not np.all(np.isfinite(tau)):
        raise CpptpValueError("trajectory's sampler gives non-finite torques: it cannot be replayed")
    return q_ref.reshape(steps, 3, n), qd_ref.reshape(steps, 3, n), tau


def _integrate(robot: Robot, x0: NDArray[np.float64], times: NDArray[np.float64], tau: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], int | None]:
    """RK4 from the state ``x0 = (q, qd)`` (2n,) over the steps between ``times`` (K+1,), s,
    under the stage torques ``tau`` (K, 3, n), Nm.

    Returns the states at ``times``, shape (K+1, 2n), and the index of the
    step after which the state was not finite (None if it stayed finite); the
    states from that step on are not set.
    """
    n = robot.n_dof
    accelerations = forward_dynamics_of(robot)

    def f(x: NDArray[np.float64], torque: NDArray[np.float64]) -> NDArray[np.float64]:
        # one row through the robot's batch, which skips the per-call input checks
        # of forward_dynamics (a third of a replay's time on the seed arm)
        q, v = x[None, :n], x[None, n:]
        return np.concatenate([x[n:], accelerations(q, v, torque[None])[0]])

    x = x0
    out = np.empty((times.size, 2 * n))
    out[0] = x
    with np.errstate(all="ignore"):     # a diverging state is detected below, not warned about
        for i in range(times.size - 1):
            h = times[i + 1] - times[i]
            t0, tm, t1 = tau[i]
            try:
                x = rk4_step(f, x, h, t0, tm, t1)
            except DIVERGENCE_ERRORS:
                return out, i
            if not np.all(np.isfinite(x)):
                return out, i
            out[i + 1] = x
    return out, None


def _diverged(robot: Robot, trajectory: Trajectory, times: NDArray[np.float64], out: NDArray[np.float64],
              failed: int, dt: float) -> SimulationResult:
    """The DIVERGED result: the states before step ``failed`` (0-based) and a step to try."""
    n = robot.n_dof
    step, joint, rate = stable_step(robot, trajectory.q)
    h = float(times[failed + 1] - times[failed])
    # The stability bound where dt was above it; else the divergence has another cause
    # (Coulomb switching, a stiff configuration between the samples): a quarter of dt.
    suggested = step if step < dt else dt / 4.0
    why = (f"RK4 is stable for the robot's stiffest viscous mode (joint {joint}, rate {rate:.4g} 1/s, "
           f"an eigenvalue of M(q)^-1 diag(viscous)) only for steps <= {RK4_REAL_STABILITY / rate:.3g} s"
           if joint >= 0 else "the robot has no viscous friction: the torques or the dynamics make it stiff")
    message = (f"the replay diverged in step {failed + 1} of {times.size - 1} (t = {times[failed]:.6g} to "
               f"{times[failed + 1]:.6g} s, step {h:.3g} s): the state is not finite after it; {why}; "
               f"replay with dt <= {suggested:.3g} s")
    inf = float("inf")
    return SimulationResult(t=times[:failed + 1].copy(), q=out[:failed + 1, :n].copy(),
                            qd=out[:failed + 1, n:].copy(), final_position_error=inf, final_speed_error=inf,
                            max_position_error=inf, status=Status.DIVERGED, message=message,
                            suggested_dt=float(suggested))
