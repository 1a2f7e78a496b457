"""The audit's jerk and torque-rate checks (issue 17, item 3), against independent computations.

- The issue's Panda finding: the DP's time-optimal motion sampled at 1 ms, differenced
  by the test itself (1.45 x the jerk limit, 7.8 x the torque rate); the audit at
  ``period=1e-3`` finds at least as much (every phase, and the steps from and to rest),
  and agrees with a dense scan of the phases done here.
- A smooth analytic motion (a degree-7 smoothstep, zero acceleration and jerk at both
  ends): the continuous-time jerk against the closed-form derivative, the torque rate
  against central differences of the robot's inverse dynamics, the windowed rate at a
  period against the closed form over a dense set of phases.
"""

from __future__ import annotations

import numpy as np
import pytest

from cpptp import Trajectory, cp
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load

pytest.importorskip("pinocchio")

PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = np.array([1.2, 0.2, -0.5, -1.2, 0.6, 2.4, -0.4])
PERIOD = 1e-3


@pytest.fixture(scope="module")
def panda_motion():
    """The issue's motion: ``cp.solve`` on the Panda's straight joint line (the DP ignores jerk)."""
    plain = load("panda", max_joint_jerk=None, max_torque_rate=None)
    res = cp.solve(plain, JointPath([PANDA_START, PANDA_GOAL]))
    assert res.ok, res.message
    return res


def _windowed_scan(tr: Trajectory, f, period: float, phases: int):
    """Max over joints' ``|f(t+T) − f(t)| / T`` on ``phases`` evenly spaced phases, rest outside ``[0, t_e]``."""
    t_end = tr.t[-1]
    zero = np.zeros((1, tr.n_dof))
    rest0, rest1 = f(tr.q[:1], zero, zero)[0], f(tr.q[-1:], zero, zero)[0]
    best = np.zeros(tr.n_dof)
    for phase in np.arange(phases) * period / phases:
        grid = phase - period + period * np.arange(int(np.ceil(t_end / period)) + 3)
        inside = (grid >= 0) & (grid <= t_end)
        vals = np.empty((grid.size, tr.n_dof))
        vals[inside] = f(*tr.sampler.sample(grid[inside])[:3])
        vals[grid < 0], vals[grid > t_end] = rest0, rest1
        best = np.maximum(best, np.abs(np.diff(vals, axis=0)).max(axis=0) / period)
    return best


def test_panda_finding_at_one_millisecond(panda_motion):
    panda = load("panda")
    tr = panda_motion.trajectory
    assert panda_motion.duration == pytest.approx(0.7898, abs=5e-4)
    lim = panda.limits
    # the figures: the 1 ms samples differenced, inside the motion
    fine = tr.resample(PERIOD)
    inside = fine.t <= tr.duration          # resample holds the end at rest after t_e: that step comes below
    fine = type(fine)(fine.t[inside], fine.q[inside], fine.qd[inside], fine.qdd[inside], fine.tau[inside])
    jerk = np.abs(np.diff(fine.qdd, axis=0)) / np.diff(fine.t)[:, None] / lim.max_joint_jerk
    tau = panda.rnea_batch(fine.q, fine.qd, fine.qdd)
    rate = np.abs(np.diff(tau, axis=0)) / np.diff(fine.t)[:, None] / lim.max_torque_rate
    assert jerk.max() == pytest.approx(1.45, abs=0.01) and int(jerk.max(axis=0).argmax()) == 1
    assert rate.max() == pytest.approx(7.8, abs=0.05) and np.all(rate.max(axis=0)[:3] > 7.0)

    audit = tr.audit(panda, period=PERIOD)
    assert not audit.ok and audit.period == PERIOD
    jerk_checks = [c for c in audit.checks if c.limit == "jerk"]
    rate_checks = [c for c in audit.checks if c.limit == "torque rate"]
    assert [c.joint for c in jerk_checks] == list(range(7)) == [c.joint for c in rate_checks]
    # at least what the 1 ms grid shows, and the steps from and to rest: q̈(0)/T and q̈(t_e)/T
    steps = np.maximum(np.abs(fine.qdd[0]), np.abs(fine.qdd[-1])) / PERIOD / lim.max_joint_jerk
    for c in jerk_checks:
        assert c.ratio >= max(jerk[:, c.joint].max(), steps[c.joint]) * (1 - 1e-9)
    # and what a dense scan of the phases (every 10 µs) finds, within what it misses between them
    dense_jerk = _windowed_scan(tr, lambda q, qd, qdd: qdd, PERIOD, 100) / lim.max_joint_jerk
    dense_rate = _windowed_scan(tr, panda.rnea_batch, PERIOD, 100) / lim.max_torque_rate
    for checks, dense in ((jerk_checks, dense_jerk), (rate_checks, dense_rate)):
        got = np.array([c.ratio for c in checks])
        # (the smooth part between windows is sampled every 1 ms, as every audit check is)
        assert np.all(got >= dense * (1 - 1e-4)) and np.all(got <= dense * 1.02)
    assert audit.worst("jerk").ratio == pytest.approx(2.0, rel=1e-6)       # 7.5 rad/s² to rest in 1 ms
    # in continuous time every jump of q̈ is an infinite jerk
    continuous = tr.audit(panda)
    assert not continuous.ok and np.isinf(continuous.worst("jerk").ratio)
    assert np.isinf(continuous.worst("torque rate").ratio)
    # limits switched off: no such checks
    plain = tr.audit(load("panda", max_joint_jerk=None, max_torque_rate=None), period=PERIOD)
    assert plain.ok and not [c for c in plain.checks if c.limit in ("jerk", "torque rate")]


