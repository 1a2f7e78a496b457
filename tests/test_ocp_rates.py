"""The OCP with the torque as a state and its rate as the control (issue 17, item 1, the OCP's part).

On a robot that sets ``max_joint_jerk`` or ``max_torque_rate`` the OCP plans
with them (``SolverOptions.torque_state``, default on there): the torque is
piecewise linear and continuous, it starts and ends at the static torque, so
the acceleration starts and ends at 0.  Every check here is of the returned
motion, not of the NLP's numbers: ``Trajectory.audit(robot, period=1e-3)``,
finite differences of the sampled acceleration and of the torque that the
robot's own inverse dynamics give for the sampled motion, and SciPy's
integration of the ramped torque.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cpptp import Status
from cpptp.robots import Planar2DoF, load

ocp = pytest.importorskip("cpptp.ocp")

START, GOAL = [-5.0, -4.0], [math.pi / 2, 0.0]
#: Limits at which the seed arm's time-optimal motion is bound by each (measured: the motion with
#: the torque continuous but its rate free reaches 3x this jerk and 20x this torque rate).
JERK_ARM = dict(max_joint_jerk=100.0)
RATE_ARM = dict(max_torque_rate=1000.0)
#: The controller period the motions are promised at (``SolverOptions.period``'s default), s.
PERIOD = 1e-3
#: Step of the finer finite differences of the (continuous) torque, s.
FD_STEP = 1e-4
#: Relative slack of the finite differences over a limit (the refinement checks the replay's
#: mean rate over steps of at most 1 ms, the differences here sample other phases).
FD_SLACK = 1e-3

PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = np.array([1.2, 0.2, -0.5, -1.2, 0.6, 2.4, -0.4])
#: A fifth of the issue's Panda line: a short joint-space task whose NLP solves in seconds.
PANDA_SHORT = PANDA_START + 0.2 * (PANDA_GOAL - PANDA_START)


def _sampled(trajectory, robot, step):
    """Times every ``step`` over the motion (and its end), the sampled ``q̈`` and the robot's own torque."""
    t = np.append(np.arange(0.0, trajectory.duration, step), trajectory.duration)
    q, qd, qdd, _ = trajectory.sampler.sample(t)
    return t, qdd, robot.rnea_batch(q, qd, qdd)


def _rates_hold(trajectory, robot):
    """Finite differences of the sampled motion within the robot's jerk and torque-rate limits.

    Over one controller period (1 ms) with the robot at rest one period before
    and after the motion (``q̈ = 0``, the static torque), which is what the
    audit at ``period=1e-3`` promises, steps from and to rest included; the
    torque, continuous, also over 0.1 ms.  And the motion leaves rest exactly.
    """
    lim = robot.limits
    n = robot.n_dof
    zero = np.zeros((1, n))
    t, qdd, tau = _sampled(trajectory, robot, PERIOD)
    t = np.r_[-PERIOD, t, trajectory.duration + PERIOD]
    qdd = np.vstack([zero, qdd, zero])
    rest = [robot.rnea_batch(trajectory.q[k:k + 1 or None], zero, zero) for k in (0, -1)]
    tau = np.vstack([rest[0], tau, rest[1]])
    dt = np.diff(t)[:, None]
    if lim.max_joint_jerk is not None:
        assert np.all(np.abs(np.diff(qdd, axis=0)) / dt <= lim.max_joint_jerk * (1 + FD_SLACK))
    if lim.max_torque_rate is not None:
        assert np.all(np.abs(np.diff(tau, axis=0)) / dt <= lim.max_torque_rate * (1 + FD_SLACK))
        fine_t, _, fine_tau = _sampled(trajectory, robot, FD_STEP)
        rate = np.abs(np.diff(fine_tau, axis=0)) / np.diff(fine_t)[:, None]
        assert np.all(rate <= lim.max_torque_rate * (1 + FD_SLACK))
    # the start node's state and its static torque give q̈ = 0 exactly (the end misses the goal node
    # by the last interval's replay gap, which the differences above count as a step)
    np.testing.assert_allclose(qdd[1], 0.0, atol=1e-9)
    np.testing.assert_allclose(tau[1], rest[0][0], atol=1e-9)


def _largest_ratio(audit, limit):
    return max(c.ratio for c in audit.checks if c.limit == limit)


@pytest.mark.parametrize("method", [ocp.MultipleShooting(30, "rk4"), ocp.MultipleShooting(80, "midpoint"),
                                    ocp.MultipleShooting(80, "heun"), ocp.Collocation(30),
                                    ocp.Collocation(30, scheme="radau"), ocp.Collocation(30, implicit=True),
                                    ocp.HermiteSimpson(30)], ids=lambda m: m.label)
