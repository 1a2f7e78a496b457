"""The time–energy DP against the exact optimum of its own discretised problem (an SOCP)."""

import math
import warnings

import numpy as np
import pytest

from cpptp import Status
from cpptp.cp import solve
from cpptp.errors import CpptpValueError
from cpptp.paths import JointPath
from cpptp.reference import convex_solve, limit_violation, profile_cost, toppra_solve
from cpptp.robots import Planar2DoF, load

# The reference is the DP's problem with the limits at the grid points.  Where
# cp.solve also holds them between grid points (margins, LimitEnforcement.THROUGHOUT)
# it solves a tighter problem, so the comparison asks for the grid-point scheme.
from cpptp.cp import DPOptions, LimitEnforcement  # noqa: E402

GRID_POINTS = LimitEnforcement.GRID_POINTS

#: Largest relative excess of the DP's cost over the optimum accepted at the
#: default 40 levels; benchmarks/convex_gap.py measured at most 2.2e-5 on these
#: paths (N = 100…1000), and the DP before its level fix reached 2e-3.
DP_GAP = 1e-4

#: Largest relative distance accepted between the reference's cost and its dual bound.
REFERENCE_BRACKET = 1e-5

#: How far the reference's cost may fall below the DP's feasible profile's
#: (solver tolerance; a DP below the optimum would be an error of the reference).
REFERENCE_SLACK = 1e-7


@pytest.fixture(scope="module")
def ur5():
    return load("ur5", friction=None)


@pytest.fixture(scope="module")
def ur5_path():
    rng = np.random.default_rng(5)
    return JointPath(rng.uniform(-2.0, 2.0, size=(5, 6)))


