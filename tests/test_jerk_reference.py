"""The jerk-limited reference (tests/jerk_reference.py): Ruckig on straight joint lines, checked three ways.

- Against the closed-form time-optimal rest-to-rest S-curve (written out here): the 1-D
  problem Ruckig solves, on seeded limit sets and lengths of all three regimes.
- Its motion, mapped back onto the joints, audited by cpptp: the binding joint's jerk
  at its limit, every other limit kept, no jump (``audit(period=None)`` ok): the
  audit's rate checks read a jerk-limited motion as Ruckig built it.
- With the jerk limit far away it is the jerk-free optimum: the DP's duration on the
  same line (torque limits far away) within the DP's grid error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cpptp import Trajectory, cp
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF

from jerk_reference import LineLimits, line_limits, ruckig_duration, seeded_cases

ruckig = pytest.importorskip("ruckig")


def s_curve_duration(length: float, lim: LineLimits) -> float:
    """Closed-form duration of the time-optimal rest-to-rest move with symmetric speed, acceleration, jerk limits."""
    v, a, j = lim.speed, lim.acceleration, lim.jerk

    def accel_time(peak):                 # time to reach speed ``peak`` from rest and the distance covered
        t = peak / a + a / j if peak >= a * a / j else 2.0 * math.sqrt(peak / j)
        return t, 0.5 * peak * t          # a symmetric acceleration profile: mean speed peak / 2

    t_acc, d_acc = accel_time(v)
    if 2.0 * d_acc <= length:
        return 2.0 * t_acc + (length - 2.0 * d_acc) / v
    peak = 0.5 * a * (-a / j + math.sqrt((a / j) ** 2 + 4.0 * length / a))   # peak (peak/a + a/j) = length
    if peak < a * a / j:
        peak = (0.5 * length * math.sqrt(j)) ** (2.0 / 3.0)                 # 2 peak sqrt(peak / j) = length
    return 2.0 * accel_time(peak)[0]


def test_ruckig_is_the_closed_form_s_curve():
    regimes = set()
    for delta, v, a, j in seeded_cases(seed=17, count=40):
        lim = line_limits(delta, v, a, j)
        for length in (0.05, 0.3, 1.0):
            expected = s_curve_duration(length, lim)
            assert ruckig_duration(length, lim) == pytest.approx(expected, rel=1e-9)
            reaches_v = 2.0 * (0.5 * lim.speed * (lim.speed / lim.acceleration + lim.acceleration / lim.jerk)) <= length
            regimes.add((reaches_v, lim.acceleration ** 2 / lim.jerk <= lim.speed))
    assert len(regimes) >= 3          # the seeded sets cover the regimes


class RuckigLine:
    """The exact sampler of Ruckig's 1-D motion on the line ``q_a + s Δ``, torques by the robot's inverse dynamics."""

    def __init__(self, robot, qa, delta, lim: LineLimits):
        self.robot, self.qa, self.delta = robot, np.asarray(qa, dtype=float), np.asarray(delta, dtype=float)
        otg, inp = ruckig.Ruckig(1), ruckig.InputParameter(1)
        inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [1.0], [0.0], [0.0]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [lim.speed], [lim.acceleration], [lim.jerk]
        self.trajectory = ruckig.Trajectory(1)
        otg.calculate(inp, self.trajectory)
        self.duration = float(self.trajectory.duration)

    def sample(self, t):
        state = np.array([[x[0] for x in self.trajectory.at_time(float(ti))[:3]] for ti in np.atleast_1d(t)])
        q = self.qa + state[:, :1] * self.delta
        qd, qdd = state[:, 1:2] * self.delta, state[:, 2:3] * self.delta
        return q, qd, qdd, self.robot.rnea_batch(q, qd, qdd)


@pytest.mark.parametrize("case", range(4))
def test_ruckig_motion_passes_the_audit_with_its_jerk_binding(case):
    delta, v, a, j = list(seeded_cases(seed=3, count=4))[case]
    delta = delta[:2]
    robot = Planar2DoF(max_torque=1e9, max_joint_speed=v[:2], max_joint_acceleration=a[:2],
                       max_joint_jerk=j[:2])
    lim = line_limits(delta, v[:2], a[:2], j[:2])
    sampler = RuckigLine(robot, [0.3, -0.2], delta, lim)
    t = np.linspace(0.0, sampler.duration, 50)
    tr = Trajectory(t, *sampler.sample(t), source="ruckig", sampler=sampler)
    audit = tr.audit(robot, dt=1e-4)
    assert audit.ok, str(audit)
    binding = int(np.argmin(j[:2] / np.abs(delta)))
    assert audit.worst("jerk").joint == binding
    assert audit.worst("jerk").ratio == pytest.approx(1.0, abs=1e-6)


def test_ruckig_without_jerk_limit_is_the_dp_optimum():
    for delta, v, a, _ in seeded_cases(seed=5, count=3):
        delta, v, a = delta[:2], v[:2], a[:2]
        robot = Planar2DoF(max_torque=1e9, max_joint_speed=v, max_joint_acceleration=a)
        qa = np.array([0.3, -0.2])
        dp = cp.solve(robot, JointPath([qa, qa + delta]), cp.DPOptions(grid=1000))
        assert dp.ok, dp.message
        jerk_free = ruckig_duration(1.0, line_limits(delta, v, a, 1e12))
        assert dp.duration == pytest.approx(jerk_free, rel=2e-3)        # the DP's grid error at N = 1000
        assert ruckig_duration(1.0, line_limits(delta, v, a, 100.0)) > dp.duration
