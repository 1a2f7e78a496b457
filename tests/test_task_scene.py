"""The work cell in task files (issue 19): ``[[obstacles]]`` and ``[scene]``, read, guarded and run.

The fixture task, ``examples/tasks/ur5_fixture.toml``, must build the cell of
tests/fixture_cell.py, and its straight path's collision must reach the
command's table.  Distances are checked against the fixture cell's own scene
(built in Python, not read from a file) at configurations sampled here, and
against coal's distance to a box for a mesh obstacle.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os

import numpy as np
import pytest
from cli_run import TASKS, run
from fixture_cell import FIXTURE, Q_GOAL, Q_LIFTED, Q_START, SAFETY_DISTANCE, TABLE, fixture_scene

from cpptp import Status
from cpptp.compare import compare
from cpptp.robots import load
from cpptp.scene import Box, Scene
from cpptp.tasks import ComparisonMethod, TaskFileError, build_scene, load_task, parse_task

FIXTURE_TASK = TASKS / "ur5_fixture.toml"
PAIR = ("wrist_3_link", "fixture")


@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


@pytest.fixture(scope="module")
def task():
    return load_task(FIXTURE_TASK)


def _straight(u):
    """The straight joint path of the fixture task at the fractions ``u`` of its way, rad (K, 6)."""
    return Q_START + np.asarray(u, dtype=float)[:, None] * (Q_GOAL - Q_START)


def test_the_fixture_task_builds_the_cell_of_the_fixture_module(task, ur5):
    assert task.safety_distance == SAFETY_DISTANCE
    assert task.scene.obstacles == (FIXTURE, TABLE)
    assert task.scene.names == ("fixture", "table")
    np.testing.assert_array_equal(build_scene(task, ur5).cell(ur5).pair_names, fixture_scene().cell(ur5).pair_names)
    reference = fixture_scene()
    rng = np.random.default_rng(3)
    configurations = [Q_START, Q_GOAL, Q_LIFTED, *_straight([0.25, 0.54, 0.75]),
                      *(Q_START + rng.uniform(-0.5, 0.5, (3, 6)))]
    for q in configurations:
        assert task.scene.distances(ur5, q) == reference.distances(ur5, q)
    # not vacuous: the cell holds a collision and a clear configuration among them
    assert reference.distances(ur5, _straight([0.54])[0])[PAIR] < -0.1
    assert min(reference.distances(ur5, Q_LIFTED).values()) > SAFETY_DISTANCE


def test_compare_reports_the_straight_paths_collision_with_the_pair(tmp_path):
    # the file's rows but the hybrid OCP (a minute of IPOPT: its own slow test in test_ocp_scene.py)
    text = FIXTURE_TASK.read_text()
    assert '"ocp_hybrid"]' in text
    quick = tmp_path / "ur5_fixture.toml"
    quick.write_text(text.replace(', "ocp_hybrid"]', "]"))
    done = run("compare", quick, "--json", "--out", tmp_path / "out")
    assert done.returncode == 1, done.stderr
    rows = {r["method"]: r for r in json.loads(done.stdout)["rows"]}
    row = rows["dp_initial"]
    # the PtP rows go around the fixture (their motions are checked at 1 ms in the test below)
    for method in ("ptp", "ptp_multistart"):
        assert rows[method]["ok"] and rows[method]["clearance"] >= SAFETY_DISTANCE, rows[method]
    assert row["status"] == "constraint_violated" and not row["ok"]
    assert "'wrist_3_link' and 'fixture'" in row["message"] and "depth" in row["message"]
    assert row["duration"] is None                   # no motion through the fixture is handed out
    assert "did not succeed (constraint_violated)" in done.stderr and "'wrist_3_link'" in done.stderr
    # the row's clearance against dense samples of the straight path in the fixture module's own scene
    reference, ur5 = fixture_scene(), load("ur5")
    dense = min(min(reference.distances(ur5, q).values()) for q in _straight(np.linspace(0.0, 1.0, 2001)))
    assert dense < -0.14
    assert dense - 2e-3 <= row["clearance"] <= dense + 1e-9
    table = (tmp_path / "out" / "comparison.csv").read_text().splitlines()
    assert "clearance" in table[0].split(",") and "constraint_violated" in table[1]


def test_the_ptp_row_goes_around_the_fixture(task, ur5):
    """The straight path collides (test above); the PtP row's motion keeps the safety distance at every 1 ms."""
    (row,) = compare(task, methods=[ComparisonMethod.PTP], replay_dt=None).rows
    assert row.status is Status.OK and row.ok, row.message
    reference, motion = fixture_scene(), row.trajectory
    times = np.linspace(0.0, motion.duration, int(motion.duration / 1e-3) + 1)
    dense = min(min(reference.distances(ur5, q).values()) for q in motion.sampler.sample(times)[0])
    assert dense >= SAFETY_DISTANCE
    assert dense - 2e-3 <= row.clearance <= dense + 1e-9


def test_a_clear_path_is_solved_and_its_clearance_audited(task, ur5):
    clear = dataclasses.replace(task, via=np.array([Q_LIFTED]))
    (row,) = compare(clear, methods=[ComparisonMethod.DP_INITIAL], replay_dt=None).rows
    assert row.status is Status.OK, row.message
    # the audit's clearance against the motion sampled every 1 ms, in the fixture module's scene
    reference, motion = fixture_scene(), row.trajectory
    times = np.linspace(0.0, motion.duration, int(motion.duration / 1e-3) + 1)
    dense = min(min(reference.distances(ur5, q).values()) for q in motion.sampler.sample(times)[0])
    assert dense > SAFETY_DISTANCE
    assert dense - 2e-3 <= row.clearance <= dense + 1e-9


