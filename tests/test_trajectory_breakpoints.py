"""The audit at a sampler's breakpoints: both one-sided limits are checked, whatever dt."""

import numpy as np
import pytest
from scipy.interpolate import PPoly

from cpptp import Trajectory
from cpptp.robots import Planar2DoF

#: Acceleration limit of the test arm, rad/s².
A_MAX = 10.0
#: Where joint 1's acceleration jumps: between two samples at 1 ms and at 0.1 ms.
T_JUMP = 0.25055
#: The excess, the acceleration away from it, and the jerk that joins them, rad/s², rad/s³.
A_PEAK, A_HOLD, JERK = 1.05 * A_MAX, 2.0, 2e4
#: How long the acceleration takes from A_PEAK to A_HOLD (0.425 ms), s.
SPAN = (A_PEAK - A_HOLD) / JERK


class _PiecewiseLinearAcceleration:
    """Joint 1's ``q̈`` linear on each interval between ``breakpoints``; joint 2 rests.

    ``q, q̇`` are its exact antiderivatives (continuous); ``q̈`` may jump at a
    breakpoint.  Intervals are ``[b_i, b_{i+1})``, as for the solvers' samplers.
    """

    def __init__(self, robot, breakpoints, start_values, slopes):
        self.robot = robot
        self.breakpoints = np.asarray(breakpoints, dtype=float)
        self.duration = float(self.breakpoints[-1])
        self.acc = PPoly(np.array([slopes, start_values], dtype=float), self.breakpoints)
        self.speed = self.acc.antiderivative()
        self.position = self.speed.antiderivative()

    def sample(self, t):
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        zeros = np.zeros_like(t)
        q, qd, qdd = (np.column_stack([f(t), zeros]) for f in (self.position, self.speed, self.acc))
        return q, qd, qdd, self.robot.rnea_batch(q, qd, qdd)

    def trajectory(self):
        t = np.linspace(0.0, self.duration, 11)
        return Trajectory(t, *self.sample(t), source="test", sampler=self)


@pytest.fixture
def robot():
    return Planar2DoF(max_torque=1e5, max_joint_acceleration=A_MAX)


def test_audit_finds_a_limit_passed_only_just_after_a_breakpoint(robot):
    # q̈ jumps from A_HOLD to A_PEAK at T_JUMP and falls back within SPAN: over the
    # limit on the right of that breakpoint only, between the samples of any grid
    motion = _PiecewiseLinearAcceleration(robot, [0.0, T_JUMP, T_JUMP + SPAN, 0.5],
                                          [A_HOLD, A_PEAK, A_HOLD], [0.0, -JERK, 0.0])
    tr = motion.trajectory()
    assert np.abs(tr.resample(1e-4).qdd[:, 0]).max() < A_MAX
    assert np.abs(motion.sample(np.nextafter(T_JUMP, 0.0))[2][0, 0]) < A_MAX   # nor the left limit
    for dt in (1e-3, 1e-4, None):
        audit = tr.audit(robot, dt=dt)
        worst = audit.worst()
        assert not audit.ok
        assert (worst.limit, worst.joint) == ("acceleration", 0)
        assert worst.ratio == pytest.approx(A_PEAK / A_MAX, rel=1e-12)
        assert worst.time == T_JUMP                 # the right limit: the breakpoint itself
        assert audit.continuous                     # q and q̇ do not jump there, q̈ does


def test_audit_names_the_left_side_of_a_breakpoint_by_its_time(robot):
    # the mirror image: q̈ rises to A_PEAK just before the breakpoint and drops there
    end = T_JUMP + SPAN
    motion = _PiecewiseLinearAcceleration(robot, [0.0, T_JUMP, end, 0.5],
                                          [A_HOLD, A_HOLD, A_HOLD], [0.0, JERK, 0.0])
    worst = motion.trajectory().audit(robot, dt=1e-3).worst()
    assert worst.ratio == pytest.approx(A_PEAK / A_MAX, rel=1e-9)
    assert worst.time == np.nextafter(end, -np.inf)   # the left limit: one ulp before it


def test_a_sample_that_is_not_finite_fails_the_audit(robot):
    # a replay can diverge between the stored samples; NaN must not slip past the max
    motion = _PiecewiseLinearAcceleration(robot, [0.0, T_JUMP, T_JUMP + SPAN, 0.5],
                                          [A_HOLD, A_HOLD, A_HOLD], [0.0, 0.0, 0.0])
    tr = motion.trajectory()
    assert tr.audit(robot, dt=1e-3).ok
    sample = motion.sample

    def diverged(t):
        q, qd, qdd, tau = sample(t)
        at = np.atleast_1d(t) == T_JUMP
        qdd[at, 1] = np.nan
        return q, qd, qdd, tau

    motion.sample = diverged
    audit = tr.audit(robot, dt=1e-3)
    assert not audit.ok and audit.worst_ratio == np.inf
    assert audit.worst().time == T_JUMP       # where it happened (the recomputed torque: every joint)
