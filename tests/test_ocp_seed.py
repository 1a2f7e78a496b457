"""Seed 001's open-loop problems on the planar arm: transcriptions, local optima, replay, audit.

The seed task (start (−5, −4), goal (π/2, 0), at rest, |u| <= 1000 Nm,
|q̇| <= 1.5π rad/s) has (at least) two local minimum-time optima, told apart by
``OptimumSignature``: A, t_e ≈ 2.173 s, joint 2 reverses twice (``rev2``);
B, t_e ≈ 2.212 s, joint 2 reverses once.  From the linear guess all shooting
integrators and Hermite–Simpson land in B, Legendre and Radau collocation in
A (all at N = 100).  Started from the collocation solution (basin A) every
method agrees within 0.5 % except explicit Euler at N = 100 (one or two
steps per interval), which has no optimum there and returns one near B.
Started from the RK4 solution (basin B) the shooting methods, Euler included,
agree within 0.5 %; Legendre, Radau and Hermite–Simpson move to A.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("casadi")

import cpptp  # noqa: E402
from cpptp import ocp  # noqa: E402
from cpptp.robots import Planar2DoF  # noqa: E402
from cpptp.cp import DPOptions  # noqa: E402

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
AUDIT_TOL = 1e-6      # Trajectory.audit's default: limits met to the solver's tolerance


@pytest.fixture(scope="module")
def arm():
    return Planar2DoF()


@pytest.fixture(scope="module")
def min_time():
    return ocp.MinimumTime(START, GOAL)


@pytest.fixture(scope="module")
def basin_a(arm, min_time):
    """Legendre collocation from the linear guess: optimum A."""
    res = ocp.solve(arm, min_time, ocp.Collocation(100))
    assert res.status is cpptp.Status.OK
    return res


@pytest.fixture(scope="module")
def rk4_default(arm, min_time):
    res = ocp.solve(arm, min_time, ocp.MultipleShooting(100, "rk4"))
    assert res.status is cpptp.Status.OK
    return res


@pytest.fixture(scope="module")
def euler_default(arm, min_time):
    res = ocp.solve(arm, min_time, ocp.MultipleShooting(100, "euler"))
    # IPOPT solves the NLP, but the replay misses the nodes by 3.3e-3 rad > replay_tolerance
    assert res.solver_status == "Solve_Succeeded" and res.status is cpptp.Status.INACCURATE, res.message
    return res


def _integral(res, integrand, m=8):
    """∫ integrand(t, q, qd, tau) dt over the trajectory, by Simpson's rule inside each interval.

    The held torque jumps at the nodes, so each interval is integrated on its own,
    from samples of the trajectory's sampler (its end approached from the left).
    """
    tn = res.t_nodes
    frac = np.linspace(0.0, 1.0, m + 1)
    t = (tn[:-1, None] + np.diff(tn)[:, None] * frac[None, :])
    t[:, -1] = np.nextafter(tn[1:], -np.inf)
    q, qd, _, tau = res.trajectory.sampler.sample(t.ravel())
    f = integrand(t.ravel(), q, qd, tau).reshape(t.shape)
    w = np.ones(m + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return float(np.sum(f @ w * np.diff(tn) / (3 * m)))


def _is_euler(method) -> bool:
    return getattr(method, "integrator", None) is ocp.Integrator.EULER


def _check_solved(arm, res):
    """Solved, the audit holds and the motion starts where asked; explicit Euler at N = 100 is INACCURATE.

    Euler's per-interval replay gap (3.3e-3 rad at N = 100) is above the default
    ``replay_tolerance`` (1e-3 rad), so its status says so while IPOPT's says solved.
    """
    if _is_euler(res.method):
        assert res.status is cpptp.Status.INACCURATE and res.converged, res.message
        assert "replay_tolerance" in res.message
    else:
        assert res.ok, res.message
    audit = res.trajectory.audit(arm, dt=1e-3)
    assert audit.worst_ratio <= 1 + AUDIT_TOL, str(audit)
    assert audit.torque_mismatch < 1e-9
    # the between-node check saw what the audit sees, and reports no excess it did not fix
    assert res.limit_excess <= 1 + AUDIT_TOL
    assert "its limit" not in res.message and res.status is not cpptp.Status.LIMITS_EXCEEDED
    # the motion starts where asked (where the held controls take it is checked by the replay tests)
    assert np.allclose(res.trajectory.q[0], START) and np.allclose(res.trajectory.qd[0], 0.0)


def test_linear_guess_lands_in_different_optima(arm, basin_a, rk4_default):
    _check_solved(arm, basin_a)
    _check_solved(arm, rk4_default)
    # two different local optima, and the result says which is which
    assert rk4_default.duration > 1.01 * basin_a.duration
    assert basin_a.optimum.speed_reversals[1] == 2
    assert rk4_default.optimum.speed_reversals[1] == 1
    assert basin_a.optimum.label != rk4_default.optimum.label
    # the effort term costs t_e little: objective = t_e + effort * ∫ Σ (u/τmax)² <= t_e (1 + 2 effort)
    for res in (basin_a, rk4_default):
        assert res.duration < res.cost <= res.duration * (1 + 2 * 1e-3) + 1e-12


def _slow(*args):
    return pytest.param(*args, marks=pytest.mark.slow)


@pytest.mark.parametrize("method, basin", [
    (ocp.MultipleShooting(100, "midpoint"), "basin_a"),
    (ocp.MultipleShooting(100, "heun"), "basin_a"),
    (ocp.MultipleShooting(100, "rk4"), "basin_a"),
    (ocp.Collocation(100, 3, "radau"), "basin_a"),
    (ocp.Collocation(100, 2, "legendre"), "basin_a"),
    (ocp.HermiteSimpson(100), "basin_a"),
    _slow(ocp.MultipleShooting(100, "euler"), "rk4_default"),
    _slow(ocp.MultipleShooting(100, "euler", steps=2), "rk4_default"),
    _slow(ocp.MultipleShooting(100, "midpoint"), "rk4_default"),
    _slow(ocp.MultipleShooting(100, "heun"), "rk4_default"),
], ids=lambda x: getattr(x, "label", x))
def test_transcriptions_agree_in_the_basin_they_start_in(method, basin, arm, min_time, request):
    """From the Legendre solution (A) or the RK4 one (B): same optimum, t_e within 0.5 %."""
    start = request.getfixturevalue(basin)
    res = ocp.solve(arm, min_time, method, guess=start)
    _check_solved(arm, res)
    assert abs(res.duration / start.duration - 1) < 5e-3
    assert res.optimum.speed_reversals == start.optimum.speed_reversals


@pytest.mark.slow
@pytest.mark.parametrize("method, guess_name", [
    (ocp.MultipleShooting(100, "euler"), "basin_a"),
    (ocp.MultipleShooting(100, "euler", steps=2), "basin_a"),
    (ocp.Collocation(100), "rk4_default"),
    (ocp.Collocation(100, 3, "radau"), "rk4_default"),
    (ocp.HermiteSimpson(100), "rk4_default"),
], ids=lambda x: getattr(x, "label", x))
def test_some_methods_have_no_optimum_in_the_other_basin(arm, min_time, basin_a, rk4_default, method,
                                                         guess_name):
    """Explicit Euler at N = 100 leaves basin A for B; Legendre/Radau collocation leave B for A.

    Hermite-Simpson has an optimum in B (it lands there from the linear guess) but started from
    the RK4 solution it moves to A.
    """
    guess = basin_a if guess_name == "basin_a" else rk4_default
    other = rk4_default if guess_name == "basin_a" else basin_a
    res = ocp.solve(arm, min_time, method, guess=guess)
    _check_solved(arm, res)
    assert abs(res.duration / guess.duration - 1) > 1e-2
    assert abs(res.duration / other.duration - 1) < 5e-3
    assert res.optimum.speed_reversals == other.optimum.speed_reversals


def test_euler_is_less_accurate_on_replay(arm, rk4_default, euler_default):
    """Same basin (B), but Euler's nodes are not where its controls take the robot."""
    assert abs(euler_default.duration / rk4_default.duration - 1) < 5e-3
    assert euler_default.replay_gap > 1e3 * rk4_default.replay_gap
    assert euler_default.replay_gap > 1e-3 and rk4_default.replay_gap < 1e-6
    sim_e = cpptp.simulate(arm, euler_default.trajectory, dt=1e-3)
    sim_r = cpptp.simulate(arm, rk4_default.trajectory, dt=1e-3)
    assert sim_e.final_position_error > 10 * sim_r.final_position_error
    assert np.abs(sim_e.q[-1] - GOAL).max() > 0.05          # Euler misses the goal by > 0.05 rad