@pytest.mark.parametrize("limits", [JERK_ARM, RATE_ARM], ids=["jerk", "torque-rate"])
def test_minimum_time_holds_the_rate_limits_with_every_transcription(method, limits):
    arm = Planar2DoF(**limits)
    res = ocp.solve(arm, ocp.MinimumTime(START, GOAL), method)
    assert res.status is Status.OK, res.message
    assert res.torque_rate is not None and res.torque_rate.shape == (method.N, 2)
    audit = res.trajectory.audit(arm, period=1e-3)
    assert audit.ok, audit
    # the limit binds: the motion uses it (to within the tightening's margin)
    limit = "jerk" if "max_joint_jerk" in limits else "torque rate"
    assert _largest_ratio(audit, limit) > 0.95
    _rates_hold(res.trajectory, arm)


def test_held_torques_pass_the_same_limits():
    # the old formulation (torques held on each interval) on the same problem: a converged solve whose
    # motion jumps in torque at every node, so its status says the limit is passed
    arm = Planar2DoF(**RATE_ARM)
    res = ocp.solve(arm, ocp.MinimumTime(START, GOAL), ocp.Collocation(30),
                    options=ocp.SolverOptions(torque_state=False))
    assert res.converged and res.status is Status.LIMITS_EXCEEDED, res.message
    assert "torque rate limit" in res.message and res.torque_rate is None
    assert _largest_ratio(res.trajectory.audit(arm, period=1e-3), "torque rate") > 10


def test_euler_at_coarse_intervals_is_inaccurate_not_ok():
    # explicit Euler's nodes miss its controls' motion by far more than the replay tolerance here,
    # as with held torques: the status says so (more intervals are its remedy)
    arm = Planar2DoF(**RATE_ARM)
    res = ocp.solve(arm, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(30, "euler"))
    assert res.status is Status.INACCURATE and "the control of interval" in res.message


def test_the_sampler_integrates_the_ramped_torque():
    from scipy.integrate import solve_ivp

    arm = Planar2DoF()
    t_nodes = np.array([0.0, 0.3, 0.5])
    x0 = np.array([0.1, -0.2, 0.5, -0.3])
    u = np.array([[20.0, -5.0], [0.0, 3.0]])
    rates = np.array([[-60.0, 40.0], [10.0, -30.0]])
    # the second node where the first interval's ramp takes the robot (SciPy), so the motion is continuous
    first = solve_ivp(lambda t, x: np.r_[x[2:], arm.forward_dynamics(x[:2], x[2:], u[0] + rates[0] * t)],
                      (0.0, 0.3), x0, rtol=1e-12, atol=1e-12)
    x1 = first.y[:, -1]
    sampler = ocp.HeldControlSampler(arm, t_nodes, np.vstack([x0, x1, x1]), u, max_step=1e-4,
                                     torque_rates=rates)
    times = np.array([0.1, 0.2999, 0.4])
    q, qd, qdd, tau = sampler.sample(times)
    np.testing.assert_allclose(tau, [u[0] + 0.1 * rates[0], u[0] + 0.2999 * rates[0], u[1] + 0.1 * rates[1]],
                               atol=1e-12)
    ref = solve_ivp(lambda t, x: np.r_[x[2:], arm.forward_dynamics(x[:2], x[2:], u[0] + rates[0] * t)],
                    (0.0, 0.2999), x0, t_eval=[0.1, 0.2999], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.hstack([q, qd])[:2], ref.y.T, atol=1e-9)
    second = solve_ivp(lambda t, x: np.r_[x[2:], arm.forward_dynamics(x[:2], x[2:], u[1] + rates[1] * t)],
                       (0.0, 0.1), x1, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.r_[q[2], qd[2]], second.y[:, -1], atol=1e-9)
    np.testing.assert_allclose(qdd[2], arm.forward_dynamics(q[2], qd[2], tau[2]))
    # one sample at a time, the scalar path: the same
    one = sampler.sample_one_by_one(times)
    for a, b in zip(one, (q, qd, qdd, tau)):
        np.testing.assert_allclose(a, b, atol=1e-12)


@pytest.mark.parametrize("problem", [ocp.MinimumEnergy(START, GOAL, duration=4.5),
                                     ocp.TimeEnergy(START, GOAL, energy_weight=0.5),
                                     ocp.Compromise(START, GOAL, duration=4.5)],
                         ids=["minimum-energy", "time-energy", "compromise-soft-goal"])
def test_energy_objectives_hold_the_rate_limits(problem):
    # both limits bind the minimum time (3.3 s): 4.5 s leaves the fixed-time problems room
    arm = Planar2DoF(**JERK_ARM, **RATE_ARM)
    res = ocp.solve(arm, problem, ocp.Collocation(30))
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(arm, period=1e-3).ok
    # the soft goal too ends at rest in acceleration (its row q̈(t_e) = 0)
    _rates_hold(res.trajectory, arm)


