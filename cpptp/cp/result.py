"""What :func:`cpptp.cp.solve` returns (:class:`CPResult`, :class:`CPStatistics`) and its rounds' profiles."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..keywords import checked_keywords
from ..result import Timing
from ..status import Status
from ..trajectory import Trajectory
from .options import DPOptions
from .projection import PathDynamics

__all__ = ["CPResult", "CPStatistics"]


@checked_keywords
@dataclass(frozen=True)
class CPStatistics:
    """Work of one solve (the wall times are in ``CPResult.timing``).

    ``rounds`` is the number of DP runs (more than one where margins were
    needed to hold the limits between grid points); ``interior_ratio`` the
    largest ``|value| / limit`` inside the intervals estimated by the last check
    (``nan`` with ``LimitEnforcement.GRID_POINTS``).
    """

    levels: int
    evaluations: int
    grid_points: int
    rounds: int = 1
    interior_ratio: float = float("nan")


@checked_keywords
@dataclass(frozen=True, eq=False)
class CPResult:
    """Result of :func:`solve`.

    Attributes
    ----------
    status : cpptp.Status
        ``OK``, or the failure: ``INFEASIBLE`` (no admissible speed at some
        ``s``, or the profile stops), ``INFEASIBLE_START``, ``INFEASIBLE_END``,
        ``INFEASIBLE_POSITION`` (the path leaves a joint's range; found before
        any DP work), ``NUMERICAL_FAILURE``, or ``LIMITS_EXCEEDED``: the
        motion passes a limit of the robot that the audit at
        ``options.period`` finds (a jerk or torque-rate limit the smoothing
        below could not meet; the message names the limit, joint and time);
        its times, cost and trajectory are kept.  Where the robot sets
        ``max_joint_jerk`` or ``max_torque_rate`` and the DP's motion passes
        one, the motion is replaced: by default (rest to rest) by the DP's
        profile averaged over a time window (:mod:`cpptp.cp.fir`), with
        ``options.jerk_steps`` (or boundary speeds) by the NLP of
        :mod:`cpptp.cp.jerk`, except a time–energy profile
        (``energy_weight > 0``) with boundary speeds or ``jerk_steps``,
        which keeps the DP's motion as ``LIMITS_EXCEEDED``.  ``trajectory``, ``duration`` and ``cost`` are
        then the replacement's, its status ``OK`` where the audit at
        ``options.period`` passes, while ``s, x, u, t, mvc, controllable``
        stay those of the first DP (the moving average's profile, possibly
        of a DP solved again on tightened limits, is
        ``trajectory.sampler.profile``; its window ``trajectory.sampler.window``).
    message : str
        What happened; for an infeasible problem, where (the ``s``) and why.
    solver_status : str
        ``""``: the DP is cpptp's own algorithm, whose outcome ``status`` says in full.
    duration : float
        ``t_e``, s (``nan`` unless ok).
    cost : float
        Objective (6): ``Σ Δt (1 + k_E Σ (tau/tau_max)²)``, s (``nan`` unless ok).
    s : ndarray, shape (N+1,)
        Grid.  With ``LimitEnforcement.THROUGHOUT`` it can hold more points
        than the ``N + 1`` asked for: intervals in which the path turns are
        halved (``stats.grid_points`` says how many); every array below then
        has that length (``u`` one less).
    x : ndarray, shape (N+1,)
        ``ṡ²`` at the grid points, 1/s² (``nan`` unless ok).
    u : ndarray, shape (N,)
        ``s̈`` on each interval, 1/s².
    t : ndarray, shape (N+1,)
        Time at the grid points, s (of the DP's profile: ``t[-1]`` is ``duration``
        unless the motion was replaced for its jerk or torque rate, see ``status``).
    mvc : ndarray, shape (N+1,)
        Maximum velocity curve (largest admissible ``x``; −1 where none), 1/s².
    controllable : ndarray, shape (N+1, 2)
        Controllable set ``[x_lo, x_hi]`` per grid point (−1 where not computed).
    fail_s : float or None
        Path parameter where the problem was found infeasible.
    trajectory : Trajectory or None
        The motion (None unless ok).
    dynamics : PathDynamics
        The projected dynamics used.
    stats : CPStatistics
        Work of the DP (levels, evaluations, rounds).
    timing : cpptp.Timing
        ``setup``: projection onto the path (and its interval midpoints);
        ``solve``: DP rounds and the trajectory; ``build`` is 0.
    options : DPOptions
        The options solved with (``levels`` resolved).
    """

    status: Status
    message: str
    solver_status: str
    duration: float
    cost: float
    s: NDArray[np.float64]
    x: NDArray[np.float64]
    u: NDArray[np.float64]
    t: NDArray[np.float64]
    mvc: NDArray[np.float64]
    controllable: NDArray[np.float64]
    fail_s: float | None
    trajectory: Trajectory | None
    dynamics: PathDynamics = field(repr=False)
    stats: CPStatistics
    timing: Timing
    options: DPOptions | None = None

    @property
    def ok(self) -> bool:
        return self.status.ok


@dataclass(frozen=True)
class _Profile:
    """The DP's output on one set of bounds (one round of :func:`solve`)."""

    status: Status
    message: str
    fail_s: float | None
    x: NDArray[np.float64]
    mvc: NDArray[np.float64]
    k_lo: NDArray[np.float64]
    k_hi: NDArray[np.float64]
    evaluations: int
    #: The row bounds (N+1, R) it was solved on (None where no DP ran).
    lo: NDArray[np.float64] | None = None
    hi: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class _Refusal:
    """Why a DP round ends without a profile: its status, its message and the ``s`` where it failed."""

    status: Status
    message: str
    fail_s: float

    def profile(self, x: NDArray[np.float64], mvc: NDArray[np.float64], k_lo: NDArray[np.float64],
                k_hi: NDArray[np.float64], evaluations: int = 0) -> _Profile:
        """The failed round's profile, with what it had computed (``x`` all ``nan``)."""
        return _Profile(self.status, self.message, self.fail_s, x, mvc, k_lo, k_hi, evaluations)