# simulate ends its steps on the nodes, where the held torque jumps, so dt = 1e-3 s replays as
# well as 1e-4 s; measured misses: RK4 shooting 3.7e-7 rad, 5.6e-7 rad/s; Legendre 5e-11 rad
REPLAY_TOL_Q, REPLAY_TOL_V = 1e-5, 1e-5


@pytest.mark.parametrize("which", ["rk4", "collocation"])
def test_replay_reaches_the_goal(arm, rk4_default, basin_a, which):
    res = rk4_default if which == "rk4" else basin_a
    sim = cpptp.simulate(arm, res.trajectory, dt=1e-3)
    assert np.abs(sim.q[-1] - GOAL).max() < REPLAY_TOL_Q
    assert np.abs(sim.qd[-1]).max() < REPLAY_TOL_V
    # the sampler's own replay (reset at each node) ends on the goal to the transcription's accuracy
    q, qd, _, _ = res.trajectory.sampler.sample(np.array([res.duration]))
    assert np.abs(q[0] - GOAL).max() < 1e-6 and np.abs(qd[0]).max() < 1e-5


def test_multistart_finds_the_better_optimum(arm, min_time):
    # Hermite-Simpson at N = 100 lands in B from the linear guess (at N = 50 it lands in A);
    # 3 of these 8 random via points lead to A
    ms = ocp.multistart(arm, min_time, ocp.HermiteSimpson(100), starts=8, seed=0, spread=1.0)
    default = ms.runs[0]
    assert default.optimum.speed_reversals[1] == 1
    assert ms.best.duration < default.duration / 1.01
    assert len(ms.optima) >= 2
    assert ms.optima[0].cost == pytest.approx(ms.best.cost)
    assert ms.best.optimum.speed_reversals[1] == 2
    assert sum(len(o.runs) for o in ms.optima) == sum(r.converged for r in ms.runs)
    _check_solved(arm, ms.best)


