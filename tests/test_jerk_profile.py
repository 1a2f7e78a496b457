"""The jerk-limited profile of cp.solve (``DPOptions.jerk_steps``, cpptp.cp.jerk; issue 17, item 1).

Judged by what does not come from the solver: the audit (continuous time and a 1 kHz
controller) and Ruckig's exact 1-D optimum on straight joint lines with the torques far
away (tests/jerk_reference.py).  Stated tolerance: the NLP's steps are equal, so each
of the S-curve's (up to four) jerk ramps can be lengthened by up to half a step:
``t_e <= t_Ruckig + 2 t_e / N``; and never below Ruckig, the exact optimum.
"""

from __future__ import annotations

import numpy as np
import pytest

from cpptp import Status, cp
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load

from jerk_reference import line_limits, ruckig_duration, seeded_cases

pytest.importorskip("ruckig")
pytest.importorskip("casadi")

PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = np.array([1.2, 0.2, -0.5, -1.2, 0.6, 2.4, -0.4])


def _within_ruckig(duration, reference, steps):
    assert reference * (1 - 1e-9) <= duration <= reference + 2.0 * duration / steps


def test_panda_jerk_limited_line_against_ruckig():
    pytest.importorskip("pinocchio")
    robot = load("panda", max_torque_rate=None)
    steps = 100
    res = cp.solve(robot, JointPath([PANDA_START, PANDA_GOAL]), cp.DPOptions(jerk_steps=steps))
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(robot).ok                       # continuous time: no jump, jerk held
    assert res.trajectory.audit(robot, period=1e-3).ok
    lim = robot.limits
    reference = ruckig_duration(1.0, line_limits(PANDA_GOAL - PANDA_START, lim.max_joint_speed,
                                                 lim.max_joint_acceleration, lim.max_joint_jerk))
    _within_ruckig(res.duration, reference, steps)


def test_panda_with_torque_rate_at_one_kilohertz():
    pytest.importorskip("pinocchio")
    robot = load("panda")
    res = cp.solve(robot, JointPath([PANDA_START, PANDA_GOAL]), cp.DPOptions(period=1e-3, jerk_steps=100))
    assert res.status is Status.OK, res.message
    audit = res.trajectory.audit(robot, period=1e-3)
    assert audit.ok, str(audit)
    lim = robot.limits
    reference = ruckig_duration(1.0, line_limits(PANDA_GOAL - PANDA_START, lim.max_joint_speed,
                                                 lim.max_joint_acceleration, lim.max_joint_jerk))
    assert res.duration >= reference * (1 - 1e-9)               # a further limit cannot make it shorter


@pytest.mark.parametrize("case", range(2))
def test_seeded_lines_against_ruckig(case):
    delta, v, a, j = list(seeded_cases(seed=11, count=2))[case]
    delta, v, a, j = delta[:2], v[:2], a[:2], j[:2]
    robot = Planar2DoF(max_torque=1e9, max_joint_speed=v, max_joint_acceleration=a, max_joint_jerk=j)
    qa = np.array([0.3, -0.2])
    steps = 60
    res = cp.solve(robot, JointPath([qa, qa + delta]), cp.DPOptions(grid=400, jerk_steps=steps))
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(robot).ok
    _within_ruckig(res.duration, ruckig_duration(1.0, line_limits(delta, v, a, j)), steps)