def test_multistart_and_a_dp_guess_hold_the_rate_limits():
    from cpptp import cp
    from cpptp.paths import JointPath

    arm = Planar2DoF(**RATE_ARM)
    problem, method = ocp.MinimumTime(START, GOAL), ocp.Collocation(30)
    runs = ocp.multistart(arm, problem, method, starts=2, seed=1)
    best = runs.best
    assert best.ok and best.trajectory.audit(arm, period=1e-3).ok, best.message
    # the hybrid's way in: the DP's motion along the straight line as the OCP's guess (cp.solve's
    # moving average keeps the rate limits; the OCP then leaves the line)
    dp = cp.solve(arm, JointPath([START, GOAL]), cp.DPOptions(grid=100))
    assert dp.ok and dp.trajectory.audit(arm, period=1e-3).ok, dp.message
    hybrid = ocp.prepare(arm, problem, method).solve(dp)
    assert hybrid.ok and hybrid.guess == "trajectory", hybrid.message
    assert hybrid.trajectory.audit(arm, period=1e-3).ok
    _rates_hold(hybrid.trajectory, arm)


@pytest.fixture(scope="module")
def panda():
    pytest.importorskip("pinocchio")
    return load("panda")


@pytest.mark.slow
def test_panda_short_move_holds_franka_jerk_and_torque_rate(panda):
    # about 10 s: the Panda's NLP (7 joints, implicit collocation) built and solved once
    problem, method = ocp.MinimumTime(PANDA_START, PANDA_SHORT), ocp.Collocation(10)
    res = ocp.solve(panda, problem, method)
    assert res.status is Status.OK, res.message
    audit = res.trajectory.audit(panda, period=1e-3)
    assert audit.ok, audit
    assert {c.limit for c in audit.checks} >= {"jerk", "torque rate"}
    assert _largest_ratio(audit, "torque rate") > 0.95        # Franka's 1000 Nm/s binds
    _rates_hold(res.trajectory, panda)


@pytest.mark.slow
def test_panda_short_move_with_held_torques_is_limits_exceeded(panda):
    # the formulation before: a converged solve whose torques jump at every node, 20x Franka's rate
    res = ocp.solve(panda, ocp.MinimumTime(PANDA_START, PANDA_SHORT), ocp.Collocation(10),
                    options=ocp.SolverOptions(torque_state=False))
    assert res.converged and res.status is Status.LIMITS_EXCEEDED, res.message
    audit = res.trajectory.audit(panda, period=1e-3)
    assert not audit.ok and _largest_ratio(audit, "torque rate") > 10


def test_compare_ocp_rows_take_the_rate_limits():
    from cpptp.compare import compare
    from cpptp.tasks import parse_task

    task = parse_task({
        "name": "seed_arm_rates",
        "robot": {"name": "planar2dof", "limits": {"max_torque_rate": 1000.0, "max_joint_jerk": 100.0}},
        "start": {"q": START}, "goal": {"q": GOAL}, "path": {"space": "joint", "points": 3},
        "dp": {"grid": 100, "final_grid": 200}, "ocp": {"transcription": "collocation", "N": 30},
        "methods": {"run": ["ocp"]}})
    table = compare(task, replay_dt=None)
    (row,) = table.rows
    assert row.status is Status.OK and row.ok, row.message
    # the row's audit (compare's own) checks the rates at the OCP's 1 ms: in continuous time the
    # replay gap at each node would be a step of q̈, an infinite jerk
    assert row.audit_worst <= 1 + 1e-6
    assert row.result.trajectory.audit(table.robot, period=1e-3).ok


def test_coulomb_friction_steps_the_acceleration_and_the_status_says_so():
    # under a continuous drive torque the exact sign(v) steps q̈ by M⁻¹ r where a joint stops: at the
    # goal the motion cannot come back to rest without a jerk step, so the status is not ok, and the
    # audit agrees
    arm = Planar2DoF(coulomb=[20.0, 10.0], **JERK_ARM)
    res = ocp.solve(arm, ocp.MinimumTime(START, GOAL), ocp.Collocation(30))
    assert res.torque_rate is not None                  # solved with the torque as a state
    assert res.status is Status.LIMITS_EXCEEDED and "jerk" in res.message, res.message
    audit = res.trajectory.audit(arm, period=1e-3)
    jerk = max((c for c in audit.checks if c.limit == "jerk"), key=lambda c: c.ratio)
    assert jerk.ratio > 1 and f"jerk limit of joint {jerk.joint}" in res.message