def _reference(res, energy_weight, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # Clarabel's reduced-accuracy stop: judged by the bracket below
        ref = convex_solve(None, None, dynamics=res.dynamics, energy_weight=energy_weight, **kwargs)
    assert ref.status in (Status.OK, Status.INACCURATE), ref.message
    # the reference pins the optimum: its feasible profile's cost and its dual bound agree
    # (benchmarks/convex_gap.py: at most 4.1e-6 apart, where Clarabel stops at reduced accuracy)
    assert ref.violation < 1e-7
    assert ref.cost - ref.dual_cost < REFERENCE_BRACKET * ref.cost
    return ref


def _compare(robot, path, N, energy_weight, levels=None, **kwargs):
    res = solve(robot, path, options=DPOptions(grid=N, energy_weight=energy_weight, levels=levels,
                                               enforcement=GRID_POINTS), **kwargs)
    assert res.ok, res.message
    ref = _reference(res, energy_weight, **{k: v for k, v in kwargs.items() if k.endswith("_speed")})
    # the DP's profile is feasible for the reference, so it cannot beat the optimum
    assert limit_violation(res.dynamics, res.x) < 1e-9
    assert res.cost >= ref.dual_cost * (1.0 - REFERENCE_SLACK)
    assert res.cost >= ref.cost * (1.0 - REFERENCE_BRACKET)
    return res, ref


def test_reference_cost_function_is_the_dps(arm, seed_path):
    """The reference's cost of the DP's profile is the DP's cost; the SOCP's cones are tight."""
    res = solve(arm, seed_path, options=DPOptions(grid=60, energy_weight=1.0, enforcement=GRID_POINTS))
    cost, duration = profile_cost(res.dynamics, res.x, 1.0)
    assert cost == pytest.approx(res.cost, rel=1e-13)
    assert duration == pytest.approx(res.duration, rel=1e-13)
    ref = _reference(res, 1.0)
    assert ref.solver_cost == pytest.approx(ref.cost, rel=1e-7)
    # and eq. (6) means what it says: the torque-squared integral of the sampled motion,
    # up to the O(Δs²) of averaging the two ends of each interval
    res = solve(arm, seed_path, options=DPOptions(grid=200, energy_weight=1.0))
    fine = res.trajectory.resample(1e-4)
    integrand = 1.0 + ((fine.tau / arm.limits.max_torque) ** 2).sum(axis=1)
    assert res.cost == pytest.approx(np.trapezoid(integrand, fine.t), rel=1e-3)


def test_time_optimal_reference_is_the_dp_and_toppra(arm, seed_path):
    res, ref = _compare(arm, seed_path, 100, 0.0)
    tp = toppra_solve(arm, seed_path, grid=100)
    assert ref.duration == pytest.approx(res.duration, rel=1e-9)
    assert ref.duration == pytest.approx(tp.duration, rel=1e-6)
    np.testing.assert_allclose(np.sqrt(ref.x), np.sqrt(res.x), atol=1e-6)


@pytest.mark.parametrize("energy_weight", [0.3, 1.0, 10.0])
@pytest.mark.parametrize("case", ["seed", "ur5"])
def test_dp_is_within_the_stated_gap(case, energy_weight, request):
    robot = request.getfixturevalue("arm" if case == "seed" else "ur5")
    path = request.getfixturevalue("seed_path" if case == "seed" else "ur5_path")
    res, ref = _compare(robot, path, 100, energy_weight)
    assert res.cost <= ref.cost * (1.0 + DP_GAP)


def test_more_levels_close_the_gap(arm, seed_path):
    """The gap is the value function's discretisation: it falls with the levels."""
    gaps = []
    for levels in (10, 40):
        res, ref = _compare(arm, seed_path, 100, 3.0, levels=levels)
        gaps.append(res.cost / ref.cost - 1.0)
    assert gaps[1] < 0.1 * gaps[0]


def test_nonzero_boundary_speeds(arm, seed_path):
    top = math.sqrt(solve(arm, seed_path, options=DPOptions(grid=80, enforcement=GRID_POINTS)).mvc[-1])
    res, ref = _compare(arm, seed_path, 80, 1.0, start_speed=0.2, end_speed=0.5 * top)
    assert ref.x[0] == pytest.approx(0.04) and ref.x[-1] == pytest.approx((0.5 * top) ** 2)
    assert res.cost <= ref.cost * (1.0 + DP_GAP)


def test_coulomb_friction_is_affine_and_kept(seed_path):
    arm = Planar2DoF(coulomb=(40.0, 20.0))
    res, ref = _compare(arm, seed_path, 80, 1.0)
    assert res.cost <= ref.cost * (1.0 + DP_GAP)


def test_viscous_friction_is_refused(seed_path):
    res = solve(Planar2DoF(viscous=(10.0, 5.0)), seed_path, options=DPOptions(grid=40, energy_weight=1.0, enforcement=GRID_POINTS))
    with pytest.raises(CpptpValueError, match="viscous"):
        convex_solve(None, None, dynamics=res.dynamics, energy_weight=1.0)


def test_infeasible_problems_give_a_status(arm, seed_path):
    weak = Planar2DoF(max_torque=100.0)          # gravity needs more on this path
    ref = convex_solve(weak, seed_path, grid=40, energy_weight=1.0)
    assert ref.status is Status.INFEASIBLE and not ref.ok
    assert np.isnan(ref.cost)
    fast = convex_solve(arm, seed_path, grid=40, end_speed=1e3)
    assert fast.status is Status.INFEASIBLE and "end_speed" in fast.message


@pytest.mark.parametrize("kwargs, name", [
    (dict(energy_weight=-1.0), "energy_weight"),
    (dict(energy_weight=True), "energy_weight"),
    (dict(start_speed="0"), "start_speed"),
    (dict(end_speed=float("nan")), "end_speed"),
    (dict(tolerance=0.0), "tolerance"),
    (dict(dynamics="projection"), "dynamics"),
])
def test_bad_input(arm, seed_path, kwargs, name):
    with pytest.raises(CpptpValueError, match=name):
        convex_solve(arm, seed_path, grid=20, **kwargs)


@pytest.mark.slow
@pytest.mark.parametrize("energy_weight", [0.1, 1.0, 10.0])
@pytest.mark.parametrize("N", [500, 1000])
@pytest.mark.parametrize("case", ["seed", "ur5"])
def test_dp_is_within_the_stated_gap_on_fine_grids(case, N, energy_weight, request):
    robot = request.getfixturevalue("arm" if case == "seed" else "ur5")
    path = request.getfixturevalue("seed_path" if case == "seed" else "ur5_path")
    res, ref = _compare(robot, path, N, energy_weight)
    assert res.cost <= ref.cost * (1.0 + DP_GAP)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_dp_is_within_the_goal_on_random_paths(seed, arm, ur5):
    """Seeded random waypoints (3–5 points in [−2, 2]), N = 200: within the 0.1 % goal.

    Measured on these 12: at most 6.4e-5 (seed 0, seed arm, k_E = 0.3).
    """
    rng = np.random.default_rng(100 + seed)
    robot = ur5 if seed % 2 else arm
    path = JointPath(rng.uniform(-2.0, 2.0, size=(int(rng.integers(3, 6)), robot.n_dof)))
    energy_weight = (0.3, 1.0, 3.0)[seed % 3]
    res, ref = _compare(robot, path, 200, energy_weight)
    assert res.cost <= ref.cost * (1.0 + 1e-3)
