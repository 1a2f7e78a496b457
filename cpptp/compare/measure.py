"""What :func:`cpptp.compare.compare` measures on every motion, by the same code whatever made it.

Energy (docs/theory.md eq. 8) and control energy at :data:`AUDIT_DT`, the
limit audit at :data:`AUDIT_DT` (with a scene, the clearance too), and the open-loop replay of the motion's
torques through the robot (:func:`cpptp.simulate`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..keywords import checked_keywords
from ..tool_audit import TOOL_JOINT

if TYPE_CHECKING:
    from ..cp import ToolLimits
    from ..robots import Robot
    from ..scene import Scene
    from ..simulate import SimulationResult
    from ..trajectory import Trajectory

__all__ = ["AUDIT_DT", "REPLAY_DT", "REPLAY_DT_FLOOR", "Measurements", "measure", "replay"]

#: Sampling period of the audit and the energy integrals, s.
AUDIT_DT = 1e-3
#: Largest RK4 step of the replay, s.  1 ms: on the seed arm the end error is 3.1e-13 rad
#: at 1 ms and 3.2e-13 rad at 0.1 ms (0.8 s against 6.7 s of replay); the task files' UR5
#: carries rotor inertia, so its fastest joint's time constant is ~0.2 s, not 0.3 ms.
REPLAY_DT = 1e-3
#: The units of the audit's tool checks, for the notes.
TOOL_UNITS = {"tool speed": "m/s", "tool acceleration": "m/s²", "tool angular speed": "rad/s"}
#: Smallest step a diverged replay is retried at, s (a stiffer robot is reported as diverged).
REPLAY_DT_FLOOR = 1e-5


@checked_keywords
@dataclass(frozen=True)
class Measurements:
    """The figures measured on one motion (nan without a motion).

    Attributes
    ----------
    energy : float
        ``∫ Σ |τ_k q̇_k| dt`` (docs/theory.md eq. 8) at :data:`AUDIT_DT`, J.
    control_energy : float
        ``∫ τᵀ τ dt`` at :data:`AUDIT_DT`, Nm² s.
    audit_worst : float
        Largest ``|value| / limit`` over every limit at :data:`AUDIT_DT`.
    replay_error : float
        ``max_k |q_sim,k(t_e) − q_k(t_e)|`` of the open-loop replay, rad.
    clearance : float
        The smallest signed distance between any link and any obstacle (and
        the self-collision pairs) along the motion, m, proved between the
        audit's samples (:meth:`cpptp.scene.Scene.audit`); nan without a scene.
    note : str
        What did not pass: a jump the audit found, a clearance under the
        safety distance, a replay that diverged ("" where all passed).
    """

    energy: float = float("nan")
    control_energy: float = float("nan")
    audit_worst: float = float("nan")
    replay_error: float = float("nan")
    clearance: float = float("nan")
    note: str = ""


@checked_keywords
def replay(robot: Robot, trajectory: Trajectory, replay_dt: float) -> SimulationResult:
    """The open-loop replay at ``replay_dt`` s, or at the smaller step a diverged replay suggests.

    A stiff robot (the UR5 with ``rotor_inertia=None``) diverges under RK4 at
    1 ms; each retry takes the replay's ``suggested_dt``, down to
    :data:`REPLAY_DT_FLOOR`.  Returns the last :class:`cpptp.SimulationResult`
    (``DIVERGED`` if none held).
    """
    from ..simulate import simulate

    sim = simulate(robot, trajectory, dt=replay_dt)
    while not sim.ok and np.isfinite(sim.suggested_dt) and REPLAY_DT_FLOOR <= sim.suggested_dt < replay_dt:
        replay_dt = float(sim.suggested_dt)
        sim = simulate(robot, trajectory, dt=replay_dt)
    return sim


@checked_keywords
def measure(robot: Robot, trajectory: Trajectory | None, replay_dt: float | None,
            tool_limits: ToolLimits | None = None, scene: Scene | None = None,
            safety_distance: float = 0.0, period: float | None = None) -> Measurements:
    """The :class:`Measurements` of ``trajectory`` on ``robot`` (all nan where it is None).

    ``replay_dt`` is the largest RK4 step of the replay, s (None: no replay,
    ``replay_error`` nan; the audit still runs).  ``tool_limits``:
    checked by the audit too (``audit_worst`` covers them), and the note says
    how close the motion comes to each.  ``scene``: the audit checks that
    every link keeps ``safety_distance`` (m) from its obstacles too, and
    ``clearance`` is what it proved.  ``period``: the controller period, s,
    at which the robot's jerk and torque-rate limits are audited (the one
    the method's own status checks; None: continuous time).
    """
    if trajectory is None:
        return Measurements()
    audit = trajectory.audit(robot, dt=AUDIT_DT, tool_limits=tool_limits, scene=scene,
                             safety_distance=safety_distance, period=period)
    sim = None if replay_dt is None else replay(robot, trajectory, replay_dt)
    notes = [f"audit: {c.limit} {c.value:.6g} of {c.bound:.6g} {TOOL_UNITS[c.limit]} (ratio {c.ratio:.6f})"
             for c in audit.checks if c.joint == TOOL_JOINT]
    if not audit.continuous:
        jump = audit.worst_jump()
        notes.append(f"audit: the {jump.quantity} of joint {jump.joint} jumps by {jump.jump:.3g} "
                     f"at t = {jump.time:.6g} s")
    if audit.clearance is not None and not audit.clearance.ok:
        notes.append(f"audit: {audit.clearance.message}")
    if sim is not None and not sim.ok:
        notes.append(f"replay: {sim.message}")
    return Measurements(energy=trajectory.energy(dt=AUDIT_DT), control_energy=trajectory.control_energy(dt=AUDIT_DT),
                        audit_worst=float(audit.worst_ratio), replay_error=float("nan") if sim is None else float(sim.final_position_error),
                        clearance=float("nan") if audit.clearance is None else float(audit.clearance.distance),
                        note="; ".join(notes))
