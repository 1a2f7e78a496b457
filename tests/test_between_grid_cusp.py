"""The check between grid points on a path that turns inside one interval (issue 18, item 2).

A motion from rest resampled at 1 ms and interpolated by arc length turns
within the first 0.1 % of its path, where the maximum velocity curve almost
touches zero: three samples per interval miss that turn.  The grid is refined
there (``cpptp.cp.intervals.resolved_grid``), and the controllable sets keep
their tops off the pinch where a forward pass found no step.
"""

import math

import numpy as np
import pytest

from cpptp import Status
from cpptp.cp import DPOptions, LimitEnforcement, solve
from cpptp.cp.intervals import midpoints, resolved_grid
from cpptp.cp.projection import project, project_at
from cpptp.paths import JointPath
from cpptp.robots import load

GRID_ONLY = LimitEnforcement.GRID_POINTS
START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])


@pytest.fixture(scope="module")
def arm():
    return load("planar2dof")


def turning_path(samples: int = 400, dt: float = 1e-3, switch: float = 0.02) -> JointPath:
    """1 ms samples of a motion from rest whose acceleration turns by 90° at ``t = switch``,
    through a quintic spline on their chord length: a near-cusp in the first 0.1 % of ``s``."""
    t = dt * np.arange(samples)
    a1, a2 = np.array([60.0, -60.0]), np.array([60.0, 60.0])
    before, after = np.minimum(t, switch), np.maximum(t - switch, 0.0)
    q = START + 0.5 * np.outer(before ** 2, a1) + np.outer(after * switch, a1) + 0.5 * np.outer(after ** 2, a2)
    return JointPath(q, degree=5)


@pytest.mark.parametrize("grid", [100, 1000])
def test_a_path_solvable_on_its_grid_points_is_solved_throughout(arm, grid):
    """Old code: INFEASIBLE_START at N = 100 (margins from the turn's bulge made s = 0 unusable);
    at N = 1000 a motion 2.2 % over a torque limit inside the turn."""
    path = turning_path()
    at_points = solve(arm, path, DPOptions(grid=grid, enforcement=GRID_ONLY))
    assert at_points.ok, at_points.message
    throughout = solve(arm, path, DPOptions(grid=grid))
    assert throughout.status is Status.OK, throughout.message
    audit = throughout.trajectory.audit(arm, dt=1e-4)
    assert audit.ok, str(audit)


def test_the_grid_is_refined_most_where_the_path_turns_and_not_on_a_smooth_path(arm):
    path = turning_path()
    pd = project(arm, path, 100)
    refined = resolved_grid(path, pd, project_at(arm, path, midpoints(pd.s)))
    assert refined is not None and np.all(np.isin(pd.s, refined)) and refined.size > pd.s.size
    # the finest intervals sit where q'' peaks (the turn), found here on a fine sampling
    fine = np.linspace(0.0, 1.0, 200001)
    turn_s = fine[np.argmax(np.abs(path.evaluate(fine)[2]).max(axis=1))]
    widths = np.diff(refined)
    finest = refined[:-1][widths <= 2 * widths.min()]
    assert widths.min() < (pd.s[1] - pd.s[0]) / 64
    assert np.all(np.abs(finest - turn_s) < pd.s[1] - pd.s[0]), (turn_s, finest)
    # a spline through 5 points: pieces far longer than an interval, nothing to refine
    smooth = JointPath(np.random.default_rng(5).uniform(-2.0, 2.0, size=(5, 2)))
    pd_smooth = project(arm, smooth, 100)
    assert resolved_grid(smooth, pd_smooth, project_at(arm, smooth, midpoints(pd_smooth.s))) is None


