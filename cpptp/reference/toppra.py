"""toppra as an independent reference for the DP (test extra; imported lazily).

toppra's "interpolation" discretisation imposes the constraints at both ends
of every interval, as cpptp's DP does; its "collocation" scheme imposes them
at the left end only (and may overshoot between grid points).

:func:`toppra_solve` answers with a :class:`ToppraResult`, which speaks the
result protocol of :mod:`cpptp.result` (``status``, ``ok``, ``message``,
``solver_status``, ``duration``, ``cost``, ``trajectory``, ``timing``).
"""

from __future__ import annotations

import enum
import functools
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..cp.profile import profile_trajectory
from ..keywords import checked_keywords
from ..paths.base import Path
from ..result import Timing
from ..robots.base import Robot
from ..status import Status
from ..trajectory import Trajectory


class Scheme(enum.Enum):
    """toppra's discretisation of the constraints."""

    INTERPOLATION = "interpolation"
    COLLOCATION = "collocation"


@checked_keywords
@dataclass(frozen=True, eq=False)
class ToppraResult:
    """A toppra solve on a cpptp grid.

    Attributes
    ----------
    status : cpptp.Status
        ``OK`` (a parameterization from the start to the end speed),
        ``INFEASIBLE`` (toppra: not controllable, no admissible profile
        reaches the end speed from the start speed) or ``NUMERICAL_FAILURE``
        (any other return code, or non-finite grid speeds).
    message : str
        toppra's return code in words (and ``t_e`` when ok).
    solver_status : str
        The name of toppra's ``ParameterizationReturnCode`` (``"Ok"``,
        ``"FailUncontrollable"``, ``"ErrForwardPassFail"``, ...).
    duration : float
        ``Σ 2 Δs / (ṡ_i + ṡ_{i+1})`` from toppra's grid speeds (the same
        formula as the DP), s; ``nan`` unless ok.
    cost : float
        toppra minimises time: eq. (6) with ``k_E = 0``, i.e. ``duration``, s
        (``nan`` unless ok).
    x : ndarray, shape (N+1,)
        toppra's ``ṡ²`` on the grid, 1/s² (``nan`` where it has none).
    s : ndarray, shape (N+1,)
        The grid.
    timing : cpptp.Timing
        ``setup``: the grid, toppra's constraint objects and its ``TOPPRA``
        instance, whose solver wrapper evaluates the constraint coefficients
        at every grid point; ``solve``: ``compute_parameterization``
        (controllable sets and forward pass); ``total``: the whole call;
        ``build`` is 0 (nothing is reused between calls).  Building
        :attr:`trajectory` is not included.
    """

    status: Status
    message: str
    solver_status: str
    duration: float
    cost: float
    x: NDArray[np.float64]
    s: NDArray[np.float64]
    timing: Timing
    #: robot and path of the solve, for :attr:`trajectory` (None unless ok)
    _motion: tuple[Robot, Path] | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.status.ok

    @functools.cached_property
    def trajectory(self) -> Trajectory | None:
        """toppra's profile as a motion (:func:`profile_trajectory`), built on first use; None unless ok.

        It is cpptp's exact sampling of toppra's grid speeds: between grid
        points toppra imposes no limit, so an audit may find excesses there
        (of order ``Δs²``; with :attr:`Scheme.COLLOCATION` at the right ends too).
        """
        if self._motion is None:
            return None
        robot, path = self._motion
        return profile_trajectory(robot, path, self.s, self.x, "toppra")


def _toppra_path(path: Path) -> Any:
    """``path`` as a toppra ``AbstractGeometricPath`` on ``s ∈ [0, 1]``."""
    import toppra

    class _Wrapped(toppra.interpolator.AbstractGeometricPath):
        def __call__(self, ss: ArrayLike, order: int = 0) -> NDArray[np.float64]:
            arr = np.atleast_1d(np.asarray(ss, dtype=float))
            out = path.evaluate(arr)[order]
            return out if np.ndim(ss) else out[0]

        @property
        def dof(self) -> int:
            return path.n_dof

        @property
        def path_interval(self) -> NDArray[np.float64]:
            return np.array([0.0, 1.0])

    return _Wrapped()