class SmoothStep:
    """``q(t) = q0 + Δ p(t / t_e)``, ``p(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷``: rest, zero q̈ and zero jerk at both ends."""

    def __init__(self, robot, q0, delta, duration):
        self.robot, self.q0, self.delta, self.duration = robot, np.asarray(q0), np.asarray(delta), duration
        self.p = np.polynomial.Polynomial([0, 0, 0, 0, 35, -84, 70, -20])

    def derivative(self, t, order):
        x = np.clip(np.asarray(t, dtype=float) / self.duration, 0.0, 1.0)
        return self.p.deriv(order)(x)[:, None] * self.delta / self.duration ** order

    def sample(self, t):
        q = self.q0 + self.derivative(t, 0)
        qd, qdd = self.derivative(t, 1), self.derivative(t, 2)
        return q, qd, qdd, self.robot.rnea_batch(q, qd, qdd)


def _smooth_motion(robot):
    sampler = SmoothStep(robot, [-1.0, 0.5], [1.5, -1.0], 0.8)
    t = np.linspace(0.0, 0.8, 41)
    return sampler, Trajectory(t, *sampler.sample(t), source="smoothstep", sampler=sampler)


def test_continuous_rates_of_an_analytic_motion():
    robot = Planar2DoF(viscous=3.0, max_joint_jerk=[500.0, 400.0], max_torque_rate=[2e4, 1e4])
    sampler, tr = _smooth_motion(robot)
    audit = tr.audit(robot, dt=1e-3)
    grid = np.linspace(0.0, 0.8, 801)
    exact_jerk = sampler.derivative(grid, 3)
    for c in (c for c in audit.checks if c.limit == "jerk"):
        k = c.joint
        # the audit's derivative is the mean over a step of 1 µs: ~1e-5 from the closed form
        assert c.value == pytest.approx(sampler.derivative([c.time], 3)[0, k], rel=1e-4)
        assert abs(c.value) == pytest.approx(np.abs(exact_jerk[:, k]).max(), rel=1e-4)
        assert c.ratio == pytest.approx(abs(c.value) / robot.limits.max_joint_jerk[k])
    h = 1e-5
    tau = lambda t: sampler.sample(np.asarray(t))[3]     # noqa: E731
    central = (tau(grid[1:-1] + h) - tau(grid[1:-1] - h)) / (2 * h)
    for c in (c for c in audit.checks if c.limit == "torque rate"):
        k = c.joint
        at = (tau([c.time + h]) - tau([c.time - h]))[0, k] / (2 * h) if 0 < c.time < 0.8 else None
        if at is not None:
            assert c.value == pytest.approx(at, rel=1e-5)
        assert abs(c.value) == pytest.approx(np.abs(central[:, k]).max(), rel=1e-4)
    worst = max(np.abs(exact_jerk).max(axis=0) / robot.limits.max_joint_jerk)
    assert (audit.worst("jerk").ratio > 1) == (worst > 1)


def test_windowed_rates_of_an_analytic_motion():
    robot = Planar2DoF(max_joint_jerk=[500.0, 400.0], max_torque_rate=[2e4, 1e4])
    sampler, tr = _smooth_motion(robot)
    period = 4e-3
    audit = tr.audit(robot, dt=1e-3, period=period)
    dense = _windowed_scan(tr, lambda q, qd, qdd: qdd, period, 200)
    got = np.array([abs(c.value) for c in audit.checks if c.limit == "jerk"])
    np.testing.assert_allclose(got, dense, rtol=1e-3)
    # over a period the jerk is averaged: never above the continuous-time peak
    assert np.all(got <= np.abs(sampler.derivative(np.linspace(0, 0.8, 8001), 3)).max(axis=0) * (1 + 1e-9))


def test_coulomb_friction_steps_the_torque():
    # a light arm without gravity: its inertial torque rate is ~300 Nm/s, far below r / T
    light = dict(b1=2.0, b2=0.5, b3=0.235, b4=0.25, b5=1.225, g1=0.0, g2=0.0)
    robot = Planar2DoF(**light, coulomb=[5.0, 0.0], max_torque_rate=1e9)
    _, tr = _smooth_motion(robot)
    continuous = tr.audit(robot)
    rate = {c.joint: c for c in continuous.checks if c.limit == "torque rate"}
    assert np.isinf(rate[0].ratio) and np.isfinite(rate[1].ratio)   # joint 0 starts moving: its friction steps
    windowed = tr.audit(robot, period=PERIOD)
    rate = {c.joint: c for c in windowed.checks if c.limit == "torque rate"}
    assert rate[0].value == pytest.approx(5.0 / PERIOD, rel=0.1)      # the step of r, seen over one period
    assert abs(rate[1].value) < 0.1 * 5.0 / PERIOD
