"""cp.solve's default jerk- and torque-rate-limited motion: the DP's profile averaged over a window (cpptp.cp.fir).

Judged by what does not come from the solver: the audit (continuous time and a 1 kHz
controller), Ruckig's exact 1-D optimum on straight joint lines with the torques far away
(tests/jerk_reference.py), and a quadrature of the DP's own profile for the sampler.

Stated tolerances against Ruckig:

- Where the DP's profile holds its acceleration and then its speed each for at least
  ``w = a/j`` (the jerk-limited optimum reaches both limits), the average is the optimum
  exactly; what is left is the DP's grid error on a line (the jerk-free DP matches Ruckig with
  the jerk far away to ~1e-6) and the window's aim ``TARGET_RATIO`` (``w`` up to 0.1 % long,
  microseconds): within 1e-4 relative (measured: at most +0.0006 %).
- Short moves, whose optimum never holds the acceleration or never cruises: the average of a DP
  with lowered acceleration and speed limits, found by golden sections; not the optimum.
  Measured on 48 seeded sets and lengths (seeds 11 and 17, 8 sets each, lengths 1, 0.3, 0.05):
  the median +0.02 %, the worst +20.0 %; the test holds every case within +25 %.
- Never below Ruckig (less 1e-9 of round-off): it is the exact optimum.
"""

from __future__ import annotations

import numpy as np
import pytest

from cpptp import Status, cp
from cpptp.cp import FilteredProfileSampler
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load

from jerk_reference import line_limits, ruckig_duration, seeded_cases

PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = np.array([1.2, 0.2, -0.5, -1.2, 0.6, 2.4, -0.4])
#: Relative tolerance against Ruckig where the average is the optimum (module docstring).
EXACT_RTOL = 1e-4
#: Largest relative gap accepted on short moves (module docstring: measured +20.0 %).
SHORT_MOVE_GAP = 0.25


def _panda_reference(robot):
    lim = robot.limits
    return ruckig_duration(1.0, line_limits(PANDA_GOAL - PANDA_START, lim.max_joint_speed,
                                            lim.max_joint_acceleration, lim.max_joint_jerk))


def test_panda_line_keeps_jerk_and_torque_rate_by_default():
    """The issue's line with the shipped Panda and no options: ok, both audits pass (before: LIMITS_EXCEEDED)."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("ruckig")
    robot = load("panda")
    res = cp.solve(robot, JointPath([PANDA_START, PANDA_GOAL]))
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(robot).ok                        # continuous time: no jump, rates held
    audit = res.trajectory.audit(robot, period=1e-3)
    assert audit.ok, str(audit)
    assert res.duration >= _panda_reference(robot) * (1 - 1e-9)  # a further limit cannot make it shorter
    jerk_only = load("panda", max_torque_rate=None)
    res = cp.solve(jerk_only, JointPath([PANDA_START, PANDA_GOAL]))
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(jerk_only, period=1e-3).ok
    assert res.duration == pytest.approx(_panda_reference(jerk_only), rel=EXACT_RTOL)


def _saturating(length, lim, margin=1.05):
    """Whether the DP's bang-coast-bang holds its acceleration and its speed each for ``margin x a/j`` or more."""
    w = lim.acceleration / lim.jerk
    accel_time = lim.speed / lim.acceleration
    cruise = length / lim.speed - accel_time
    return accel_time >= margin * w and cruise >= margin * w


def _line_case(delta, v, a, j):
    robot = Planar2DoF(max_torque=1e9, max_joint_speed=v, max_joint_acceleration=a, max_joint_jerk=j)
    qa = np.array([0.3, -0.2])
    res = cp.solve(robot, JointPath([qa, qa + delta]), cp.DPOptions(grid=1000))
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(robot).ok
    return res.duration, ruckig_duration(1.0, line_limits(delta, v, a, j))


def test_seeded_long_lines_are_ruckigs_optimum():
    pytest.importorskip("ruckig")
    checked = 0
    for delta, v, a, j in seeded_cases(seed=11, count=8):
        delta, v, a, j = delta[:2], v[:2], a[:2], j[:2]
        for length in (1.0, 0.3):
            lim = line_limits(delta * length, v, a, j)
            if not _saturating(1.0, lim):
                continue
            duration, reference = _line_case(delta * length, v, a, j)
            assert duration == pytest.approx(reference, rel=EXACT_RTOL)
            assert duration >= reference * (1 - 1e-9)
            checked += 1
    assert checked >= 4


