"""The independent reference for jerk-limited profiles (issue 17): Ruckig on a straight joint line.

On a straight joint-space line ``q(s) = q_a + s (q_b − q_a)``, ``s ∈ [0, 1]``, with
only speed, acceleration and jerk limits (torque limits far away), the path
problem is one-dimensional: ``q̇ = Δ ṡ``, ``q̈ = Δ s̈``, ``q⃛ = Δ s⃛``, so each joint
bounds the path derivatives by ``limit_k / |Δ_k|`` and the smallest bound (the
binding joint) is the path's.  Ruckig solves that 1-D rest-to-rest problem
exactly (time-optimal, jerk-limited: up to seven phases of constant jerk).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LineLimits:
    """The path limits of a straight joint line: ``ṡ``, ``s̈``, ``s⃛`` bounds (1/s, 1/s², 1/s³), ``s ∈ [0, 1]``."""

    speed: float
    acceleration: float
    jerk: float


def line_limits(delta, max_joint_speed, max_joint_acceleration, max_joint_jerk) -> LineLimits:
    """The 1-D limits of the line with joint steps ``delta`` (n,): per derivative, the binding joint's."""
    moving = np.abs(np.asarray(delta, dtype=float)) > 0
    d = np.abs(np.asarray(delta, dtype=float))[moving]

    def bound(limit):
        return float(np.min(np.broadcast_to(np.asarray(limit, dtype=float), moving.shape)[moving] / d))

    return LineLimits(bound(max_joint_speed), bound(max_joint_acceleration), bound(max_joint_jerk))


def ruckig_duration(length: float, limits: LineLimits) -> float:
    """Ruckig's time-optimal duration of the rest-to-rest move over ``length`` under ``limits``, s."""
    import ruckig

    otg = ruckig.Ruckig(1)
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [float(length)], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [limits.speed], [limits.acceleration], [limits.jerk]
    trajectory = ruckig.Trajectory(1)
    result = otg.calculate(inp, trajectory)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise RuntimeError(f"Ruckig failed: {result}")
    return float(trajectory.duration)


def seeded_cases(seed: int, count: int):
    """``count`` random (joint steps (n,), speed, acceleration, jerk limits) of a 3-joint line, from ``seed``.

    The limits span the three regimes: the speed limit reached or not, the
    acceleration limit reached or not (jerk-bound profiles).
    """
    rng = np.random.default_rng(seed)
    for _ in range(count):
        delta = rng.uniform(-2.0, 2.0, 3)
        yield (delta, rng.uniform(0.5, 3.0, 3), rng.uniform(2.0, 20.0, 3),
               10.0 ** rng.uniform(1.0, 3.5, 3))
