"""The audit of :meth:`cpptp.Trajectory.audit`: its steps and what it returns.

:func:`audit_trajectory` takes the steps in order: the samples to check (every
``dt``, both sides of each breakpoint, more where a joint with Coulomb friction
reverses), the torques recomputed by the robot's inverse dynamics, one
:class:`LimitCheck` per limit and joint, the continuity checks, the verdict.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import validation as check
from .errors import CpptpValueError
from .keywords import checked_keywords
from .rate_audit import rate_checks
from .robots.base import Robot, check_robot
from .robots.limits import JointLimits
from .sample_jumps import POSITION_JUMP_TOLERANCE, SPEED_JUMP_TOLERANCE, JumpCheck, jump_checks
from .tool_audit import TOOL_JOINT, ToolLimits, check_tool_limits, tool_checks

if TYPE_CHECKING:
    from .scene import Clearance
    from .trajectory import Sampler, Trajectory


@checked_keywords
@dataclass(frozen=True)
class LimitCheck:
    """The worst use of one limit on one joint.

    Attributes
    ----------
    limit : str
        ``"torque"``, ``"speed"``, ``"acceleration"``, ``"position"``, ``"jerk"``,
        ``"torque rate"`` (:mod:`cpptp.rate_audit`); with tool limits also
        ``"tool speed"`` (m/s), ``"tool acceleration"`` (m/s²), ``"tool angular
        speed"`` (rad/s), norms of the tool frame's motion.
    joint : int
        Joint index; ``cpptp.tool_audit.TOOL_JOINT`` (-1) for the tool checks.
    ratio : float
        Largest ``|value| / limit`` (for positions: 1 at a bound, > 1 beyond).
    time : float
        Time of the worst sample, s.  At a breakpoint of the sampler it says
        the side: the breakpoint itself for the right limit (the start of an
        interval), one ulp before it for the left limit (the end of the one before).
    value : float
        The value there (Nm, rad/s, rad/s², rad, rad/s³ or Nm/s).
    bound : float
        The limit it is compared with.
    """

    limit: str
    joint: int
    ratio: float
    time: float
    value: float
    bound: float


@checked_keywords
@dataclass(frozen=True)
class Audit:
    """Independent check of a trajectory against a robot's limits.

    Torques are recomputed from the kinematic samples by the robot's own
    inverse dynamics (friction included), not taken from the solver.  Where a
    joint is exactly at rest its Coulomb friction is static (anywhere in
    ``[−r, r]``) and the audit takes the value that loads the motor least.

    Attributes
    ----------
    ok : bool
        ``worst_ratio <= 1 + tolerance``, ``torque_mismatch <= torque_tolerance``
        and ``continuous``.
    worst_ratio : float
        Largest ratio over all limits and joints.
    checks : list of LimitCheck
        One entry per limit and joint.
    dt : float
        Sampling period used, s.
    tolerance : float
        Relative tolerance used for ``ok``.
    torque_mismatch : float
        Largest ``|tau_trajectory − rnea(q, qd, qdd)| / max_torque``: how far the
        trajectory's own torques are from the robot's inverse dynamics (at
        samples where a joint rests this includes the static-friction choice).
    jumps : list of JumpCheck
        One entry per quantity (``"position"``, ``"speed"``) and joint: the
        largest jump between consecutive samples beyond what a continuous
        motion with the sampled peak acceleration can do (see
        :mod:`cpptp.sample_jumps`), rad or rad/s.
    continuous : bool
        Every jump within its tolerance (``JumpCheck.tolerance``); ``ok`` needs it.
    position_jump_tolerance : float
        Largest position jump accepted, rad (m for a prismatic joint).
    speed_jump_tolerance : float
        Largest speed jump accepted, as a fraction of each joint's ``max_joint_speed``.
    joint_names : tuple of str
        The robot's joint names, which ``str(audit)`` names the joints by
        (``joint 0 (shoulder_pan_joint)``); empty: by index only.
    period : float
        Controller period the jerk and torque rate were checked at, s (``nan``:
        continuous time, or no such limit).
    clearance : cpptp.scene.Clearance or None
        With a scene (``Trajectory.audit(..., scene=)``): the motion's
        clearance from the obstacles (and between the links); ``ok`` needs
        ``clearance.ok``.  None without a scene.
    """

    ok: bool
    worst_ratio: float
    checks: list[LimitCheck]
    dt: float
    tolerance: float
    torque_mismatch: float
    jumps: list[JumpCheck] = field(default_factory=list)
    continuous: bool = True
    position_jump_tolerance: float = POSITION_JUMP_TOLERANCE
    speed_jump_tolerance: float = SPEED_JUMP_TOLERANCE
    joint_names: tuple[str, ...] = ()
    period: float = float("nan")
    clearance: Clearance | None = None

    def joint_label(self, k: int) -> str:
        """Joint ``k`` as the messages name it: ``"0 (joint1)"``, or ``"0"`` without names."""
        return f"{k} ({self.joint_names[k]})" if 0 <= k < len(self.joint_names) else str(k)

    def worst(self, limit: str | None = None) -> LimitCheck:
        """The check with the largest ratio, optionally for one kind of limit."""
        pool = [c for c in self.checks if limit is None or c.limit == limit]
        if not pool:
            raise CpptpValueError(f"audit has no check for limit {limit!r}")
        return max(pool, key=lambda c: c.ratio)

    def worst_jump(self, quantity: str | None = None) -> JumpCheck:
        """The largest jump relative to its tolerance, optionally of ``"position"`` or ``"speed"``."""
        pool = [j for j in self.jumps if quantity is None or j.quantity == quantity]
        if not pool:
            raise CpptpValueError(f"audit has no continuity check for quantity {quantity!r}")
        return max(pool, key=lambda j: j.jump / j.tolerance if j.tolerance > 0 else (np.inf if j.jump > 0 else 0.0))

    def __str__(self) -> str:
        w = self.worst()
        where = "" if w.joint == TOOL_JOINT else f" joint {self.joint_label(w.joint)}"
        text = (f"Audit(ok={self.ok}, worst_ratio={self.worst_ratio:.6f}: {w.limit}{where} "
                f"at t={w.time:.4f} s, dt={self.dt:g} s")
        if self.clearance is not None and not self.clearance.ok:
            text += f"; {self.clearance.message}"
        if not self.continuous:
            j = self.worst_jump()
            unit = "rad" if j.quantity == "position" else "rad/s"
            text += (f"; not continuous: {j.quantity} of joint {self.joint_label(j.joint)} jumps by {j.jump:.3g} {unit} "
                     f"between t={j.time:.6g} s and {j.time + j.step:.6g} s")
        return text + ")"


#: Extra samples put into each gap between two audit samples across which a joint with
#: Coulomb friction reverses (1 ms gaps are then checked every 10 µs).
REVERSAL_SUBSAMPLES = 99


def reversal_subsamples(t: NDArray[np.float64], qd: NDArray[np.float64], coulomb: ArrayLike,
                        within: NDArray[np.bool_] | None = None) -> NDArray[np.float64]:
    """Times that subdivide every gap of the samples ``t`` (K,), sorted, across which a joint
    with Coulomb friction reverses (its speed in ``qd`` (K, n) changes sign), shape (M,).
    ``within`` (K-1,), optional: only the gaps it marks True count (e.g. those inside one
    interval of a held control).

    Where a joint reverses its friction flips by ``2 r`` and the accelerations jump; a
    joint held near rest can reverse many times between two samples (a replay with the
    exact ``sign`` has no sticking), and a limit can be passed for less than a sample
    period there.  :data:`REVERSAL_SUBSAMPLES` evenly spaced times per such gap.
    """
    r = np.broadcast_to(np.asarray(coulomb, dtype=float), (qd.shape[1],))
    reverses = np.any((qd[:-1] * qd[1:] < 0.0) & (r > 0.0)[None, :], axis=1)
    gaps = np.flatnonzero(reverses if within is None else reverses & within)
    if gaps.size == 0:
        return np.empty(0)
    frac = np.arange(1, REVERSAL_SUBSAMPLES + 1) / (REVERSAL_SUBSAMPLES + 1)
    return (t[gaps, None] + (t[gaps + 1] - t[gaps])[:, None] * frac[None, :]).ravel()


class _Samples(NamedTuple):
    """The states an audit checks, in any order of time.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Times, s.
    q, qd, qdd : ndarray, shape (K, n)
        Joint positions (rad), speeds (rad/s), accelerations (rad/s²).
    tau : ndarray, shape (K, n)
        The trajectory's own torques there, Nm.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    tau: NDArray[np.float64]

    def joined(self, more: _Samples) -> _Samples:
        """These samples followed by ``more``."""
        return _Samples(np.concatenate([self.t, more.t]), np.vstack([self.q, more.q]),
                        np.vstack([self.qd, more.qd]), np.vstack([self.qdd, more.qdd]),
                        np.vstack([self.tau, more.tau]))


