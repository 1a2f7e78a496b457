"""Seeded random continuous-path problems, shared by tests/test_robustness.py and
benchmarks/robustness.py.

Problem ``k`` of a suite is drawn from ``numpy.random.default_rng((suite_seed, k))``:
the seed arm or the UR5, 3–7 random joint waypoints, random torque and speed
limits, with or without an acceleration limit, with or without friction (viscous
and Coulomb), and sometimes a joint range that the path may leave.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load

#: Grids drawn for the quick suite (cheap) and the slow one.
QUICK_GRIDS = (100, 200)
SLOW_GRIDS = (100, 300, 1000)


@dataclass(frozen=True)
class Problem:
    """One random CP problem.

    Attributes
    ----------
    label : str
        Readable description (robot, points, limits) for failure messages.
    robot : cpptp.robots.Robot
    path : cpptp.paths.JointPath
    grid : int
        Number of intervals N.
    frictionless : bool
        No friction at all: toppra solves the same problem.
    has_range : bool
        The robot has a joint range (toppra does not see it).
    """

    label: str
    robot: object
    path: JointPath
    grid: int
    frictionless: bool
    has_range: bool
    start_speed: float = 0.0
    end_speed: float = 0.0

    @property
    def speeds(self) -> dict:
        """``start_speed`` and ``end_speed`` as keyword arguments of ``solve``."""
        return {"start_speed": self.start_speed, "end_speed": self.end_speed}


@lru_cache(maxsize=None)
def _ur5_model(friction: bool, acceleration: bool):
    # no rotor inertia: the suites' cases (and the figures of docs/cp.md measured on them) are the
    # URDF's rigid body with random limits and friction, not the shipped UR5's assumed drives
    kwargs: dict = {"rotor_inertia": None} if friction else {"friction": None, "rotor_inertia": None}
    if not acceleration:
        kwargs["max_joint_acceleration"] = None
    return load("ur5", **kwargs)


def _ur5(rng, friction: bool, acceleration: bool):
    from cpptp.robots.limits import JointLimits

    base = _ur5_model(friction, acceleration)
    n = base.n_dof
    # A PinocchioRobot shares one model; a copy with other limits keeps that model.
    import copy

    robot = copy.copy(base)
    lim = base.limits
    robot.limits = JointLimits.create(
        n, lim.max_torque * rng.uniform(0.6, 1.5, n), lim.max_joint_speed * rng.uniform(0.5, 1.5, n),
        None if lim.max_joint_acceleration is None else lim.max_joint_acceleration * rng.uniform(0.5, 1.5, n),
        lim.lower_position, lim.upper_position)
    return robot


def problem(suite_seed: int, k: int, grids=QUICK_GRIDS) -> Problem:
    """Problem ``k`` of the suite ``suite_seed`` (deterministic)."""
    rng = np.random.default_rng((suite_seed, k))
    friction = bool(rng.random() < 0.4)
    acceleration = bool(rng.random() < 0.5)
    grid = int(rng.choice(grids))
    n_points = int(rng.integers(3, 8))
    has_range = False
    if rng.random() < 0.5:
        # below 1030 Nm gravity alone can be too much for joint 0 somewhere
        kw = dict(max_torque=rng.uniform(800.0, 3000.0, 2), max_joint_speed=rng.uniform(1.0, 6.0, 2))
        if acceleration:
            kw["max_joint_acceleration"] = rng.uniform(3.0, 40.0, 2)
        if friction:
            kw.update(viscous=rng.uniform(0.0, 100.0, 2), coulomb=rng.uniform(0.0, 50.0, 2))
        if rng.random() < 0.2:
            has_range = True
            kw.update(lower_position=-2.5, upper_position=2.5)
        robot = Planar2DoF(**kw)
        points = rng.uniform(-3.0, 3.0, size=(n_points, 2))
        name = "seed arm"
    else:
        robot = _ur5(rng, friction, acceleration)
        points = rng.uniform(-2.0, 2.0, size=(n_points, 6))
        name = "UR5"
    start_speed = end_speed = 0.0
    if rng.random() < 0.15:
        # a path speed of about a joint-speed limit over the path's size: sometimes too fast
        scale = float(robot.limits.max_joint_speed.min()) / float(np.abs(np.diff(points, axis=0)).sum())
        start_speed, end_speed = scale * rng.uniform(0.0, 3.0, 2)
    label = (f"problem {suite_seed}/{k}: {name}, {n_points} points, N = {grid}, "
             f"friction {'on' if friction else 'off'}, acceleration limit {'on' if acceleration else 'off'}"
             f"{', joint range ±2.5' if has_range else ''}"
             f"{f', start/end speed {start_speed:.4g}/{end_speed:.4g}' if start_speed or end_speed else ''}")
    return Problem(label, robot, JointPath(points), grid, not friction, has_range, start_speed, end_speed)


def leaves_range(problem: Problem, samples: int = 20001) -> bool:
    """Whether the path leaves the robot's joint range, by dense sampling (independent of solve)."""
    lim = problem.robot.limits
    if lim.lower_position is None:
        return False
    q = problem.path.q(np.linspace(0.0, 1.0, samples))
    return bool(np.any(q > lim.upper_position + 1e-9) or np.any(q < lim.lower_position - 1e-9))


#: toppra's seidel solver meets its constraints to about this relative tolerance.
TOPPRA_AUDIT_TOLERANCE = 1e-4


def toppra_profile_admissible(problem: Problem, ref) -> bool:
    """Whether toppra's profile ``ref`` (a ToppraResult) meets the limits at the grid points.

    toppra can return a profile whose end speed breaks a joint-speed limit at
    ``s = 1`` (its interpolation scheme does not constrain the last grid
    point); such an answer is no evidence that the problem is feasible.
    """
    from cpptp import Trajectory
    from cpptp.cp import ProfileSampler

    s = np.linspace(0.0, 1.0, problem.grid + 1)
    x = np.maximum(ref.x, 0.0)
    u = np.diff(x) / (2.0 * np.diff(s))
    den = np.sqrt(x[:-1]) + np.sqrt(x[1:])
    if np.any(den <= 0):
        return False
    t = np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s) / den)])
    sampler = ProfileSampler(problem.robot, problem.path, s, x, u, t)
    tr = Trajectory(t, *sampler.sample(t), source="toppra", sampler=sampler)
    return tr.audit(problem.robot, dt=None, tolerance=TOPPRA_AUDIT_TOLERANCE).ok


def with_jerk_limit(robot, factor: float = 20.0):
    """A copy of ``robot`` whose joints' jerk limit is ``factor`` times their acceleration limit
    (10 times their speed limit where they have none), rad/s³: the jerk-limited suites' robots."""
    limited = copy.copy(robot)
    lim = robot.limits
    base = lim.max_joint_acceleration if lim.max_joint_acceleration is not None else 10 * lim.max_joint_speed
    limited.limits = dataclasses.replace(lim, max_joint_jerk=factor * base)
    return limited