@pytest.mark.slow
def test_seeded_short_moves_against_ruckig():
    pytest.importorskip("ruckig")
    gaps = []
    for seed in (11, 17):
        for delta, v, a, j in seeded_cases(seed=seed, count=8):
            delta, v, a, j = delta[:2], v[:2], a[:2], j[:2]
            for length in (1.0, 0.3, 0.05):
                duration, reference = _line_case(delta * length, v, a, j)
                assert reference * (1 - 1e-9) <= duration <= reference * (1 + SHORT_MOVE_GAP)
                gaps.append(duration / reference - 1)
    assert np.median(gaps) < 1e-3


def test_sampler_is_the_moving_average_of_the_dp_profile():
    """s, ṡ, s̈ of the filtered sampler against a quadrature of the DP's own s(t) and its differences."""
    robot = Planar2DoF()
    path = JointPath([[-1.0, -0.5], [0.8, 0.6], [1.2, 0.2]])
    dp = cp.solve(robot, path, cp.DPOptions(grid=200))
    assert dp.ok
    w = 0.05
    sampler = FilteredProfileSampler(robot, path, dp.trajectory.sampler, w)
    assert sampler.duration == pytest.approx(dp.duration + w)
    t = np.array([0.0, 0.013, 0.3 * dp.duration, 0.71 * dp.duration, dp.duration + 0.4 * w, dp.duration + w])

    def dp_s(tau):
        s = dp.trajectory.sampler.path_state(np.clip(tau, 0.0, dp.duration))[0]
        return np.where(tau < 0.0, 0.0, np.where(tau > dp.duration, 1.0, s))

    def mean(ti):
        tau = np.linspace(ti - w, ti, 200_001)
        return np.trapezoid(dp_s(tau), tau) / w

    s, sd, sdd = sampler.path_state(t)
    np.testing.assert_allclose(s, [mean(ti) for ti in t], atol=1e-9)
    np.testing.assert_allclose(sd, (dp_s(t) - dp_s(t - w)) / w, atol=1e-9)
    h = 1e-6
    inner = t[1:-1]
    finite = (sampler.path_state(inner + h)[1] - sampler.path_state(inner - h)[1]) / (2 * h)
    np.testing.assert_allclose(sdd[1:-1], finite, rtol=1e-5, atol=1e-6)
    assert s[0] == 0.0 and sd[0] == 0.0 and sdd[0] == 0.0 and s[-1] == pytest.approx(1.0) and sd[-1] == 0.0


def test_time_energy_profile_is_smoothed_and_its_cost_is_the_motions():
    """energy_weight > 0: the time–energy DP's profile is averaged; the cost is eq. (6) along the returned motion
    (checked by a trapezoid of the robot's own torques at 0.1 ms)."""
    robot = Planar2DoF(max_joint_jerk=200.0)
    path = JointPath([[-5.0, -4.0], [np.pi / 2, 0.0]])
    weight = 0.5
    res = cp.solve(robot, path, cp.DPOptions(grid=200, energy_weight=weight, period=1e-3))
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(robot, period=1e-3).ok
    fine = res.trajectory.resample(1e-4)
    tau = robot.rnea_batch(fine.q, fine.qd, fine.qdd)
    cost = np.trapezoid(1.0 + weight * np.sum((tau / robot.limits.max_torque) ** 2, axis=1), fine.t)
    assert res.cost == pytest.approx(cost, rel=1e-4)


def test_seed_arm_tightens_a_limit_the_average_passes():
    """The torque-limited seed arm: averaging pushes a torque over its limit, the DP is solved again with it
    tightened, and the motion returned passes the audit at 1 kHz and in continuous time."""
    robot = Planar2DoF(max_joint_jerk=200.0)
    path = JointPath([[-5.0, -4.0], [np.pi / 2, 0.0]])
    free = cp.solve(Planar2DoF(), path)
    res = cp.solve(robot, path, cp.DPOptions(period=1e-3))
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(robot, period=1e-3).ok and res.trajectory.audit(robot).ok
    assert res.duration > free.duration
    assert "2 rounds" in res.message or "3 rounds" in res.message or "4 rounds" in res.message