def audit_trajectory(trajectory: Trajectory, robot: Robot, *, dt: float | None, tolerance: float,
                     torque_tolerance: float, position_jump_tolerance: float, speed_jump_tolerance: float,
                     exact: bool, tool_limits: ToolLimits | None = None, period: float | None = None) -> Audit:
    """The audit of :meth:`cpptp.Trajectory.audit`, which documents what it checks.

    Parameters
    ----------
    trajectory : Trajectory
        The motion, ``n`` joints.
    robot : Robot
        Whose limits and inverse dynamics it is checked against; ``n`` joints.
    dt : float or None
        Sampling period, s; None: the stored samples only.
    tolerance : float
        Relative excess allowed over every limit.
    torque_tolerance : float
        Largest ``|tau − rnea(q, qd, qdd)|`` allowed, relative to ``max_torque``.
    position_jump_tolerance : float
        Largest jump of a joint position allowed, rad (m for a prismatic joint).
    speed_jump_tolerance : float
        Largest jump of a joint speed allowed, as a fraction of its ``max_joint_speed``.
    exact : bool
        Whether ``trajectory.sampler`` evaluates the motion exactly between
        samples (False for linear interpolation of stored ones, which gains
        nothing from subsamples at reversals nor for the continuity checks).
    tool_limits : ToolLimits, optional
        Tool limits to check too, at the same samples (:func:`cpptp.tool_audit.tool_checks`).

    Returns
    -------
    Audit

    Raises
    ------
    cpptp.errors.CpptpValueError
        A robot with another joint count, a non-positive ``dt`` or
        ``period``, negative tolerances, or a ``dt`` whose samples cannot fit
        in memory.
    """
    check_robot("robot", robot)
    if robot.n_dof != trajectory.n_dof:
        raise CpptpValueError(f"robot has {robot.n_dof} joints, trajectory has {trajectory.n_dof}")
    dt = check.positive("dt", dt, allow_none=True, unit="s")
    tolerance = check.nonnegative("tolerance", tolerance)
    torque_tolerance = check.nonnegative("torque_tolerance", torque_tolerance)
    position_jump_tolerance = check.nonnegative("position_jump_tolerance", position_jump_tolerance, unit="rad")
    speed_jump_tolerance = check.nonnegative("speed_jump_tolerance", speed_jump_tolerance)
    tool_limits = check_tool_limits("tool_limits", tool_limits)
    period = check.positive("period", period, allow_none=True, unit="s")
    samples = _audit_samples(trajectory, robot, dt, exact)
    tau, mismatch = _recomputed_torques(robot, samples)
    lim = robot.limits
    checks = _limit_checks(lim, samples.t, samples.q, samples.qd, samples.qdd, tau)
    checks += [LimitCheck(use.limit, TOOL_JOINT, use.ratio, use.time, use.value, use.bound)
               for use in tool_checks(robot, tool_limits, samples.t, samples.q, samples.qd, samples.qdd)]
    checks += [LimitCheck(*worst) for worst in rate_checks(trajectory, robot, samples.t, period, exact)]
    worst = max(c.ratio for c in checks)
    jumps = _continuity(trajectory, samples, exact, position_jump_tolerance,
                        speed_jump_tolerance * lim.max_joint_speed)
    continuous = all(j.jump <= j.tolerance for j in jumps)
    ok = worst <= 1.0 + tolerance and mismatch <= torque_tolerance and continuous
    return Audit(ok=bool(ok), worst_ratio=float(worst), checks=checks,
                 dt=float(dt) if dt is not None else float("nan"), tolerance=float(tolerance),
                 torque_mismatch=mismatch, jumps=jumps, continuous=bool(continuous),
                 position_jump_tolerance=float(position_jump_tolerance),
                 speed_jump_tolerance=float(speed_jump_tolerance), joint_names=tuple(robot.joint_names),
                 period=float(period) if period is not None else float("nan"))


