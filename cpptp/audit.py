"""What :meth:`cpptp.Trajectory.audit` returns: limit checks, continuity checks, the verdict."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import CpptpValueError
from .sample_jumps import POSITION_JUMP_TOLERANCE, SPEED_JUMP_TOLERANCE, JumpCheck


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
        Time of the worst sample, s.  At a breakpoint of the sampler it says
        the side: the breakpoint itself for the right limit (the start of an
        interval), one ulp before it for the left limit (the end of the one before).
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
        text = (f"Audit(ok={self.ok}, worst_ratio={self.worst_ratio:.6f}: {w.limit} joint {w.joint} "
                f"at t={w.time:.4f} s, dt={self.dt:g} s")
        if not self.continuous:
            j = self.worst_jump()
            unit = "rad" if j.quantity == "position" else "rad/s"
            text += (f"; not continuous: {j.quantity} of joint {j.joint} jumps by {j.jump:.3g} {unit} "
                     f"between t={j.time:.6g} s and {j.time + j.step:.6g} s")
        return text + ")"


#: Extra samples put into each gap between two audit samples across which a joint with
#: Coulomb friction reverses (1 ms gaps are then checked every 10 µs).
REVERSAL_SUBSAMPLES = 99


def reversal_subsamples(t, qd, coulomb, within=None) -> np.ndarray:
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
