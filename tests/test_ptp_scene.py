"""PtP around the obstacles of a scene (issue 19, item 3): the search keeps every link clear.

The fixture cell (tests/fixture_cell.py): the straight path drives the UR5's
wrist 0.15 m into a box.  Every check of a motion here is independent of the
search: the trajectory's own samples every 1 ms through coal's distances
(``Scene.cell(robot).distances``, one ``pinocchio.computeDistances`` per
configuration), and the audit (``Trajectory.audit(robot, scene=...)``).
"""

from __future__ import annotations

import pickle
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from cpptp import Status, ptp
from cpptp.paths import JointPath
from cpptp.robots import load
from cpptp.scene import Box, Clearance, Scene

from fixture_cell import FIXTURE, Q_GOAL, Q_START, SAFETY_DISTANCE, TABLE, fixture_scene


@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


def _variables(points: int = 3, bound: float = 1.0) -> ptp.JointSpaceVariables:
    """The straight fixture path through ``points`` equally spaced points, the middle ones free by ±bound rad."""
    return ptp.JointSpaceVariables(np.linspace(Q_START, Q_GOAL, points), lower=-bound, upper=bound)


def _samples_1ms(trajectory) -> np.ndarray:
    """The trajectory's configurations every 1 ms and at its end, shape (K, 6)."""
    times = np.append(np.arange(0.0, trajectory.duration, 1e-3), trajectory.duration)
    return trajectory.sampler.sample(times)[0]


@pytest.fixture(scope="module")
def scene_result(ur5):
    return ptp.solve(ur5, _variables(), max_evaluations=200, scene=fixture_scene(), safety_distance=SAFETY_DISTANCE)


def test_ptp_in_the_scene_finds_a_path_clear_at_every_millisecond(ur5, scene_result):
    # not vacuous: the straight path, the search's initial path, drives the wrist into the fixture
    straight = fixture_scene().clearance(ur5, JointPath([Q_START, Q_GOAL]))
    assert straight.distance < 0 and straight.sampled_distance < -0.1, straight.message
    assert straight.pair == ("wrist_3_link", "fixture")
    assert scene_result.initial_cp.ok and scene_result.evaluations > 1
    res = scene_result
    assert res.status is Status.OK, res.message
    assert isinstance(res.clearance, Clearance) and res.clearance.ok, res.clearance
    assert res.clearance.distance >= SAFETY_DISTANCE
    # coal's distances at every 1 ms sample of the motion handed out, every pair
    cell = fixture_scene().cell(ur5)
    distances = cell.distances(_samples_1ms(res.trajectory))
    assert distances.min() >= SAFETY_DISTANCE, distances.min()
    audit = res.trajectory.audit(ur5, scene=fixture_scene(), safety_distance=SAFETY_DISTANCE)
    assert audit.ok, str(audit)
    assert audit.clearance.ok and audit.clearance.distance >= SAFETY_DISTANCE
    assert res.min_clearance == pytest.approx(res.clearance.distance - SAFETY_DISTANCE)


def test_without_the_scene_the_same_search_drives_through_the_fixture(ur5, scene_result):
    free = ptp.solve(ur5, _variables(), max_evaluations=200)
    assert free.ok, free.message
    assert fixture_scene().cell(ur5).distances(_samples_1ms(free.trajectory)).min() < 0
    # the clear path costs little: the shoulder's sweep sets the time either way
    assert scene_result.duration <= 1.05 * free.duration


def test_the_search_clearance_is_a_lower_bound_of_dense_samples(ur5):
    scene = fixture_scene()
    problem = ptp.PtPProblem(ur5, _variables(4), scene=scene, safety_distance=SAFETY_DISTANCE)
    rng = np.random.default_rng(3)
    cell = scene.cell(ur5)
    dense = np.linspace(0.0, 1.0, 10_001)
    for theta in rng.uniform(-1.0, 1.0, (6, problem.variables.size)):
        path = problem.variables.path(theta)
        coarse = problem.scene_clearance(path)
        true_min = cell.distances(path.q(dense)).min()
        assert coarse.distance <= true_min + 1e-12, (coarse, true_min)
        evaluation = problem.evaluate(theta)
        assert evaluation.clearance <= true_min - SAFETY_DISTANCE + 1e-12


