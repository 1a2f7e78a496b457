"""The checked options of :func:`cpptp.cp.solve` (internal): every bad argument raises, naming itself."""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..memory import grid_guard
from ..errors import CpptpValueError
from ..paths.base import Path, check_path
from ..robots.base import Robot, check_robot
from .intervals import LimitEnforcement
from .projection import PathDynamics, check_path_continuity, make_grid, motion_sign

#: The grid of :func:`cpptp.cp.solve` where ``DPOptions.grid`` is None: intervals.
DEFAULT_GRID = 1000

#: Value-function levels per stage where ``energy_weight > 0`` and ``levels`` is not given.
DEFAULT_LEVELS = 40
#: Smallest relative tolerance of the golden-section search (a few ulps).
MIN_TOLERANCE = 1e-14
#: Largest path speed ``ṡ`` a boundary speed may ask for, 1/s (its square stays finite).
MAX_PATH_SPEED = 1e100


def _real(name: str, value: object) -> float:
    return check.real(name, value)


def check_speed(name: str, value: object) -> float:
    """A boundary path speed ``ṡ`` in ``[0, MAX_PATH_SPEED]``, 1/s, checked and returned squared (``ṡ²``)."""
    value = _real(name, value)
    if value < 0 or value > MAX_PATH_SPEED:
        raise CpptpValueError(f"{name} = {value!r} must be a path speed ds/dt in [0, {MAX_PATH_SPEED:g}] (1/s)")
    return value ** 2


#: How closely a re-used projection must match the path and robot it is used with
#: (relative, with the same as an absolute floor): round-off of an equal path or model
#: built anew passes, another path or other masses do not.
DYNAMICS_MATCH_RTOL = 1e-9
#: Grid points at which a re-used projection's rows are recomputed from the robot.
DYNAMICS_SPOT_CHECKS = 3


def _same(have: NDArray[np.float64], want: NDArray[np.float64]) -> bool:
    scale = max(float(np.max(np.abs(want), initial=0.0)), 1.0)
    return have.shape == want.shape and bool(np.all(np.abs(have - want) <= DYNAMICS_MATCH_RTOL * scale))


def check_dynamics(pd: PathDynamics, robot: Robot, grid: ArrayLike | None, path: Path | None = None) -> PathDynamics:
    """A re-used projection must belong to this path, robot (dynamics, limits, friction) and grid.

    The path is compared at every grid point (``q, q', q''``); the robot's rows
    ``a, b, c`` are recomputed at :data:`DYNAMICS_SPOT_CHECKS` grid points.
    """
    if not isinstance(pd, PathDynamics):
        raise CpptpValueError(f"dynamics must be a PathDynamics, got {type(pd).__name__}")
    if grid is not None:
        s = make_grid(grid)
        if s.shape != pd.s.shape or not np.array_equal(s, pd.s):
            raise CpptpValueError(f"grid ({s.size} points) differs from the grid of dynamics "
                                  f"({pd.s.size} points): pass one or the other")
    lim = robot.limits
    pairs = [("max_torque", pd.max_torque, lim.max_torque),
             ("max_joint_speed", pd.max_joint_speed, lim.max_joint_speed)]
    for name, have, want in pairs:
        if have.shape != want.shape or not np.array_equal(have, want):
            raise CpptpValueError(f"dynamics.{name} {have.tolist()} differs from the robot's {want.tolist()}")
    acc_have, acc_want = pd.max_joint_acceleration, lim.max_joint_acceleration
    if (acc_have is None) != (acc_want is None) or (
            acc_have is not None and not np.array_equal(acc_have, cast("NDArray[np.float64]", acc_want))):
        raise CpptpValueError("dynamics.max_joint_acceleration differs from the robot's")
    if not np.array_equal(pd.viscous, robot.friction.viscous * pd.dq):
        raise CpptpValueError("dynamics was projected with another viscous friction than the robot's")
    if not np.array_equal(pd.coulomb, robot.friction.coulomb * motion_sign(pd.dq)):
        raise CpptpValueError("dynamics was projected with another Coulomb friction than the robot's")
    if path is not None:
        q, dq, ddq = path.evaluate(pd.s)
        for name, have, want in (("q", pd.q, q), ("dq", pd.dq, dq), ("ddq", pd.ddq, ddq)):
            if not _same(have, want):
                worst = float(np.max(np.abs(have - want))) if have.shape == want.shape else float("nan")
                raise CpptpValueError(f"dynamics was projected on another path: its {name} differs from the "
                                      f"path's at the grid points by up to {worst:.3g}")
        from .projection import project_at

        picks = np.unique(np.linspace(0, pd.s.size - 1, DYNAMICS_SPOT_CHECKS).round().astype(int))
        spot = project_at(robot, path, pd.s[picks])
        for name in ("a", "b", "c"):
            have, want = getattr(pd, name)[picks], getattr(spot, name)
            if not _same(have, want):
                raise CpptpValueError(f"dynamics was projected with another robot model: its row {name} differs "
                                      f"from {robot.name}'s at s = {pd.s[picks].tolist()} by up to "
                                      f"{float(np.max(np.abs(have - want))):.3g}")
    return pd


