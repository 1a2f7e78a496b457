"""Initial guesses for the NLP: linear interpolation, via points, or any Trajectory.

A guess gives the duration ``t_e`` (used only where it is free), the state at
any scaled time ``s = t / t_e`` in ``[0, 1]`` and the torque on each interval.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..keywords import checked_keywords
from ..validation import finite_array
from ..errors import CpptpValueError
from ..robots.base import Robot
from .problems import Terms

if TYPE_CHECKING:
    from ..trajectory import Trajectory


@checked_keywords
@dataclass(frozen=True)
class LinearGuess:
    """Joint positions linear in time from start through ``via`` points to goal.

    Speeds are the constant slope of each piece, torques the robot's inverse
    dynamics at zero acceleration (gravity, Coriolis, friction), clipped to
    98 % of the torque limit.

    Attributes
    ----------
    duration : float, optional
        ``t_e`` guess, s, for free-time problems (default: a bang-bang estimate
        from the torque and speed limits, see :func:`duration_estimate`).
    via : tuple of arrays (n,)
        Intermediate joint positions, equally spaced in time.
    """

    duration: float | None = None
    via: tuple[NDArray[np.float64], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", check.positive("LinearGuess duration", self.duration,
                                                            allow_none=True, unit="s"))
        object.__setattr__(self, "via", tuple(finite_array(f"via[{i}]", p, (None,))
                                              for i, p in enumerate(self.via)))


class CarriesMotion(Protocol):
    """A result whose motion can start the OCP: an ``OCPResult``, a ``PtPResult``, a ``CPResult``."""

    @property
    def trajectory(self) -> Trajectory | None: ...


#: What ``guess`` arguments take (:func:`cpptp.ocp.solve`): None (the default linear guess), a
#: :class:`LinearGuess`, a :class:`cpptp.Trajectory`, or a result that carries one.
Guess = Union[LinearGuess, "Trajectory", CarriesMotion, None]


@checked_keywords
def duration_estimate(robot: Robot, points: NDArray[np.float64]) -> float:
    """Rough ``t_e`` for a rest-to-rest motion through ``points`` (m, n).

    Per joint: bang-bang with acceleration ``0.5 τ_max / M_kk`` at the start and
    the speed limit, over the joint's total travel; the slowest joint, +20 %.
    """
    travel = np.abs(np.diff(points, axis=0)).sum(axis=0)
    m = robot.mass_matrix(points[0])
    acc = 0.5 * robot.limits.max_torque / np.maximum(np.diag(m), 1e-12)
    if robot.limits.max_joint_acceleration is not None:
        acc = np.minimum(acc, robot.limits.max_joint_acceleration)
    v = robot.limits.max_joint_speed
    t = np.where(travel > v ** 2 / acc, travel / v + v / acc, 2.0 * np.sqrt(travel / acc))
    return max(1.2 * float(t.max()), 1e-2)


class GuessEvaluator:
    """The guess, resolved for one robot and problem (internal)."""

    def __init__(self, robot: Robot, terms: Terms, guess: Guess) -> None:
        from ..trajectory import Trajectory

        self.robot = robot
        n = robot.n_dof
        if guess is None:
            guess = LinearGuess()
        if not isinstance(guess, (LinearGuess, Trajectory)) and hasattr(guess, "trajectory"):
            # an OCPResult, a PtPResult, a CPResult: anything that carries its motion
            if not isinstance(guess.trajectory, Trajectory):
                raise CpptpValueError(f"guess is a {type(guess).__name__} whose trajectory is "
                                      f"{guess.trajectory!r}, not a Trajectory (a failed or non-finite solve)")
            guess = guess.trajectory
        if isinstance(guess, Trajectory):
            if guess.n_dof != n:
                raise CpptpValueError(f"guess trajectory has {guess.n_dof} joints, robot has {n}")
            self.kind = "trajectory"
            self._traj = guess
            sampler = guess.sampler
            assert sampler is not None              # Trajectory.__post_init__ gives every trajectory one
            self._sampler = sampler
            self.duration = guess.duration
        elif isinstance(guess, LinearGuess):
            self.kind = "linear"
            pts = [terms.x0[:n]] + [self._via(i, p, n) for i, p in enumerate(guess.via)] + [terms.xe[:n]]
            self._points = np.array(pts)
            self._knots = np.linspace(0.0, 1.0, len(pts))
            self.duration = guess.duration if guess.duration is not None else duration_estimate(robot, self._points)
        else:
            raise CpptpValueError(f"guess = {guess!r} must be None, a LinearGuess, a Trajectory or a result "
                                  "with a trajectory attribute (OCPResult, PtPResult, CPResult)")
        if terms.duration is not None:
            self.duration = terms.duration  # a trajectory guess is stretched in time to fit
        self.duration = float(np.clip(self.duration, terms.min_duration, terms.max_duration))

    @staticmethod
    def _via(i: int, p: NDArray[np.float64], n: int) -> NDArray[np.float64]:
        if p.shape != (n,):
            raise CpptpValueError(f"via[{i}] must have shape ({n},), got {p.shape}")
        return p

    def states(self, s: ArrayLike) -> NDArray[np.float64]:
        """Guessed states ``(K, 2n)`` at scaled times ``s (K,)``."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
        if self.kind == "trajectory":
            q, qd, _, _ = self._sampler.sample(s * self._traj.duration)
            return np.hstack([q, qd * self._traj.duration / self.duration])
        n = self.robot.n_dof
        q = np.stack([np.interp(s, self._knots, self._points[:, k]) for k in range(n)], axis=1)
        piece = np.clip(np.searchsorted(self._knots, s, side="right") - 1, 0, len(self._knots) - 2)
        slope = np.diff(self._points, axis=0) / (np.diff(self._knots)[:, None] * self.duration)
        return np.hstack([q, slope[piece]])

    def torques(self, s_mid: NDArray[np.float64]) -> NDArray[np.float64]:
        """Guessed torques ``(K, n)`` on intervals centred at ``s_mid (K,)``."""
        lim = 0.98 * self.robot.limits.max_torque
        if self.kind == "trajectory":
            q, qd, qdd, tau = self._sampler.sample(np.clip(s_mid, 0.0, 1.0) * self._traj.duration)
            stretch = self._traj.duration / self.duration
            if stretch != 1.0:
                # the same path at another pace: speeds scale by the stretch, accelerations by its square
                tau = self.robot.rnea_batch(q, qd * stretch, qdd * stretch ** 2)
        else:
            x = self.states(s_mid)
            n = self.robot.n_dof
            tau = np.array([self.robot.nonlinear_effects(xx[:n], xx[n:]) for xx in x])
        return np.clip(tau, -lim, lim)
