"""The clearance of a sampled motion: :func:`audit_clearance` (a :class:`~cpptp.trajectory.Trajectory` in a scene).

The motion is sampled every ``dt`` (and at its end) through its own sampler,
and the interval bound of :mod:`cpptp.scene.bound` runs in time: between two
samples ``|q̇_k|`` is bounded by ``max(|q̇_k(t_a)|, |q̇_k(t_b)|) + h/2 ·
max(|q̈_k(t_a)|, |q̈_k(t_b)|)`` and by the chord ``|q_k(t_b) − q_k(t_a)| / h``
(whichever is larger): exact where ``|q̈|`` is largest at a sample end, as for
the DP's piecewise-constant path accelerations, an estimate elsewhere.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..keywords import checked_keywords
from ..trajectory import Trajectory
from ..validation import instance, integer, nonnegative, positive
from .bound import refine
from .obstacles import SceneError
from .scene import DEFAULT_TOLERANCE, Clearance, Scene, clearance_result

__all__ = ["audit_clearance"]


@checked_keywords
def audit_clearance(trajectory: Trajectory, robot: object, scene: Scene, dt: float = 1e-3,
                    safety_distance: float = 0.0, tolerance: float = DEFAULT_TOLERANCE,
                    max_samples: int = 1_000_000) -> Clearance:
    """Whether every link keeps ``safety_distance`` (m) from every obstacle (and itself) along ``trajectory``.

    Parameters
    ----------
    trajectory : cpptp.Trajectory
        The motion.
    robot : PinocchioRobot
        The robot it moves.
    scene : Scene
        The cell.
    dt : float
        Sampling period, s (> 0); refined between samples where the bound needs it.
    safety_distance, tolerance, max_samples
        As :meth:`Scene.check_path` (``Clearance.s`` is a time, s, here).

    Returns
    -------
    Clearance
        ``status`` ``CONSTRAINT_VIOLATED`` names the pair, the time and the depth.
    """
    trajectory = instance("trajectory", trajectory, Trajectory, "a cpptp.Trajectory", error=SceneError)
    scene = instance("scene", scene, Scene, "a cpptp.scene.Scene", error=SceneError)
    step = positive("dt", dt, unit="s")
    safety = nonnegative("safety_distance", safety_distance, unit="m")
    tol = positive("tolerance", tolerance, unit="m")
    budget = integer("max_samples", max_samples, lower=2)
    cell = scene.cell(robot)
    if trajectory.n_dof != cell.model.nq:
        raise SceneError(f"trajectory has {trajectory.n_dof} joints, robot {cell.model.nq}")
    duration = trajectory.duration
    times = np.unique(np.concatenate((np.arange(0.0, duration, step), trajectory.t, [duration])))
    sampler = trajectory.sampler
    assert sampler is not None

    def configurations(t: NDArray[np.float64]) -> NDArray[np.float64]:
        return sampler.sample(t)[0]

    def speeds(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
        qa, qda, qdda, _ = sampler.sample(a)
        qb, qdb, qddb, _ = sampler.sample(b)
        h = (b - a)[:, None]
        bound = np.maximum(np.abs(qda), np.abs(qdb)) + 0.5 * h * np.maximum(np.abs(qdda), np.abs(qddb))
        return np.maximum(bound, np.abs(qb - qa) / h)

    found = refine(lambda t: cell.distances(configurations(t)), speeds, cell.pair_bounds, times, tol, safety,
                   budget)
    return clearance_result(found, cell, safety, tol, "t")
