"""cpptp.ocp: input validation, result types, the held-control sampler."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("casadi")

import cpptp  # noqa: E402
from cpptp import ocp  # noqa: E402
from cpptp.errors import CpptpValueError  # noqa: E402
from cpptp.robots import Planar2DoF  # noqa: E402

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])


@pytest.fixture(scope="module")
def arm():
    return Planar2DoF()


# -- bad input raises CpptpValueError naming the argument ---------------------------------------------
@pytest.mark.parametrize("make, words", [
    (lambda: ocp.MultipleShooting(0), "N = 0"),
    (lambda: ocp.MultipleShooting(-3), "N = -3"),
    (lambda: ocp.MultipleShooting(2.5), "N = 2.5"),
    (lambda: ocp.MultipleShooting(True), "N = True"),
    (lambda: ocp.MultipleShooting(10, "rk5"), "integrator = 'rk5'"),
    (lambda: ocp.MultipleShooting(10, steps=0), "steps = 0"),
    (lambda: ocp.Collocation(10, degree=0), "degree = 0"),
    (lambda: ocp.Collocation(10, degree=12), "degree = 12"),
    (lambda: ocp.Collocation(10, scheme="lobatto"), "scheme = 'lobatto'"),
    (lambda: ocp.Collocation(10, implicit="yes"), "implicit"),
    (lambda: ocp.HermiteSimpson(-1), "N = -1"),
    (lambda: ocp.MinimumEnergy(START, GOAL, duration=-1.0), "duration = -1.0"),
    (lambda: ocp.MinimumEnergy(START, GOAL, duration=float("nan")), "duration = nan"),
    (lambda: ocp.MinimumEnergy([np.nan, 0.0], GOAL), "start[0] = nan"),
    (lambda: ocp.MinimumTime(START, GOAL, effort=-1e-3), "effort = -0.001"),
    (lambda: ocp.MinimumTime(START, GOAL, min_duration=2.0, max_duration=1.0), "min_duration"),
    (lambda: ocp.TimeEnergy(START, GOAL, time_weight=0.0), "time_weight = 0.0"),
    (lambda: ocp.Compromise(START, GOAL, duration=None), "time_weight"),
    (lambda: ocp.SolverOptions(tolerance=0.0), "SolverOptions.tolerance = 0.0"),
    (lambda: ocp.SolverOptions(max_iter=-1), "max_iter = -1"),
    (lambda: ocp.SolverOptions(hessian="bfgs"), "hessian = 'bfgs'"),
    (lambda: ocp.SolverOptions(mu_strategy="fast"), "mu_strategy = 'fast'"),
    (lambda: ocp.SolverOptions(coulomb_epsilon=-1.0), "coulomb_epsilon = -1.0"),
    (lambda: ocp.SolverOptions(replay_tolerance=0.0), "SolverOptions.replay_tolerance = 0.0"),
    (lambda: ocp.LinearGuess(duration=0.0), "duration = 0.0"),
    (lambda: ocp.LinearGuess(duration="abc"), "duration = 'abc'"),
    (lambda: ocp.LinearGuess(duration="2"), "duration = '2'"),
    (lambda: ocp.MinimumEnergy(START, GOAL, duration="3"), "duration = '3' must be a number, not a string"),
    (lambda: ocp.MinimumEnergy(START, GOAL, duration=True), "duration = True must be a number, not a bool"),
])
def test_bad_input_is_a_value_error(make, words):
    with pytest.raises(CpptpValueError) as info:
        make()
    assert words in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("problem, method, guess, words", [
    (ocp.MinimumTime([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]), ocp.MultipleShooting(5), None, "start must have shape (2,)"),
    (ocp.MinimumTime(START, [0.0, 0.0, 0.0]), ocp.MultipleShooting(5), None, "goal must have shape (2,)"),
    (ocp.MinimumEnergy(START, GOAL, R=np.ones((3, 3))), ocp.MultipleShooting(5), None, "R must have shape (2, 2)"),
    (ocp.Quadratic(START, GOAL, Q=-np.eye(4)), ocp.MultipleShooting(5), None, "Q must be positive semidefinite"),
    (ocp.MinimumTime(START, GOAL), "rk4", None, "method = 'rk4'"),
    ("OCP3", ocp.MultipleShooting(5), None, "problem = 'OCP3'"),
    (ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(5), "linear", "guess = 'linear'"),
    (ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(5), ocp.LinearGuess(via=([1.0, 2.0, 3.0],)), "via[0]"),
])
def test_bad_solve_arguments(arm, problem, method, guess, words):
    with pytest.raises(CpptpValueError) as info:
        ocp.solve(arm, problem, method, guess=guess)
    assert words in str(info.value)


def test_strings_become_enums():
    m = ocp.MultipleShooting(10, "heun", steps=2)
    assert m.integrator is ocp.Integrator.HEUN and m.label == "shooting-heunx2"
    c = ocp.Collocation(10, 2, "radau")
    assert c.scheme is ocp.CollocationScheme.RADAU
    assert ocp.SolverOptions(hessian="limited-memory").hessian is ocp.Hessian.LIMITED_MEMORY


def test_collocation_coefficients_integrate_polynomials():
    """Independent check of the Lagrange basis: derivative and quadrature are exact on polynomials."""
    for scheme in ("legendre", "radau"):
        for d in (1, 2, 3, 5):
            tau, c, dd, b = ocp.Collocation(4, d, scheme).coefficients()
            for p in range(d + 1):
                vals = tau ** p
                assert np.allclose(c.T @ vals, p * tau ** max(p - 1, 0) * (p > 0), atol=1e-9)
                assert math.isclose(dd @ vals, 1.0, abs_tol=1e-9)
            # quadrature on the collocation points (weight of tau_0 is not used)
            assert math.isclose(b[1:].sum(), 1.0, abs_tol=1e-12)
            exact_to = 2 * d - 1 if scheme == "legendre" else 2 * d - 2
            for p in range(exact_to + 1):
                assert math.isclose(b[1:] @ tau[1:] ** p, 1.0 / (p + 1), abs_tol=1e-10)


# -- results ------------------------------------------------------------------------------------------
def test_result_fields_and_trajectory(arm):
    res = ocp.solve(arm, ocp.MinimumEnergy(START, GOAL, duration=3.0), ocp.MultipleShooting(30),
                    options=ocp.SolverOptions(samples_per_interval=2))
    assert res.status is cpptp.Status.OK and res.ok
    assert "Optimal Solution Found" in res.message
    assert res.iterations > 0 and (res.timing.build + res.timing.setup) > 0 and res.timing.solve > 0
    assert res.duration == pytest.approx(3.0)
    tr = res.trajectory
    assert isinstance(tr, cpptp.Trajectory) and tr.source == "ocp"
    assert tr.joint_names == arm.joint_names and tr.robot_name == arm.name      # what files and figures name
    assert tr.t.shape == (30 * 3 + 1,) and tr.q.shape == (91, 2)
    assert np.allclose(tr.t[::3], res.t_nodes)
    # tau is the held control; qdd the robot's forward dynamics of it
    assert np.allclose(tr.tau[:-1:3], res.u)
    for q, v, a, tau in zip(tr.q, tr.qd, tr.qdd, tr.tau):
        assert np.allclose(a, arm.forward_dynamics(q, v, tau), rtol=1e-12, atol=1e-9)
    assert res.trajectory.audit(arm).ok
    # the objective is the problem's cost, recomputed independently from the samples
    assert res.cost == pytest.approx(tr.control_energy(dt=1e-4), rel=1e-4)
    assert "MinimumEnergy" in res.summary()


def test_simulate_steps_onto_node_times_that_are_multiples_of_dt(arm):
    """Node times k·0.05 s and a 1 ms grid meet within rounding: each step must start on the new torque.

    (Regression: keeping the grid time a rounding error before the node started the next step on
    the previous interval's torque, an O(dt) error in the replay.)
    """
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(4)
    big_n = 20
    t_nodes = np.linspace(0.0, 1.0, big_n + 1)
    u = rng.uniform(-300.0, 300.0, size=(big_n, 2))
    x0 = np.array([-1.0, 0.5, 0.0, 0.0])
    # nodes on the exact motion, so that the replay has no node gaps
    x_nodes = [x0]
    f = lambda i: (lambda s, x: np.r_[x[2:], arm.forward_dynamics(x[:2], x[2:], u[i])])  # noqa: E731
    for i in range(big_n):
        sol = solve_ivp(f(i), (t_nodes[i], t_nodes[i + 1]), x_nodes[-1], rtol=1e-11, atol=1e-11)
        x_nodes.append(sol.y[:, -1])
    x_nodes = np.array(x_nodes)
    sampler = ocp.HeldControlSampler(arm, t_nodes, x_nodes, u, max_step=1e-4)
    q, qd, qdd, tau = sampler.sample(t_nodes)
    traj = cpptp.Trajectory(t_nodes, q, qd, qdd, tau, source="test", sampler=sampler)
    for dt in (1e-3, 1e-4):
        sim = cpptp.simulate(arm, traj, dt=dt)
        assert np.abs(sim.q[-1] - x_nodes[-1, :2]).max() < 1e-7, dt


def test_held_control_sampler_against_scipy(arm):
    """The sampler's motion is the robot's forward dynamics under the held torque (solve_ivp check)."""
    from scipy.integrate import solve_ivp

    t_nodes = np.array([0.0, 0.3, 0.5])
    x_nodes = np.array([[-1.0, 0.5, 0.2, -0.1], [0.0, 0.0, 0.0, 0.0], [0.3, 0.1, 1.0, 0.5]])
    u = np.array([[400.0, -100.0], [-200.0, 250.0]])
    sampler = ocp.HeldControlSampler(arm, t_nodes, x_nodes, u, max_step=1e-3)
    t = np.array([0.5, 0.01, 0.3, 0.1, 0.29999, 0.41])           # unsorted on purpose
    q, qd, qdd, tau = sampler.sample(t)
    for k, tk in enumerate(t):
        i = 0 if tk < 0.3 else 1
        f = lambda s, x, i=i: np.r_[x[2:], arm.forward_dynamics(x[:2], x[2:], u[i])]  # noqa: E731
        if tk == t_nodes[i]:
            ref = x_nodes[i]
        else:
            ref = solve_ivp(f, (t_nodes[i], tk), x_nodes[i], rtol=1e-12, atol=1e-12).y[:, -1]
        assert np.allclose(np.r_[q[k], qd[k]], ref, atol=1e-9)
        assert np.allclose(tau[k], u[i])
        assert np.allclose(qdd[k], arm.forward_dynamics(q[k], qd[k], u[i]))
    gaps = sampler.node_gaps()
    assert gaps.shape == (2, 4) and gaps[0].max() > 0.01      # node 1 is not where interval 0 ends
    assert np.array_equal(sampler.breakpoints, t_nodes)
    with pytest.raises(CpptpValueError):
        ocp.HeldControlSampler(arm, t_nodes, x_nodes, u[:1])


@pytest.mark.parametrize("kwargs, words", [
    (dict(seed=-1), "seed = -1"),
    (dict(seed="x"), "seed = 'x'"),
    (dict(spread=None), "spread = None"),
    (dict(relative_tolerance=-1.0), "relative_tolerance = -1.0"),
    (dict(starts=0, include_default=False), "starts >= 1"),
])
def test_bad_multistart_arguments(arm, kwargs, words):
    with pytest.raises(CpptpValueError) as info:
        ocp.multistart(arm, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(5), **kwargs)
    assert words in str(info.value)


def test_optimum_signature_ignores_noise_and_short_arcs():
    """A joint that does not move has no reversals; arcs shorter than 2 % of the intervals are dropped."""
    rng = np.random.default_rng(0)
    big_n = 200
    u = np.zeros((big_n, 2))
    u[:, 0] = np.where(np.arange(big_n) < 100, 1000.0, -1000.0)
    u[50:53, 0] = 0.0                       # 3 intervals (1.5 %) inside: dropped
    u[:, 1] = np.where(np.arange(big_n) % 2 == 0, 1000.0, -1000.0)   # chatter, every arc 1 interval
    qd = np.zeros((big_n + 1, 2))
    qd[:, 0] = np.sin(np.linspace(0, np.pi, big_n + 1))
    qd[:, 1] = 1e-12 * rng.normal(size=big_n + 1)   # solver noise on a joint at rest
    sig = ocp.OptimumSignature.from_solution(u, qd, np.array([1000.0, 1000.0]), np.array([3.0, 3.0]))
    assert sig.torque_arcs == ("+-", "~")
    assert sig.speed_reversals == (0, 0)


def test_optimum_signature():
    u = np.r_[np.full(10, 1000.0), np.linspace(990, -990, 5), np.full(10, -1000.0)]
    u = np.stack([u, np.full(25, 3.0)], axis=1)
    qd = np.stack([np.sin(np.linspace(0, 3 * np.pi, 26)), np.linspace(0, 1, 26)], axis=1)
    sig = ocp.OptimumSignature.from_solution(u, qd, np.array([1000.0, 1000.0]))
    assert sig.torque_arcs == ("+o-", "o")
    assert sig.speed_reversals == (2, 0)
    assert sig.label == "j0:+o-(rev2) j1:o"


def test_guess_from_trajectory_and_result(arm):
    first = ocp.solve(arm, ocp.MinimumEnergy(START, GOAL, duration=3.0), ocp.MultipleShooting(20))
    again = ocp.solve(arm, ocp.MinimumEnergy(START, GOAL, duration=3.0), ocp.MultipleShooting(20), guess=first)
    assert again.guess == "trajectory" and first.guess == "linear"
    assert again.iterations < first.iterations
    assert again.cost == pytest.approx(first.cost, rel=1e-6)


def test_trajectory_guess_stretched_in_time_keeps_the_path(arm):
    """A guess of another duration: same path, speeds × stretch, torques by inverse dynamics of that pace."""
    from cpptp.ocp.guess import GuessEvaluator

    fast = ocp.solve(arm, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(30))
    assert fast.ok, fast.message
    problem = ocp.MinimumEnergy(START, GOAL, duration=3.0)
    ev = GuessEvaluator(arm, problem.terms(arm), fast.trajectory)
    s = np.linspace(0.05, 0.95, 7)
    stretch = fast.duration / 3.0
    q, qd, qdd, _ = fast.trajectory.sampler.sample(s * fast.duration)
    states = ev.states(s)
    np.testing.assert_allclose(states[:, :2], q)
    np.testing.assert_allclose(states[:, 2:], qd * stretch)
    expect = np.clip(arm.rnea_batch(q, qd * stretch, qdd * stretch ** 2), -980.0, 980.0)
    np.testing.assert_allclose(ev.torques(s), expect, rtol=1e-12, atol=1e-9)


def test_refinement_keeps_the_iterate_with_the_smallest_excess(arm, monkeypatch):
    """Bookkeeping of the tightening restarts, with the excess of each round forced: 1.5, 1.2, 1.4."""
    import cpptp.ocp.solver as solver_module

    excesses = iter([1.5, 1.2, 1.4])
    monkeypatch.setattr(solver_module, "worst_excess",
                        lambda rows, ext: (next(excesses), "speed of joint 1 in interval 3"))
    monkeypatch.setattr(solver_module, "tighten", lambda rows, bounds, ext, tol, values=None: True)
    res = ocp.solve(arm, ocp.MinimumEnergy(START, GOAL, duration=3.0), ocp.MultipleShooting(10),
                    options=ocp.SolverOptions(limit_refinements=2))
    assert res.status is cpptp.Status.LIMITS_EXCEEDED and res.solver_status == "Solve_Succeeded"
    assert res.refinements == 2
    assert res.limit_excess == 1.2
    assert "returned the solution of restart 1 of 2" in res.message
    assert "speed of joint 1 in interval 3 reaches 1.2 x its limit" in res.message


# -- the result protocol: cpptp.Status, and IPOPT's own return status as solver_status ----------------
@pytest.mark.parametrize("return_status, status", [
    ("Solve_Succeeded", cpptp.Status.OK),
    ("Solved_To_Acceptable_Level", cpptp.Status.ACCEPTABLE),
    ("Feasible_Point_Found", cpptp.Status.ACCEPTABLE),
    ("Infeasible_Problem_Detected", cpptp.Status.INFEASIBLE),
    ("Maximum_Iterations_Exceeded", cpptp.Status.NOT_CONVERGED),
    ("Maximum_CpuTime_Exceeded", cpptp.Status.NOT_CONVERGED),
    ("Maximum_WallTime_Exceeded", cpptp.Status.NOT_CONVERGED),
    ("Search_Direction_Becomes_Too_Small", cpptp.Status.NOT_CONVERGED),
    ("Restoration_Failed", cpptp.Status.NUMERICAL_FAILURE),
    ("Error_In_Step_Computation", cpptp.Status.NUMERICAL_FAILURE),
    ("Invalid_Number_Detected", cpptp.Status.NUMERICAL_FAILURE),
    ("Diverging_Iterates", cpptp.Status.NUMERICAL_FAILURE),
    ("User_Requested_Stop", cpptp.Status.FAILED),
    ("Invalid_Problem_Definition", cpptp.Status.FAILED),
    ("Invalid_Option", cpptp.Status.FAILED),
    ("Insufficient_Memory", cpptp.Status.FAILED),
    ("NonIpopt_Exception_Thrown", cpptp.Status.FAILED),
    ("a status IPOPT does not have", cpptp.Status.FAILED),
])
def test_ipopt_return_statuses_become_cpptp_statuses(return_status, status):
    from cpptp.ocp.result import classify

    verdict, message = classify(return_status)
    assert verdict is status
    assert message.startswith("EXIT: ") and message.endswith(f"[{return_status}]")


def test_results_carry_a_cpptp_status_and_ipopts_return_status(arm):
    problem, method = ocp.MinimumEnergy(START, GOAL, duration=3.0), ocp.MultipleShooting(30)
    solved = ocp.solve(arm, problem, method)
    assert solved.status is cpptp.Status.OK and solved.ok and solved.converged
    assert solved.solver_status == "Solve_Succeeded" and "[Solve_Succeeded]" in solved.message
    stopped = ocp.solve(arm, problem, method, options=ocp.SolverOptions(max_iter=2))
    assert stopped.status is cpptp.Status.NOT_CONVERGED and not stopped.ok and not stopped.converged
    assert stopped.solver_status == "Maximum_Iterations_Exceeded"
    assert stopped.message.startswith("EXIT: Maximum Number of Iterations Exceeded.")
    assert "(solver: Maximum_Iterations_Exceeded)" not in stopped.summary()   # the status says it already

    multi = ocp.multistart(arm, problem, method, starts=1)
    assert isinstance(multi, cpptp.MultiStartResult) and isinstance(multi.status, cpptp.Status)
    assert multi.status is multi.best.status is cpptp.Status.OK and multi.ok
    assert multi.message == f"2 of 2 starts ended ok; the best: {multi.best.message}"
    assert len(multi.runs) == 2 and all(isinstance(r.solver_status, str) for r in multi.runs)
    assert all(isinstance(o, cpptp.Optimum) for o in multi.optima) and multi.optima[0].cost == multi.cost
    assert sorted(i for o in multi.optima for i in o.runs) == [0, 1]
    assert multi.optima[0].label == multi.best.optimum.label and multi.optima[0].theta is None

    failed = ocp.multistart(arm, problem, method, starts=1, options=ocp.SolverOptions(max_iter=2))
    assert failed.status is cpptp.Status.NOT_CONVERGED and not failed.ok and failed.optima == []
    assert failed.message.startswith("0 of 2 starts ended ok; the best: EXIT: Maximum Number of Iterations")
    assert [r.solver_status for r in failed.runs] == ["Maximum_Iterations_Exceeded"] * 2


@pytest.mark.parametrize("ipopt, words", [
    ({"bogus_option": 1}, ["SolverOptions.ipopt['bogus_option'] = 1", "IPOPT has no option 'bogus_option'"]),
    ({"mu_stratgy": "adaptive"}, ["'mu_stratgy'", "did you mean 'mu_strategy'"]),
    ({"tol": "abc"}, ["SolverOptions.ipopt['tol'] = 'abc'", "must be a real number with 0 < tol"]),
    ({"ipopt.tol": -1e-8}, ["['ipopt.tol'] = -1e-08", "0 < tol"]),
    ({"mu_strategy": "sideways"}, ["['mu_strategy'] = 'sideways'", "is not one of ['monotone', 'adaptive']"]),
    ({"max_iter": 1.5}, ["['max_iter'] = 1.5", "must be an integer with 0 <= max_iter"]),
    ({"print_level": 13}, ["['print_level'] = 13", "0 <= print_level <= 12"]),
    ({"bound_frac": 0.75}, ["['bound_frac'] = 0.75", "0 < bound_frac <= 0.5"]),
    ({"hessian_approximation": True}, ["= True", "must be a string (one of ['exact', 'limited-memory'])"]),
    ({"sb": "maybe"}, ["['sb'] = 'maybe'", "one of ['yes', 'no']"]),
])
def test_raw_ipopt_options_are_checked_against_ipopts_own_registry(ipopt, words):
    # each used to pass here and end in CasADi's RuntimeError when the solver was built (or, on
    # other IPOPT builds, in a solve with status Invalid_Option)
    with pytest.raises(CpptpValueError) as info:
        ocp.SolverOptions(ipopt=ipopt)
    for text in words:
        assert text in str(info.value)


def test_valid_raw_ipopt_options_pass_and_reach_ipopt(arm):
    ipopt = {"bound_push": 1e-6, "ipopt.mu_init": 1e-2, "sb": "yes", "max_iter": 3, "mu_strategy": "MONOTONE",
             "tol": 1}
    options = ocp.SolverOptions(ipopt=ipopt)
    assert options.ipopt == ipopt
    res = ocp.solve(arm, ocp.MinimumTime(START, GOAL), ocp.Collocation(N=10), options=options)
    assert res.solver_status == "Maximum_Iterations_Exceeded"         # IPOPT took max_iter = 3


def test_nmpc_ipopt_options_are_checked_at_construction():
    mpc = pytest.importorskip("cpptp.mpc")
    with pytest.raises(mpc.MPCValueError, match=r"Ipopt\.ipopt\['mu_strategy'\] = 'sideways' is not one of"):
        mpc.Ipopt(ipopt={"mu_strategy": "sideways"})
    assert mpc.Ipopt(ipopt={"bound_push": 1e-6}).ipopt == {"bound_push": 1e-6}