@pytest.mark.parametrize("method", [ocp.MultipleShooting(50, "rk4"), ocp.HermiteSimpson(50),
                                    ocp.MultipleShooting(50, "euler")], ids=lambda m: m.label)
def test_impossible_fixed_time_is_a_status(arm, method):
    res = ocp.solve(arm, ocp.MinimumEnergy(START, GOAL, duration=0.5), method)
    assert res.status in (cpptp.Status.INFEASIBLE, cpptp.Status.NOT_CONVERGED, cpptp.Status.NUMERICAL_FAILURE,
                          cpptp.Status.FAILED)
    assert not res.ok
    assert res.message.startswith("EXIT:")
    assert res.constraint_violation > 1e-3


# -- OCP1, OCP2, the compromise, time-energy ------------------------------------------------------
@pytest.fixture(scope="module")
def fixed_time_results(arm):
    method = ocp.MultipleShooting(60)
    return {name: ocp.solve(arm, problem, method) for name, problem in [
        ("ocp1", ocp.MinimumEnergy(START, GOAL, duration=3.0)),
        ("ocp2", ocp.Quadratic(START, GOAL, duration=3.0)),
        ("compromise", ocp.Compromise(START, GOAL, duration=3.0)),
        ("compromise_g", ocp.Compromise(START, GOAL, duration=3.0, G=1e6)),
    ]}


def test_fixed_time_problems(arm, fixed_time_results):
    r = fixed_time_results
    for res in r.values():
        _check_solved(arm, res)
        assert res.duration == pytest.approx(3.0)
    # OCP1's cost is the control energy of its motion, and no other feasible motion does better
    energy = lambda t, q, qd, tau: (tau ** 2).sum(axis=1)  # noqa: E731
    e1 = _integral(r["ocp1"], energy)
    assert r["ocp1"].cost == pytest.approx(e1, rel=1e-6)
    assert e1 < _integral(r["ocp2"], energy)
    # OCP2's cost, recomputed from its samples, is lower than on OCP1's motion
    q2 = np.diag([1.0, 1.0, 0.01, 0.01])

    def ocp2(t, q, qd, tau):
        x = np.hstack([q, qd]) - np.r_[GOAL, 0.0, 0.0]
        return np.einsum("ki,ij,kj->k", x, q2, x) + 1e-5 * (tau ** 2).sum(axis=1)

    assert r["ocp2"].cost == pytest.approx(_integral(r["ocp2"], ocp2), rel=1e-6)
    assert r["ocp2"].cost < _integral(r["ocp1"], ocp2)
    # the compromise's goal is soft: a larger terminal weight G gets closer
    miss = {k: np.abs(r[k].x_nodes[-1] - np.r_[GOAL, 0.0, 0.0]).max() for k in ("compromise", "compromise_g")}
    assert miss["compromise_g"] < miss["compromise"] / 10
    assert np.abs(r["ocp1"].x_nodes[-1] - np.r_[GOAL, 0.0, 0.0]).max() < 1e-8