def test_a_scene_the_robot_cannot_have_is_refused_before_any_method(task):
    planar = parse_task({"name": "p", "robot": {"name": "planar2dof"}, "start": {"q": [0.0, 0.0]},
                         "goal": {"q": [1.0, 0.5]}, "obstacles": [{"type": "sphere", "radius": 0.1,
                                                                    "position": [0.5, 0.0, 0.0]}]})
    with pytest.raises(TaskFileError, match=r"<mapping>: \[\[obstacles\]\] / \[scene\]: .*planar2dof"):
        compare(planar, methods=[ComparisonMethod.DP_INITIAL])


def test_mpc_refuses_a_task_with_obstacles():
    done = run("mpc", FIXTURE_TASK)
    assert done.returncode == 2 and "[[obstacles]]" in done.stderr and "does not avoid them" in done.stderr


# -- mesh and SRDF files -------------------------------------------------------------------

def _cube_stl(path, edge):
    """An ASCII STL of a cube of ``edge`` (the file's units) centred on its origin: 12 triangles."""
    h = edge / 2
    corners = np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    lines = ["solid cube"]
    for a, b, c, d in faces:
        for tri in ((a, b, c), (a, c, d)):
            lines += ["facet normal 0 0 0", "outer loop", *(f"vertex {x} {y} {z}" for x, y, z in corners[list(tri)]),
                      "endloop", "endfacet"]
    path.write_text("\n".join(lines + ["endsolid cube"]) + "\n")


def _cell_task(folder, obstacles, scene=None):
    data = {"name": "cell", "robot": {"name": "ur5"}, "start": {"q": Q_START.tolist()},
            "goal": {"q": Q_GOAL.tolist()}, "obstacles": obstacles}
    if scene is not None:
        data["scene"] = scene
    return parse_task(data, str(folder / "task.toml"))


def test_a_mesh_obstacle_in_mm_is_at_the_distance_of_the_box_it_draws(tmp_path, ur5):
    (tmp_path / "parts").mkdir()
    _cube_stl(tmp_path / "parts" / "cube.STL", 200.0)            # mm
    task = _cell_task(tmp_path, [{"type": "mesh", "name": "cube", "file": "parts/cube.STL",
                                  "position": [-0.6, -0.1, 0.15], "rpy": [0.0, 0.0, 0.3], "scale": [1e-3] * 3}])
    box = Scene([Box(size=(0.2, 0.2, 0.2), position=(-0.6, -0.1, 0.15), rpy=(0.0, 0.0, 0.3), name="cube")])
    assert os.path.samefile(task.scene.obstacles[0].file, tmp_path / "parts" / "cube.STL")
    for q in (Q_START, Q_LIFTED, _straight([0.4])[0]):
        got, expected = task.scene.distances(ur5, q), box.distances(ur5, q)
        assert got.keys() == expected.keys()
        for pair, value in expected.items():
            assert got[pair] == pytest.approx(value, abs=1e-6), pair
    assert min(expected.values()) < 0.3         # near enough that the mesh's placement shows


def test_an_srdf_beside_the_task_removes_its_pairs(tmp_path, ur5):
    (tmp_path / "ur5.srdf").write_text('<robot name="ur5"><disable_collisions link1="forearm_link" '
                                       'link2="wrist_3_link" reason="Never"/></robot>')
    ball = [{"type": "sphere", "radius": 0.1, "position": [0.0, 0.0, -1.0]}]
    plain = _cell_task(tmp_path, ball, {"self_collision": True})
    pruned = _cell_task(tmp_path, ball, {"self_collision": True, "srdf": "ur5.srdf"})
    assert ("forearm_link", "wrist_3_link") in plain.scene.distances(ur5, Q_START)
    assert ("forearm_link", "wrist_3_link") not in pruned.scene.distances(ur5, Q_START)


def test_a_link_that_leaves_the_task_folder_is_refused(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    _cube_stl(outside / "cube.stl", 0.1)
    folder = tmp_path / "tasks"
    folder.mkdir()
    os.symlink(outside / "cube.stl", folder / "cube.stl")
    with pytest.raises(TaskFileError, match=r"obstacles\[0\]\.file = 'cube\.stl' leaves the task file's folder"):
        _cell_task(folder, [{"type": "mesh", "file": "cube.stl"}])


def test_a_task_without_a_cell_has_no_scene():
    task = parse_task({"name": "t", "robot": {"name": "planar2dof"}, "start": {"q": [0.0, 0.0]},
                       "goal": {"q": [1.0, 0.5]}})
    assert task.scene is None and task.safety_distance == 0.0 and math.isfinite(task.safety_distance)


@pytest.mark.parametrize("method, target", [(ComparisonMethod.PTP, "cpptp.ptp.solve"),
                                            (ComparisonMethod.PTP_MULTISTART, "cpptp.ptp.multistart"),
                                            (ComparisonMethod.OCP, "cpptp.ocp.prepare")])
def test_each_row_hands_its_solver_the_scene(task, monkeypatch, method, target):
    """Every row's solver call gets the task's ``scene=`` and ``safety_distance=`` (a stand-in solver
    records them and stops the row)."""
    import importlib

    module, name = target.rsplit(".", 1)
    seen = {}

    def record(*args, **kwargs):
        seen.update(kwargs)
        raise RuntimeError("recorded")

    monkeypatch.setattr(importlib.import_module(module), name, record)
    (row,) = compare(task, methods=[method], replay_dt=None).rows
    assert row.status is Status.FAILED and "recorded" in row.message
    assert seen["scene"] is task.scene and seen["safety_distance"] == SAFETY_DISTANCE
