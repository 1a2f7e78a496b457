"""The options of the dynamic programme, :class:`DPOptions`, shared by :func:`cpptp.cp.solve` and cpptp.ptp."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import validation as check
from ..errors import CpptpValueError
from ..keywords import checked_keywords
from .checked_options import DEFAULT_LEVELS, MIN_TOLERANCE
from .intervals import LimitEnforcement

#: Fewest time steps of a jerk-limited profile (``DPOptions.jerk_steps``).
MIN_JERK_STEPS = 10
#: Most time steps (the NLP grows with them: 400 steps of the Panda take about 25 s).
MAX_JERK_STEPS = 10_000
#: Default relative tolerance of the golden-section search in ``sqrt(x)``.
DEFAULT_RELATIVE_TOLERANCE = 1e-8


@checked_keywords
@dataclass(frozen=True, eq=False)
class DPOptions:
    """How the dynamic programme on ``(s, ṡ²)`` is set up.

    :func:`cpptp.cp.solve` takes it as ``options``; :func:`cpptp.ptp.solve`
    and :func:`cpptp.ptp.multistart` pass it unchanged to every DP solve of
    the search.

    Attributes
    ----------
    grid : int or array_like or None
        Number of intervals ``N`` (uniform in ``s``) or the grid itself.
        None: 1000 in :func:`cpptp.cp.solve` (or the grid of a re-used
        projection), the search grid of 300 in cpptp.ptp.
    levels : int or None
        Levels ``M`` of the value function per stage.  None: none for
        ``energy_weight = 0`` (the Bellman minimiser is then the upper end of
        the reachable interval and needs no value function), 40 otherwise.
    energy_weight : float
        ``k_E`` of eq. (6) with ``k_T = 1``: weight of the normalised squared
        torque (0: time-optimal).
    enforcement : LimitEnforcement
        ``THROUGHOUT`` (default): the limits hold at every time, also between
        grid points; ``GRID_POINTS``: at both ends of every interval only.
    relative_tolerance : float
        Relative tolerance of the golden-section search in ``sqrt(x)``, in
        [1e-14, 1).
    period : float or None
        Controller period, s, at which the robot's jerk and torque-rate limits
        (``max_joint_jerk``, ``max_torque_rate``) are checked, as
        :meth:`cpptp.Trajectory.audit`'s ``period`` (a jump of ``q̈`` counts as
        ``Δq̈ / period``); None: in continuous time, where every jump of the
        DP's ``q̈`` is an infinite jerk.  Where the robot sets either limit and
        the DP's motion passes it, ``cp.solve`` returns a jerk-limited motion
        instead (``jerk_steps``), judged by the audit at this period.
    jerk_steps : int or None
        How the jerk-limited motion is made where the robot sets a jerk or
        torque-rate limit that the DP's motion passes.  None (default): the
        DP's profile averaged over a time window (:mod:`cpptp.cp.fir`; tens of
        milliseconds, the time-optimal S-curve on a straight line whose
        profile reaches its acceleration and speed limits, within 20 % on
        short moves), rest to rest (other boundary speeds take the NLP with
        :data:`cpptp.cp.jerk.DEFAULT_STEPS` steps), time-optimal or
        time–energy.  An integer ``N >= 10``: :mod:`cpptp.cp.jerk`'s
        minimum-time profile with piecewise-constant path jerk on ``N`` equal
        time steps (CasADi and IPOPT, warm-started from the DP; seconds),
        within ``2 t_e / N`` of the jerk-limited optimum on a straight line
        (docs/theory.md), time-optimal only (``energy_weight = 0``): for
        short moves, and where the torque rate binds on a path without a cruise.
    """

    grid: ArrayLike | None = None
    levels: int | None = None
    energy_weight: float = 0.0
    enforcement: LimitEnforcement = LimitEnforcement.THROUGHOUT
    relative_tolerance: float = DEFAULT_RELATIVE_TOLERANCE
    period: float | None = None
    jerk_steps: int | None = None

    def __post_init__(self) -> None:
        energy_weight = check.real("energy_weight", self.energy_weight)
        if energy_weight < 0:
            raise CpptpValueError(f"energy_weight = {energy_weight!r} must be finite and >= 0")
        levels = self.levels
        if levels is not None:
            if not isinstance(levels, (int, np.integer)) or isinstance(levels, (bool, np.bool_)) \
                    or levels < 0 or levels == 1:
                raise CpptpValueError(f"levels = {check.describe(levels)} must be 0 (time-optimal only) "
                                      f"or an integer >= 2")
            levels = int(levels)
            if levels == 0 and energy_weight > 0:
                raise CpptpValueError(f"levels = 0 needs energy_weight = 0, got energy_weight = {energy_weight!r}")
        tolerance = check.real("relative_tolerance", self.relative_tolerance)
        if not (MIN_TOLERANCE <= tolerance < 1):
            raise CpptpValueError(f"relative_tolerance = {tolerance!r} must lie in [{MIN_TOLERANCE:g}, 1)")
        if not isinstance(self.enforcement, LimitEnforcement):
            raise CpptpValueError(f"enforcement = {self.enforcement!r} must be a LimitEnforcement "
                                  f"({', '.join(m.name for m in LimitEnforcement)})")
        if isinstance(self.grid, (str, bytes)):
            raise CpptpValueError(f"grid = {self.grid!r} must be an integer number of intervals >= 2, "
                                  f"or an array")
        object.__setattr__(self, "energy_weight", energy_weight)
        object.__setattr__(self, "levels", levels)
        object.__setattr__(self, "relative_tolerance", tolerance)
        object.__setattr__(self, "period", check.positive("period", self.period, allow_none=True, unit="s"))
        if self.jerk_steps is not None:
            steps = check.integer("jerk_steps", self.jerk_steps, lower=MIN_JERK_STEPS, upper=MAX_JERK_STEPS)
            if energy_weight > 0:
                raise CpptpValueError(f"jerk_steps = {steps} needs energy_weight = 0 (the jerk-limited profile is "
                                      f"time-optimal), got energy_weight = {energy_weight!r}")
            object.__setattr__(self, "jerk_steps", steps)

    @property
    def resolved_levels(self) -> int:
        """``levels`` with None resolved by ``energy_weight``."""
        if self.levels is not None:
            return self.levels
        return 0 if self.energy_weight == 0.0 else DEFAULT_LEVELS

    def replace(self, **changes: Any) -> DPOptions:
        """A copy with ``changes`` (validated again); an unknown name is a CpptpValueError listing the fields."""
        fields: dict[str, Any] = dict(grid=self.grid, levels=self.levels, energy_weight=self.energy_weight,
                      enforcement=self.enforcement, relative_tolerance=self.relative_tolerance,
                      period=self.period, jerk_steps=self.jerk_steps)
        unknown = sorted(set(changes) - set(fields))
        if unknown:
            raise CpptpValueError(f"DPOptions.replace got unknown fields {unknown}; DPOptions has {sorted(fields)}")
        fields.update(changes)
        return DPOptions(**fields)

