"""From a phase-plane profile to times, cost and an exactly sampled trajectory (docs/theory.md §5)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..keywords import checked_keywords
from ..samplers import Samples
from ..trajectory import Trajectory
from .projection import PathDynamics, motion_sign, path_motion

if TYPE_CHECKING:
    from ..paths.base import Path
    from ..robots.base import Robot
    from .result import _Profile


@checked_keywords
class ProfileSampler:
    """Exact motion of a phase-plane profile: ``s(t) = s_i + √x_i τ + u_i τ²/2`` per interval.

    Positions and derivatives come from the path, torques from ``robot.rnea``.

    Parameters
    ----------
    robot : Robot
    path : Path
    s, x : ndarray, shape (N+1,)
        Grid and ``ṡ²`` on it, 1/s².
    u : ndarray, shape (N,)
        ``s̈`` per interval, 1/s².
    t : ndarray, shape (N+1,)
        Times of the grid points, s.
    """

    def __init__(self, robot: Robot, path: Path, s: NDArray[np.float64], x: NDArray[np.float64],
                 u: NDArray[np.float64], t: NDArray[np.float64]) -> None:
        self.robot, self.path = robot, path
        self.s, self.x, self.u, self.t = s, x, u, t
        self.duration = float(t[-1])
        #: Times where ``s̈`` (and so the torque) jumps, s.
        self.breakpoints = t

    def path_state(self, times: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``s, ṡ, s̈`` at ``times`` (shape (K,)), each of shape (K,)."""
        times = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        # A time on a breakpoint belongs to the interval that starts there, except t_e.
        i = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.u.size - 1)
        tau = times - self.t[i]
        sd0 = np.sqrt(self.x[i])
        acc = self.u[i]
        s = np.clip(self.s[i] + sd0 * tau + 0.5 * acc * tau * tau, self.s[i], self.s[i + 1])
        sd = np.maximum(sd0 + acc * tau, 0.0)
        return s, sd, acc

    def sample(self, times: ArrayLike) -> Samples:
        return path_motion(self.robot, self.path, *self.path_state(times))


def interval_accelerations(s: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``u_i = s̈ = (x_{i+1} − x_i) / (2 Δs_i)`` per interval (constant inside it), 1/s², shape (N,)."""
    return np.diff(x) / (2.0 * np.diff(s))


def interval_times(s: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``Δt_i = 2 Δs_i / (sqrt(x_i) + sqrt(x_{i+1}))`` per interval (inf where both are 0), s."""
    ds = np.diff(s)
    den = np.sqrt(x[:-1]) + np.sqrt(x[1:])
    with np.errstate(divide="ignore"):
        dt = np.where(den > 0, 2.0 * ds / np.where(den > 0, den, 1.0), np.inf)
    return dt


def interval_energy(pd: PathDynamics, x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """``e_i``: the mean over both ends of interval ``i`` of ``Σ_k (tau_k / tau_max,k)²`` (eq. 6), shape (N,)."""
    n_int = x.size - 1
    left = pd.torque(np.arange(n_int), x[:-1], u) / pd.max_torque
    right = pd.torque(np.arange(1, n_int + 1), x[1:], u) / pd.max_torque
    return 0.5 * ((left ** 2).sum(axis=1) + (right ** 2).sum(axis=1))


def assemble(robot: Robot, path: Path, pd: PathDynamics, profile: _Profile, energy_weight: float) -> dict[str, Any]:
    """Times, cost and trajectory of a DP profile: the keyword arguments of ``CPResult``.

    ``profile`` carries ``status, message, fail_s, x, mvc, k_lo, k_hi``; only an
    ok one gets times, cost and a :class:`~cpptp.Trajectory`.
    """
    s, x = pd.s, profile.x
    out = dict(status=profile.status, message=profile.message, duration=float("nan"),
               cost=float("nan"), s=s, x=x, u=np.full(s.size - 1, np.nan), t=np.full(s.size, np.nan),
               mvc=profile.mvc, controllable=np.column_stack([profile.k_lo, profile.k_hi]),
               fail_s=profile.fail_s, trajectory=None, dynamics=pd)
    if not profile.status.ok:
        return out
    u = interval_accelerations(s, x)
    dt = interval_times(s, x)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    duration = float(t[-1])
    # the energy only where it is weighed (two torque evaluations over the grid): a
    # time-optimal cost is sum(dt), which sum(dt (1 + 0 e)) is to the last bit
    cost = float(np.sum(dt))
    if energy_weight:
        cost = float(np.sum(dt * (1.0 + energy_weight * interval_energy(pd, x, u))))
    sampler = ProfileSampler(robot, path, s, x, u, t)
    # Grid samples straight from the projection (u of the interval that starts
    # there); eq. (4) equals rnea with friction for ṡ > 0.
    u_at = np.append(u, u[-1])
    sd = np.sqrt(x)[:, None]
    dq = pd.dq * np.abs(motion_sign(pd.dq))
    qdd = dq * u_at[:, None] + pd.ddq * x[:, None]
    # PathDynamics.torque at every grid point, without its gather of every array by index
    tau = pd.a * u_at[:, None] + pd.b * x[:, None] + pd.c + pd.viscous * sd + pd.coulomb
    trajectory = Trajectory(t, pd.q, dq * sd, qdd, tau,
                            source="dp", sampler=sampler, joint_names=robot.joint_names, robot_name=robot.name)
    out.update(message=f"optimal profile found: t_e = {duration:.6g} s", duration=duration,
               cost=cost, u=u, t=t, trajectory=trajectory)
    return out


def profile_trajectory(robot: Robot, path: Path, s: NDArray[np.float64], x: NDArray[np.float64],
                       source: str) -> Trajectory:
    """The exact motion of the phase-plane profile ``x`` on the grid ``s``.

    ``s̈`` is constant on each interval, ``u_i = (x_{i+1} − x_i) / (2 Δs_i)``,
    as in the DP (:class:`cpptp.cp.ProfileSampler`); the samples are at the
    grid times, torques by ``robot.rnea``, friction included.

    Parameters
    ----------
    robot : Robot
    path : Path
        The robot and path the profile belongs to.
    s, x : ndarray, shape (N+1,)
        Grid and ``ṡ²`` on it, 1/s² (no interval with ``ṡ = 0`` at both ends).
    source : str
        ``Trajectory.source``.
    """
    u = interval_accelerations(s, x)
    t = np.concatenate([[0.0], np.cumsum(interval_times(s, x))])
    sampler = ProfileSampler(robot, path, s, x, u, t)
    return Trajectory(t, *sampler.sample(t), source=source, sampler=sampler, joint_names=robot.joint_names,
                      robot_name=robot.name)
