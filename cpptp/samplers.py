"""How a :class:`cpptp.Trajectory` is evaluated between its samples: the :class:`Sampler` protocol.

Every solver hands its trajectory a sampler that evaluates its own motion
exactly (the DP's ``cpptp.cp.ProfileSampler``, the OCP's and the closed
loop's ``cpptp.ocp.HeldControlSampler``); a trajectory of samples alone (a
loaded file) gets :class:`LinearSampler`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["Samples", "Sampler", "LinearSampler"]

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