def _audit_samples(trajectory: Trajectory, robot: Robot, dt: float | None, exact: bool) -> _Samples:
    """The states to check: every ``dt`` (None: the stored samples), both sides of each
    breakpoint and, with an ``exact`` sampler, the :func:`reversal_subsamples` of the
    samples every ``dt``."""
    fine = trajectory if dt is None else trajectory.resample(dt)
    samples = _Samples(fine.t, fine.q, fine.qd, fine.qdd, fine.tau)
    sides = _breakpoint_sides(trajectory)
    if sides is not None:
        # a limit can be passed on one side of a jump only (the start of an interval,
        # where a held input has just jumped): the grid meets a breakpoint by chance
        samples = samples.joined(sides)
    if exact:
        # finer where a joint with Coulomb friction reverses between two samples: its
        # friction flips there, and a peak can be shorter than the sampling period
        rt = reversal_subsamples(fine.t, fine.qd, robot.friction.coulomb)
        if rt.size:
            sampler = cast("Sampler", trajectory.sampler)     # set by Trajectory.__post_init__
            samples = samples.joined(_Samples(rt, *sampler.sample(rt)))
    return samples


def _breakpoint_sides(trajectory: Trajectory) -> _Samples | None:
    """Both one-sided limits at the trajectory sampler's breakpoints, or None without breakpoints.

    For breakpoints ``b_0 < … < b_M`` (the start and end of the motion
    included): the right limits at ``b_0 … b_{M−1}`` (the samples there,
    each the start of an interval) and the left limits one ulp before
    ``b_1 … b_M`` (each the end of an interval under its own input), ``2 M``
    samples; the times are those of the samples, so a :class:`LimitCheck`
    there says which side it is.  Each side is sampled once and serves both
    the limit and the continuity checks.
    """
    breaks = getattr(trajectory.sampler, "breakpoints", None)
    if breaks is None or np.size(breaks) < 2:
        return None
    b = np.clip(np.asarray(breaks, dtype=float).ravel(), 0.0, trajectory.t[-1])
    times = np.concatenate([b[:-1], np.nextafter(b[1:], -np.inf)])
    sampler = cast("Sampler", trajectory.sampler)     # set by Trajectory.__post_init__
    return _Samples(times, *sampler.sample(times))


