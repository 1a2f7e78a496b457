"""Solvers on robots with jerk and torque-rate limits (issue 17, item 1): no motion claims ok that passes one.

cp.solve (and so cpptp.ptp) smooths the DP's motion where it passes one (cpptp.cp.fir); cpptp.ocp
with held torques (``SolverOptions(torque_state=False)``; tests/test_ocp_rates.py has its default)
does not plan with these limits; what they return on a robot that sets them is judged by the
audit's rate checks (recomputed here by ``Trajectory.audit``), and a motion that passes one is
``LIMITS_EXCEEDED`` with the limit, joint and time named.  Where the limits are loose enough
the DP's motion stays as it is.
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


def test_cp_solve_names_a_rate_limit_no_smoothing_meets():
    """A UR5 given a torque-rate limit below its Coulomb friction's step from rest at 1 kHz (7.5 Nm in 1 ms):
    no timing along the path meets it, and the result says which limit, joint and time."""
    pytest.importorskip("pinocchio")
    ur5 = load("ur5", max_torque_rate=2000.0)
    path = JointPath([[0.0, -1.2, 1.0, -1.4, -1.57, 0.0], [0.5, -1.0, 0.8, -1.2, -1.2, 0.4]])
    res = cp.solve(ur5, path, cp.DPOptions(grid=200, period=1e-3))
    assert res.status is Status.LIMITS_EXCEEDED and not res.ok
    audit = res.trajectory.audit(ur5, period=1e-3)
    worst = audit.worst("torque rate")
    assert not audit.ok and worst.ratio > 1
    assert "torque rate limit of joint" in res.message and "at t = " in res.message
    plain = cp.solve(load("ur5"), path, cp.DPOptions(grid=200))
    assert plain.ok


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
    assert not free.trajectory.audit(tight, period=1e-3).ok
    res = cp.solve(tight, path, cp.DPOptions(grid=200, period=1e-3))
    assert res.ok and "moving average" in res.message      # the DP's motion fails: the filtered one is returned
    assert res.trajectory.audit(tight, period=1e-3).ok and res.duration > free.duration


def test_ptp_search_runs_on_jerk_limited_motions(panda):
    """Every evaluation of the search is cp.solve's filtered motion: the search sees the limits, and the motion
    it returns keeps them at 1 kHz (before issue 17's filter, the initial path was INFEASIBLE_INITIAL)."""
    from cpptp import ptp

    variables = ptp.JointSpaceVariables(np.linspace(PANDA_START, PANDA_GOAL, 3), lower=-0.1, upper=0.1)
    res = ptp.solve(panda, variables, options=cp.DPOptions(grid=100, period=1e-3), max_evaluations=3)
    assert res.ok, res.message
    assert "moving average" in res.initial_cp.message
    assert res.trajectory.audit(panda, period=1e-3).ok


def test_ocp_motion_with_held_torques_on_a_jerk_limited_arm_is_limits_exceeded():
    ocp = pytest.importorskip("cpptp.ocp")
    arm = Planar2DoF(max_joint_jerk=1e4)
    res = ocp.solve(arm, ocp.MinimumTime([-5.0, -4.0], [math.pi / 2, 0.0]), ocp.MultipleShooting(40, "rk4"),
                    options=ocp.SolverOptions(torque_state=False))
    assert res.status is Status.LIMITS_EXCEEDED, res.message
    assert "jerk limit" in res.message and "held torques (SolverOptions.torque_state=False) does not plan" in res.message
    assert not res.trajectory.audit(arm, period=1e-3).ok
