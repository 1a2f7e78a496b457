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


def test_ptp_motion_on_the_panda_passes_at_one_kilohertz():
    """Issue 17: PtP motions on the Panda keep its jerk and torque rate (the search runs the NLP per path)."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("nlopt")
    from cpptp import ptp

    robot = load("panda")
    variables = ptp.JointSpaceVariables(np.linspace(PANDA_START, PANDA_GOAL, 3), lower=-0.1, upper=0.1)
    res = ptp.solve(robot, variables, options=cp.DPOptions(grid=100, period=1e-3, jerk_steps=40),
                    max_evaluations=6, final_grid=None)
    assert res.ok, res.message
    audit = res.trajectory.audit(robot, period=1e-3)
    assert audit.ok, str(audit)
    assert res.duration <= res.initial_duration


@pytest.mark.slow
def test_seeded_robustness_problems_with_jerk_limits():
    """Seeded problems of the robustness suite (random robots, paths, friction, boundary speeds) given a jerk
    limit of 20 x their acceleration limit (10 rad/s³ x their speed limit without one): every motion
    cp.solve calls ok passes the 1 kHz audit, jerk included; the others name their status (at 40 steps,
    problems 0 and 4 end NOT_CONVERGED after IPOPT's 3000 iterations, 5 INFEASIBLE_POSITION)."""

    from robustness_cases import problem, with_jerk_limit

    solved = 0
    for k in range(6):
        case = problem(17, k)
        robot = with_jerk_limit(case.robot)
        res = cp.solve(robot, case.path, cp.DPOptions(grid=case.grid, period=1e-3, jerk_steps=40), **case.speeds)
        if res.ok:
            solved += 1
            audit = res.trajectory.audit(robot, period=1e-3)
            assert audit.ok, f"{case.label}: {audit}"
        else:
            assert res.message, case.label
    assert solved >= 3


def test_boundary_speeds_carry_over():
    robot = Planar2DoF(max_joint_jerk=200.0)
    path = JointPath([[-5.0, -4.0], [np.pi / 2, 0.0]])
    res = cp.solve(robot, path, cp.DPOptions(period=1e-3, jerk_steps=60), start_speed=0.1, end_speed=0.05)
    assert res.status is Status.OK, res.message
    tr = res.trajectory
    _, dq, _ = path.evaluate(np.array([0.0, 1.0]))
    np.testing.assert_allclose(tr.qd[[0, -1]], dq * np.array([[0.1], [0.05]]), rtol=1e-9, atol=1e-12)
    assert tr.audit(robot, period=1e-3).ok
