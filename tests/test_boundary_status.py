"""A start or goal no motion can have is an infeasible task: a status in cp, ptp and ocp alike.

docs/errors.md, "Start or goal outside the joint range".  Malformed boundaries
(wrong shape, NaN) stay exceptions.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

pytest.importorskip("casadi")

import cpptp  # noqa: E402
from cpptp import cp, ocp, ptp  # noqa: E402
from cpptp.errors import CpptpValueError  # noqa: E402
from cpptp.paths import JointPath  # noqa: E402
from cpptp.robots import Planar2DoF  # noqa: E402

START, GOAL = [-5.0, -4.0], [math.pi / 2, 0.0]
#: The seed arm with its range cut to [-6, 1] rad: the seed goal's joint 0 (pi/2) is outside it.
NARROW = dict(lower_position=[-6.0, -6.0], upper_position=[1.0, 1.0])


@pytest.fixture(scope="module")
def narrow():
    return Planar2DoF(**NARROW)


def _assert_no_motion(res, status):
    assert isinstance(res, cpptp.Result)
    assert res.status is status and res.ok is False and res.status.ok is False
    assert math.isnan(res.duration) and math.isnan(res.cost) and res.trajectory is None
    assert isinstance(res.timing, cpptp.Timing) and res.timing.total >= res.timing.setup >= 0.0


def test_the_three_solvers_answer_a_goal_outside_the_range_with_a_status(narrow):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dp = cp.solve(narrow, JointPath([START, GOAL]), cp.DPOptions(grid=100))
        search = ptp.solve(narrow, ptp.JointSpaceVariables([START, [-2.0, -2.0], GOAL]), cp.DPOptions(grid=100),
                           max_evaluations=5, final_grid=None)
        res = ocp.solve(narrow, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(N=10))
    _assert_no_motion(dp, cpptp.Status.INFEASIBLE_POSITION)
    assert search.status is cpptp.Status.INFEASIBLE_INITIAL and not search.ok
    _assert_no_motion(res, cpptp.Status.INFEASIBLE_POSITION)
    assert res.solver_status == ""      # IPOPT did not run
    assert res.iterations == 0 and res.timing.build == 0.0 and res.timing.solve == 0.0
    assert res.message == ("goal position of joint 0 (joint1) = 1.5707963267948966 rad is outside "
                           "[-6.0, 1.0] rad, beyond its upper_position 1.0: no motion can end there")
    for words in ("joint 0 (joint1)", "upper_position 1"):     # the same joint and limit as the DP's
        assert words in dp.message


@pytest.mark.parametrize("problem, status, words", [
    (ocp.MinimumTime([-5.0, -7.0], GOAL), cpptp.Status.INFEASIBLE_POSITION,
     "start position of joint 1 (joint2) = -7.0 rad is outside [-6.0, 1.0] rad, beyond its lower_position -6.0: "
     "no motion can start there"),
    (ocp.MinimumEnergy(START, [0.0, 0.0, 9.0, 0.0]), cpptp.Status.INFEASIBLE_SPEED,
     "goal speed of joint 0 (joint1) = 9.0 rad/s exceeds its max_joint_speed 4.71238898038469 rad/s"),
    (ocp.TimeEnergy(([0.0, 0.0], [0.0, -5.0]), [0.5, 0.5]), cpptp.Status.INFEASIBLE_SPEED,
     "start speed of joint 1 (joint2) = -5.0 rad/s"),
    (ocp.Compromise(START, [0.5, 1.5], hard_goal=True), cpptp.Status.INFEASIBLE_POSITION,
     "goal position of joint 1 (joint2) = 1.5"),
])
def test_every_problem_is_refused_by_a_status_before_the_nlp_is_built(narrow, problem, status, words):
    prepared = ocp.prepare(narrow, problem, ocp.Collocation(N=10))
    assert prepared.nlp is None and prepared.solver is None and prepared.build_time == 0.0
    assert prepared.infeasibility is not None and words in prepared.infeasibility.message
    for guess in (None, ocp.LinearGuess(via=([0.0, 0.0],))):
        res = prepared.solve(guess)
        _assert_no_motion(res, status)
        assert words in res.message and res.method is prepared.method and res.problem is problem


def test_multistart_returns_the_status_of_every_start(narrow):
    res = ocp.multistart(narrow, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(N=10), starts=2)
    _assert_no_motion(res, cpptp.Status.INFEASIBLE_POSITION)
    assert len(res.runs) == 3 and res.optima == []
    assert all(r.status is cpptp.Status.INFEASIBLE_POSITION for r in res.runs)
    assert "goal position of joint 0 (joint1)" in res.message


@pytest.mark.parametrize("past", [0.0, 1e-10])
def test_a_goal_inside_the_range_still_solves(narrow, past):
    """The check refuses only what is outside: the seed goal moved to the range's end solves, and so
    does one a round-off past it, within the DP's allowance (robots.limits.POSITION_ATOL)."""
    goal = [1.0 + past, 0.0]
    res = ocp.solve(narrow, ocp.MinimumTime(START, goal), ocp.MultipleShooting(N=20))
    assert res.ok and res.trajectory is not None and res.timing.build > 0.0
    assert res.trajectory.audit(narrow, dt=1e-3).ok
    dp = cp.solve(narrow, JointPath([START, goal]), cp.DPOptions(grid=100))
    assert dp.ok, dp.message


def test_a_goal_beyond_the_allowance_is_refused_by_the_dp_and_the_ocp_alike(narrow):
    goal = [1.0 + 2e-9, 0.0]
    _assert_no_motion(ocp.solve(narrow, ocp.MinimumTime(START, goal), ocp.MultipleShooting(N=20)),
                      cpptp.Status.INFEASIBLE_POSITION)
    assert cp.solve(narrow, JointPath([START, goal]), cp.DPOptions(grid=100)).status is \
        cpptp.Status.INFEASIBLE_POSITION


def test_a_soft_goal_outside_the_range_is_a_target_not_a_boundary(narrow):
    """Compromise without hard_goal only weights the distance to its goal: the motion stops at the limit."""
    res = ocp.solve(narrow, ocp.Compromise(START, [0.5, 1.5]), ocp.Collocation(N=20))
    assert res.ok, res.message
    end = res.trajectory.q[-1]
    assert end[1] == pytest.approx(1.0, abs=1e-3)          # as near to 1.5 as joint 2's range allows
    assert res.trajectory.audit(narrow, dt=1e-3).ok


@pytest.mark.parametrize("make, words", [
    (lambda arm: ocp.solve(arm, ocp.MinimumTime([0.0, 0.0, 0.0], GOAL), ocp.MultipleShooting(N=5)),
     "start must have shape (2,)"),
    (lambda arm: ocp.MinimumTime(START, [np.nan, 9.0]), "goal[0] = nan"),
    # an impossible goal does not hide a malformed guess
    (lambda arm: ocp.solve(arm, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(N=5), guess="linear"),
     "guess = 'linear'"),
    (lambda arm: ocp.prepare(arm, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(N=5)).solve(
        ocp.LinearGuess(via=([1.0, 2.0, 3.0],))), "via[0]"),
])
def test_malformed_boundaries_and_guesses_still_raise(narrow, make, words):
    with pytest.raises(CpptpValueError) as info:
        make(narrow)
    assert words in str(info.value)