def _recomputed_torques(robot: Robot, samples: _Samples) -> tuple[NDArray[np.float64], float]:
    """The robot's inverse dynamics at ``samples``, shape (K, n), Nm, and the largest gap
    of the trajectory's own torques from it, relative to ``max_torque``.

    At a sample where a joint is exactly at rest its Coulomb friction is
    static, anywhere in ``[−r, r]`` (the rigid-body rnea there has none): the
    torque returned takes the value that loads the motor least, and the gap
    is what lies beyond that range.  The kinetic value a moment later is in
    the next samples.
    """
    tau = robot.rnea_batch(samples.q, samples.qd, samples.qdd)
    r = np.broadcast_to(robot.friction.coulomb, tau.shape)
    rest = (samples.qd == 0.0) & (r > 0.0)
    gap = np.abs(samples.tau - tau)
    gap = np.where(rest, np.maximum(gap - r, 0.0), gap)
    mismatch = float(np.max(gap / robot.limits.max_torque))
    tau = np.where(rest, np.sign(tau) * np.maximum(np.abs(tau) - r, 0.0), tau)
    return tau, mismatch


def _limit_checks(limits: JointLimits, t: NDArray[np.float64], q: NDArray[np.float64], qd: NDArray[np.float64],
                  qdd: NDArray[np.float64], tau: NDArray[np.float64]) -> list[LimitCheck]:
    """One :class:`LimitCheck` per limit of ``limits`` and joint, at samples in any order.

    Parameters
    ----------
    limits : JointLimits
        Torque and speed limits, and acceleration and position limits where set.
    t : ndarray, shape (K,)
        Sample times, s.
    q, qd, qdd : ndarray, shape (K, n)
        Joint positions (rad), speeds (rad/s), accelerations (rad/s²).
    tau : ndarray, shape (K, n)
        Joint torques, Nm.

    Returns
    -------
    list of LimitCheck
        Torque, speed, acceleration and position, each for joints ``0 … n−1``.
    """
    checks = _worst_per_joint("torque", t, tau, limits.max_torque)
    checks += _worst_per_joint("speed", t, qd, limits.max_joint_speed)
    if limits.max_joint_acceleration is not None:
        checks += _worst_per_joint("acceleration", t, qdd, limits.max_joint_acceleration)
    if limits.lower_position is not None:
        # JointLimits.create sets the two together
        upper = cast("NDArray[np.float64]", limits.upper_position)
        mid = 0.5 * (upper + limits.lower_position)
        half = 0.5 * (upper - limits.lower_position)
        checks += _worst_per_joint("position", t, q - mid, half)
    return checks