def test_a_halved_grid_keeps_the_dense_check_where_the_grid_was_refined(arm):
    # Halving the intervals with a margin (cp.solve's answer to margins that make the problem
    # infeasible) puts new points inside the refined part; resolved_grid then finds nothing left to
    # refine, and the dense check of those intervals must stay (cpptp.cp.solve._interval_check).
    from cpptp.cp.solve import _interval_check, _Projector

    path = turning_path()
    project_s = _Projector(arm, path, None)
    pd, check = _interval_check(project_s, path, project(arm, path, 100))
    spans = check.dense_spans()
    assert spans is not None and spans.shape[1] == 2
    halved = np.unique(np.concatenate([pd.s, midpoints(pd.s)]))
    again, check_again = _interval_check(project_s, path, project_s(halved), spans)
    again_spans = check_again.dense_spans()
    assert again_spans is not None
    # every old dense interval is covered by new dense ones: twice as many, over the same total span
    assert again_spans.shape[0] == 2 * spans.shape[0]
    assert np.sum(np.diff(again_spans, axis=1)) == pytest.approx(np.sum(np.diff(spans, axis=1)), rel=1e-12)
    assert np.array_equal(again.s, halved)


def test_the_dense_check_kernel_is_the_numpy_check_bit_for_bit(arm):
    """cpptp.cp.interval_kernels.check_dense against the NumPy code it replaced
    (tests/dense_check_reference.py): the same failures, worst ratio and margins, bit for bit, on
    profiles that pass and fail, with the left and right ends of neighbouring intervals summed."""
    from dense_check_reference import check_dense as numpy_check_dense

    from cpptp.cp.profile import interval_accelerations
    from cpptp.cp.solve import _interval_check, _Projector

    path = turning_path()
    project_s = _Projector(arm, path, None)
    kernel_pd, kernel_check = _interval_check(project_s, path, project(arm, path, 100))
    _, numpy_check = _interval_check(project_s, path, project(arm, path, 100))
    dense = kernel_check._dense[0]
    assert dense.size > 10 and np.any(np.diff(dense) == 1)      # neighbours share an end
    at_points = solve(arm, path, DPOptions(grid=kernel_pd.s, enforcement=GRID_ONLY))
    assert at_points.ok
    rng = np.random.default_rng(3)
    failed_any = passed_any = False
    for scale, noise in ((1.0, 0.0), (1.02, 0.0), (0.5, 0.0), (0.25, 0.0), (0.9, 0.02)):
        x = at_points.x * scale * rng.uniform(1.0 - noise, 1.0, at_points.x.size)
        x[0] = x[-1] = 0.0
        u = interval_accelerations(kernel_pd.s, x)
        got = kernel_check._check_dense(x, u)
        want = numpy_check_dense(numpy_check, x, u)
        assert got == want, (scale, got, want)
        failed_any |= got[0] > 0
        passed_any |= got[0] == 0
        for mine, theirs in ((kernel_check.margin_lo, numpy_check.margin_lo),
                             (kernel_check.margin_hi, numpy_check.margin_hi),
                             (kernel_check.margin_speed, numpy_check.margin_speed)):
            assert np.array_equal(mine.view(np.int64), theirs.view(np.int64))
    assert failed_any and passed_any and np.any(kernel_check.margin_hi > 0)


def test_the_points_the_check_adds_on_short_pieces_are_guarded_for_memory(arm, monkeypatch):
    """The grid's own guard counts N + 1 points; on a path of short pieces the refined grid and the
    dense check's 9 points an interval are counted too, before they are allocated (old code: the
    solve went on and allocated them, several times what the guard had counted)."""
    from cpptp import memory
    from cpptp.errors import CpptpValueError

    path = turning_path(samples=2000)
    grid = 2000
    # a limit that the grid's own estimate passes and the dense points' does not
    per_point = memory.GRID_BYTES_PER_JOINT * arm.n_dof
    limit = int(4 * (grid + 1) * per_point / memory.MEMORY_SHARE)
    monkeypatch.setattr(memory, "memory_limit", lambda: memory.MemoryLimit(limit, "a test's limit"))
    with pytest.raises(CpptpValueError, match=r"^grid = '<2001 points>' needs .* points \(the grid, refined"):
        solve(arm, path, DPOptions(grid=grid))
    assert solve(arm, path, DPOptions(grid=grid, enforcement=GRID_ONLY)).ok      # no check, no extra points


