"""The one result type every solver returns: a time-sampled robot motion.

A :class:`Trajectory` holds samples ``t (K,)``, ``q, qd, qdd, tau (K, n)`` and,
when the solver can provide it, a *sampler* that evaluates the motion exactly
at any time (the DP's piecewise-constant ``s̈`` kinematics, MATH.md section 5).
Metrics (duration, energy) and the limit :meth:`Trajectory.audit` are computed
the same way whatever produced the motion, so methods compare on equal terms.
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Protocol

import numpy as np

from . import _validation as check
from ._validation import finite_array
from .integration import STEP_COUNT_SLACK
from .errors import CpptpValueError, TrajectoryFileError

#: Peak memory per time sample of ``resample`` followed by ``audit``, per joint, bytes:
#: the samples, the sampler's path evaluation, rnea_batch's temporaries, the ratios;
#: measured 137 (seed arm) and 114 (UR5) by benchmarks/memory_estimates.py.
SAMPLE_BYTES_PER_JOINT = 30 * 8
#: The same per sample, for the time column and index arrays, bytes.
SAMPLE_BYTES = 8 * 8


class Sampler(Protocol):
    """Evaluates a motion exactly at times ``t`` (shape ``(K,)``, s)."""

    duration: float

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return ``q, qd, qdd, tau``, each of shape ``(K, n)``."""


class LinearSampler:
    """Fallback sampler: linear interpolation of stored samples.

    Used for trajectories loaded from files or built from samples alone; it is
    exact only at the sample times.
    """

    def __init__(self, t, q, qd, qdd, tau):
        self.t, self.q, self.qd, self.qdd, self.tau = t, q, qd, qdd, tau
        self.duration = float(t[-1] - t[0])

    def sample(self, t):
        def interp(y):
            return np.stack([np.interp(t, self.t, y[:, k]) for k in range(y.shape[1])], axis=1)

        return interp(self.q), interp(self.qd), interp(self.qdd), interp(self.tau)