def test_ptp_on_the_panda_keeps_the_limits_by_default():
    """ptp.solve and ptp.multistart on the shipped Panda, default DP options: the motions pass at 1 kHz."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("nlopt")
    from cpptp import ptp

    robot = load("panda")
    variables = ptp.JointSpaceVariables(np.linspace(PANDA_START, PANDA_GOAL, 3), lower=-0.1, upper=0.1)
    res = ptp.solve(robot, variables, max_evaluations=6)
    assert res.ok, res.message
    assert res.trajectory.audit(robot, period=1e-3).ok and res.trajectory.audit(robot).ok
    many = ptp.multistart(robot, variables, starts=1, max_evaluations=4, final_grid=300)
    assert many.ok, many.best.message
    assert many.best.trajectory.audit(robot, period=1e-3).ok


@pytest.mark.slow
def test_seeded_robustness_problems_with_jerk_limits_by_default():
    """The quick robustness suite's first 40 problems (seed 9) given a jerk limit of 20 x their acceleration limit
    (10 rad/s³ x their speed limit without one), default options at period 1 ms: every ok motion passes the
    1 kHz audit, and every rest-to-rest problem the jerk-free DP solves is ok (problem 34 needed the estimate's
    aim lowered after the audit: it ended LIMITS_EXCEEDED at 1.0035 x before)."""
    from robustness_cases import QUICK_GRIDS, problem, with_jerk_limit

    solved = 0
    for k in range(40):
        case = problem(9, k, QUICK_GRIDS)
        robot = with_jerk_limit(case.robot)
        options = cp.DPOptions(grid=case.grid, period=1e-3)
        res = cp.solve(robot, case.path, options, **case.speeds)
        if res.ok:
            solved += 1
            audit = res.trajectory.audit(robot, period=1e-3)
            assert audit.ok, f"{case.label}: {audit}"
        else:
            assert res.message, case.label
        if not any(case.speeds.values()) and cp.solve(case.robot, case.path, options).ok:
            assert res.ok, f"{case.label}: {res.message}"
    assert solved >= 25


def test_a_time_energy_profile_with_boundary_speeds_is_limits_exceeded():
    """The average starts and ends at rest; a time–energy profile that does not (the NLP is time-optimal only)
    keeps the DP's motion and says why (before: the same status, with no word on the boundary speeds)."""
    robot = Planar2DoF(max_joint_jerk=200.0)
    path = JointPath([[-5.0, -4.0], [np.pi / 2, 0.0]])
    res = cp.solve(robot, path, cp.DPOptions(grid=200, period=1e-3, energy_weight=0.3), start_speed=0.1)
    assert res.status is Status.LIMITS_EXCEEDED and "start_speed = end_speed = 0" in res.message
    assert "jerk limit of joint" in res.message
    assert not res.trajectory.audit(robot, period=1e-3).ok


@pytest.mark.slow
def test_boundary_speeds_take_the_nlp_by_default():
    """Non-zero start and end speeds with default options: the NLP with its default steps (about 10 s)."""
    pytest.importorskip("casadi")
    from cpptp.cp.jerk import DEFAULT_STEPS

    robot = Planar2DoF(max_joint_jerk=200.0)
    path = JointPath([[-5.0, -4.0], [np.pi / 2, 0.0]])
    res = cp.solve(robot, path, cp.DPOptions(grid=200, period=1e-3), start_speed=0.1, end_speed=0.05)
    assert res.status is Status.OK, res.message
    assert f"jerk-limited NLP, {DEFAULT_STEPS} steps" in res.message
    _, dq, _ = path.evaluate(np.array([0.0, 1.0]))
    np.testing.assert_allclose(res.trajectory.qd[[0, -1]], dq * np.array([[0.1], [0.05]]), rtol=1e-9, atol=1e-12)
    assert res.trajectory.audit(robot, period=1e-3).ok


