"""The two CP benchmark cases shared by the benchmark scripts."""

from __future__ import annotations

import math

import numpy as np

from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load


def seed_case():
    """Seed arm, straight joint path (−5, −4) → (π/2, 0), no friction."""
    return "seed arm", Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])


def ur5_case():
    """UR5 rigid body (no friction, no rotor inertia) through 5 seeded random joint waypoints.

    The rigid body of the URDF, as when the figures of docs/cp.md were measured
    (before the shipped UR5 had rotor inertia): a DP/toppra case, not the UR5 of the tasks.
    """
    rng = np.random.default_rng(5)
    return "UR5", load("ur5", friction=None, rotor_inertia=None), JointPath(rng.uniform(-2.0, 2.0, size=(5, 6)))


def best_of(fn, repeat: int):
    """Smallest wall time of ``repeat`` calls and the last result."""
    import time

    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out
