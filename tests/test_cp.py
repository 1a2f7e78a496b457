"""The phase-plane DP: cross-checked against toppra, audited, replayed."""

import math

import numpy as np
import pytest

import cpptp
from cpptp import Status
from cpptp.cp import DPOptions, LimitEnforcement, project, solve
from cpptp.paths import JointPath
from cpptp.reference import Scheme, toppra_solve
from cpptp.robots import Planar2DoF, load

SEED_START = np.array([-5.0, -4.0])
SEED_GOAL = np.array([math.pi / 2, 0.0])


@pytest.fixture(scope="module")
def ur5_torque_speed():
    """The UR5 with torque and speed limits only (issue 3's cross-check case)."""
    return load("ur5", friction=None, max_joint_acceleration=None)


@pytest.fixture(scope="module")
def ur5_path():
    rng = np.random.default_rng(5)
    return JointPath(rng.uniform(-2.0, 2.0, size=(5, 6)))


#: Largest t_e cost of holding the limits between grid points against the
#: grid-point-only profile at N = 1000 (docs/cp.md; benchmarks/robustness.py).
THROUGHOUT_COST_N1000 = 1e-3

GRID_ONLY = LimitEnforcement.GRID_POINTS


@pytest.mark.parametrize("N", [200, 1000])
@pytest.mark.parametrize("case", ["arm", "ur5_torque_speed", "ur5"])
def test_matches_toppra_interpolation_scheme(case, N, request):
    """Torque + speed limits (seed arm, UR5), and the UR5 with its acceleration limits as well.

    On the grid-point-only discretisation both solve the same problem; holding the
    limits between grid points costs a little time on top of it, never less.
    """
    robot = request.getfixturevalue(case)
    path = request.getfixturevalue("seed_path" if case == "arm" else "ur5_path")
    res = solve(robot, path, options=DPOptions(grid=N, enforcement=GRID_ONLY))
    ref = toppra_solve(robot, path, grid=N, scheme=Scheme.INTERPOLATION)
    assert res.ok, res.message
    if case == "ur5_torque_speed":
        assert robot.limits.max_joint_acceleration is None
    assert np.isfinite(ref.duration)
    assert abs(res.duration / ref.duration - 1.0) < 5e-4
    # and profile by profile, not only in total
    np.testing.assert_allclose(np.sqrt(res.x), np.sqrt(ref.x), atol=2e-3 * np.sqrt(res.x).max())
    safe = solve(robot, path, options=DPOptions(grid=N))
    assert safe.ok, safe.message
    assert safe.duration >= res.duration * (1 - 1e-12)
    if N == 1000:
        assert safe.duration / ref.duration - 1.0 < THROUGHOUT_COST_N1000


def test_collocation_scheme_is_faster_but_dp_tends_to_it(arm, seed_path):
    """toppra's left-end (collocation) scheme gives a shorter time; both converge as N grows."""
    gaps = []
    for N in (200, 1000):
        res = solve(arm, seed_path, options=DPOptions(grid=N))
        ref = toppra_solve(arm, seed_path, grid=N, scheme=Scheme.COLLOCATION)
        assert ref.duration < res.duration
        gaps.append(res.duration - ref.duration)
    assert gaps[1] < 0.5 * gaps[0]


def test_grid_point_torques_match_projection(arm, seed_path):
    res = solve(arm, seed_path, options=DPOptions(grid=300))
    pd = res.dynamics
    tau_left = pd.torque(np.arange(300), res.x[:-1], res.u)
    tau_right = pd.torque(np.arange(1, 301), res.x[1:], res.u)
    assert np.abs(tau_left).max() <= 1000 * (1 + 1e-9)
    assert np.abs(tau_right).max() <= 1000 * (1 + 1e-9)


def test_viscous_friction_slows_down_and_audit_holds(seed_path):
    plain = solve(Planar2DoF(), seed_path, options=DPOptions(grid=1000))
    robot = Planar2DoF(viscous=[80.0, 40.0], coulomb=[20.0, 10.0])
    res = solve(robot, seed_path, options=DPOptions(grid=1000))
    assert res.ok, res.message
    assert res.duration > plain.duration * 1.01
    assert res.trajectory.audit(robot, dt=None, tolerance=1e-6).ok
    assert res.trajectory.audit(robot, dt=1e-3, tolerance=5e-3).ok
    # the frictionless robot's profile would break the friction robot's limits
    assert not plain.trajectory.audit(robot, dt=None, tolerance=1e-3).ok