def test_margins_that_make_the_end_unreachable_refine_the_grid_instead():
    """Robustness problem 9/31 (seed arm, friction, acceleration limit, N = 100): the margins near
    s = 0.97 left no way to the end (old code: INFEASIBLE_END; GRID_POINTS solves it, and
    THROUGHOUT does from N = 150 on).  Halving the intervals with a margin there solves it."""
    from robustness_cases import QUICK_GRIDS, problem

    case = problem(9, 31, QUICK_GRIDS)
    assert case.grid == 100
    assert solve(case.robot, case.path, DPOptions(grid=case.grid, enforcement=GRID_ONLY)).ok
    res = solve(case.robot, case.path, DPOptions(grid=case.grid))
    assert res.status is Status.OK, res.message
    assert res.s.size > case.grid + 1
    audit = res.trajectory.audit(case.robot, dt=1e-4)
    assert audit.ok, str(audit)


@pytest.fixture(scope="module")
def ocp_paths(arm):
    """The seed arm's minimum-time OCP motions (Hermite–Simpson, N = 100), from the default guess
    and the best of a multi-start, resampled at 1 ms, through a quintic spline by chord length."""
    from cpptp import ocp

    problem, method = ocp.MinimumTime(START, GOAL), ocp.HermiteSimpson(100)
    default = ocp.solve(arm, problem, method)
    best = ocp.multistart(arm, problem, method, starts=8, seed=0).best
    paths = {}
    for name, res in (("default", default), ("best", best)):
        assert res.ok, res.message
        q = res.trajectory.resample(1e-3).q
        paths[name] = JointPath(q[np.r_[True, np.any(np.diff(q, axis=0) != 0.0, axis=1)]], degree=5)
    return paths


@pytest.mark.slow
@pytest.mark.parametrize("grid", [100, 10000])
def test_no_numerical_failure_on_the_resampled_ocp_path(arm, ocp_paths, grid):
    """Old code: INFEASIBLE at N = 100, NUMERICAL_FAILURE at N = 10 000 (a forward pass an ulp
    off a pinched controllable set), where GRID_POINTS solves."""
    path = ocp_paths["default"]
    assert solve(arm, path, DPOptions(grid=grid, enforcement=GRID_ONLY)).ok
    res = solve(arm, path, DPOptions(grid=grid))
    assert res.status is Status.OK, res.message
    audit = res.trajectory.audit(arm, dt=1e-4)
    assert audit.ok, str(audit)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["default", "best"])
@pytest.mark.parametrize("grid", [1000, 2500])
def test_motions_on_paths_of_pieces_shorter_than_an_interval_keep_the_limits(arm, ocp_paths, name, grid):
    """Pieces of the path (1 ms samples) about half an interval long: the check with three samples
    per interval missed third-order peaks inside them.  Old code: a torque limit exceeded by
    3.1e-4 (default path) and 5.4e-4 (best path) at N = 1000, 1.8e-4 and 2.1e-4 at N = 2500."""
    res = solve(arm, ocp_paths[name], DPOptions(grid=grid))
    assert res.status is Status.OK, res.message
    audit = res.trajectory.audit(arm, dt=1e-4)
    assert audit.ok, str(audit)


@pytest.mark.slow
def test_the_margin_vanishes_as_the_grid_is_refined(arm, ocp_paths):
    """THROUGHOUT against GRID_POINTS on THROUGHOUT's own grid: measured 3.0e-3, 9.4e-4, 1.9e-4 at
    N = 5000, 10 000, 20 000 (9.7e-5 at 40 000); old code 1.8e-2, 1.26e-2, 4.5e-4 (the issue's
    1.26 %), and a motion 0.025 % over a torque limit at 10 000."""
    path = ocp_paths["best"]
    gaps = []
    for grid in (5000, 10000, 20000):
        res = solve(arm, path, DPOptions(grid=grid))
        assert res.ok, res.message
        audit = res.trajectory.audit(arm, dt=1e-4)
        assert audit.ok, str(audit)
        same_grid = solve(arm, path, DPOptions(grid=res.s, enforcement=GRID_ONLY))
        assert same_grid.ok, same_grid.message
        gaps.append(res.duration / same_grid.duration - 1.0)
    assert all(g >= -1e-9 for g in gaps), gaps
    assert gaps[1] < gaps[0] and gaps[2] < gaps[1], gaps
    assert gaps[1] < 1e-3 and gaps[2] < gaps[0] / 4, gaps
