"""The one result type every solver returns: a time-sampled robot motion.

A :class:`Trajectory` holds samples ``t (K,)``, ``q, qd, qdd, tau (K, n)`` and,
when the solver can provide it, a *sampler* that evaluates the motion exactly
at any time (the DP's piecewise-constant ``s̈`` kinematics, docs/theory.md section 5).
Metrics (duration, energy) and the limit :meth:`Trajectory.audit` are computed
the same way whatever produced the motion, so methods compare on equal terms.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import validation as check
from .keywords import checked_keywords
from .memory import memory_guard
from . import trajectory_files as files
from .validation import finite_array
from .audit import Audit, audit_trajectory
from .errors import CpptpValueError, TrajectoryFileError
from .robots.base import check_robot
from .runge_kutta import STEP_COUNT_SLACK
from .sample_jumps import POSITION_JUMP_TOLERANCE, SPEED_JUMP_TOLERANCE

if TYPE_CHECKING:
    from .robots.base import Robot
    from .trajectory_files import FilePath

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


#: ``q, qd, qdd, tau`` at ``K`` times, each of shape ``(K, n)``: what a :class:`Sampler` returns.
Samples = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


class Sampler(Protocol):
    """Evaluates a motion exactly at times ``t`` (shape ``(K,)``, s).

    A sampler may also have ``breakpoints`` (an array of times, s, where the
    solver's input jumps), which the audit and :func:`cpptp.simulate` use.
    """

    duration: float

    def sample(self, t: NDArray[np.float64]) -> Samples:
        """Return ``q, qd, qdd, tau``, each of shape ``(K, n)``."""


class LinearSampler:
    """Fallback sampler: linear interpolation of stored samples.

    Used for trajectories loaded from files or built from samples alone; it is
    exact only at the sample times.
    """

    def __init__(self, t: NDArray[np.float64], q: NDArray[np.float64], qd: NDArray[np.float64],
                 qdd: NDArray[np.float64], tau: NDArray[np.float64]) -> None:
        self.t, self.q, self.qd, self.qdd, self.tau = t, q, qd, qdd, tau
        self.duration = float(t[-1] - t[0])

    def sample(self, t: NDArray[np.float64]) -> Samples:
        def interp(y: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.stack([np.interp(t, self.t, y[:, k]) for k in range(y.shape[1])], axis=1)

        return interp(self.q), interp(self.qd), interp(self.qdd), interp(self.tau)


@checked_keywords
@dataclass(frozen=True, eq=False)
class Trajectory:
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
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    tau: NDArray[np.float64]
    source: str = "samples"
    sampler: Sampler | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        t = files.check_times(self.t)
        n = np.asarray(self.q).shape[-1] if np.ndim(self.q) == 2 else None
        arrays = {}
        for name in ("q", "qd", "qdd", "tau"):
            arrays[name] = finite_array(name, getattr(self, name), (t.size, n))
        object.__setattr__(self, "t", t)
        for name, arr in arrays.items():
            object.__setattr__(self, name, arr)
        if self.sampler is None:
            object.__setattr__(self, "sampler", LinearSampler(t, *arrays.values()))

    # -- basic metrics -----------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return self.q.shape[1]

    @property
    def duration(self) -> float:
        """Final time minus start time, s."""
        return float(self.t[-1] - self.t[0])

    def resample(self, dt: float) -> Trajectory:
        """Samples every ``dt`` seconds (the end time included), from the exact sampler.

        Raises
        ------
        cpptp.errors.CpptpValueError
            A non-positive ``dt``, one longer than the motion (it would keep
            only the two ends), or one whose samples cannot fit in memory.
        """
        dt = check.positive("dt", dt, unit="s")
        if dt > self.duration:
            raise CpptpValueError(
                f"dt = {dt!r} s is longer than the {self.duration:.6g} s motion: sampling every dt would keep only "
                f"its two ends; use dt <= {self.duration:.6g} s")
        samples = self.duration / dt
        memory_guard("dt", dt, samples, SAMPLE_BYTES + SAMPLE_BYTES_PER_JOINT * self.n_dof,
                           f"time samples over the {self.duration:.6g} s motion")
        k = max(int(np.ceil(samples - STEP_COUNT_SLACK)), 1)
        t = np.append(dt * np.arange(k), self.t[-1])
        if t[-2] >= t[-1]:
            t = np.delete(t, -2)
        q, qd, qdd, tau = cast(Sampler, self.sampler).sample(t)     # set by __post_init__
        return Trajectory(t, q, qd, qdd, tau, self.source, self.sampler)

    def _fine(self, dt: float | None) -> Trajectory:
        return self if dt is None else self.resample(check.positive("dt", dt, unit="s"))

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
              speed_jump_tolerance: float = SPEED_JUMP_TOLERANCE, *, period: float | None = None) -> Audit:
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
        return audit_trajectory(self, robot, dt=dt, tolerance=tolerance, torque_tolerance=torque_tolerance,
                                position_jump_tolerance=position_jump_tolerance,
                                speed_jump_tolerance=speed_jump_tolerance,
                                exact=not isinstance(self.sampler, LinearSampler), period=period)

    # -- export --------------------------------------------------------------------
    def _columns(self) -> tuple[list[str], NDArray[np.float64]]:
        names = ["t"]
        for key in ("q", "qd", "qdd", "tau"):
            names += [f"{key}{k}" for k in range(self.n_dof)]
        data = np.column_stack([self.t, self.q, self.qd, self.qdd, self.tau])
        return names, data

    def to_csv(self, path: FilePath) -> None:
        """Write the samples as CSV, exact round trip (source included).

        Line 1 is the header ``t,q0..,qd0..,qdd0..,tau0..``, then one row per
        sample with 17 digits, then ``# source = "<source>"`` (JSON-quoted; pass
        ``comment="#"`` to pandas or NumPy readers).
        The name must end in ``.csv`` (what :meth:`load` reads as CSV).
        """
        names, data = self._columns()
        files.write_csv(path, self.source, names, data)

    def to_json(self, path: FilePath) -> None:
        """Write the samples as JSON (lists of floats, full precision); the name must end in ``.json``."""
        files.write_json(path, {"source": self.source, "t": self.t.tolist(), "q": self.q.tolist(),
                                "qd": self.qd.tolist(), "qdd": self.qdd.tolist(), "tau": self.tau.tolist()})

    def to_npz(self, path: FilePath) -> None:
        """Write the samples as a NumPy ``.npz`` archive; the name must end in ``.npz``."""
        files.write_npz(path, {"t": self.t, "q": self.q, "qd": self.qd, "qdd": self.qdd,
                               "tau": self.tau, "source": np.array(self.source)})

    @classmethod
    def load(cls, path: FilePath) -> Trajectory:
        """Read a trajectory written by ``to_csv``, ``to_json`` or ``to_npz`` (by suffix).

        Raises
        ------
        cpptp.errors.TrajectoryFileError
            The file is missing, truncated, corrupted or not in the layout
            written by cpptp; the message names the file and what is wrong.
        """
        name = check.file_path("path", path, error=TrajectoryFileError)
        read = files.reader(name)
        if not os.path.isfile(name):
            raise TrajectoryFileError(f"trajectory file {name!r} not found")
        try:
            arrays, source = read(name)
            t, q, qd, qdd, tau = arrays
            return cls(t, q, qd, qdd, tau, source=source)
        except TrajectoryFileError:
            raise
        except CpptpValueError as exc:
            raise TrajectoryFileError(f"trajectory file {name!r}: {exc}") from None
        except files.READ_ERRORS as exc:
            raise TrajectoryFileError(
                f"trajectory file {name!r} is truncated or corrupted: {type(exc).__name__}: {exc}") from None