def test_panda_with_torque_rate_joins_two_windows_in_its_cruise():
    """With Franka's torque rate the braking half needs the longer window: the two halves are averaged apart and
    joined mid-cruise, where both are the DP's motion delayed by half their window; shorter than one window for
    both, and audited (before: one window of 15.3 ms, t_e = 0.805058 s)."""
    pytest.importorskip("pinocchio")
    from cpptp.cp.filtered_sampler import SplicedProfileSampler

    robot = load("panda")
    path = JointPath([PANDA_START, PANDA_GOAL])
    res = cp.solve(robot, path)
    assert res.status is Status.OK, res.message
    assert res.trajectory.audit(robot).ok and res.trajectory.audit(robot, period=1e-3).ok
    joined = res.trajectory.sampler
    assert isinstance(joined, SplicedProfileSampler)
    first, second = joined.first, joined.second
    assert first.window < second.window
    assert res.duration == pytest.approx(joined.profile.duration + 0.5 * (first.window + second.window), rel=1e-12)
    assert res.duration < joined.profile.duration + second.window
    # at the join both sides are the DP's cruise, delayed by half of the first window
    t = joined.join + np.array([-1e-7, 0.0, 1e-7])
    s, sd, sdd = joined.path_state(t)
    dp_s, dp_sd, dp_sdd = joined.profile.path_state(t - first.window / 2)
    np.testing.assert_allclose(s, dp_s, atol=1e-12)
    np.testing.assert_allclose(sd, dp_sd, rtol=1e-9)
    np.testing.assert_allclose(sdd, 0.0, atol=1e-9)
    np.testing.assert_allclose(joined.path_jerk(t), 0.0, atol=1e-6)


@pytest.mark.parametrize("seed, k", [(9, 1), (9, 11), (3, 33)])
@pytest.mark.parametrize("factor", [3.0, 0.3])
def test_tight_jerk_limits_end_in_a_motion_or_a_named_limit(seed, k, factor):
    """Jerk limits of 3 x and 0.3 x the acceleration limit (10 x the speed limit without one): the DP is solved again with tightened limits
    (on a grid refined where the path turns) and with lower ones for short phases. That used to raise
    (a window estimated from the first grid against a re-solved profile's) or end INFEASIBLE_END
    without a motion where the tightened DP found none; now a motion passes the 1 kHz audit, or the
    status names the limit it passes and the motion is kept."""
    from robustness_cases import QUICK_GRIDS, problem, with_jerk_limit

    case = problem(seed, k, QUICK_GRIDS)
    robot = with_jerk_limit(case.robot, factor)
    assert cp.solve(case.robot, case.path, cp.DPOptions(grid=case.grid)).ok
    res = cp.solve(robot, case.path, cp.DPOptions(grid=case.grid, period=1e-3))
    assert res.trajectory is not None, res.message
    audit = res.trajectory.audit(robot, period=1e-3)
    if res.ok:
        assert audit.ok, f"{case.label}: {audit}"
    else:
        assert res.status is Status.LIMITS_EXCEEDED and not audit.ok
        assert "limit of joint" in res.message or "limit of the tool" in res.message


@pytest.mark.parametrize("optimum", [0.08, 0.3, 0.5, 0.9])
def test_slower_phases_returns_the_scale_of_the_motion_it_returns(monkeypatch, optimum):
    """The short-move search over lower acceleration and speed limits, on a stand-in DP whose averaged
    duration is least at acceleration x ``optimum`` and speed x 0.6: the scale it returns is the one
    its motion was solved at (the tightening rounds after it start from that scale)."""
    import types

    from cpptp.cp import fir_window
    from cpptp.trajectory import Trajectory

    def resolve(scale):
        solved = object.__new__(Trajectory)     # only its sampler is read: the limits it was solved at
        object.__setattr__(solved, "sampler", types.SimpleNamespace(
            acceleration=float(scale["acceleration"][0]), speed=float(scale["speed"][0])))
        return solved

    def choose_window(robot, path, tables, profile, window, *args, **kwargs):
        duration = (10.0 + np.log(profile.acceleration / optimum) ** 2 + np.log(profile.speed / 0.6) ** 2)
        return types.SimpleNamespace(duration=duration, window=0.1, profile=profile), 0.5

    monkeypatch.setattr(fir_window, "choose_window", choose_window)
    monkeypatch.setattr(fir_window, "initial_window", lambda pd, limits, profile: 0.1)
    start = types.SimpleNamespace(duration=1e9, window=0.1, profile=None)
    scale = {key: np.ones(2) for key in ("speed", "acceleration", "torque")}
    best, best_scale = fir_window.slower_phases(types.SimpleNamespace(limits=None), None, None, None, resolve,
                                                scale, start)
    assert best_scale["acceleration"][0] == pytest.approx(best.profile.acceleration, rel=1e-12)
    assert best_scale["torque"][0] == pytest.approx(best.profile.acceleration, rel=1e-12)
    assert best_scale["speed"][0] == pytest.approx(best.profile.speed, rel=1e-12)
    assert best.profile.acceleration == pytest.approx(optimum, rel=0.05)