@dataclass(frozen=True)
class Settings:
    """The checked DP options of one :func:`solve` call (speeds as given and squared)."""

    levels: int
    energy_weight: float
    x_start: float
    x_end: float
    start_speed: float
    end_speed: float
    tolerance: float

    @property
    def dp_args(self) -> tuple[int, float, float, float, float, float, float]:
        """The trailing arguments of :func:`cpptp.cp.dp_run.run_dp`."""
        return (self.levels, self.energy_weight, self.x_start, self.x_end, self.start_speed,
                self.end_speed, self.tolerance)


def checked_settings(robot: Robot, path: Path, grid: ArrayLike | None, levels: int | None, energy_weight: float,
                      start_speed: float, end_speed: float, tolerance: float,
                      enforcement: LimitEnforcement) -> Settings:
    """Validate :func:`solve`'s arguments (naming each bad one) and resolve the default ``levels``."""
    check_robot("robot", robot)
    check_path("path", path, robot=robot)
    check_path_continuity("path", path)     # also when solve re-uses a projection (dynamics=)
    start_speed, end_speed = _real("start_speed", start_speed), _real("end_speed", end_speed)
    energy_weight = _real("energy_weight", energy_weight)
    if energy_weight < 0:
        raise CpptpValueError(f"energy_weight = {energy_weight!r} must be finite and >= 0")
    if levels is None:
        levels = 0 if energy_weight == 0.0 else DEFAULT_LEVELS
    if not isinstance(levels, (int, np.integer)) or isinstance(levels, (bool, np.bool_)) \
            or levels < 0 or levels == 1:
        raise CpptpValueError(f"levels = {levels!r} must be 0 (time-optimal only) or an integer >= 2")
    levels = int(levels)
    grid_guard(DEFAULT_GRID if grid is None else grid, robot.n_dof, levels)
    if levels == 0 and energy_weight > 0:
        raise CpptpValueError(f"levels = 0 needs energy_weight = 0, got energy_weight = {energy_weight!r}")
    tolerance = _real("tolerance", tolerance)
    if not (MIN_TOLERANCE <= tolerance < 1):
        raise CpptpValueError(f"tolerance = {tolerance!r} must lie in [{MIN_TOLERANCE:g}, 1)")
    x_start = check_speed("start_speed", start_speed)
    x_end = check_speed("end_speed", end_speed)
    if not isinstance(enforcement, LimitEnforcement):
        raise CpptpValueError(f"enforcement = {enforcement!r} must be a LimitEnforcement "
                              f"({', '.join(m.name for m in LimitEnforcement)})")
    return Settings(levels, energy_weight, x_start, x_end, start_speed, end_speed, tolerance)
