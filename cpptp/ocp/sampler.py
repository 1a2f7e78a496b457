"""An honest sampler for piecewise-constant controls.

The NLP's controls are held constant on each interval ``[t_i, t_{i+1})``.
Between the nodes the motion is what the *robot's own* forward dynamics make
of the held torque, not an interpolation: :class:`HeldControlSampler`
integrates the robot's forward dynamics (exact Coulomb ``sign``, no CasADi)
from the node state at ``t_i`` with RK4 substeps of at most ``max_step``, all
intervals side by side through ``robot.forward_dynamics_batch``
(:func:`cpptp.robots.base.forward_dynamics_rows`: row by row through
``forward_dynamics`` where a subclass overrides only that).
So ``Trajectory.audit`` checks the limits between the nodes and
``cpptp.simulate`` replays what the controls really do.

At a node the sampler returns the NLP's node state (the start of the next
interval).  Where a transcription is inaccurate (explicit Euler at coarse
``N``) the integrated end of an interval differs from the next node: the
sampled motion then jumps at the node, by :meth:`HeldControlSampler.node_gaps`.
``t = t_e`` belongs to the last interval (the state its control really
reaches).

With ``torque_rates`` (the OCP with the torque as a state,
``SolverOptions.torque_state``) the control held on each interval is the
torque rate: the torque is ``u_i + ṙ_i (t − t_i)``, linear in time, and the
replay integrates ``(q, q̇, τ)`` (RK4 is exact on the linear torque).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..runge_kutta import STEP_COUNT_SLACK, rk4_step
from ..robots.base import Robot, forward_dynamics_rows

#: ``q, q̇, q̈, τ`` at the sample times, each ``(K, n)``.
Samples = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


@checked_keywords
class HeldControlSampler:
    """Samples ``q, q̇, q̈, τ`` of a zero-order-hold control by RK4 replay from the nodes.

    Parameters
    ----------
    robot : Robot
        The model whose ``forward_dynamics`` defines the motion.
    t_nodes : ndarray, shape (N+1,)
        Node times, s, increasing from 0.
    x_nodes : ndarray, shape (N+1, 2n)
        Node states ``(q, q̇)``.
    u : ndarray, shape (N, n)
        Joint torque held on each interval, Nm (friction included); with
        ``torque_rates``, the torque at each interval's start.
    max_step : float
        Largest RK4 substep, s (default 1 ms).
    torque_rates : ndarray, shape (N, n), optional
        Torque rate held on each interval, Nm/s (None: the torque itself held).

    Attributes
    ----------
    duration : float
        ``t_nodes[-1] − t_nodes[0]``, s.
    breakpoints : ndarray, shape (N+1,)
        The node times, where the torque jumps: a replay that steps exactly
        onto them integrates the held control without a switching error.
    """

    def __init__(self, robot: Robot, t_nodes: ArrayLike, x_nodes: ArrayLike, u: ArrayLike,
                 max_step: float = 1e-3, torque_rates: ArrayLike | None = None) -> None:
        t_nodes = np.asarray(t_nodes, dtype=float)
        x_nodes = np.asarray(x_nodes, dtype=float)
        u = np.asarray(u, dtype=float)
        n = robot.n_dof
        if t_nodes.ndim != 1 or t_nodes.size < 2 or np.any(np.diff(t_nodes) <= 0):
            raise CpptpValueError(f"t_nodes must be increasing with >= 2 entries, got {t_nodes!r}")
        big_n = t_nodes.size - 1
        if x_nodes.shape != (big_n + 1, 2 * n) or u.shape != (big_n, n):
            raise CpptpValueError(f"x_nodes must have shape {(big_n + 1, 2 * n)} and u {(big_n, n)}, "
                                  f"got {x_nodes.shape} and {u.shape}")
        if not (np.isfinite(max_step) and max_step > 0):
            raise CpptpValueError(f"max_step = {max_step!r} must be > 0")
        rates = None if torque_rates is None else np.asarray(torque_rates, dtype=float)
        if rates is not None and rates.shape != u.shape:
            raise CpptpValueError(f"torque_rates must have the shape of u, {u.shape}, got {rates.shape}")
        self.robot, self.t_nodes, self.x_nodes, self.u = robot, t_nodes, x_nodes, u
        self.torque_rates = rates
        self.max_step = float(max_step)
        self.duration = float(t_nodes[-1] - t_nodes[0])
        self.breakpoints = t_nodes
        self._n = n

    def _f(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        """``ẋ = (q̇, q̈)`` of stacked states ``x (L, 2n)`` under torques ``u (L, n)``; with torque rates,
        ``ẋ = (q̇, q̈, τ̇)`` of ``x = (q, q̇, τ) (L, 3n)`` under rates ``u (L, n)``."""
        n = self._n
        if self.torque_rates is None:
            return np.concatenate([x[:, n:], forward_dynamics_rows(self.robot, x[:, :n], x[:, n:], u)], axis=1)
        acc = forward_dynamics_rows(self.robot, x[:, :n], x[:, n:2 * n], x[:, 2 * n:])
        return np.concatenate([x[:, n:2 * n], acc, u], axis=1)

    def torque(self, t: NDArray[np.float64], idx: NDArray[np.intp]) -> NDArray[np.float64]:
        """The torque at times ``t (K,)`` of intervals ``idx (K,)``, ``(K, n)``, Nm."""
        if self.torque_rates is None:
            return self.u[idx]
        return self.u[idx] + self.torque_rates[idx] * (t - self.t_nodes[idx])[:, None]

    def _replay(self, lane: NDArray[np.intp], times: NDArray[np.float64]) -> NDArray[np.float64]:
        """States at ``times`` (K,), each replayed in interval ``lane[j]`` from that interval's node.

        ``(lane, times)`` must be sorted (by interval, then time).  Within an
        interval the replay steps from sample to sample, each span cut into
        the fewest RK4 steps of at most ``max_step``; all intervals take their
        steps side by side, one batched forward dynamics per RK4 stage.
        Returns ``(K, 2n)``.
        """
        count = times.size
        n2 = 2 * self._n
        out = np.empty((count, n2))
        if count == 0:
            return out
        first = np.r_[True, lane[1:] != lane[:-1]]
        span = times - np.where(first, self.t_nodes[lane], np.r_[0.0, times[:-1]])
        steps = np.where(span > 0.0, np.maximum(1, np.ceil(span / self.max_step - STEP_COUNT_SLACK)), 0).astype(int)
        h = span / np.maximum(steps, 1)
        heads = np.flatnonzero(first)              # each interval's first sample ...
        ends = np.r_[heads[1:], count]             # ... and one past its last
        at, left = heads.copy(), steps[heads]      # per interval: the sample it steps toward, steps to go
        x = self.x_nodes[lane[heads]].copy()
        u = self.u[lane[heads]]
        if self.torque_rates is not None:
            # the torque rides along as a state, the rate is the held control
            x = np.hstack([x, u])
            u = self.torque_rates[lane[heads]]
        live = np.arange(heads.size)
        while live.size:
            arrived = live[left[live] == 0]
            while arrived.size:                    # record the samples reached, aim at the next
                out[at[arrived]] = x[arrived, :n2]
                at[arrived] += 1
                arrived = arrived[at[arrived] < ends[arrived]]
                left[arrived] = steps[at[arrived]]
                arrived = arrived[left[arrived] == 0]
            live = live[at[live] < ends[live]]
            if live.size:
                x[live] = rk4_step(self._f, x[live], h[at[live], None], u[live])
                left[live] -= 1
        return out

    def interval(self, t: ArrayLike) -> NDArray[np.intp]:
        """Index of the interval holding each time (``t_e`` in the last one)."""
        idx = np.searchsorted(self.t_nodes, np.asarray(t, dtype=float), side="right") - 1
        return np.clip(idx, 0, self.t_nodes.size - 2)

    def sample(self, t: ArrayLike) -> Samples:
        """``q, q̇, q̈, τ`` at times ``t`` (any order, clipped to ``[0, t_e]``), each ``(K, n)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise CpptpValueError("sample times must be a finite 1-D array")
        n = self._n
        order = np.argsort(t, kind="stable")
        ts = np.clip(t[order], self.t_nodes[0], self.t_nodes[-1])
        idx = self.interval(ts)
        x_sorted = self._replay(idx, ts)
        x_out = np.empty_like(x_sorted)
        x_out[order] = x_sorted
        tau = np.empty((t.size, n))
        tau[order] = self.torque(ts, idx)
        a_out = forward_dynamics_rows(self.robot, x_out[:, :n], x_out[:, n:], tau) if t.size else tau.copy()
        return x_out[:, :n], x_out[:, n:], a_out, tau

    def interval_ends(self) -> NDArray[np.float64]:
        """State reached at the end of each interval from its start node, ``(N, 2n)``."""
        return self._replay(np.arange(self.u.shape[0]), self.t_nodes[1:])

    def sample_one_by_one(self, t: ArrayLike) -> Samples:
        """:meth:`sample` with the scalar ``robot.forward_dynamics``, one sample and interval at a time.

        The replay :meth:`sample` vectorised, step for step the same: the
        reference that tests/test_ocp_sampler.py and benchmarks/bench_audit.py
        compare it with, and the faster one for a single interval and sample
        (the closed loop's plant step, :mod:`cpptp.mpc.closed_loop`).
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        n = self._n
        order = np.argsort(t, kind="stable")
        ts = np.clip(t[order], self.t_nodes[0], self.t_nodes[-1])
        idx = self.interval(ts)

        rates = self.torque_rates

        def f(x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
            if rates is None:
                return np.concatenate([x[n:], self.robot.forward_dynamics(x[:n], x[n:], u)])
            return np.concatenate([x[n:2 * n], self.robot.forward_dynamics(x[:n], x[n:2 * n], x[2 * n:]), u])

        x_out = np.empty((t.size, 2 * n))
        a_out = np.empty((t.size, n))
        current, tc = -1, 0.0
        x = np.empty(2 * n)            # the state; the first sample's interval starts it from its node
        for j, (tt, i) in enumerate(zip(ts, idx)):
            if i != current:
                current, x, tc = i, self.x_nodes[i].copy(), self.t_nodes[i]
                if rates is not None:
                    x = np.concatenate([x, self.u[i]])
            span = tt - tc
            control = self.u[i] if rates is None else rates[i]
            if span > 0.0:
                m = max(1, math.ceil(span / self.max_step - STEP_COUNT_SLACK))
                for _ in range(m):
                    x = rk4_step(f, x, span / m, control)
            tc = tt
            x_out[order[j]] = x[:2 * n]
            torque = self.torque(np.array([tt]), np.array([i]))[0]
            a_out[order[j]] = self.robot.forward_dynamics(x[:n], x[n:2 * n], torque)
        clipped = np.clip(t, self.t_nodes[0], self.t_nodes[-1])
        tau = self.torque(clipped, self.interval(clipped))
        return x_out[:, :n], x_out[:, n:], a_out, tau

    def node_gaps(self) -> NDArray[np.float64]:
        """``|interval end − next node|`` per interval, ``(N, 2n)``: the transcription's replay error."""
        return np.abs(self.interval_ends() - self.x_nodes[1:])
