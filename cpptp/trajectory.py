"""The one result type every solver returns: a time-sampled robot motion.

A :class:`Trajectory` holds samples ``t (K,)``, ``q, qd, qdd, tau (K, n)`` and,
when the solver can provide it, a *sampler* that evaluates the motion exactly
at any time (the DP's piecewise-constant ``s̈`` kinematics, docs/theory.md section 5).
Metrics (duration, energy) and the limit :meth:`Trajectory.audit` are computed
the same way whatever produced the motion, so methods compare on equal terms.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import validation as check
from .keywords import checked_keywords
from .memory import memory_guard
from . import trajectory_files as files
from .trajectory_formats import check_joint_names, uniform_period
from .validation import finite_array
from .audit import Audit, audit_trajectory
from .errors import CpptpValueError
from .robots.base import check_robot
from .runge_kutta import STEP_COUNT_SLACK
from .sample_jumps import POSITION_JUMP_TOLERANCE, SPEED_JUMP_TOLERANCE
from .samplers import LinearSampler, Sampler
from .trajectory_export import TrajectoryFiles

if TYPE_CHECKING:
    from .robots.base import Robot
    from .scene import Scene
    from .tool_audit import ToolLimits

#: ``Trajectory.audit``'s default ``torque_tolerance``: the largest gap between a
#: trajectory's own torques and its robot's inverse dynamics, relative to ``max_torque``.
TORQUE_TOLERANCE = 1e-6

#: Peak memory per time sample of ``resample`` followed by ``audit``, per joint, bytes:
#: the samples, the sampler's path evaluation or replay, rnea_batch's temporaries, the ratios;
#: measured 213 (seed arm) and 189 (UR5) on DP motions, 211 and 186 on held-control
#: motions of 1000 intervals, by benchmarks/memory_estimates.py.
SAMPLE_BYTES_PER_JOINT = 30 * 8
#: The same per sample, for the time column and index arrays, bytes.
SAMPLE_BYTES = 8 * 8


@checked_keywords
@dataclass(frozen=True, eq=False)
class Trajectory(TrajectoryFiles):
    """A robot motion sampled in time.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Sample times, s, increasing strictly from ``t[0] = 0``.
    q, qd, qdd : ndarray, shape (K, n)
        Joint positions (rad), speeds (rad/s), accelerations (rad/s²).
    tau : ndarray, shape (K, n)
        Feed-forward joint torques (Nm), friction included.
    source : str
        Which solver produced it (``"dp"``, ``"ocp"``, ``"file"``, ...).
    sampler : Sampler, optional
        Exact evaluation at arbitrary times; defaults to linear interpolation
        (:class:`LinearSampler`): after construction it is never None.
    joint_names : tuple of str, optional
        One name per joint, the robot's (every solver sets them); files name
        their columns by them, figures their lines.
    robot_name : str, optional
        The name of the robot that made the motion (``Robot.name``).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    tau: NDArray[np.float64]
    source: str = "samples"
    sampler: Sampler | None = field(default=None, repr=False)
    joint_names: tuple[str, ...] | None = None
    robot_name: str | None = None

    def __post_init__(self) -> None:
        t = files.check_times(self.t)
        n = np.asarray(self.q).shape[-1] if np.ndim(self.q) == 2 else None
        arrays = {}
        for name in ("q", "qd", "qdd", "tau"):
            arrays[name] = finite_array(name, getattr(self, name), (t.size, n))
        object.__setattr__(self, "t", t)
        for name, arr in arrays.items():
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "joint_names", check_joint_names(self.joint_names, arrays["q"].shape[1]))
        if self.robot_name is not None and not isinstance(self.robot_name, str):
            raise CpptpValueError(f"robot_name = {self.robot_name!r} must be a string or None")
        if self.sampler is None:
            object.__setattr__(self, "sampler", LinearSampler(t, arrays["q"], arrays["qd"], arrays["qdd"],
                                                              arrays["tau"]))

    # -- basic metrics -----------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return self.q.shape[1]

    @property
    def duration(self) -> float:
        """Final time minus start time, s."""
        return float(self.t[-1] - self.t[0])

    @property
    def period(self) -> float | None:
        """The sampling period where the samples are uniform (``t[k] = k · period``), else None, s.

        Uniform means within :data:`cpptp.trajectory_formats.PERIOD_TOLERANCE`
        (half a nanosecond, what a ROS time resolves); a :meth:`resample`'s
        samples are exactly ``k · period``.
        """
        return uniform_period(self.t)

    def resample(self, period: float, robot: Robot | None = None) -> Trajectory:
        """Samples exactly at ``t = k · period``, the end rounded up to a whole period and held.

        ``t = period * arange(K)`` (each time one product, no accumulated
        sums), where ``K − 1`` periods is the motion's duration rounded up.
        Samples up to the end of the motion come from the exact sampler; the
        last sample, and any after the end, hold the final state: the end
        position, zero speed, zero acceleration and the torque at rest.  The
        torque at rest is ``robot.rnea(q_end, 0, 0)`` (gravity; static friction
        is whatever holds, zero here) of ``robot``, else of the sampler's robot
        (every solver's sampler has one); without either (samples alone, a
        loaded file) the last torque sample is held, which is the torque at
        rest where the motion ends at zero acceleration, as every file written
        from a resample does.

        Parameters
        ----------
        period : float
            Sampling period, s (a controller's cycle), at most the duration.
        robot : Robot, optional
            Whose inverse dynamics give the torque at rest.

        Returns
        -------
        Trajectory
            With the same sampler, source, joint and robot names; its duration
            is a whole number of periods.

        Raises
        ------
        cpptp.errors.CpptpValueError
            A non-positive ``period``, one longer than the motion (it would
            keep only the two ends), one whose samples cannot fit in memory, or
            a robot with another joint count.
        """
        period = check.positive("period", period, unit="s")
        if period > self.duration:
            raise CpptpValueError(
                f"period = {period!r} s is longer than the {self.duration:.6g} s motion: sampling every period "
                f"would keep only its two ends; use period <= {self.duration:.6g} s")
        samples = self.duration / period
        memory_guard("period", period, samples, SAMPLE_BYTES + SAMPLE_BYTES_PER_JOINT * self.n_dof,
                     f"time samples over the {self.duration:.6g} s motion")
        # a duration that is a whole number of periods up to round-off gets no extra period
        steps = max(int(np.ceil(samples - STEP_COUNT_SLACK)), 1)
        t = period * np.arange(steps + 1, dtype=float)
        sampler = cast(Sampler, self.sampler)     # set by __post_init__
        end = min(self.duration, sampler.duration)
        moving = int(np.searchsorted(t, end, side="right"))     # samples within the motion ...
        moving = min(moving, t.size - 1)                         # ... the last one always at rest
        q, qd, qdd, tau = (np.empty((t.size, self.n_dof)) for _ in range(4))
        q[:moving], qd[:moving], qdd[:moving], tau[:moving] = sampler.sample(t[:moving])
        q_end = sampler.sample(np.array([end]))[0][0]
        q[moving:], qd[moving:], qdd[moving:] = q_end, 0.0, 0.0
        tau[moving:] = self._rest_torque(q_end, self.tau[-1], robot)
        return Trajectory(t, q, qd, qdd, tau, self.source, sampler, self.joint_names, self.robot_name)

    def _rest_torque(self, q: NDArray[np.float64], last: NDArray[np.float64],
                     robot: Robot | None) -> NDArray[np.float64]:
        """The torque holding the robot at rest at ``q`` (n,): ``robot``'s (else the sampler's) or ``last``."""
        if robot is None:
            robot = getattr(self.sampler, "robot", None)
        if robot is None:
            return last
        check_robot("robot", robot)
        if robot.n_dof != self.n_dof:
            raise CpptpValueError(f"robot has {robot.n_dof} joints, trajectory has {self.n_dof}")
        zero = np.zeros((1, self.n_dof))
        return np.asarray(robot.rnea_batch(q[None, :], zero, zero)[0], dtype=float)

    def _within(self, dt: float) -> Trajectory:
        """Samples every ``dt`` within the motion, its end included (not a whole period: the metrics')."""
        steps = max(int(np.ceil(self.duration / dt - STEP_COUNT_SLACK)), 1)
        memory_guard("dt", dt, steps, SAMPLE_BYTES + SAMPLE_BYTES_PER_JOINT * self.n_dof,
                     f"time samples over the {self.duration:.6g} s motion")
        t = np.append(dt * np.arange(steps), self.t[-1])
        sampler = cast(Sampler, self.sampler)     # set by __post_init__
        return Trajectory(t, *sampler.sample(t), self.source, sampler, self.joint_names, self.robot_name)

    def _fine(self, dt: float | None) -> Trajectory:
        if dt is None:
            return self
        dt = check.positive("dt", dt, unit="s")
        if dt > self.duration:
            raise CpptpValueError(f"dt = {dt!r} s is longer than the {self.duration:.6g} s motion; "
                                  f"use dt <= {self.duration:.6g} s")
        return self._within(dt)

    def energy(self, dt: float | None = 1e-3) -> float:
        """Mechanical work without recuperation ``∫ Σ_k |tau_k qd_k| dt``, J (docs/theory.md eq. 8).

        Evaluated by the trapezoidal rule on samples every ``dt`` (``None``: the stored samples).
        """
        tr = self._fine(dt)
        return float(np.trapezoid(np.abs(tr.tau * tr.qd).sum(axis=1), tr.t))

    def control_energy(self, R: ArrayLike | None = None, dt: float | None = 1e-3) -> float:
        """Seed 001's control energy ``∫ tauᵀ R tau dt`` (``R`` default identity), Nm² s."""
        tr = self._fine(dt)
        r = np.eye(self.n_dof) if R is None else finite_array("R", R)
        if r.ndim == 1:
            r = np.diag(r)
        if r.shape != (self.n_dof, self.n_dof):
            raise CpptpValueError(f"R must have shape ({self.n_dof}, {self.n_dof}) or ({self.n_dof},), got {r.shape}")
        integrand = np.einsum("ki,ij,kj->k", tr.tau, r, tr.tau)
        return float(np.trapezoid(integrand, tr.t))

    # -- audit ---------------------------------------------------------------------
    def audit(self, robot: Robot, dt: float | None = 1e-3, tolerance: float = 1e-6,
              torque_tolerance: float = TORQUE_TOLERANCE,
              position_jump_tolerance: float = POSITION_JUMP_TOLERANCE,
              speed_jump_tolerance: float = SPEED_JUMP_TOLERANCE, *,
              tool_limits: ToolLimits | None = None, period: float | None = None, scene: Scene | None = None,
              safety_distance: float = 0.0) -> Audit:
        """Check every limit of ``robot`` at a sampling period ``dt`` (``None``: stored samples).

        Torques are recomputed with ``robot.rnea`` from ``q, qd, qdd``.  If the
        sampler has ``breakpoints`` (where the solver's input jumps), both
        one-sided limits there are checked too, whatever ``dt``: the right limit
        (the sample at the breakpoint, where the next interval starts with the
        input that has just jumped) and the left limit (one ulp earlier: the end
        of the previous interval under its own input).  With an exact sampler,
        every gap between two samples across which a joint with Coulomb
        friction reverses is checked at
        :data:`cpptp.audit.REVERSAL_SUBSAMPLES` more points: the friction flips
        there, and a peak can be shorter than ``dt``.  ``ok`` also needs the trajectory's own
        torques to match the recomputed ones within ``torque_tolerance``
        (relative to ``max_torque``), and the motion to be continuous: between
        consecutive samples ``q`` must follow the trapezoid of ``qd`` and ``qd``
        that of ``qdd`` within what the sampled peak acceleration allows
        (:mod:`cpptp.sample_jumps`), up to the jump tolerances.  For a trajectory
        without an exact sampler (a loaded file) that check uses the stored
        samples, since interpolating them adds nothing.

        Where the robot sets ``max_joint_jerk`` or ``max_torque_rate``, the
        rate of ``q̈`` and of the recomputed torque is checked too (checks
        ``"jerk"`` and ``"torque rate"``, :mod:`cpptp.rate_audit`).  The robot
        stands still before and after the motion, so a motion that starts or
        ends with ``q̈ ≠ 0`` steps there.  With ``period = T``, as a controller
        that reads the motion every ``T`` sees it: the change over every window
        of one period, at every phase, so a jump ``Δq̈`` counts as ``Δq̈ / T``
        (``audit(robot, period=0.001)`` is the check of a 1 kHz controller).
        With ``period = None``, in continuous time: the derivative inside the
        intervals between breakpoints, and a jump (of ``q̈``; of the torque
        also where a Coulomb friction starts, stops or reverses) is an infinite
        rate, so a motion whose acceleration jumps fails a jerk limit unless a
        period is given.

        Parameters
        ----------
        robot : Robot
            Whose limits (torque, joint speed, acceleration, position) and
            inverse dynamics are checked; its joint count must match.
        dt : float or None, default 1e-3
            Sampling period, s: the trajectory is evaluated by its own sampler
            (exact for solver results; linear interpolation of the samples for a
            loaded file).  None: at the stored samples only.
        tolerance : float, default 1e-6
            Relative excess allowed over every limit: ``ok`` needs
            ``worst_ratio <= 1 + tolerance``.
        torque_tolerance : float, default 1e-6
            Largest ``|tau − rnea(q, qd, qdd)|`` allowed, relative to ``max_torque``.
        position_jump_tolerance : float, default 1e-3
            Largest jump of a joint position allowed, rad (m for a prismatic
            joint; ``cpptp.sample_jumps.POSITION_JUMP_TOLERANCE``).
        speed_jump_tolerance : float, default 0.02
            Largest jump of a joint speed allowed, as a fraction of that
            joint's ``max_joint_speed`` (``cpptp.sample_jumps.SPEED_JUMP_TOLERANCE``).
        tool_limits : cpptp.cp.ToolLimits, optional
            Also check the tool frame's speed, acceleration and angular speed
            (norms, m/s, m/s², rad/s) at the same samples, from the sampled
            ``q, qd, qdd`` through the robot's Jacobian and drift:
            :class:`LimitCheck` rows ``"tool speed"``, ``"tool acceleration"``,
            ``"tool angular speed"`` with ``joint = -1``.
        period : float, optional
            Controller period of the jerk and torque-rate checks, s (above).
        scene : cpptp.scene.Scene, optional
            Also check that every link keeps ``safety_distance`` (m) from the
            scene's obstacles (and the other links) along the motion, at the
            same ``dt`` with the bound between samples of
            :meth:`cpptp.scene.Scene.audit`: ``audit.clearance``, and ``ok``
            needs it.

        Returns
        -------
        Audit
            ``ok``, the worst ratio and one :class:`LimitCheck` per limit and joint
            (where and when it is closest to its bound), and one
            :class:`cpptp.sample_jumps.JumpCheck` per quantity and joint.

        Raises
        ------
        cpptp.errors.CpptpValueError
            A robot with another joint count, a non-positive ``dt`` or
            ``period``, negative tolerances, or a ``dt`` whose samples cannot
            fit in memory.
        """
        if dt is not None and check.positive("dt", dt, unit="s") > self.duration:
            raise CpptpValueError(f"dt = {dt!r} s is longer than the {self.duration:.6g} s motion: sampling "
                                  f"every dt would keep only its two ends; use dt <= {self.duration:.6g} s")
        subject = _WithinMotion(self.t, self.q, self.qd, self.qdd, self.tau, self.source, self.sampler,
                                self.joint_names, self.robot_name)
        audit = audit_trajectory(subject, robot, dt=dt, tolerance=tolerance, torque_tolerance=torque_tolerance,
                                 position_jump_tolerance=position_jump_tolerance,
                                 speed_jump_tolerance=speed_jump_tolerance,
                                 exact=not isinstance(self.sampler, LinearSampler), tool_limits=tool_limits,
                                 period=period)
        if scene is None:
            return audit
        # a method of the scene: this layer is below cpptp.scene and does not import it
        clearance = scene.audit(self, robot, dt=1e-3 if dt is None else dt, safety_distance=safety_distance)
        return dataclasses.replace(audit, clearance=clearance, ok=audit.ok and clearance.ok)

class _WithinMotion(Trajectory):
    """The audit's view of a trajectory: :meth:`resample` samples within the motion, its end included.

    The audit checks the motion itself, up to its end: a motion that ends
    moving (a closed loop's run of a set length) is not stopped dead by the
    hold at rest of :meth:`Trajectory.resample`.
    """

    def resample(self, period: float, robot: Robot | None = None) -> Trajectory:
        return self._within(period)
