"""Continuity of a sampled motion: do positions and speeds jump between samples?

A motion a robot can execute has ``q`` and ``q̇`` continuous in time (``q̈`` may
jump: the DP's ``s̈`` is piecewise constant).  Between consecutive samples
``t_i < t_{i+1}`` (``h = t_{i+1} − t_i``) the trapezoid rule then predicts each
step of ``q`` from ``q̇`` and each step of ``q̇`` from ``q̈``, within bounds that
follow from the peak acceleration ``A_k = max |q̈_k|`` alone:

- position: ``|Δq − h (q̇_i + q̇_{i+1}) / 2| <= A h² / 4`` (trapezoid error of an
  integrand with Lipschitz constant ``A``; sharp for a tent);
- speed: ``|Δq̇ − h (q̈_i + q̈_{i+1}) / 2| <= 2 A h`` (both the integral and the
  trapezoid lie in ``h · [min q̈, max q̈]``, whatever ``q̈`` does in between,
  jumps included).

``A`` is taken from the samples, so it is multiplied by
:data:`ACCELERATION_SAFETY` against peaks between them.  What exceeds the bound
is a *jump*: a change no motion with that peak acceleration makes in ``h``.
Jumps below the bound are invisible at that sampling period; the bound shrinks
with ``h`` (as ``h²`` and ``h``) while a jump does not, so a finer ``dt`` shows
smaller ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Factor on the sampled peak ``|q̈|`` for the peak between samples: a DP motion
#: sampled every 1 ms reaches 1.0 (its peaks are at the breakpoints, which the audit
#: samples); a motion whose ``q̈`` peaks between samples gets up to twice the
#: sampled value.
ACCELERATION_SAFETY = 2.0
#: Default largest position jump accepted, rad (m for a prismatic joint): above the node
#: gaps of the project's accurate transcriptions (UR5 collocation at N = 50: up to
#: 6.1e-4 rad, docs/ocp.md), below those of explicit Euler on the seed arm (3.3e-3 rad
#: at N = 100, 0.24 rad at N = 10).
POSITION_JUMP_TOLERANCE = 1e-3
#: Default largest speed jump accepted, as a fraction of the joint's ``max_joint_speed``:
#: UR5 collocation at N = 50 jumps by up to 0.042 rad/s (1.3 % of its 3.15 rad/s), the
#: seed arm's Euler at N = 10 by 0.63 rad/s (13 % of 4.7 rad/s).
SPEED_JUMP_TOLERANCE = 0.02


@dataclass(frozen=True)
class JumpCheck:
    """The largest jump of one quantity on one joint between consecutive samples.

    Attributes
    ----------
    quantity : str
        ``"position"`` (``q`` against the trapezoid of ``q̇``, rad) or
        ``"speed"`` (``q̇`` against the trapezoid of ``q̈``, rad/s).
    joint : int
        Joint index.
    jump : float
        ``max(|residual| − bound, 0)`` at the worst sample interval, rad or rad/s:
        0 when the samples are consistent with a continuous motion.
    time : float
        Start of that sample interval, s.
    step : float
        Its length ``h``, s.
    residual : float
        ``Δq − h (q̇_i + q̇_{i+1}) / 2`` (or the same for ``q̇``) there.
    bound : float
        What a continuous motion can reach there: ``ACCELERATION_SAFETY A h² / 4``
        (position) or ``2 ACCELERATION_SAFETY A h`` (speed).
    tolerance : float
        Largest ``jump`` accepted, rad or rad/s.
    """

    quantity: str
    joint: int
    jump: float
    time: float
    step: float
    residual: float
    bound: float
    tolerance: float

    @property
    def ok(self) -> bool:
        """``jump <= tolerance``."""
        return self.jump <= self.tolerance


def jump_checks(t: NDArray[np.float64], q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64],
                position_tolerance: ArrayLike, speed_tolerance: ArrayLike) -> list[JumpCheck]:
    """One :class:`JumpCheck` per quantity (position, speed) and joint.

    Parameters
    ----------
    t : ndarray, shape (K,)
        Sample times, s, non-decreasing (equal times, as at a breakpoint's two
        sides, are skipped).
    q, qd, qdd : ndarray, shape (K, n)
        Positions (rad), speeds (rad/s) and accelerations (rad/s²) there.
    position_tolerance : float or ndarray (n,)
        Largest position jump accepted, rad.
    speed_tolerance : float or ndarray (n,)
        Largest speed jump accepted, rad/s.

    Returns
    -------
    list of JumpCheck
        Positions, then speeds, each for joints ``0 … n−1``.
    """
    h = np.diff(t)
    keep = h > 0.0
    peak = ACCELERATION_SAFETY * np.max(np.abs(qdd), axis=0)
    hk = h[keep, None]
    res_q = (np.diff(q, axis=0) - 0.5 * h[:, None] * (qd[1:] + qd[:-1]))[keep]
    res_v = (np.diff(qd, axis=0) - 0.5 * h[:, None] * (qdd[1:] + qdd[:-1]))[keep]
    starts = t[:-1][keep]
    n = q.shape[1]
    out = []
    for name, res, bound, tol in (("position", res_q, 0.25 * peak * hk ** 2, position_tolerance),
                                  ("speed", res_v, 2.0 * peak * hk, speed_tolerance)):
        tol = np.broadcast_to(np.asarray(tol, dtype=float), (n,))
        excess = np.maximum(np.abs(res) - bound, 0.0)
        for k in range(n):
            if res.shape[0] == 0:
                out.append(JumpCheck(name, k, 0.0, 0.0, 0.0, 0.0, 0.0, float(tol[k])))
                continue
            # the worst interval by excess; where none exceeds, the one closest to its bound
            ratio = np.abs(res[:, k]) / np.where(bound[:, k] > 0, bound[:, k], np.inf)
            i = int(np.argmax(excess[:, k])) if excess[:, k].any() else int(np.argmax(ratio))
            out.append(JumpCheck(name, k, float(excess[i, k]), float(starts[i]), float(hk[i, 0]),
                                 float(res[i, k]), float(bound[i, k]), float(tol[k])))
    return out