@checked_keywords
def toppra_constraints(robot: Robot, scheme: Scheme = Scheme.INTERPOLATION) -> list[Any]:
    """toppra's torque (Coulomb friction as its ``fs_coef``) and speed constraints for ``robot``.

    Viscous friction has no place in toppra's torque constraint; a robot with
    viscous friction is refused rather than silently compared on another problem.

    Returns
    -------
    list of toppra constraints
        ``JointTorqueConstraint``, ``JointVelocityConstraint`` and, where the
        robot has acceleration limits, ``JointAccelerationConstraint``.
    """
    import toppra.constraint as tc

    if robot.friction.viscous.any():
        raise ValueError("toppra's JointTorqueConstraint has no viscous friction term")
    kind = (tc.DiscretizationType.Interpolation if scheme is Scheme.INTERPOLATION
            else tc.DiscretizationType.Collocation)
    tau = robot.limits.max_torque
    rigid = robot.rnea_rigid
    torque = tc.JointTorqueConstraint(lambda q, v, a: rigid(q, v, a), np.column_stack([-tau, tau]),
                                      robot.friction.coulomb.copy(), discretization_scheme=kind)
    vmax = robot.limits.max_joint_speed
    cons = [torque, tc.JointVelocityConstraint(np.column_stack([-vmax, vmax]))]
    if robot.limits.max_joint_acceleration is not None:
        amax = robot.limits.max_joint_acceleration
        cons.append(tc.JointAccelerationConstraint(np.column_stack([-amax, amax]),
                                                   discretization_scheme=kind))
    return cons


@checked_keywords
def toppra_solve(robot: Robot, path: Path, grid: ArrayLike, scheme: Scheme = Scheme.INTERPOLATION,
                 start_speed: float = 0.0, end_speed: float = 0.0) -> ToppraResult:
    """Solve the time-optimal problem with toppra (seidel solver) on the same grid.

    An uncontrollable instance (``Status.INFEASIBLE``) or a failed forward
    pass (``Status.NUMERICAL_FAILURE``) is a result with that status, not an
    exception.

    Parameters
    ----------
    robot : cpptp.robots.Robot
        Without viscous friction (see :func:`toppra_constraints`).
    path : cpptp.paths.Path
    grid : int or array_like
        As for :func:`cpptp.cp.solve`: ``N`` uniform intervals or the grid points.
    scheme : Scheme
        toppra's discretisation of the constraints.
    start_speed, end_speed : float
        Path speed ``ṡ`` at ``s = 0`` and ``s = 1``, 1/s.

    Returns
    -------
    ToppraResult
    """
    import toppra.algorithm as ta
    from toppra.algorithm.algorithm import ParameterizationReturnCode as Code

    from ..cp.projection import make_grid

    t0 = time.perf_counter()
    s = make_grid(grid)
    inst = ta.TOPPRA(toppra_constraints(robot, scheme), _toppra_path(path), gridpoints=s,
                     solver_wrapper="seidel")
    t1 = time.perf_counter()
    _, sd, _, _ = inst.compute_parameterization(start_speed, end_speed, return_data=True)
    t2 = time.perf_counter()
    code = inst.problem_data.return_code
    status = {Code.Ok: Status.OK, Code.FailUncontrollable: Status.INFEASIBLE}.get(code, Status.NUMERICAL_FAILURE)
    x = np.full(s.size, np.nan) if sd is None else np.asarray(sd, dtype=float) ** 2
    if status.ok and not np.all(np.isfinite(x)):
        status = Status.NUMERICAL_FAILURE
    nan = float("nan")
    if not status.ok:
        return ToppraResult(status=status, message=f"toppra: {code.value}", solver_status=code.name, duration=nan,
                            cost=nan, x=x, s=s,
                            timing=Timing(setup=t1 - t0, solve=t2 - t1, total=time.perf_counter() - t0))
    sd = np.sqrt(x)
    duration = float(np.sum(2.0 * np.diff(s) / (sd[:-1] + sd[1:])))
    return ToppraResult(status=status, message=f"toppra: {code.value}: t_e = {duration:.6g} s",
                        solver_status=code.name, duration=duration, cost=duration, x=x, s=s,
                        timing=Timing(setup=t1 - t0, solve=t2 - t1, total=time.perf_counter() - t0),
                        _motion=(robot, path))