def test_viscous_limit_curves_are_curved(seed_path):
    """The torque limit on x at fixed u is not linear once viscous friction is on."""
    robot = Planar2DoF(viscous=[200.0, 100.0])
    pd = project(robot, seed_path, grid=50)
    x = np.linspace(0.0, 4.0, 9)
    tau = pd.torque(np.full(x.size, 10), x, np.zeros(x.size))[:, 0]
    second_diff = tau[2:] - 2 * tau[1:-1] + tau[:-2]
    assert np.abs(second_diff).max() > 1e-3


def test_energy_weight_trades_time_for_energy(arm, seed_path):
    weights = [0.0, 0.3, 1.0, 3.0, 10.0, 30.0]
    durations, energies = [], []
    for k in weights:
        res = solve(arm, seed_path, options=DPOptions(grid=300, energy_weight=k, levels=40 if k else None))
        assert res.ok, res.message
        assert res.trajectory.audit(arm, dt=None).ok
        durations.append(res.duration)
        energies.append(res.trajectory.energy())
    assert np.all(np.diff(durations) > 0), durations
    assert np.all(np.diff(energies) < 0), energies


def test_levels_do_not_change_the_time_optimal_profile(arm, seed_path):
    a = solve(arm, seed_path, options=DPOptions(grid=300))
    b = solve(arm, seed_path, options=DPOptions(grid=300, levels=20))
    np.testing.assert_allclose(a.x, b.x, rtol=1e-12, atol=1e-12)


def test_boundary_speeds(arm, seed_path):
    res = solve(arm, seed_path, options=DPOptions(grid=500), start_speed=0.2, end_speed=0.1)
    assert res.ok, res.message
    assert math.isclose(math.sqrt(res.x[0]), 0.2, rel_tol=1e-12)
    assert math.isclose(math.sqrt(res.x[-1]), 0.1, rel_tol=1e-9)
    np.testing.assert_allclose(res.trajectory.qd[0], 0.2 * seed_path.dq(0.0), rtol=1e-9)
    # above the MVC at the start (speed limit 1.5 pi over a path of joint length ~6.6)
    too_fast = solve(arm, seed_path, options=DPOptions(grid=500), start_speed=5.0)
    assert too_fast.status is Status.INFEASIBLE_START
    assert too_fast.fail_s == 0.0 and "start_speed" in too_fast.message
    assert too_fast.trajectory is None and np.isnan(too_fast.duration)
    end_fast = solve(arm, seed_path, options=DPOptions(grid=500), end_speed=5.0)
    assert end_fast.status is Status.INFEASIBLE_END


def test_gravity_beyond_torque_limit_is_infeasible(seed_path):
    weak = Planar2DoF(max_torque=300.0)  # holding the arm out needs g1 + g2 = 1030 Nm
    res = solve(weak, seed_path, options=DPOptions(grid=400))
    assert res.status is Status.INFEASIBLE
    assert res.fail_s is not None and 0.0 <= res.fail_s <= 1.0
    q_fail = seed_path.q(res.fail_s)
    assert np.any(np.abs(weak.gravity(q_fail)) > 300.0)
    assert f"s = {res.fail_s:.6g}" in res.message
    assert res.trajectory is None


def test_start_at_rest_where_gravity_is_too_strong():
    # horizontal arm at rest needs 1030 Nm on joint 1; only moving fast could help, not rest
    res = solve(Planar2DoF(max_torque=600.0), JointPath([[0.0, 0.0], [1.0, 0.0]]), options=DPOptions(grid=400))
    assert res.status is Status.INFEASIBLE_START
    assert res.fail_s == 0.0


def test_replay_reaches_the_end(arm, seed_path):
    res = solve(arm, seed_path, options=DPOptions(grid=1000))
    sim = cpptp.simulate(arm, res.trajectory, dt=2e-4)
    assert sim.final_position_error < 1e-3
    assert np.abs(sim.q[-1] - SEED_GOAL).max() < 1e-3


def test_trajectory_samples_follow_the_path(arm, seed_path):
    res = solve(arm, seed_path, options=DPOptions(grid=400))
    fine = res.trajectory.resample(1e-3)
    # every sample is on the straight line between start and goal
    direction = (SEED_GOAL - SEED_START) / np.linalg.norm(SEED_GOAL - SEED_START)
    rel = fine.q - SEED_START
    off = rel - np.outer(rel @ direction, direction)
    assert np.abs(off).max() < 1e-9
    assert res.duration <= fine.t[-1] < res.duration + 1e-3        # rounded up to a whole period
    # speeds by finite differences of positions
    fd = np.gradient(fine.q, fine.t, axis=0)
    assert np.abs(fd[1:-1] - fine.qd[1:-1]).max() < 0.02 * np.abs(fine.qd).max()