@pytest.mark.slow
def test_time_energy_between_min_time_and_slow(arm, rk4_default):
    method = ocp.MultipleShooting(100)
    te = ocp.solve(arm, ocp.TimeEnergy(START, GOAL, time_weight=1.0, energy_weight=1.0), method)
    _check_solved(arm, te)
    assert te.duration > rk4_default.duration
    # its objective is the DP's eq. 6 evaluated on the trajectory's own samples
    j = _integral(te, lambda t, q, qd, tau: 1.0 + ((tau / arm.limits.max_torque) ** 2).sum(axis=1))
    assert te.cost == pytest.approx(j, rel=1e-9)
    heavier = ocp.solve(arm, ocp.TimeEnergy(START, GOAL, time_weight=1.0, energy_weight=5.0), method, guess=te)
    assert heavier.duration > te.duration


@pytest.mark.slow
def test_compromise_free_time(arm):
    res = ocp.solve(arm, ocp.Compromise(START, GOAL, duration=None, time_weight=10.0),
                    ocp.MultipleShooting(60))
    _check_solved(arm, res)
    slower = ocp.solve(arm, ocp.Compromise(START, GOAL, duration=None, time_weight=1.0),
                       ocp.MultipleShooting(60), guess=res)
    assert slower.duration > res.duration


# -- friction and acceleration limits ------------------------------------------------------------------
def test_friction_and_what_the_coulomb_smoothing_costs():
    arm = Planar2DoF(viscous=(20.0, 8.0), coulomb=(60.0, 30.0))
    problem = ocp.MinimumEnergy(START, GOAL, duration=3.0)
    gaps, miss = {}, {}
    for eps in (0.3, 0.01):
        res = ocp.solve(arm, problem, ocp.Collocation(60), options=ocp.SolverOptions(coulomb_epsilon=eps))
        _check_solved(arm, res)
        gaps[eps] = res.replay_gap
        # the torque includes friction: replay it through the robot's exact-sign friction
        sim = cpptp.simulate(arm, res.trajectory, dt=1e-3)
        miss[eps] = np.abs(sim.q[-1] - GOAL).max()
    # a wider smoothing plans with a friction further from the robot's: larger replay errors
    assert gaps[0.3] > 10 * gaps[0.01]
    assert miss[0.3] > 5 * miss[0.01]
    assert miss[0.01] < 1e-2            # 3 s open loop through the exact sign(v): measured 4.5e-3 rad


def test_acceleration_limit_is_met_between_nodes():
    arm = Planar2DoF(max_joint_acceleration=6.0)
    for method in (ocp.MultipleShooting(60), ocp.Collocation(40), ocp.Collocation(40, implicit=True)):
        res = ocp.solve(arm, ocp.MinimumTime(START, GOAL), method)
        _check_solved(arm, res)
        assert res.trajectory.audit(arm, dt=1e-3).worst("acceleration").ratio > 0.999   # active


def test_position_limits_are_met_between_nodes():
    """Joint ranges hold between the nodes too (bounds tightened where the replay crosses them)."""
    arm = Planar2DoF(lower_position=[-2.0, -0.3], upper_position=[0.5, 1.0], max_joint_acceleration=[8.0, 12.0])
    problem = ocp.MinimumTime([-1.5, 0.0], [-0.2, 0.2])
    for method in (ocp.MultipleShooting(20), ocp.HermiteSimpson(20), ocp.Collocation(20, 2, "radau", implicit=True)):
        res = ocp.solve(arm, problem, method)
        assert res.ok, res.message
        audit = res.trajectory.audit(arm, dt=1e-4)
        assert audit.worst("position").ratio <= 1 + 1e-6, (method.label, str(audit))
        assert audit.worst_ratio <= 1 + 1e-6, (method.label, str(audit))


