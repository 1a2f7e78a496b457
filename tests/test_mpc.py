"""Closed-loop NMPC on seed 001's arm (issue 8): model error, noise, stability, failures, tracking, bad input.

The plant with model error is seed 001's ``Planar2DoF(b1=180, b2=45)``; the
controller's model is the nominal arm.  Closed-loop runs are checked on the
plant's own record and through ``Trajectory.audit`` / ``cpptp.simulate``,
never on the solver's claims alone.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("casadi")

import cpptp  # noqa: E402
from cpptp import ocp  # noqa: E402
from cpptp.mpc import (FeedForward, Ipopt, LQRTerminal, MPCValueError, NMPC, QuadraticTerminal,  # noqa: E402
                       RealTimeIteration, SQP, StepInfo, check_terminal_decrease, simulate_closed_loop)
from cpptp.robots import Planar2DoF  # noqa: E402
from cpptp.cp import DPOptions  # noqa: E402

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
TARGET = np.r_[GOAL, 0.0, 0.0]
END_TOL = 0.01        # issue 8: each state within 0.01 of the target after 5 s
NOISE_TOL = 0.05      # issue 8: within 0.05 over the last second with sigma = 0.01


def _every_step_solved(run):
    """No fallback, no divergence; the status is the plant's audit (the seed's controller has no
    ``speed_margin``, so between samples the plant may pass a speed limit: LIMITS_EXCEEDED)."""
    assert run.fallbacks == 0 and run.status is not cpptp.Status.DIVERGED, run.message
    assert run.ok == run.audit.ok, run.message
    assert run.ok or run.status is cpptp.Status.LIMITS_EXCEEDED, run.message


@pytest.fixture(scope="module")
def model():
    return Planar2DoF()


@pytest.fixture(scope="module")
def plant():
    return Planar2DoF(b1=180.0, b2=45.0)


@pytest.fixture(scope="module")
def rti(model):
    return NMPC(model, target=GOAL, solver=RealTimeIteration())


# -- the three solver modes agree on one horizon problem ----------------------------------------------
def test_solver_modes_agree_on_one_step(model):
    x0 = np.r_[START, 0.0, 0.0]
    ip = NMPC(model, target=GOAL, solver=Ipopt())
    u_ip = ip.step(x0, t=0.0)
    assert ip.last_step.status is cpptp.Status.OK and ip.last_step.solver_status == "Solve_Succeeded"
    sqp = NMPC(model, target=GOAL, solver=SQP(tolerance=1e-9))
    u_sqp = sqp.step(x0, t=0.0)
    assert sqp.last_step.status is cpptp.Status.OK
    # repeated Gauss-Newton steps from the cold guess converge to the same optimum
    many = NMPC(model, target=GOAL, solver=RealTimeIteration(iterations=30))
    u_rti = many.step(x0, t=0.0)
    for u in (u_sqp, u_rti):
        assert np.allclose(u, u_ip, atol=1e-3 * 1000.0)
    assert abs(sqp.last_step.value - ip.last_step.value) <= 1e-6 * ip.last_step.value
    # the plan starts at the measurement and keeps the torque limits
    plan = ip.last_step.plan_states
    assert np.allclose(plan[0], x0, atol=1e-8)
    assert np.all(np.abs(ip.last_step.plan_torques) <= model.limits.max_torque * (1 + 1e-9))


# -- model error: closed loop reaches, open loop misses (seed 001 Fig. 4.1) ---------------------------
@pytest.mark.slow
def test_model_error_closed_loop_reaches_target_open_loop_misses(model, plant, rti):
    run = simulate_closed_loop(rti, plant, START, 5.0, progress=False)
    _every_step_solved(run)
    end = np.abs(run.x[-1] - TARGET)
    assert np.all(end <= END_TOL), end
    audit = run.trajectory.audit(plant, dt=1e-3)
    assert audit.worst("torque").ratio <= 1.0 + 1e-9

    ocp_res = ocp.solve(model, ocp.MinimumEnergy(START, GOAL, 3.0), ocp.MultipleShooting(150))
    assert ocp_res.ok, ocp_res.message
    open_loop = simulate_closed_loop(FeedForward(ocp_res.trajectory, model), plant, START, 5.0, progress=False)
    nominal = simulate_closed_loop(FeedForward(ocp_res.trajectory, model), model, START, 5.0, progress=False)
    # the OCP torques are right for the model (so the miss is the model error's) ...
    assert np.abs(nominal.x[150] - TARGET).max() <= END_TOL
    # ... and on the plant they end far away, at t_e and after
    assert np.abs(open_loop.x[150] - TARGET).max() > 10 * END_TOL
    assert np.abs(open_loop.x[-1] - TARGET).max() > 100 * end.max()


@pytest.mark.slow
def test_ipopt_and_sqp_reach_the_target_with_model_error(model, plant):
    for solver in (Ipopt(), SQP()):
        run = simulate_closed_loop(NMPC(model, target=GOAL, solver=solver), plant, START, 5.0, progress=False)
        _every_step_solved(run)
        assert np.all(np.abs(run.x[-1] - TARGET) <= END_TOL)


# -- noise (seed 001 Figs. 4.2-4.3) ------------------------------------------------------------------
@pytest.mark.slow
def test_noise_five_seeds_stays_near_target(plant, rti):
    for seed in range(5):
        run = simulate_closed_loop(rti, plant, START, 5.0, noise_std=0.01, seed=seed, progress=False)
        _every_step_solved(run)
        assert run.max_error_after(4.0) <= NOISE_TOL, (seed, run.max_error_after(4.0))
        # the controller saw noise, not the true state
        assert np.std(run.x_measured - run.x[:-1]) == pytest.approx(0.01, rel=0.15)


def test_noise_is_seeded(model, rti):
    a = simulate_closed_loop(rti, model, START, 0.2, noise_std=0.01, seed=3, progress=False)
    b = simulate_closed_loop(rti, model, START, 0.2, noise_std=0.01, seed=3, progress=False)
    c = simulate_closed_loop(rti, model, START, 0.2, noise_std=0.01, seed=4, progress=False)
    assert np.array_equal(a.x_measured, b.x_measured) and np.array_equal(a.u, b.u)
    assert not np.array_equal(a.x_measured, c.x_measured)


# -- stability (seed 001 section 5) ------------------------------------------------------------------
def test_terminal_decrease_holds_on_sampled_terminal_set(rti):
    ing = rti.terminal_ingredients
    assert ing.level is not None and ing.level > 0
    check = check_terminal_decrease(rti, samples=3000, seed=11)
    assert check.ok and check.admissible and check.worst_excess <= 0.0
    # the check can fail: a level set 8 times larger leaves the torque or speed limits
    assert not check_terminal_decrease(rti, samples=3000, seed=11, level=8 * ing.level).ok


def test_terminal_region_collapses_without_the_margin(model):
    # with P (almost) the plain LQR Riccati matrix the linear decrease is exactly -l, and the
    # nonlinear terms break the condition on all but a tiny neighbourhood of the target
    tight = NMPC(model, target=GOAL, terminal=LQRTerminal(margin=1e-6), solver=RealTimeIteration())
    wide = NMPC(model, target=GOAL, solver=RealTimeIteration())
    assert tight.terminal_ingredients.level < 1e-3 * wide.terminal_ingredients.level


@pytest.mark.slow
def test_value_decreases_along_the_nominal_loop(model):
    nmpc = NMPC(model, target=GOAL, solver=Ipopt())
    run = simulate_closed_loop(nmpc, model, START, 5.0, progress=False)
    _every_step_solved(run)
    dec = run.value_decrease()
    assert dec.ok, dec.worst
    assert np.all(np.diff(run.value) < 0)


# -- failures ---------------------------------------------------------------------------------------
def test_forced_solver_failure_is_survived_and_recorded(model):
    failing = NMPC(model, target=GOAL, solver=Ipopt(max_iter=1))
    run = simulate_closed_loop(failing, model, START, 0.5, progress=False)
    assert run.status is cpptp.Status.FALLBACK and not run.ok
    assert len(run.step_status) == 25 and run.fallbacks == 25
    assert np.all(np.isnan(run.value)) and np.all(np.isfinite(run.x))
    assert "previous plan" in run.message


def test_failure_after_a_good_step_applies_the_shifted_plan(model):
    nmpc = NMPC(model, target=GOAL, solver=Ipopt())
    x0 = np.r_[START, 0.0, 0.0]
    nmpc.step(x0, t=0.0)
    plan = nmpc.last_step.plan_torques
    nmpc.backend = Ipopt(max_iter=1).backend(nmpc.nlp, model)   # the next solve cannot converge
    x1 = nmpc.last_step.plan_states[1]
    u = nmpc.step(x1, t=nmpc.interval)
    assert nmpc.last_step.status is cpptp.Status.FALLBACK
    assert nmpc.last_step.solver_status == "Maximum_Iterations_Exceeded"
    assert np.allclose(u, plan[1])
    u2 = nmpc.step(x1, t=2 * nmpc.interval)
    assert np.allclose(u2, plan[2])


# -- the result protocol: cpptp.Status, and the solver's own words as solver_status --------------------
def test_steps_and_runs_carry_a_cpptp_status_and_the_solvers_own_status(model, rti):
    run = simulate_closed_loop(rti, model, START, 0.1, progress=False)
    assert run.status is cpptp.Status.OK and run.ok and run.solver_status == ""      # cpptp's own loop
    assert run.step_status == [cpptp.Status.OK] * 5
    assert run.step_solver_status == ["real-time iteration"] * 5
    step = rti.last_step
    assert isinstance(step, StepInfo) and step.status is cpptp.Status.OK
    assert step.solver_status == "real-time iteration" and step.message == "qp solved"
    open_loop = FeedForward(run.trajectory, model)
    open_loop.step(np.r_[START, 0.0, 0.0], t=0.0)
    assert open_loop.last_step.status is cpptp.Status.OK and open_loop.last_step.solver_status == "open-loop"

    failing = NMPC(model, target=GOAL, solver=Ipopt(max_iter=1))
    bad = simulate_closed_loop(failing, model, START, 0.04, progress=False)
    assert bad.status is cpptp.Status.FALLBACK and not bad.ok and bad.solver_status == ""
    assert bad.step_status == [cpptp.Status.FALLBACK] * 2
    assert bad.step_solver_status == ["Maximum_Iterations_Exceeded"] * 2
    step = failing.last_step
    assert step.status is cpptp.Status.FALLBACK and step.solver_status == "Maximum_Iterations_Exceeded"
    assert step.message.endswith("[Maximum_Iterations_Exceeded]: applied the shifted previous plan")


# -- tracking a time-optimal reference ---------------------------------------------------------------
@pytest.mark.slow
def test_tracking_beats_feed_forward_on_mismatched_plant(model, plant):
    from cpptp.cp import solve
    from cpptp.paths import JointPath

    planner = Planar2DoF(max_torque=900.0)     # 10 % torque margin for the feedback
    dp = solve(planner, JointPath([START, GOAL]), options=DPOptions(grid=1000))
    assert dp.status.ok
    ref = dp.trajectory
    duration = ref.duration + 1.0
    nmpc = NMPC(model, reference=ref, Q=[100.0, 100.0, 1.0, 1.0], solver=RealTimeIteration(), speed_margin=0.005)
    run = simulate_closed_loop(nmpc, plant, START, duration, progress=False)
    assert run.ok, run.message
    # with the speed bound 0.5 % inside the limit, the plant keeps every limit between the samples too
    assert run.trajectory.audit(plant, dt=1e-3).ok
    ff = simulate_closed_loop(FeedForward(ref, model), plant, START, duration, progress=False)
    exact_ff = cpptp.simulate(plant, ref)   # the feed-forward torques without sampling
    assert run.final_error() < 0.01
    assert run.final_error() < 0.01 * ff.final_error()
    assert np.abs(run.x[-1, :2] - GOAL).max() < 0.01 * exact_ff.final_position_error
    # the reference itself: the tracking error along the way stays small
    assert np.abs(run.error[:, :2]).max() < 0.05


# -- result: a Trajectory that replays -----------------------------------------------------------------
def test_closed_loop_trajectory_replays_and_exports(model, plant, rti, tmp_path):
    run = simulate_closed_loop(rti, plant, START, 0.6, progress=False)
    traj = run.trajectory
    assert isinstance(traj, cpptp.Trajectory) and traj.duration == pytest.approx(0.6)
    replay = cpptp.simulate(plant, traj, dt=1e-3)
    assert abs(replay.q[-1] - run.x[-1, :2]).max() < 1e-9
    audit = traj.audit(plant, dt=1e-3)
    assert audit.torque_mismatch < 1e-9
    traj.to_npz(tmp_path / "loop.npz")
    back = cpptp.Trajectory.load(tmp_path / "loop.npz")
    assert np.array_equal(back.tau, traj.tau)
    assert np.all(run.solve_time > 0) and np.all(run.step_time >= run.solve_time)
    assert np.all(run.iterations == 1)


def test_seed_weights_leave_the_arm_without_torque(model, plant):
    # seed 001's Q = I, R = I on unscaled torques, no terminal cost: torque costs 1e6 per kNm², a
    # position error of a few rad costs ~10, so the controller barely acts and the arm swings under gravity
    seed = NMPC(model, target=GOAL, Q=1.0, R=1.0, control_scale=1.0, terminal=QuadraticTerminal(0.0),
                solver=RealTimeIteration())
    run = simulate_closed_loop(seed, plant, START, 1.0, progress=False)
    assert np.abs(run.u).max() < 1.0
    assert np.abs(run.x[-1] - TARGET).max() > 1.0


# -- bad input --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, words", [
    (dict(horizon=-1.0), ["horizon", "-1.0"]),
    (dict(horizon=0.0), ["horizon"]),
    (dict(intervals=0), ["intervals", "0"]),
    (dict(Q=[1.0, -1.0, 1.0, 1.0]), ["Q", "positive semidefinite", "-1"]),
    (dict(R=[1.0, 0.0]), ["R", "positive definite"]),
    (dict(R=[[1.0, 2.0], [0.0, 1.0]]), ["R", "symmetric"]),
    (dict(Q=np.eye(3)), ["Q", "(4, 4)"]),
    (dict(control_scale=[1000.0, 0.0]), ["control_scale[1]", "joint 1"]),
    (dict(transcription=ocp.Collocation(50)), ["transcription", "MultipleShooting"]),
    (dict(transcription=ocp.MultipleShooting(20)), ["transcription.N", "20", "50"]),
    (dict(solver="ipopt"), ["solver", "'ipopt'"]),
    (dict(terminal="lqr"), ["terminal"]),
    (dict(target=[1.0, 2.0, 3.0]), ["target", "(3,)"]),
    (dict(target=None), ["target", "reference"]),
    (dict(speed_margin=1.0), ["speed_margin", "1.0", "< 1"]),
])
def test_bad_controller_input_raises_named_error(model, kwargs, words):
    args = dict(target=GOAL, solver=RealTimeIteration())
    args.update(kwargs)
    with pytest.raises(MPCValueError) as info:
        NMPC(model, **args)
    assert issubclass(info.type, cpptp.errors.CpptpValueError)
    for word in words:
        assert word in str(info.value), (word, str(info.value))


def test_bad_loop_input_raises_named_error(model, rti):
    with pytest.raises(MPCValueError, match=r"x_measured must have shape \(4,\).*\(3,\)"):
        rti.step([0.0, 0.0, 0.0], t=0.0)
    with pytest.raises(MPCValueError, match=r"period = 1.5 s is larger than the controller's horizon = 1.0 s"):
        simulate_closed_loop(rti, model, START, 5.0, period=1.5)
    with pytest.raises(MPCValueError, match=r"x0 must have shape"):
        simulate_closed_loop(rti, model, [1.0, 2.0, 3.0], 1.0)
    with pytest.raises(MPCValueError, match=r"noise_std = -0.1"):
        simulate_closed_loop(rti, model, START, 1.0, noise_std=-0.1)
    with pytest.raises(MPCValueError, match=r"duration = -1"):
        simulate_closed_loop(rti, model, START, -1.0)
    # issue 16: NumPy's own TypeError before
    with pytest.raises(MPCValueError, match=r"seed = 'x' must be an integer"):
        simulate_closed_loop(rti, model, START, 1.0, seed="x")
    with pytest.raises(MPCValueError, match=r"seed = -1"):
        simulate_closed_loop(rti, model, START, 1.0, seed=-1)
    with pytest.raises(MPCValueError, match=r"Ipopt.max_iter = 0"):
        Ipopt(max_iter=0)
    with pytest.raises(MPCValueError, match=r"level"):
        check_terminal_decrease(rti, level=-1.0)


def test_unstable_discretisation_is_refused_by_the_lqr_terminal():
    # the UR5's light wrist without rotor inertia, with smoothed Coulomb friction (slope r / eps = 28
    # Nm s/rad), is far too stiff for one RK4 step of 20 ms: the terminal ingredients say so instead
    # of returning nonsense
    pytest.importorskip("pinocchio")
    from cpptp.robots import load

    with pytest.raises(MPCValueError, match=r"spectral radius .* >= 1.*steps per interval"):
        NMPC(load("ur5", rotor_inertia=None), horizon=0.5, intervals=25, target=[0.5, -1.0, 1.0, 0.0, 0.5, 0.0],
             solver=RealTimeIteration())


def test_prepare_converges_to_the_ipopt_solution_and_warm_starts_the_loop(model, plant):
    x0 = np.r_[START, 0.0, 0.0]
    ip = NMPC(model, target=GOAL, solver=Ipopt())
    u_ip = ip.step(x0, t=0.0)
    rti = NMPC(model, target=GOAL, solver=RealTimeIteration())
    info = rti.prepare(x0, t=0.0)
    assert info.status.ok and 1 < info.iterations < 100
    assert np.allclose(info.plan_torques[0], u_ip, atol=1e-2)
    assert info.value == pytest.approx(ip.last_step.value, rel=1e-6)
    run = simulate_closed_loop(rti, plant, START, 1.0, progress=False, prepare=True)
    # the first step starts from the prepared plan: one QP, and the torque IPOPT would apply
    assert np.allclose(run.u[0], u_ip, atol=1e-2)
    assert run.fallbacks == 0 and np.all(run.iterations == 1)
    # without a speed_margin the mismatched plant may pass a speed limit between samples: the status says
    assert run.ok == run.audit.ok and (run.ok or run.status is cpptp.Status.LIMITS_EXCEEDED)


# -- status: the plant's motion audited at the end of the run --------------------------------------------
def test_plant_passing_a_speed_limit_is_limits_exceeded(rti, plant):
    """Noise 0.05 pushes the mismatched plant past its speed limit between samples (every step solves)."""
    run = simulate_closed_loop(rti, plant, START, 1.5, noise_std=0.05, seed=0, progress=False)
    assert run.fallbacks == 0
    assert run.status is cpptp.Status.LIMITS_EXCEEDED and not run.ok
    audit = run.trajectory.audit(plant, dt=1e-3)       # the check the status rests on, done again
    assert not audit.ok and run.audit.worst_ratio == pytest.approx(audit.worst_ratio)
    worst = audit.worst()
    assert f"{worst.limit} of joint {worst.joint} ({plant.joint_names[worst.joint]})" in run.message
    assert f"t = {worst.time:.4f} s" in run.message and "speed_margin" in run.message
    # without the audit the status promises nothing between samples, and says so
    unaudited = simulate_closed_loop(rti, plant, START, 1.5, noise_std=0.05, seed=0, progress=False,
                                     audit_dt=None)
    assert unaudited.status is cpptp.Status.OK and unaudited.audit is None
    assert "not audited" in unaudited.message


def test_clean_run_keeps_its_audit(rti, plant):
    run = simulate_closed_loop(rti, plant, START, 0.4, progress=False)
    assert run.status is cpptp.Status.OK and run.audit.ok and run.audit.dt == pytest.approx(1e-3)
    assert run.trajectory.joint_names == plant.joint_names and run.trajectory.robot_name == plant.name
    with pytest.raises(MPCValueError, match="audit_dt"):
        simulate_closed_loop(rti, plant, START, 0.4, progress=False, audit_dt=-1.0)