def _worst_per_joint(limit: str, t: NDArray[np.float64], values: NDArray[np.float64],
                     bound: NDArray[np.float64]) -> list[LimitCheck]:
    """For each joint, the sample of ``values`` (K, n) with the largest ``|value| / bound`` (n,)."""
    # a non-finite sample (a replay that diverged between the stored samples) passes no limit
    ratios = np.abs(values) / bound
    ratios = np.where(np.isnan(ratios), np.inf, ratios)
    checks = []
    for k in range(values.shape[1]):
        i = int(np.argmax(ratios[:, k]))
        checks.append(LimitCheck(limit, k, float(ratios[i, k]), float(t[i]), float(values[i, k]),
                                 float(bound[k])))
    return checks


def _continuity(trajectory: Trajectory, samples: _Samples, exact: bool, position_tolerance: float,
                speed_tolerance: NDArray[np.float64]) -> list[JumpCheck]:
    """The continuity checks of the audit, on ``samples`` sorted in time.

    With the breakpoints' two sides among the samples, each jump of the motion
    lies alone in a one-ulp step between them and is measured exactly.
    ``speed_tolerance`` (n,), rad/s.  Without an ``exact`` sampler the stored
    samples are checked: interpolating them adds nothing.
    """
    if not exact:
        return jump_checks(trajectory.t, trajectory.q, trajectory.qd, trajectory.qdd, position_tolerance,
                           speed_tolerance)
    order = np.argsort(samples.t, kind="stable")
    return jump_checks(samples.t[order], samples.q[order], samples.qd[order], samples.qdd[order],
                       position_tolerance, speed_tolerance)