@dataclass(frozen=True)
class LimitCheck:
    """The worst use of one limit on one joint.

    Attributes
    ----------
    limit : str
        ``"torque"``, ``"speed"``, ``"acceleration"``, ``"position"``.
    joint : int
        Joint index.
    ratio : float
        Largest ``|value| / limit`` (for positions: 1 at a bound, > 1 beyond).
    time : float
        Time of the worst sample, s.
    value : float
        The value there (Nm, rad/s, rad/s² or rad).
    bound : float
        The limit it is compared with.
    """

    limit: str
    joint: int
    ratio: float
    time: float
    value: float
    bound: float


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
        ``worst_ratio <= 1 + tolerance`` and ``torque_mismatch <= torque_tolerance``.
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
    """

    ok: bool
    worst_ratio: float
    checks: list[LimitCheck]
    dt: float
    tolerance: float
    torque_mismatch: float

    def worst(self, limit: str | None = None) -> LimitCheck:
        """The check with the largest ratio, optionally for one kind of limit."""
        pool = [c for c in self.checks if limit is None or c.limit == limit]
        if not pool:
            raise CpptpValueError(f"audit has no check for limit {limit!r}")
        return max(pool, key=lambda c: c.ratio)

    def __str__(self) -> str:
        w = self.worst()
        return (f"Audit(ok={self.ok}, worst_ratio={self.worst_ratio:.6f}: {w.limit} joint {w.joint} "
                f"at t={w.time:.4f} s, dt={self.dt:g} s)")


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
        Exact evaluation at arbitrary times; defaults to linear interpolation.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    source: str = "samples"
    sampler: Sampler | None = field(default=None, repr=False)

    def __post_init__(self):
        t = finite_array("t", self.t, (None,))
        if t.size < 2:
            raise CpptpValueError(f"a trajectory needs at least 2 samples, got {t.size}")
        if t[0] != 0.0:
            raise CpptpValueError(f"t must start at 0, got t[0] = {float(t[0])!r}")
        if np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0))
            raise CpptpValueError(f"t must increase: t[{i}] = {float(t[i])!r}, t[{i + 1}] = {float(t[i + 1])!r}")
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

    def resample(self, dt: float) -> "Trajectory":
        """Samples every ``dt`` seconds (the end time included), from the exact sampler."""
        dt = check.positive("dt", dt, unit="s")
        samples = self.duration / dt
        check.memory_guard("dt", dt, samples, SAMPLE_BYTES + SAMPLE_BYTES_PER_JOINT * self.n_dof,
                           f"time samples over the {self.duration:.6g} s motion")
        k = max(int(np.ceil(samples - STEP_COUNT_SLACK)), 1)
        t = np.append(dt * np.arange(k), self.t[-1])
        if t[-2] >= t[-1]:
            t = np.delete(t, -2)
        q, qd, qdd, tau = self.sampler.sample(t)
        return Trajectory(t, q, qd, qdd, tau, self.source, self.sampler)

    def _fine(self, dt: float | None) -> "Trajectory":
        return self if dt is None else self.resample(check.positive("dt", dt, unit="s"))

    def energy(self, dt: float | None = 1e-3) -> float:
        """Mechanical work without recuperation ``∫ Σ_k |tau_k qd_k| dt``, J (MATH.md eq. 8).

        Evaluated by the trapezoidal rule on samples every ``dt`` (``None``: the stored samples).
        """
        tr = self._fine(dt)
        return float(np.trapezoid(np.abs(tr.tau * tr.qd).sum(axis=1), tr.t))

    def control_energy(self, R=None, dt: float | None = 1e-3) -> float:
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
    def audit(self, robot, dt: float | None = 1e-3, tolerance: float = 1e-6,
              torque_tolerance: float = 1e-6) -> Audit:
        """Check every limit of ``robot`` at a sampling period ``dt`` (``None``: stored samples).

        Torques are recomputed with ``robot.rnea`` from ``q, qd, qdd``.  If the
        sampler has ``breakpoints`` (where the solver's input jumps), the left
        limits there are checked too.  ``ok`` also needs the trajectory's own
        torques to match the recomputed ones within ``torque_tolerance``
        (relative to ``max_torque``).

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

        Returns
        -------
        Audit
            ``ok``, the worst ratio and one :class:`LimitCheck` per limit and joint
            (where and when it is closest to its bound).

        Raises
        ------
        cpptp.errors.CpptpValueError
            A robot with another joint count, a non-positive ``dt``, negative
            tolerances, or a ``dt`` whose samples cannot fit in memory.
        """
        check.robot("robot", robot)
        if robot.n_dof != self.n_dof:
            raise CpptpValueError(f"robot has {robot.n_dof} joints, trajectory has {self.n_dof}")
        dt = check.positive("dt", dt, allow_none=True, unit="s")
        tolerance = check.nonnegative("tolerance", tolerance)
        torque_tolerance = check.nonnegative("torque_tolerance", torque_tolerance)
        tr = self._fine(dt)
        t = tr.t
        q, qd, qdd, tau_claimed = tr.q, tr.qd, tr.qdd, tr.tau
        breaks = getattr(self.sampler, "breakpoints", None)
        if breaks is not None:
            # Where the solver's input jumps, check the left limits too: the end of each
            # interval with that interval's input, which the samples at the breakpoints
            # (right limits) do not show.
            left = np.nextafter(np.asarray(breaks, dtype=float)[1:], -np.inf)
            lq, lqd, lqdd, ltau = self.sampler.sample(left)
            t = np.concatenate([t, left])
            q, qd = np.vstack([q, lq]), np.vstack([qd, lqd])
            qdd, tau_claimed = np.vstack([qdd, lqdd]), np.vstack([tau_claimed, ltau])
        tau = robot.rnea_batch(q, qd, qdd)
        # At a sample where a joint is exactly at rest its Coulomb friction is static,
        # anywhere in [-r, r] (the rigid-body rnea there has none): take the value that
        # loads the motor least.  The kinetic value a moment later is in the next samples.
        r = np.broadcast_to(robot.friction.coulomb, tau.shape)
        rest = (qd == 0.0) & (r > 0.0)
        lim = robot.limits
        gap = np.abs(tau_claimed - tau)
        gap = np.where(rest, np.maximum(gap - r, 0.0), gap)
        mismatch = float(np.max(gap / lim.max_torque))
        tau = np.where(rest, np.sign(tau) * np.maximum(np.abs(tau) - r, 0.0), tau)
        checks = []

        def add(name, values, bound):
            ratios = np.abs(values) / bound
            for k in range(self.n_dof):
                i = int(np.argmax(ratios[:, k]))
                checks.append(LimitCheck(name, k, float(ratios[i, k]), float(t[i]),
                                         float(values[i, k]), float(bound[k])))

        add("torque", tau, lim.max_torque)
        add("speed", qd, lim.max_joint_speed)
        if lim.max_joint_acceleration is not None:
            add("acceleration", qdd, lim.max_joint_acceleration)
        if lim.lower_position is not None:
            mid = 0.5 * (lim.upper_position + lim.lower_position)
            half = 0.5 * (lim.upper_position - lim.lower_position)
            add("position", q - mid, half)
        worst = max(c.ratio for c in checks)
        ok = worst <= 1.0 + tolerance and mismatch <= torque_tolerance
        return Audit(bool(ok), float(worst), checks,
                     float(dt) if dt is not None else float("nan"), float(tolerance), mismatch)

    # -- export --------------------------------------------------------------------
    def _columns(self):
        names = ["t"]
        for key in ("q", "qd", "qdd", "tau"):
            names += [f"{key}{k}" for k in range(self.n_dof)]
        data = np.column_stack([self.t, self.q, self.qd, self.qdd, self.tau])
        return names, data

    def to_csv(self, path) -> None:
        """Write the samples as CSV (header ``t,q0..,qd0..,qdd0..,tau0..``), exact round trip."""
        names, data = self._columns()
        _atomic_write(path, lambda f: np.savetxt(f, data, delimiter=",", header=",".join(names),
                                                 comments="", fmt="%.17g"))

    def to_json(self, path) -> None:
        """Write the samples as JSON (lists of floats, full precision)."""
        doc = {"source": self.source, "t": self.t.tolist(), "q": self.q.tolist(),
               "qd": self.qd.tolist(), "qdd": self.qdd.tolist(), "tau": self.tau.tolist()}
        _atomic_write(path, lambda f: f.write(json.dumps(doc).encode()))

    def to_npz(self, path) -> None:
        """Write the samples as a NumPy ``.npz`` archive."""
        _atomic_write(path, lambda f: np.savez(f, t=self.t, q=self.q, qd=self.qd, qdd=self.qdd,
                                               tau=self.tau, source=np.array(self.source)))

    @classmethod
    def load(cls, path) -> "Trajectory":
        """Read a trajectory written by ``to_csv``, ``to_json`` or ``to_npz`` (by suffix).

        Raises
        ------
        cpptp.errors.TrajectoryFileError
            The file is missing, truncated, corrupted or not in the layout
            written by cpptp; the message names the file and what is wrong.
        """
        name = check.file_path("path", path, error=TrajectoryFileError)
        suffix = FsPath(name).suffix.lower()
        readers = {".npz": _read_npz, ".json": _read_json, ".csv": _read_csv}
        if suffix not in readers:
            raise TrajectoryFileError(
                f"unknown trajectory file type {suffix!r} of {name!r}: use .csv, .json or .npz")
        if not os.path.isfile(name):
            raise TrajectoryFileError(f"trajectory file {name!r} not found")
        try:
            arrays, source = readers[suffix](name)
            return cls(*arrays, source=source)
        except TrajectoryFileError:
            raise
        except CpptpValueError as exc:
            raise TrajectoryFileError(f"trajectory file {name!r}: {exc}") from None
        except (OSError, ValueError, KeyError, IndexError, TypeError, EOFError,
                zipfile.BadZipFile) as exc:
            raise TrajectoryFileError(
                f"trajectory file {name!r} is truncated or corrupted: {type(exc).__name__}: {exc}") from None


_KEYS = ("t", "q", "qd", "qdd", "tau")


def _file_error(name: str, what: str) -> TrajectoryFileError:
    return TrajectoryFileError(f"trajectory file {name!r}: {what}")


def _read_npz(name: str):
    # The file is opened here, not by np.load, so that it is closed when the archive is bad.
    with open(name, "rb") as f, np.load(f, allow_pickle=False) as z:
        missing = [k for k in _KEYS if k not in z.files]
        if missing:
            raise _file_error(name, f"missing arrays {missing} (has {sorted(z.files)})")
        arrays = [np.array(z[k]) for k in _KEYS]
        source = str(z["source"]) if "source" in z.files else "file"
    return arrays, source


def _read_json(name: str):
    with open(name, encoding="utf-8") as f:
        try:
            doc = json.load(f)
        except json.JSONDecodeError as exc:
            raise _file_error(name, f"not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise _file_error(name, f"expected a JSON object with keys {list(_KEYS)}, got a {type(doc).__name__}")
    missing = [k for k in _KEYS if k not in doc]
    if missing:
        raise _file_error(name, f"missing keys {missing} (has {sorted(doc)})")
    arrays = [finite_array(k, doc[k]) for k in _KEYS]
    source = doc.get("source", "file")
    return arrays, source if isinstance(source, str) else "file"


def _read_csv(name: str):
    with open(name, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        body = f.read()
    if len(header) < 5 or (len(header) - 1) % 4:
        raise _file_error(name, f"header has {len(header)} columns {header[:6]}...; expected "
                                f"1 + 4 n: t, q0.., qd0.., qdd0.., tau0..")
    n = (len(header) - 1) // 4
    expected = ["t"] + [f"{key}{k}" for key in ("q", "qd", "qdd", "tau") for k in range(n)]
    if header != expected:
        wrong = next(i for i, (h, e) in enumerate(zip(header, expected)) if h != e)
        raise _file_error(name, f"header column {wrong} is {header[wrong]!r}, expected {expected[wrong]!r} "
                                f"(header must be {','.join(expected)})")
    rows = [line for line in body.splitlines() if line.strip()]
    data = np.empty((len(rows), len(header)))
    for i, line in enumerate(rows):
        cells = line.split(",")
        if len(cells) != len(header):
            raise _file_error(name, f"line {i + 2} has {len(cells)} values, the header {len(header)}")
        try:
            data[i] = [float(c) for c in cells]
        except ValueError:
            raise _file_error(name, f"line {i + 2} is not numeric: {line[:60]!r}") from None
    blocks = [data[:, 1 + i * n:1 + (i + 1) * n] for i in range(4)]
    return [data[:, 0], *blocks], "file"


def _atomic_write(path, writer) -> None:
    """Write to a temporary file next to ``path`` and rename: nothing half-written."""
    import tempfile

    target = FsPath(check.file_path("path", path, error=TrajectoryFileError))
    if not target.parent.is_dir():
        raise TrajectoryFileError(f"path {str(target)!r}: folder {str(target.parent)!r} does not exist")
    if target.is_dir():
        raise TrajectoryFileError(f"path {str(target)!r} is a folder, not a file name")
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=target.suffix)
    except OSError as exc:
        raise TrajectoryFileError(f"path {str(target)!r}: cannot write in its folder: {exc}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            writer(f)
        os.replace(tmp, target)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise TrajectoryFileError(f"path {str(target)!r}: cannot write: {exc}") from None
        raise