def test_remaining_excess_is_reported():
    """Without tightening rounds, an excess between the nodes is measured and named in the message."""
    arm = Planar2DoF(lower_position=[-2.0, -0.3], upper_position=[0.5, 1.0], max_joint_acceleration=[8.0, 12.0])
    problem = ocp.MinimumTime([-1.5, 0.0], [-0.2, 0.2])
    res = ocp.solve(arm, problem, ocp.MultipleShooting(20), options=ocp.SolverOptions(limit_refinements=0))
    assert res.refinements == 0
    # IPOPT solved the NLP; the motion it returns does not keep its limits, and the status says so
    assert res.solver_status == "Solve_Succeeded" and res.status is cpptp.Status.LIMITS_EXCEEDED and not res.ok
    audit = res.trajectory.audit(arm, dt=1e-4)
    assert audit.worst_ratio > 1 + 1e-4                       # the node-only solution crosses a limit
    assert res.limit_excess == pytest.approx(audit.worst_ratio, rel=1e-4)
    assert "x its limit" in res.message and "joint" in res.message
    assert "limit_refinements" in res.message and res.message.endswith("[Solve_Succeeded]")


def test_diverging_replay_is_not_an_exception():
    """A stiff model whose between-node replay diverges still returns a result, saying so."""
    d = Planar2DoF()
    arm = Planar2DoF(b1=d.b1 * 1e-4, b2=d.b2 * 1e-4, b3=d.b3 * 1e-4, b4=d.b4 * 1e-4, b5=d.b5 * 1e-4,
                     g1=d.g1 * 1e-4, g2=d.g2 * 1e-4, viscous=(100.0, 100.0), coulomb=(1.0, 1.0))
    res = ocp.solve(arm, ocp.MinimumEnergy(START, GOAL, duration=3.0), ocp.Collocation(30))
    assert res.converged, res.message          # IPOPT solves the NLP
    assert "diverged" in res.message                 # but the replay through the robot does not hold
    assert res.status is cpptp.Status.INACCURATE and not res.ok
    assert np.isnan(res.limit_excess)
    assert res.trajectory is None or np.all(np.isfinite(res.trajectory.q))


def test_dp_and_ocp_on_the_same_cost(arm):
    """TimeEnergy is the DP's eq. 6: the free-path optimum costs no more than the straight-line DP profile.

    Measured: DP (N = 1000, k_E = 1) 3.7095 at t_e = 2.783 s; OCP (Legendre N = 100, from the
    DP trajectory) 3.2913 at t_e = 2.780 s.  Minimum time: DP 2.2359 s, OCP 2.1730 s.
    """
    from cpptp.cp import solve as dp_solve
    from cpptp.paths import JointPath

    path = JointPath([START, GOAL])
    dp = dp_solve(arm, path, options=DPOptions(grid=1000, energy_weight=1.0, levels=40))
    assert dp.ok, dp.message
    # the DP's cost, recomputed from its trajectory at 0.1 ms
    fine = dp.trajectory.resample(1e-4)
    integrand = 1.0 + ((fine.tau / arm.limits.max_torque) ** 2).sum(axis=1)
    assert dp.cost == pytest.approx(np.trapezoid(integrand, fine.t), rel=1e-3)
    te = ocp.solve(arm, ocp.TimeEnergy(START, GOAL, time_weight=1.0, energy_weight=1.0), ocp.Collocation(100),
                   guess=dp.trajectory)
    _check_solved(arm, te)
    assert te.guess == "trajectory"
    assert te.cost < dp.cost
    # minimum time: the free path is faster than the straight line's time-optimal profile
    fastest = dp_solve(arm, path, options=DPOptions(grid=1000))
    mt = ocp.solve(arm, ocp.MinimumTime(START, GOAL, effort=0.0), ocp.Collocation(100), guess=fastest.trajectory)
    _check_solved(arm, mt)
    assert mt.duration < fastest.duration


