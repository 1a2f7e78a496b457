"""The clearance of a sampled motion: :func:`audit_clearance` (a :class:`~cpptp.trajectory.Trajectory` in a scene).

The work is :meth:`cpptp.scene.Scene.audit`'s; this is its function form.

The motion is sampled every ``dt`` (and at its end) through its own sampler,
and the interval bound of :mod:`cpptp.scene.bound` runs in time: between two
samples ``|q̇_k|`` is bounded by ``max(|q̇_k(t_a)|, |q̇_k(t_b)|) + h/2 ·
max(|q̈_k(t_a)|, |q̈_k(t_b)|)`` and by the chord ``|q_k(t_b) − q_k(t_a)| / h``
(whichever is larger).  That is a proof where ``|q̈_k|`` is largest at an end
of each interval; where it peaks inside one, the speed bound misses by at
most ``h²/8`` times the jerk, so at ``dt = 1 ms`` it is an estimate whose
error is far below the distances' tolerance for any motion a drive follows.
"""

from __future__ import annotations

from ..keywords import checked_keywords
from ..trajectory import Trajectory
from ..validation import instance
from .obstacles import SceneError
from .scene import DEFAULT_TOLERANCE, Clearance, Scene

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
    scene = instance("scene", scene, Scene, "a cpptp.scene.Scene", error=SceneError)
    return scene.audit(trajectory, robot, dt=dt, safety_distance=safety_distance, tolerance=tolerance,
                       max_samples=max_samples)