def test_convergence_in_grid(arm, seed_path):
    d = [solve(arm, seed_path, options=DPOptions(grid=N)).duration for N in (500, 1000, 2000)]
    first, second = d[0] - d[1], d[1] - d[2]
    assert first > 0 and second > 0
    assert 1.5 < first / second < 3.0


@pytest.mark.parametrize("kwargs, match", [
    ({"grid": 1}, "grid"),
    ({"grid": [0.0, 0.5, 0.4, 1.0]}, r"grid\[1\]"),
    ({"grid": [0.1, 0.5, 1.0]}, "0 to 1"),
    ({"energy_weight": -1.0}, "energy_weight"),
    ({"levels": 1}, "levels"),
    ({"start_speed": float("nan")}, "start_speed"),
    ({"end_speed": -1.0}, "end_speed"),
])
def test_bad_input(arm, seed_path, kwargs, match):
    with pytest.raises(cpptp.CpptpValueError, match=match):
        solve(arm, seed_path, **_as_options(kwargs))


@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
def test_export_round_trip(arm, seed_path, tmp_path, suffix):
    tr = solve(arm, seed_path, options=DPOptions(grid=100)).trajectory.resample(4e-3)
    path = tmp_path / f"traj{suffix}"
    getattr(tr, f"to_{suffix[1:]}")(path)
    back = cpptp.Trajectory.load(path)
    for name in ("t", "q", "qd", "qdd", "tau"):
        np.testing.assert_array_equal(getattr(back, name), getattr(tr, name))


# -- regressions found in review -------------------------------------------------------

@pytest.mark.parametrize("fraction", [0.3, 0.6, 0.9])
def test_nonzero_end_speed_matches_toppra(arm, seed_path, fraction):
    """The controllable set next to a narrow end target is found, not jumped over."""
    mvc_end = solve(arm, seed_path, options=DPOptions(grid=500)).mvc[-1]
    end_speed = fraction * math.sqrt(mvc_end)
    res = solve(arm, seed_path, options=DPOptions(grid=500), end_speed=end_speed)
    ref = toppra_solve(arm, seed_path, grid=500, end_speed=end_speed)
    assert res.ok, res.message
    assert res.duration == pytest.approx(ref.duration, rel=5e-5)
    assert math.sqrt(res.x[-1]) == pytest.approx(end_speed, rel=1e-9)
    assert res.trajectory.audit(arm, dt=None).ok


def test_strong_viscous_friction_is_solved_and_admissible(seed_path):
    # Its controllable sets are not intervals: the forward pass must step around the gap.
    robot = Planar2DoF(viscous=[400.0, 200.0], coulomb=[50.0, 20.0])
    for grid in (59, 60):
        res = solve(robot, seed_path, options=DPOptions(grid=grid))
        assert res.ok, res.message
        assert res.trajectory.audit(robot, dt=None, tolerance=1e-9).ok
    res = solve(robot, seed_path, options=DPOptions(grid=100, energy_weight=10.0, levels=40))
    assert res.ok and np.isfinite(res.cost)
    assert res.trajectory.audit(robot, dt=None, tolerance=1e-9).ok


def test_value_function_converges_in_levels_with_friction(seed_path):
    robot = Planar2DoF(viscous=[80.0, 40.0], coulomb=[50.0, 20.0])
    costs = [solve(robot, seed_path, options=DPOptions(grid=100, energy_weight=10.0, levels=m)).cost for m in (10, 20, 40, 80)]
    assert np.all(np.isfinite(costs))
    assert np.all(np.diff(costs) < 1e-9 * costs[0]), costs
    assert costs[-2] - costs[-1] < 0.2 * (costs[0] - costs[1])


def test_joints_standing_still_get_no_coulomb_torque():
    # joint 2 stays at -0.5 rad; the spline gives it |q'| ~ 1e-16 of random sign
    path = JointPath([[-1.0, -0.5], [0.0, -0.5], [1.2, -0.5]])
    plain = solve(Planar2DoF(), path, options=DPOptions(grid=200))
    sticky = Planar2DoF(coulomb=[0.0, 700.0])
    res = solve(sticky, path, options=DPOptions(grid=200))
    assert res.ok
    assert res.duration == pytest.approx(plain.duration, rel=1e-12)
    np.testing.assert_allclose(res.trajectory.tau[:, 1], plain.trajectory.tau[:, 1], atol=1e-9)
    assert np.all(res.trajectory.qd[:, 1] == 0.0)
    assert res.trajectory.audit(sticky, dt=1e-3, tolerance=5e-3).ok


