"""Task files: ``[path] space = "waypoints"`` (a planner's list timed as given) and pinned ``via`` points (issue 20)."""

from __future__ import annotations

import tomllib
from pathlib import Path as FsPath

import numpy as np
import pytest
from fixture_cell import Q_GOAL, Q_LIFTED, Q_START, SAFETY_DISTANCE, fixture_scene

from cpptp import Status
from cpptp.compare import PathRecord, compare
from cpptp.cp import DPOptions, solve_sections
from cpptp.robots import load
from cpptp.tasks import ComparisonMethod, PathSpace, TaskFileError, initial_path, parse_task

TASKS = FsPath(__file__).resolve().parents[1] / "examples" / "tasks"
#: The shoulder lifted by 0.5 rad: waypoints with it pass over the fixture.
LIFT = np.array([0.0, -0.5, 0.0, 0.0, 0.0, 0.0])


def _fixture_data(**path):
    data = tomllib.loads((TASKS / "ur5_fixture.toml").read_text())
    data["path"] = path
    data.pop("methods")
    return data


@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


def _distance_to_polyline(q, waypoints):
    """Smallest Euclidean distance, rad, from each row of ``q`` to the polyline through ``waypoints``."""
    best = np.full(len(q), np.inf)
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        d = b - a
        t = np.clip(((q - a) @ d) / (d @ d), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(q - (a + t[:, None] * d), axis=1))
    return best


def _sampled(motion, dt=1e-3):
    times = np.linspace(0.0, motion.duration, int(np.ceil(motion.duration / dt)) + 1)
    return times, motion.sampler.sample(times)


def test_a_waypoint_task_times_the_list_inside_its_tube_and_clear_of_the_fixture(ur5):
    # the planner's detour over the fixture: two waypoints with the shoulder lifted
    via = [0.75 * Q_START + 0.25 * Q_GOAL + LIFT, 0.25 * Q_START + 0.75 * Q_GOAL + LIFT]
    tasks = {d: parse_task(_fixture_data(space="waypoints", via=[list(v) for v in via], max_deviation=d), "w.toml")
             for d in (0.0, 0.05)}
    assert tasks[0.05].methods == (ComparisonMethod.DP_INITIAL, ComparisonMethod.OCP)   # the default, cut
    rows = {d: compare(t, methods=[ComparisonMethod.DP_INITIAL], replay_dt=None).rows[0] for d, t in tasks.items()}
    waypoints = np.vstack([Q_START, *via, Q_GOAL])
    scene = fixture_scene()
    for d, row in rows.items():
        assert row.status is Status.OK and row.ok, row.message
        motion = row.trajectory
        assert motion.audit(ur5).ok
        _, (q, qd, _, _) = _sampled(motion)
        assert _distance_to_polyline(q, waypoints).max() <= d + 1e-9
        clearance = min(min(scene.distances(ur5, x).values()) for x in q)      # every 1 ms sample
        assert clearance >= SAFETY_DISTANCE
        assert row.clearance >= SAFETY_DISTANCE
    # the stops: at rest on every waypoint; the blends are faster, never slower
    _, (q, qd, _, _) = _sampled(rows[0.0].trajectory, 1e-4)
    for w in via:
        k = np.argmin(np.linalg.norm(q - w, axis=1))
        assert np.linalg.norm(q[k] - w) < 1e-6 and np.linalg.norm(qd[k]) < 1e-2
    assert rows[0.05].duration < rows[0.0].duration
    # the row's record rebuilds the motion
    record = PathRecord.from_dict(rows[0.05].path.to_dict())
    assert record.space is PathSpace.WAYPOINTS
    again = solve_sections(ur5, record.path(ur5), record.dp_options())
    assert again.duration == pytest.approx(rows[0.05].duration, rel=1e-12)


def test_a_pinned_waypoint_is_passed_exactly_at_rest(ur5):
    via = [Q_START + 0.6 * LIFT, Q_LIFTED, Q_GOAL + 0.6 * LIFT]
    task = parse_task(_fixture_data(space="waypoints", via=[list(v) for v in via], max_deviation=0.05,
                                    pinned=[1]), "w.toml")
    path = initial_path(task, ur5)
    assert path.stops == (2,)
    (row,) = compare(task, methods=[ComparisonMethod.DP_INITIAL], replay_dt=None).rows
    assert row.ok, row.message
    _, (q, qd, _, _) = _sampled(row.trajectory, 1e-4)
    k = np.argmin(np.linalg.norm(q - Q_LIFTED, axis=1))
    assert np.abs(q[k] - Q_LIFTED).max() < 1e-9 and np.linalg.norm(qd[k]) < 1e-2
    # the other waypoints are blended: the motion does not pass them
    assert _distance_to_polyline(q, np.vstack([Q_START, *via, Q_GOAL])).max() <= 0.05 + 1e-9
    assert np.linalg.norm(q - via[0], axis=1).min() > 1e-3


def test_pinned_via_points_stay_put_in_the_ptp_search():
    data = tomllib.loads((TASKS / "seed_arm.toml").read_text())
    via = [[-3.0, -3.0], [-1.0, -2.0], [0.5, -1.0]]
    data["path"] = {"space": "joint", "via": via, "pinned": [1], "lower": -1.0, "upper": 1.0}
    data["ptp"] = {"max_evaluations": 40}
    task = parse_task(data, "pinned.toml")
    (row,) = compare(task, methods=[ComparisonMethod.PTP], replay_dt=None).rows
    assert row.ok, row.message
    points = row.path.points
    assert np.array_equal(points[2], via[1])                # the pinned row, bit for bit
    moved = np.abs(points[[1, 3]] - np.array(via)[[0, 2]]).max()
    assert moved > 1e-3                                      # the free ones did move (not vacuous)
    assert row.result.trajectory.audit(load("planar2dof")).ok


def test_ptp_rows_on_a_waypoint_task_are_refused_where_they_are_asked_for(ur5):
    task = parse_task(_fixture_data(space="waypoints", via=[list(Q_LIFTED)], max_deviation=0.05), "w.toml")
    with pytest.raises(TaskFileError, match=r"'ptp'.*moves? the path's points.*\['dp_initial', 'ocp'\]"):
        compare(task, methods=[ComparisonMethod.PTP], replay_dt=None)
