"""WaypointPath: the tube around the polyline, pinned waypoints, derivatives, and the DP's bounds (issue 20)."""

from __future__ import annotations

import numpy as np
import pytest

from cpptp import Status, cp
from cpptp.errors import CpptpValueError
from cpptp.paths import JointPath, WaypointPath
from cpptp.robots import load
from fixture_cell import Q_GOAL, Q_LIFTED, Q_START, SAFETY_DISTANCE, fixture_scene

DEVIATIONS = (0.01, 0.05, 0.1)
SEEDS = (0, 1, 2, 3)


def random_waypoints(seed: int, count: int = 6, n_dof: int = 6) -> np.ndarray:
    """A planner-like list for the UR5: steps of up to 0.8 rad per joint from a mid-range posture."""
    rng = np.random.default_rng(seed)
    start = np.array([0.0, -1.2, 1.6, -1.6, -1.57, 0.0])[:n_dof]
    return start + np.cumsum(np.vstack([np.zeros(n_dof), rng.uniform(-0.8, 0.8, (count - 1, n_dof))]), axis=0)


def distance_to_polyline(points: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Euclidean distance of each row of ``q`` (K, n) to the polyline through ``points`` (brute force)."""
    best = np.full(len(q), np.inf)
    for a, b in zip(points[:-1], points[1:]):
        d = b - a
        lam = np.clip((q - a) @ d / (d @ d), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(q - (a + lam[:, None] * d), axis=1))
    return best


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("max_deviation", DEVIATIONS)
def test_path_stays_in_the_tube_and_reaches_its_bound(seed, max_deviation):
    wp = random_waypoints(seed)
    path = WaypointPath(wp, max_deviation=max_deviation)
    assert path.continuity_order == 3
    s = np.linspace(0.0, 1.0, 10_001)
    dist = distance_to_polyline(wp, path.q(s))
    assert dist.max() <= max_deviation * (1 + 1e-12)
    # the analytic bound is reached at each blend's middle, the corner's parameter: the blends do round
    # the corners (a path that kept the polyline would pass the tube test with distance 0)
    middle = distance_to_polyline(wp, path.q(path.s_waypoints[1:-1]))
    np.testing.assert_allclose(middle, path.deviations[1:-1], rtol=1e-9, atol=1e-15)
    # and the tube is used: each blend touches the tube's wall, or it takes half of a segment
    seg = np.linalg.norm(np.diff(wp, axis=0), axis=1)
    touches = np.isclose(middle, max_deviation, rtol=1e-9, atol=0)
    half = np.isclose(path.blend_lengths[1:-1], 0.5 * np.minimum(seg[:-1], seg[1:]), rtol=1e-12, atol=0)
    assert np.all(touches | half) and (touches.any() or max_deviation > 0.01)


def test_blends_take_at_most_half_of_each_segment():
    wp = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.1], [2.0, 0.1], [2.0, 2.0]])
    path = WaypointPath(wp, max_deviation=10.0)           # a tube so wide that the segments limit the blends
    seg = np.linalg.norm(np.diff(wp, axis=0), axis=1)
    np.testing.assert_allclose(path.blend_lengths[1:-1], 0.5 * np.minimum(seg[:-1], seg[1:]))
    # neighbouring blends meet at most at the middle of the short segment between them
    sigma = path.s_waypoints * path.length
    assert np.all(sigma[1:-2] + path.blend_lengths[1:-2] <= sigma[2:-1] - path.blend_lengths[2:-1] + 1e-12)
    dist = distance_to_polyline(wp, path.q(np.linspace(0, 1, 10_001)))
    assert dist.max() <= path.deviations.max() * (1 + 1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_derivatives_match_finite_differences_and_are_continuous(seed):
    path = WaypointPath(random_waypoints(seed), max_deviation=0.05)
    s = np.linspace(1e-3, 1 - 1e-3, 4001)
    h = 1e-6
    for low, high in ((path.q, path.dq), (path.dq, path.ddq)):
        fd = (low(s + h) - low(s - h)) / (2 * h)
        scale = max(1.0, float(np.abs(high(s)).max()))
        np.testing.assert_allclose(high(s), fd, atol=1e-5 * scale)
    fd3 = (path.ddq(s + h) - path.ddq(s - h)) / (2 * h)
    np.testing.assert_allclose(path.dddq(s), fd3, atol=1e-5 * max(1.0, float(np.abs(fd3).max())))
    # q to q''' continuous across every blend end: C³, as continuity_order says
    knots = path.interior_knots
    eps = 1e-11
    for f in (path.q, path.dq, path.ddq, path.dddq):
        scale = max(1.0, float(np.abs(f(s)).max()))
        np.testing.assert_allclose(f(knots - eps), f(knots + eps), atol=1e-6 * scale)


def test_pinned_waypoints_are_passed_exactly_and_cut_the_sections():
    wp = random_waypoints(7, count=7)
    names = [f"p{j}" for j in range(len(wp))]
    path = WaypointPath(wp, max_deviation=0.1, pinned=[2, "p4"], names=names)
    assert path.stops == (2, 4)
    np.testing.assert_allclose(path.q(path.s_waypoints[[0, 2, 4, 6]]), wp[[0, 2, 4, 6]], rtol=0, atol=1e-12)
    # the unpinned corners are blended: not passed
    assert np.all(np.linalg.norm(path.q(path.s_waypoints[[1, 3, 5]]) - wp[[1, 3, 5]], axis=1) > 1e-3)
    assert path.continuity_order == 0            # the DP refuses it whole ...
    sections = path.sections                     # ... and times these, rest to rest
    assert [len(sec.waypoints) for sec in sections] == [3, 3, 3]
    for sec, (a, b) in zip(sections, ((0, 2), (2, 4), (4, 6))):
        assert sec.continuity_order == 3
        np.testing.assert_allclose(sec.q(0.0), wp[a], rtol=0, atol=1e-12)
        np.testing.assert_allclose(sec.q(1.0), wp[b], rtol=0, atol=1e-12)
        # the same blends as in the whole path
        np.testing.assert_array_equal(sec.blend_lengths[1:-1], path.blend_lengths[a + 1:b])
    with pytest.raises(CpptpValueError, match="C\\^0.*stops at waypoints \\[2, 4\\].*cpptp.cp.solve_sections"):
        cp.project(load("ur5"), path, 100)


def test_grid_adds_points_across_each_blend():
    path = WaypointPath(random_waypoints(2), max_deviation=0.01)
    grid = path.grid(200, per_blend=30)
    assert grid[0] == 0.0 and grid[-1] == 1.0 and np.all(np.diff(grid) > 0)
    assert np.all(np.isin(np.linspace(0, 1, 201), grid) | (np.min(np.abs(
        np.linspace(0, 1, 201)[:, None] - grid[None, :]), axis=1) <= 1e-9))
    for i in range(1, len(path.waypoints) - 1):
        half = path.blend_lengths[i] / path.length
        inside = (grid >= path.s_waypoints[i] - half - 1e-12) & (grid <= path.s_waypoints[i] + half + 1e-12)
        assert inside.sum() >= 31                     # the blend's ends (its knots) and 29 points between
    assert np.all(np.min(np.abs(path.interior_knots[:, None] - grid[None, :]), axis=1) < 1e-12)
    assert WaypointPath(random_waypoints(2), max_deviation=0.0).grid(200).size == 201


def test_zero_deviation_stops_at_every_waypoint():
    wp = random_waypoints(3, count=5)
    path = WaypointPath(wp, max_deviation=0.0)
    assert path.stops == (1, 2, 3)
    np.testing.assert_allclose(path.q(path.s_waypoints), wp, rtol=0, atol=1e-12)
    assert distance_to_polyline(wp, path.q(np.linspace(0, 1, 10_001))).max() < 1e-12
    assert [sec.continuity_order for sec in path.sections] == [np.inf] * 4


def _rest_to_rest(robot, paths, options):
    """Duration of the motion through ``paths``, each rest to rest, joined and audited (every 1 ms)."""
    res = cp.solve_sections(robot, paths, options)
    assert res.ok, res.message
    audit = res.trajectory.audit(robot)
    assert audit.ok, audit
    return res.duration


@pytest.mark.parametrize("seed", SEEDS)
def test_dp_duration_lies_between_the_longest_segment_and_stopping_everywhere(seed):
    robot = load("ur5")
    options = cp.DPOptions(grid=600)
    wp = random_waypoints(seed)
    stop_everywhere = _rest_to_rest(robot, WaypointPath(wp, max_deviation=0.0), options)
    longest = int(np.argmax(np.linalg.norm(np.diff(wp, axis=0), axis=1)))
    longest_alone = _rest_to_rest(robot, JointPath(wp[longest:longest + 2]), options)
    # small tubes too: their short blends need the grid refined in them (WaypointPath.grid, which
    # solve_sections uses); on 600 uniform intervals a 1e-3 rad tube is slower than stopping, or infeasible
    tubes = (1e-4, 1e-3, *DEVIATIONS)
    durations = [_rest_to_rest(robot, WaypointPath(wp, max_deviation=d), options) for d in tubes]
    for d, t_e in zip(tubes, durations):
        assert longest_alone <= t_e <= stop_everywhere, (d, longest_alone, t_e, stop_everywhere)
    # a wider tube is never slower here (the blends of the narrower tubes lie inside it)
    assert all(a >= b for a, b in zip(durations[:-1], durations[1:])), durations


def test_solve_sections_joins_the_rest_to_rest_motions_through_the_pinned_waypoints():
    robot = load("ur5")
    wp = random_waypoints(5, count=6)
    path = WaypointPath(wp, max_deviation=0.05, pinned=[2, 3])
    res = cp.solve_sections(robot, path, cp.DPOptions(grid=400))
    assert res.ok, res.message
    assert len(res.sections) == 3
    np.testing.assert_allclose(res.duration, sum(r.duration for r in res.sections), rtol=1e-14)
    tr = res.trajectory
    assert tr.duration == pytest.approx(res.duration, rel=1e-12)
    audit = tr.audit(robot)                       # the joined motion, every 1 ms and at every join
    assert audit.ok, audit
    # at each join the robot is at rest on the pinned waypoint
    joins = np.cumsum([r.duration for r in res.sections[:-1]])
    q, qd, _, _ = tr.sampler.sample(np.concatenate([joins, joins - 1e-9]))
    np.testing.assert_allclose(q[:2], wp[[2, 3]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=1e-6)
    # the samples are the sections' own, shifted
    second = res.sections[1].trajectory
    k = np.searchsorted(tr.t, joins[0] + second.t[5])
    np.testing.assert_allclose(tr.q[k], second.q[5], rtol=0, atol=1e-12)


def test_solve_sections_names_the_failing_section_and_refuses_sections_that_do_not_meet():
    robot = load("ur5", max_joint_speed=np.full(6, 0.5))
    wp = random_waypoints(5, count=4)
    wp[3] = wp[2] + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 9.0])      # beyond wrist 3's range
    res = cp.solve_sections(robot, WaypointPath(wp, max_deviation=0.0), cp.DPOptions(grid=100))
    assert not res.ok and res.trajectory is None and len(res.sections) == 3
    assert res.message.startswith("section 2 of 3:"), res.message
    with pytest.raises(CpptpValueError, match="path\\[1\\] starts"):
        cp.solve_sections(robot, [JointPath(wp[:2]), JointPath(wp[2:])])


def test_a_reversal_turns_back_on_the_segment_and_the_dp_times_it():
    a = np.array([0.0, -1.2, 1.6, -1.6, -1.57, 0.0])
    wp = np.array([a, a + 0.5, a])                        # out and back: θ = π, q' = 0 where it turns
    path = WaypointPath(wp, max_deviation=0.05)
    s = np.linspace(0.0, 1.0, 10_001)
    assert distance_to_polyline(wp, path.q(s)).max() < 1e-12
    turn = path.q(path.s_waypoints[1])
    np.testing.assert_allclose(path.dq(path.s_waypoints[1]), 0.0, atol=1e-12)
    # it turns back 5 l / 16 short of the waypoint (inside the tube: pin the waypoint to reach it)
    np.testing.assert_allclose(np.linalg.norm(turn - wp[1]), 5 * path.blend_lengths[1] / 16, rtol=1e-12)
    res = cp.solve(load("ur5"), path, cp.DPOptions(grid=400))
    assert res.ok, res.message
    assert res.trajectory.audit(load("ur5")).ok


def test_a_detour_through_the_fixture_cell_clears_it_blended_and_stopping():
    robot, scene = load("ur5"), fixture_scene()
    options = cp.DPOptions(grid=400)
    straight = cp.solve_sections(robot, WaypointPath([Q_START, Q_GOAL], max_deviation=0.05), options,
                                 scene=scene, safety_distance=SAFETY_DISTANCE)
    assert straight.status is Status.CONSTRAINT_VIOLATED and "'fixture'" in straight.message
    for d in (0.0, 0.05):
        res = cp.solve_sections(robot, WaypointPath([Q_START, Q_LIFTED, Q_GOAL], max_deviation=d), options,
                                scene=scene, safety_distance=SAFETY_DISTANCE)
        assert res.ok, res.message
        audit = res.trajectory.audit(robot, scene=scene, safety_distance=SAFETY_DISTANCE)
        assert audit.ok and audit.clearance.distance >= SAFETY_DISTANCE, audit


def test_a_join_that_breaks_the_jerk_limit_is_limits_exceeded():
    """Each section ends at rest, but its acceleration does not: at a join it jumps from one section's
    last value to the next one's first, which only the joined motion shows (review of issue 20)."""
    from cpptp.cp import DPOptions, solve_sections

    robot = load("ur5", max_joint_jerk=4e4)
    path = WaypointPath([[0.0, -1.2, 1.6, -1.6, -1.57, 0.0], [0.6, -1.0, 1.4, -1.6, -1.57, 0.0],
                         [1.2, -1.2, 1.6, -1.6, -1.57, 0.0]], max_deviation=0.0)
    res = solve_sections(robot, path, DPOptions(grid=200, period=1e-3))
    assert all(section.ok for section in res.sections)        # each section alone keeps the limit
    audit = res.trajectory.audit(robot, period=1e-3)
    assert not audit.ok                                        # the joined motion does not
    assert res.status is Status.LIMITS_EXCEEDED and not res.ok, res.message
    assert "jerk limit of joint 0" in res.message


def test_a_pinned_waypoint_on_a_straight_line_is_still_a_stop():
    """The path runs straight through it, but a pinned waypoint is passed at rest: cp.solve refuses the
    path (it would pass at speed) and solve_sections stops there (review of issue 20)."""
    from cpptp.cp import DPOptions, solve_sections

    ur5 = load("ur5")
    # exactly collinear (a float midpoint turns by round-off, which already made it a stop)
    a, b = np.array([0.0, -1.5, 1.5, -1.5, -1.5, 0.0]), np.array([1.0, -1.0, 1.0, -1.0, -1.0, 0.5])
    path = WaypointPath([a, 0.5 * (a + b), b], max_deviation=0.05, pinned=[1])
    assert not path._turns[1]
    assert path.stops == (1,) and path.continuity_order == 0
    with pytest.raises(CpptpValueError, match="solve_sections"):
        cp.solve(ur5, path)
    res = solve_sections(ur5, path, DPOptions(grid=300))
    assert res.ok, res.message
    t = np.linspace(0.0, res.trajectory.duration, 20001)
    q, qd = res.trajectory.sampler.sample(t)[:2]
    k = np.argmin(np.linalg.norm(q - 0.5 * (a + b), axis=1))
    assert np.linalg.norm(q[k] - 0.5 * (a + b)) < 1e-6 and np.linalg.norm(qd[k]) < 1e-2