def test_no_clear_path_within_the_bounds_is_a_status_naming_the_pair(ur5):
    # ±0.02 rad cannot lift the wrist 0.15 m out of the fixture
    res = ptp.solve(ur5, _variables(bound=0.02), max_evaluations=30, scene=fixture_scene(),
                    safety_distance=SAFETY_DISTANCE)
    assert res.status is Status.CONSTRAINT_VIOLATED and not res.ok
    assert "'wrist_3_link' and 'fixture'" in res.message and "depth" in res.message, res.message
    assert res.clearance is not None and not res.clearance.ok and res.min_clearance < 0
    # the status keeps its promise: the motion handed out does collide
    audit = res.trajectory.audit(ur5, scene=fixture_scene(), safety_distance=SAFETY_DISTANCE)
    assert not audit.ok and not audit.clearance.ok


def test_a_goal_inside_an_obstacle_is_a_status_before_any_search(ur5):
    tool = ur5.forward_kinematics(Q_GOAL)[0][:3]
    caged = Scene([FIXTURE, TABLE, Box(size=(0.2, 0.2, 0.2), position=tuple(tool), name="cage")])
    res = ptp.solve(ur5, _variables(), max_evaluations=200, scene=caged, safety_distance=SAFETY_DISTANCE)
    assert res.status is Status.CONSTRAINT_VIOLATED and res.evaluations == 1, res.message
    assert "goal" in res.message and "'cage'" in res.message and "depth" in res.message, res.message
    multi = ptp.multistart(ur5, _variables(), starts=2, scene=caged, safety_distance=SAFETY_DISTANCE)
    assert multi.status is Status.CONSTRAINT_VIOLATED and multi.runs == [] and "'cage'" in multi.message


def test_a_safety_distance_no_pose_keeps_is_a_status(ur5):
    # the table lies 0.2 m under the base: no configuration keeps 0.5 m from it
    res = ptp.solve(ur5, _variables(), max_evaluations=200, scene=fixture_scene(), safety_distance=0.5)
    assert res.status is Status.CONSTRAINT_VIOLATED, res.message
    assert "start" in res.message and "0.5 m" in res.message and "'table'" in res.message, res.message


def test_scene_and_sphere_obstacles_both_hold(ur5, scene_result):
    # a sphere on the tool's path of the scene-only result: the search must leave both
    middle = scene_result.path.q(0.5)
    sphere = ptp.SphereObstacle(center=ur5.forward_kinematics(middle)[0][:3], radius=0.05)
    res = ptp.solve(ur5, _variables(), max_evaluations=300, scene=fixture_scene(), obstacles=sphere,
                    safety_distance=SAFETY_DISTANCE)
    assert res.ok, res.message
    q = _samples_1ms(res.trajectory)
    tool = np.array([ur5.forward_kinematics(qi)[0][:3] for qi in q])
    # the tool is checked at samples of s (clearance_samples), so allow a millimetre between them
    assert sphere.distance(tool).min() >= SAFETY_DISTANCE - 1e-3
    assert fixture_scene().cell(ur5).distances(q).min() >= SAFETY_DISTANCE
    assert res.min_clearance >= 0


def test_multistart_in_the_scene_on_an_executor_equals_serial(ur5):
    scene = fixture_scene()
    scene.cell(ur5)
    assert pickle.loads(pickle.dumps(scene)).clearance(ur5, JointPath([Q_START, Q_GOAL])).distance < 0
    kwargs = dict(starts=2, seed=1, max_evaluations=60, scene=scene, safety_distance=SAFETY_DISTANCE)
    serial = ptp.multistart(ur5, _variables(), **kwargs)
    with ThreadPoolExecutor(max_workers=2) as pool:    # the runs' payload is pickled all the same
        pooled = ptp.multistart(ur5, _variables(), executor=pool, **kwargs)
    assert serial.ok, serial.message
    for a, b in zip(serial.runs, pooled.runs):
        np.testing.assert_array_equal(a.theta, b.theta)
    best = pooled.best
    assert best.clearance is not None and best.clearance.ok
    assert scene.cell(ur5).distances(_samples_1ms(best.trajectory)).min() >= SAFETY_DISTANCE


def test_multistart_in_the_scene_on_a_process_pool_equals_serial(ur5):
    kwargs = dict(starts=1, seed=2, max_evaluations=40, scene=fixture_scene(), safety_distance=SAFETY_DISTANCE)
    serial = ptp.multistart(ur5, _variables(), **kwargs)
    with ProcessPoolExecutor(max_workers=2) as pool:
        pooled = ptp.multistart(ur5, _variables(), executor=pool, **kwargs)
    assert [r.status for r in pooled.runs] == [r.status for r in serial.runs]
    for a, b in zip(serial.runs, pooled.runs):
        np.testing.assert_array_equal(a.theta, b.theta)
    assert pooled.best.clearance is not None and pooled.best.clearance.ok == serial.best.clearance.ok