def test_grid_audit_sees_right_end_violations(arm, seed_path):
    """A left-end-only (collocation) profile breaks the limits at interval ends: the audit says so."""
    from cpptp.cp import ProfileSampler

    ref = toppra_solve(arm, seed_path, grid=50, scheme=Scheme.COLLOCATION)
    s = np.linspace(0.0, 1.0, 51)
    x = ref.x
    u = np.diff(x) / (2 * np.diff(s))
    t = np.concatenate([[0.0], np.cumsum(2 * np.diff(s) / (np.sqrt(x[:-1]) + np.sqrt(x[1:])))])
    sampler = ProfileSampler(arm, seed_path, s, x, u, t)
    tr = cpptp.Trajectory(t, *sampler.sample(t), source="toppra", sampler=sampler)
    audit = tr.audit(arm, dt=None)
    assert not audit.ok and audit.worst_ratio > 1.05
    ours = solve(arm, seed_path, options=DPOptions(grid=50)).trajectory.audit(arm, dt=None)
    assert ours.ok


def test_audit_rejects_torques_that_are_not_the_robots(arm, seed_path):
    tr = solve(arm, seed_path, options=DPOptions(grid=100)).trajectory
    forged = cpptp.Trajectory(tr.t, tr.q, tr.qd, tr.qdd, 1.5 * tr.tau)
    audit = forged.audit(arm, dt=None)
    assert not audit.ok and audit.torque_mismatch > 0.1


@pytest.mark.parametrize("kwargs, match", [
    ({"levels": float("nan")}, "levels"), ({"grid": float("nan")}, "grid"),
    ({"grid": float("inf")}, "grid"), ({"levels": float("inf")}, "levels"),
    ({"energy_weight": None}, "energy_weight"), ({"energy_weight": "1"}, "energy_weight"),
    ({"start_speed": None}, "start_speed"), ({"start_speed": [0.1, 0.2]}, "start_speed"),
    ({"end_speed": 1e200}, "end_speed"), ({"tolerance": 1e-16}, "tolerance"),
    ({"tolerance": None}, "tolerance"),
])
def test_more_bad_input(arm, seed_path, kwargs, match):
    with pytest.raises(cpptp.CpptpValueError, match=match):
        solve(arm, seed_path, **_as_options(kwargs))


def _as_options(kwargs):
    """``solve`` keywords with the DP ones as a DPOptions (built inside the ``pytest.raises``)."""
    dp = {("relative_tolerance" if k == "tolerance" else k): v for k, v in kwargs.items()
          if k in ("grid", "levels", "energy_weight", "tolerance")}
    rest = {k: v for k, v in kwargs.items() if k not in dp and k != "tolerance"}
    return dict(rest, options=DPOptions(**dp)) if dp else rest


def test_reused_dynamics_must_match(arm, seed_path):
    pd = project(arm, seed_path, 80)
    assert solve(arm, seed_path, dynamics=pd).s.size == 81
    with pytest.raises(cpptp.CpptpValueError, match="grid"):
        solve(arm, seed_path, options=DPOptions(grid=50), dynamics=pd)
    with pytest.raises(cpptp.CpptpValueError, match="max_torque"):
        solve(Planar2DoF(max_torque=2000.0), seed_path, dynamics=pd)
    with pytest.raises(cpptp.CpptpValueError, match="viscous"):
        solve(Planar2DoF(viscous=1.0), seed_path, dynamics=pd)
    # another path (the motion would end at this projection's end, not the path's)
    other = JointPath([[-5.0, -4.0], [0.0, 1.0]])
    with pytest.raises(cpptp.CpptpValueError, match="another path: its q differs"):
        solve(arm, other, dynamics=pd)
    # the same limits and friction, other masses
    with pytest.raises(cpptp.CpptpValueError, match="another robot model: its row"):
        solve(Planar2DoF(b1=180.0, b2=45.0), seed_path, dynamics=pd)
    # an equal path built anew is the same path
    again = JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]])
    assert solve(arm, again, dynamics=pd).duration == solve(arm, seed_path, dynamics=pd).duration


def test_explicit_grid_and_statistics(arm, seed_path):
    """A non-uniform grid array is used as given; the statistics say what the solve did."""
    rng = np.random.default_rng(11)
    grid = np.unique(np.r_[0.0, np.sort(rng.uniform(0.0, 1.0, 400)), 1.0])
    res = solve(arm, seed_path, options=DPOptions(grid=grid, levels=40))
    assert res.ok, res.message
    np.testing.assert_array_equal(res.s, grid)
    assert res.stats.levels == 40
    assert res.timing.total > 0 and res.stats.evaluations > 0
    audit = res.trajectory.audit(arm, dt=1e-3, tolerance=5e-3)
    assert audit.ok, str(audit)
    uniform = solve(arm, seed_path, options=DPOptions(grid=grid.size - 1, levels=40))
    assert abs(res.duration / uniform.duration - 1) < 5e-3     # measured 0.2 %: the random gaps are coarser
