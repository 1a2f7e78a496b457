"""Solvers on robots with jerk and torque-rate limits (issue 17, item 1): no motion claims ok that passes one.

cp.solve and cpptp.ptp do not plan with these limits by default (nor cpptp.ocp with held
torques, ``SolverOptions(torque_state=False)``; tests/test_ocp_rates.py has its default); what they return on a
robot that sets them is judged by the audit's rate checks (recomputed here by
``Trajectory.audit``), and a motion that passes one is ``LIMITS_EXCEEDED`` with the
limit, joint and time named.  Where the limits are loose enough the motion stays ok.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cpptp import Status, cp
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load

PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = np.array([1.2, 0.2, -0.5, -1.2, 0.6, 2.4, -0.4])


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("pinocchio")
    return load("panda")


def test_cp_solve_on_the_panda_names_the_rate_limit(panda):
    path = JointPath([PANDA_START, PANDA_GOAL])
    res = cp.solve(panda, path)
    assert res.status is Status.LIMITS_EXCEEDED and not res.ok
    assert "jerk limit of joint 0 ('panda_joint1')" in res.message and "continuous time" in res.message
    assert res.trajectory is not None and res.duration == pytest.approx(0.7898, abs=5e-4)
    assert not res.trajectory.audit(panda).ok
    at_1khz = cp.solve(panda, path, cp.DPOptions(period=1e-3))
    assert at_1khz.status is Status.LIMITS_EXCEEDED
    audit = at_1khz.trajectory.audit(panda, period=1e-3)
    worst = max((c for c in audit.checks if c.limit in ("jerk", "torque rate")), key=lambda c: c.ratio)
    assert f"{worst.limit} limit of joint {worst.joint}" in at_1khz.message
    assert f"{worst.ratio:.4g} x the limit" in at_1khz.message and "0.001 s" in at_1khz.message
    # every other limit holds: the audit's only failures are the rate checks
    assert all(c.ratio <= 1 + 1e-6 for c in audit.checks if c.limit not in ("jerk", "torque rate"))
    plain = cp.solve(load("panda", max_joint_jerk=None, max_torque_rate=None), path)
    assert plain.ok and plain.duration == at_1khz.duration


def test_loose_rate_limits_keep_the_dp_motion_ok():
    path = JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])
    free = cp.solve(Planar2DoF(), path, cp.DPOptions(grid=200))
    assert free.ok
    # the largest step the DP's motion makes in 1 ms, measured here: limits just above it pass
    tr = free.trajectory
    audit = tr.audit(Planar2DoF(max_joint_jerk=1.0, max_torque_rate=1.0), period=1e-3)
    jerk = np.array([abs(c.value) for c in audit.checks if c.limit == "jerk"])
    rate = np.array([abs(c.value) for c in audit.checks if c.limit == "torque rate"])
    loose = Planar2DoF(max_joint_jerk=1.01 * jerk, max_torque_rate=1.01 * rate)
    res = cp.solve(loose, path, cp.DPOptions(grid=200, period=1e-3))
    assert res.ok, res.message
    assert res.trajectory.audit(loose, period=1e-3).ok
    tight = Planar2DoF(max_joint_jerk=0.99 * jerk, max_torque_rate=1.01 * rate)
    res = cp.solve(tight, path, cp.DPOptions(grid=200, period=1e-3))
    assert res.status is Status.LIMITS_EXCEEDED and "jerk limit" in res.message


def test_ptp_search_sees_the_rate_limits_as_infeasible(panda):
    from cpptp import ptp

    variables = ptp.JointSpaceVariables(np.linspace(PANDA_START, PANDA_GOAL, 3), lower=-0.1, upper=0.1)
    res = ptp.solve(panda, variables, options=cp.DPOptions(grid=100), max_evaluations=3)
    assert not res.ok and res.status is Status.INFEASIBLE_INITIAL
    assert "jerk limit" in res.initial_cp.message


def test_ocp_motion_with_held_torques_on_a_jerk_limited_arm_is_limits_exceeded():
    ocp = pytest.importorskip("cpptp.ocp")
    arm = Planar2DoF(max_joint_jerk=1e4)
    res = ocp.solve(arm, ocp.MinimumTime([-5.0, -4.0], [math.pi / 2, 0.0]), ocp.MultipleShooting(40, "rk4"),
                    options=ocp.SolverOptions(torque_state=False))
    assert res.status is Status.LIMITS_EXCEEDED, res.message
    assert "jerk limit" in res.message and "held torques (SolverOptions.torque_state=False) does not plan" in res.message
    assert not res.trajectory.audit(arm, period=1e-3).ok
