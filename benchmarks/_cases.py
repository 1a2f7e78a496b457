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


def issue18_case():
    """Issue 18's UR5 case: the shipped UR5 without friction, a random 5-point joint path in ±1.2 rad (seed 0)."""
    rng = np.random.default_rng(0)
    return "UR5 issue 18", load("ur5", friction=None), JointPath(rng.uniform(-1.2, 1.2, size=(5, 6)))


def seeded_suite(per_robot: int = 20, seed: int = 18, grid: int = 1000):
    """``2 per_robot`` seeded problems ``(name, robot, path, N)`` that toppra solves as they are.

    Problem ``k`` is drawn from ``default_rng((seed, k))``: the seed arm (its own limits, 3–7
    joint points uniform in ±3 rad) for even ``k``, the shipped UR5 without friction (3–7
    points in ±1.2 rad, as issue 18's case) for odd ``k``; no friction, no joint range.
    """
    ur5 = load("ur5", friction=None)
    cases = []
    for k in range(2 * per_robot):
        rng = np.random.default_rng((seed, k))
        points = int(rng.integers(3, 8))
        if k % 2 == 0:
            cases.append((f"seed arm {k}", Planar2DoF(), JointPath(rng.uniform(-3.0, 3.0, size=(points, 2))), grid))
        else:
            cases.append((f"UR5 {k}", ur5, JointPath(rng.uniform(-1.2, 1.2, size=(points, 6))), grid))
    return cases