# -- statuses: IPOPT converged, but the motion it returns breaks its promise --------------------------
def test_speed_passed_between_nodes_without_refinements_is_limits_exceeded():
    """Hermite-Simpson N = 15 with acceleration limits: the node-only solution passes a speed limit by 0.28 %."""
    arm = Planar2DoF(max_joint_acceleration=[30.0, 30.0])
    method = ocp.HermiteSimpson(15)
    res = ocp.solve(arm, ocp.MinimumTime(START, GOAL), method, options=ocp.SolverOptions(limit_refinements=0))
    assert res.status is cpptp.Status.LIMITS_EXCEEDED and not res.ok and res.solver_status == "Solve_Succeeded"
    audit = res.trajectory.audit(arm, dt=1e-3)
    assert not audit.ok and audit.worst().limit == "speed"            # the status says what the audit finds
    assert res.limit_excess == pytest.approx(audit.worst_ratio, rel=1e-4)
    worst = audit.worst()
    interval = int(np.searchsorted(res.t_nodes, worst.time, side="right")) - 1
    assert f"speed of joint {worst.joint} in interval {interval} reaches" in res.message
    assert "limit_refinements" in res.message and "N = 15" in res.message
    # the default refinements fix it, and the status is IPOPT's again
    fixed = ocp.solve(arm, ocp.MinimumTime(START, GOAL), method)
    assert fixed.status is cpptp.Status.OK and fixed.trajectory.audit(arm, dt=1e-3).ok, fixed.message


def test_coarse_euler_is_inaccurate():
    """Euler N = 10: solved, but each interval's replay misses its next node by up to 0.24 rad."""
    arm = Planar2DoF()
    method = ocp.MultipleShooting(10, ocp.Integrator.EULER)
    res = ocp.solve(arm, ocp.MinimumTime(START, GOAL), method)
    assert res.status is cpptp.Status.INACCURATE and not res.ok and res.solver_status == "Solve_Succeeded"
    assert res.replay_gap > 0.1
    gaps = res.trajectory.sampler.node_gaps()[:, :2]
    i, k = np.unravel_index(int(np.argmax(gaps)), gaps.shape)
    assert f"interval {i} " in res.message and f"node {i + 1} at joint {k}" in res.message
    assert "more intervals" in res.message and "RK4" in res.message
    # the open-loop replay of the whole motion misses the goal: what the status warns of
    assert np.abs(cpptp.simulate(arm, res.trajectory, dt=1e-3).q[-1] - GOAL).max() > 0.5
    # the threshold is the option's: a tolerance above the gap makes the same motion ok
    loose = ocp.solve(arm, ocp.MinimumTime(START, GOAL), method, options=ocp.SolverOptions(replay_tolerance=1.0))
    assert loose.status is cpptp.Status.OK and loose.replay_gap == pytest.approx(res.replay_gap)


@pytest.mark.parametrize("method", [ocp.MultipleShooting(50, "midpoint"), ocp.MultipleShooting(50, "heun"),
                                    ocp.MultipleShooting(50), ocp.HermiteSimpson(50), ocp.Collocation(50)],
                         ids=lambda m: m.label)
def test_defaults_at_n50_are_ok_on_the_seed_arm(arm, min_time, method):
    """The coarsest defaults measured (midpoint/Heun N = 50: gap 3.8e-4 rad) stay within replay_tolerance."""
    res = ocp.solve(arm, min_time, method)
    assert res.status is cpptp.Status.OK, res.message
    assert res.replay_gap <= ocp.SolverOptions().replay_tolerance


def test_multistart_prefers_an_ok_start_to_a_cheaper_inaccurate_one(arm, min_time, monkeypatch):
    """The best start is the cheapest ok one; a cheaper converged start whose motion misses nodes is not."""
    import dataclasses

    real = ocp.solve(arm, min_time, ocp.MultipleShooting(10, ocp.Integrator.EULER))
    inaccurate = dataclasses.replace(real, cost=1.0)                       # the cheapest, not ok
    fine = dataclasses.replace(real, status=cpptp.Status.OK, cost=2.0)
    failed = dataclasses.replace(real, status=cpptp.Status.NOT_CONVERGED,
                                 solver_status="Maximum_Iterations_Exceeded", cost=0.5,
                                 constraint_violation=1.0)
    answers = iter([inaccurate, fine, failed])
    monkeypatch.setattr(ocp.PreparedOCP, "solve", lambda self, guess=None: next(answers))
    ms = ocp.multistart(arm, min_time, ocp.MultipleShooting(10, ocp.Integrator.EULER), starts=2)
    assert ms.best is fine and ms.ok
    # the NLP optima count the converged starts, ok or not
    assert [o.cost for o in ms.optima] == [1.0, 2.0]
    # with no ok start, the cheapest converged one (its status says what is wrong with it)
    answers = iter([inaccurate, failed])
    ms = ocp.multistart(arm, min_time, ocp.MultipleShooting(10, ocp.Integrator.EULER), starts=1)
    assert ms.best is inaccurate and ms.status is cpptp.Status.INACCURATE and not ms.ok
