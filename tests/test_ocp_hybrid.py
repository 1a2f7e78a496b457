"""The hybrid: a PtP result as the OCP's initial guess, on the seed arm (issue 7, item 3).

From the linear guess, RK4 shooting at N = 100 lands in the seed task's
optimum B (t_e ≈ 2.2128 s, joint 2 reverses once); started from a PtP path
(which bends joint 2 the way optimum A does) it reaches A (≈ 2.1732 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("casadi")

import cpptp  # noqa: E402
from cpptp import ocp  # noqa: E402
from cpptp.ocp.guess import GuessEvaluator  # noqa: E402
from cpptp.ptp import solve as ptp_solve  # noqa: E402
from cpptp.ptp import JointSpaceVariables  # noqa: E402
from cpptp.robots import Planar2DoF  # noqa: E402
from cpptp.cp import DPOptions  # noqa: E402

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
#: Optima closer than this are one optimum: far above IPOPT's tol (1e-7), far below
#: the 1.8 % between the seed task's optima A and B.
SAME_OPTIMUM_RTOL = 1e-3


def _straight(k):
    return np.array([START + (GOAL - START) * f for f in np.linspace(0.0, 1.0, k)])


def _single_start_ptp(arm):
    """Example 03's joint-space search: two free points within ±1 rad (t_e 2.2270 s at grid 300, 2.2230 s re-solved at 1000)."""
    return ptp_solve(arm, JointSpaceVariables(_straight(4), lower=-1.0, upper=1.0), options=DPOptions(grid=300), max_evaluations=150)


def _multi_start_ptp(arm, starts=12, seed=0):
    """Best of ``starts`` BOBYQA runs from seeded random offsets of three free points (±1.5 rad).

    Written out rather than through ``cpptp.ptp.multistart`` so that the test pins
    the starts.  With 12 starts the best path (2.2146 s at grid 300, 2.2092 s
    re-solved at 1000) leads RK4 shooting to A; which basin the OCP reaches
    depends on the path's shape, not on how short its duration is (docs/ocp.md,
    "Hybrid", for the best of the first 8).
    """
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(starts):
        base = _straight(5)
        base[1:-1] += rng.uniform(-1.5, 1.5, size=(3, 2))
        res = ptp_solve(arm, JointSpaceVariables(base, lower=-1.5, upper=1.5), options=DPOptions(grid=300), max_evaluations=200)
        if res.ok and (best is None or res.duration < best.duration):
            best = res
    return best


def test_trajectory_guess_is_what_the_nlp_starts_from():
    """States at the nodes, torques on the intervals and t_e of the NLP's x0 are the PtP motion's."""
    arm = Planar2DoF()
    ptp = _single_start_ptp(arm)
    problem = ocp.MinimumTime(START, GOAL)
    prepared = ocp.prepare(arm, problem, ocp.MultipleShooting(40, "rk4"))
    parts = prepared.nlp.unpack(prepared.nlp.initial(GuessEvaluator(arm, prepared.terms, ptp)))
    traj = ptp.trajectory
    assert parts["T"] == pytest.approx(traj.duration, rel=1e-12)
    t_nodes = np.linspace(0.0, traj.duration, 41)
    q, qd, _, _ = traj.sampler.sample(t_nodes)
    # the NLP clips its start point to the speed bounds, which the DP meets to 1e-6 relative
    vmax = arm.limits.max_joint_speed
    np.testing.assert_allclose(parts["X"].T, np.hstack([q, np.clip(qd, -vmax, vmax)]), atol=1e-12)
    tau_mid = traj.sampler.sample(0.5 * (t_nodes[:-1] + t_nodes[1:]))[3]
    np.testing.assert_allclose(parts["U"].T, np.clip(tau_mid, -0.98 * arm.limits.max_torque,
                                                     0.98 * arm.limits.max_torque), rtol=1e-9, atol=1e-9)


@pytest.fixture(scope="module")
def ptp_results():
    arm = Planar2DoF()
    return _single_start_ptp(arm), _multi_start_ptp(arm)


@pytest.mark.slow
@pytest.mark.parametrize("method", [ocp.MultipleShooting(100, "rk4"), ocp.HermiteSimpson(100)],
                         ids=lambda m: m.label)
def test_hybrid_reaches_a_better_optimum_than_the_default_guess(ptp_results, method):
    arm = Planar2DoF()
    prepared = ocp.prepare(arm, ocp.MinimumTime(START, GOAL), method)
    default = prepared.solve()
    assert default.status is cpptp.Status.OK, default.message
    for ptp in ptp_results:
        hybrid = prepared.solve(ptp)        # the PtPResult itself
        assert hybrid.status is cpptp.Status.OK, hybrid.message
        assert hybrid.guess == "trajectory"
        assert hybrid.cost < (1 - SAME_OPTIMUM_RTOL) * default.cost, (hybrid.summary(), default.summary())
        # the free-path optimum of the PtP path's basin is faster than the path itself
        assert hybrid.duration < ptp.duration
        assert hybrid.trajectory.audit(arm, dt=1e-3).ok
        assert hybrid.optimum.speed_reversals[1] > default.optimum.speed_reversals[1]


def test_guess_without_a_trajectory_names_it():
    from cpptp.errors import CpptpValueError

    class Failed:
        trajectory = None

    arm = Planar2DoF()
    with pytest.raises(CpptpValueError, match="Failed whose trajectory is None"):
        ocp.solve(arm, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(5), guess=Failed())
