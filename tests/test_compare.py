"""The PtP-versus-OCP comparison: every row and column, in the protocol's names, reloadable, honest about failures."""

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")

import cpptp  # noqa: E402
from cpptp import ocp  # noqa: E402
from cpptp.compare import COLUMNS, Comparison, ComparisonRow, PathRecord, compare  # noqa: E402
from cpptp.cp import DPOptions, solve  # noqa: E402
from cpptp.paths import JointPath  # noqa: E402
from cpptp.tasks import ComparisonMethod, build_robot, load_task, parse_task, path_variables  # noqa: E402

TASKS = Path(__file__).resolve().parents[1] / "examples" / "tasks"


@pytest.fixture(scope="module")
def seed_task():
    return load_task(TASKS / "seed_arm.toml")


@pytest.fixture(scope="module")
def quick_task(seed_task):
    # the seed task on coarser grids and a smaller budget: the point is the table, not the optimum
    return dataclasses.replace(seed_task, grid=100, final_grid=300, max_evaluations=40, starts=2,
                               ocp_intervals=40)


@pytest.fixture(scope="module")
def table(quick_task):
    return compare(quick_task)


@pytest.fixture(scope="module")
def small_table(quick_task):
    """DP and PtP rows only: quick enough for the quick suite."""
    return compare(quick_task, methods=(ComparisonMethod.DP_INITIAL, ComparisonMethod.PTP))


@pytest.mark.slow
def test_every_row_and_column(table, quick_task):
    assert [r.method for r in table.rows] == list(quick_task.methods)
    assert set(quick_task.methods) == {ComparisonMethod.DP_INITIAL, ComparisonMethod.PTP,
                                       ComparisonMethod.PTP_MULTISTART, ComparisonMethod.OCP,
                                       ComparisonMethod.OCP_HYBRID}
    for r in table.rows:
        assert r.ok, (r.method, r.message)
        for name in ("duration", "energy", "control_energy", "robot_time", "end_to_end_time", "audit_worst",
                     "replay_error"):
            assert np.isfinite(getattr(r, name)), (r.method, name)
        assert r.energy > 0 and r.control_energy > 0
        _assert_times_are_the_protocols(r)
        _assert_fields_are_the_results(r)
        assert r.audit_worst <= 1 + 1e-3, r
        assert r.replay_error < 1e-3, r
    md = table.to_markdown().splitlines()
    assert len(md) == 2 + len(table.rows)
    assert all(line.count("|") == md[0].count("|") for line in md)
    dp, ptp, multi = (table.row(m) for m in (ComparisonMethod.DP_INITIAL, ComparisonMethod.PTP,
                                             ComparisonMethod.PTP_MULTISTART))
    plain, hybrid = table.row(ComparisonMethod.OCP), table.row(ComparisonMethod.OCP_HYBRID)
    assert dp.solves == 1 and dp.iterations == 0
    assert ptp.solves > 1 and plain.iterations > 0 and plain.solves == 0
    assert hybrid.guess_time == multi.result.timing.total
    # the OCP's own IPOPT outcome, and no path: its motion is free
    assert plain.solver_status == plain.result.solver_status != "" and plain.path is None and hybrid.path is None
    # a PtP search's NLopt return code; DP and the multi-start have no solver of their own
    assert ptp.solver_status == ptp.result.solver_status != "" and dp.solver_status is multi.solver_status is None
    # the NLP is the OCP's build, not its set-up (the initial guess): it takes far longer here
    for row in (plain, hybrid):
        assert row.timing.build > 10 * row.timing.setup > 0.0
    # PtP is never slower than the path it started from (same final grid)
    assert ptp.duration <= dp.duration * (1 + 1e-9) and multi.duration <= ptp.duration * (1 + 1e-9)
    # the multi-start row is the multi-start's: its status and timing, its best run's motion and path
    assert multi.result.best.trajectory is multi.trajectory
    np.testing.assert_array_equal(multi.path.theta, multi.result.best.theta)


def _assert_times_are_the_protocols(row):
    """The row's timing is its result's; its end-to-end time adds the robot and the guess."""
    timing = row.result.timing
    assert row.timing is timing
    assert row.end_to_end_time == row.robot_time + timing.total + row.guess_time
    assert row.end_to_end_time >= row.robot_time + timing.build + timing.setup + timing.solve + row.guess_time
    assert row.robot_time > 0.0       # the table built the task's robot itself
    if row.method.value.startswith(("dp", "ptp")):
        assert timing.build == 0.0 and row.guess_time == 0.0 and timing.setup > 0.0


def _assert_fields_are_the_results(row):
    """Status, duration, cost and message are the result's own (the message where the measurements passed)."""
    res = row.result
    assert row.status is res.status
    assert (row.duration, row.cost) == (res.duration, res.cost)
    assert row.message == res.message


def test_times_are_those_of_each_methods_timing(small_table):
    for row in small_table.rows:
        _assert_times_are_the_protocols(row)
        _assert_fields_are_the_results(row)
    robot_times = {row.robot_time for row in small_table.rows}
    assert len(robot_times) == 1
    header = small_table.to_markdown().splitlines()[0]
    assert "| robot [s] | build [s] | setup [s] | solve [s] | guess [s] | end to end [s] |" in header


def test_rows_are_measured_on_the_motion_not_taken_from_the_solver(small_table, quick_task):
    table = small_table
    dp = table.row(ComparisonMethod.DP_INITIAL)
    assert dp.energy == pytest.approx(dp.result.trajectory.energy(dt=1e-3), rel=1e-12)
    robot = build_robot(quick_task)
    again = solve(robot, JointPath(path_variables(quick_task, robot).base),
                  options=DPOptions(grid=quick_task.final_grid))
    assert dp.duration == pytest.approx(again.duration, rel=1e-12)


def test_the_path_of_a_row_rebuilds_its_motion(small_table, quick_task):
    """The recorded intermediate points and options give the row's duration again, bit for bit."""
    robot = build_robot(quick_task)
    dp, ptp = small_table.row(ComparisonMethod.DP_INITIAL), small_table.row(ComparisonMethod.PTP)
    np.testing.assert_array_equal(dp.path.theta, 0.0)
    np.testing.assert_array_equal(ptp.path.points, ptp.result.points)
    assert ptp.path.dp["grid"] == quick_task.final_grid and not ptp.path.options
    for row in (dp, ptp):
        record = PathRecord.from_dict(json.loads(json.dumps(row.path.to_dict())))
        assert solve(robot, record.path(robot), record.dp_options()).duration == row.duration


def test_a_task_space_path_rebuilds_as_the_search_built_it():
    """A task path's record carries the search's continuation and grid: the same IK nodes, the same duration."""
    task = parse_task({"name": "planar_task", "robot": {"name": "planar2dof"}, "start": {"q": [0.1, 1.0]},
                       "goal": {"q": [0.6, 0.8]}, "path": {"space": "task", "points": 4, "normal": [-0.05, 0.05]},
                       "dp": {"grid": 60, "final_grid": 100}, "ptp": {"max_evaluations": 12}})
    out = compare(task, methods=(ComparisonMethod.DP_INITIAL, ComparisonMethod.PTP))
    dp, ptp = out.row(ComparisonMethod.DP_INITIAL), out.row(ComparisonMethod.PTP)
    assert ptp.ok and np.any(ptp.path.theta != 0.0)
    assert not dp.path.options and ptp.path.options["grid_points"] == 61
    assert ptp.path.to_dict()["options"]["continuation"] == {"scheme": "batched", "coarse_stride": 8}
    for row in (dp, ptp):
        record = PathRecord.from_dict(json.loads(json.dumps(row.path.to_dict())))
        assert solve(out.robot, record.path(out.robot), record.dp_options()).duration == row.duration


@pytest.mark.parametrize("which", ["small_table", pytest.param("table", marks=pytest.mark.slow)])
def test_json_and_csv_reload(which, request, tmp_path):
    table = request.getfixturevalue(which)
    table.to_json(tmp_path / "t.json")
    back = Comparison.load_json(tmp_path / "t.json")
    assert back.task == table.task and len(back.rows) == len(table.rows)
    for a, b in zip(table.rows, back.rows):
        assert b.result is None and b.method is a.method
        assert b.to_dict() == a.to_dict()
        assert (b.timing.build, b.timing.total) == (a.timing.build, a.timing.total)
    table.to_csv(tmp_path / "t.csv")
    with open(tmp_path / "t.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["method"] for r in rows] == [r.method.value for r in table.rows]
    assert list(rows[0]) == list(COLUMNS)
    assert [float(r["timing.solve"]) for r in rows] == [r.timing.solve for r in table.rows]
    assert [float(r["duration"]) for r in rows] == [r.duration for r in table.rows]


def test_a_failing_method_is_a_row_with_its_status(quick_task):
    # an OCP that cannot converge in 3 iterations: a row that says so, the table goes on
    task = dataclasses.replace(quick_task, methods=(ComparisonMethod.OCP, ComparisonMethod.DP_INITIAL),
                               ocp_options={"max_iter": 3})
    out = compare(task)
    bad = out.row(ComparisonMethod.OCP)
    assert not bad.ok and bad.status is not cpptp.Status.OK and bad.message
    assert math.isnan(bad.energy) and math.isnan(bad.audit_worst)
    assert out.row(ComparisonMethod.DP_INITIAL).ok
    assert isinstance(bad.result, ocp.OCPResult)
    # a failed solve still says where its time went, as its result does
    _assert_times_are_the_protocols(bad)
    assert bad.timing.build > 0.0 and bad.guess_time == 0.0


def test_a_method_that_raises_is_a_row_without_result_or_timing(quick_task):
    """The hybrid OCP without a PtP motion to start from: status error, no timing, nan figures, in every format."""
    # the goal's joint 0 (pi/2 rad) lies outside this range: the PtP search has no initial motion
    narrow = dataclasses.replace(quick_task, methods=(ComparisonMethod.OCP_HYBRID,),
                                 robot_options={"upper_position": [1.0, 1.0], "lower_position": [-6.0, -6.0]})
    out = compare(narrow)
    row, = out.rows
    assert row.status is cpptp.Status.FAILED and not row.ok and row.result is None and row.timing is None
    assert "no PtP motion" in row.message and row.trajectory is None
    assert math.isnan(row.end_to_end_time) and row.robot_time > 0.0
    assert row.to_dict()["timing"] is None and row.to_dict()["duration"] is None
    assert "| ocp_hybrid | failed | — |" in out.to_markdown()


@pytest.mark.slow
def test_time_energy_rows(quick_task):
    task = dataclasses.replace(quick_task, methods=(ComparisonMethod.PTP_TIME_ENERGY, ComparisonMethod.OCP_TIME_ENERGY),
                               energy_weight=1.0)
    out = compare(task)
    ptp, opt = out.row(ComparisonMethod.PTP_TIME_ENERGY), out.row(ComparisonMethod.OCP_TIME_ENERGY)
    assert ptp.ok and opt.ok, (ptp.message, opt.message)
    # the OCP's free motion is a lower bound of eq. 6 over all paths, up to discretisation
    assert opt.cost <= ptp.cost * 1.01
    assert opt.guess_time == ptp.result.timing.total
    assert ptp.path.dp["energy_weight"] == 1.0


def test_bad_arguments():
    from cpptp import CpptpValueError

    with pytest.raises(CpptpValueError, match="task"):
        compare("seed_arm.toml")
    task = parse_task({"name": "t", "robot": {"name": "planar2dof"}, "start": {"q": [0.0, 0.0]},
                       "goal": {"q": [1.0, 0.5]}})
    with pytest.raises(CpptpValueError, match="methods"):
        compare(task, methods=["ptp"])


def test_columns_are_the_rows_scalar_fields_with_timing_flattened(small_table):
    names = [f.name for f in dataclasses.fields(ComparisonRow) if f.name not in ("timing", "path", "result")]
    assert set(COLUMNS) == set(names) | {"timing.build", "timing.setup", "timing.solve", "timing.total"}
    assert tuple(small_table.rows[0].columns()) == COLUMNS


def test_progress_must_be_a_bool():
    from cpptp.errors import CpptpValueError
    from cpptp.tasks import load_task

    task = load_task(__import__("pathlib").Path(__file__).resolve().parents[1] / "examples/tasks/seed_arm.toml")
    with pytest.raises(CpptpValueError, match="progress"):
        compare(task, methods=[ComparisonMethod.DP_INITIAL], progress="yes")


def test_a_diverging_replay_is_retried_at_the_suggested_step(tmp_path):
    """The UR5 without rotor inertia (rotor_inertia=None) diverges under RK4 at 1 ms; the row's replay retries."""
    from cpptp.compare import REPLAY_DT, replay
    from cpptp.cp import DPOptions, solve
    from cpptp.paths import JointPath
    from cpptp.robots import load
    from cpptp.simulate import simulate

    ur5 = load("ur5", rotor_inertia=None)
    res = solve(ur5, JointPath([[0.0, -1.5, 1.5, -1.5, -1.5, 0.0], [0.15, -1.4, 1.35, -1.4, -1.35, 0.2]]),
                options=DPOptions(grid=300))
    from cpptp import Trajectory

    res.trajectory.resample(1e-3).to_npz(tmp_path / "ur5.npz")
    motion = Trajectory.load(tmp_path / "ur5.npz")   # 1 ms samples, linear in between
    assert not simulate(ur5, motion, dt=REPLAY_DT).ok
    sim = replay(ur5, motion, REPLAY_DT)
    assert sim.ok and sim.final_position_error < 1e-2


def test_one_nlp_and_one_initial_path_per_comparison(quick_task, monkeypatch):
    """The plain and the hybrid OCP rows share one NLP; compare builds the initial path once (issue 18, item 4)."""
    from cpptp.ocp.solver import PreparedOCP
    from cpptp.ptp import JointSpaceVariables

    built, initial_paths = [], []
    original_init, original_path = PreparedOCP.__init__, JointSpaceVariables.path

    def counting_init(self, *args, **kwargs):
        built.append(type(args[1]).__name__)
        original_init(self, *args, **kwargs)

    def counting_path(self, x):
        if np.array_equal(x, self.initial):
            initial_paths.append(x)
        return original_path(self, x)

    monkeypatch.setattr(PreparedOCP, "__init__", counting_init)
    monkeypatch.setattr(JointSpaceVariables, "path", counting_path)
    table = compare(quick_task, methods=[ComparisonMethod.DP_INITIAL, ComparisonMethod.OCP])
    assert built == ["MinimumTime"] and len(initial_paths) == 1
    assert [r.ok for r in table.rows] == [True, True]
    built.clear()
    table = compare(quick_task, methods=[ComparisonMethod.PTP, ComparisonMethod.OCP, ComparisonMethod.OCP_HYBRID])
    assert built == ["MinimumTime"]
    plain, hybrid = table.rows[1], table.rows[2]
    # each row's build is the shared NLP's: what the method alone would cost
    assert plain.timing.build > 0 and hybrid.timing.build >= plain.timing.build * 0.999
    assert hybrid.ok


def test_no_replay_leaves_the_replay_column_empty_and_keeps_the_audit(quick_task):
    with_replay = compare(quick_task, methods=[ComparisonMethod.DP_INITIAL]).rows[0]
    row = compare(quick_task, methods=[ComparisonMethod.DP_INITIAL], replay_dt=None).rows[0]
    assert math.isnan(row.replay_error) and not math.isnan(with_replay.replay_error)
    assert row.audit_worst == with_replay.audit_worst and row.duration == with_replay.duration
    with pytest.raises(cpptp.CpptpValueError, match="replay_dt = True"):
        compare(quick_task, replay_dt=True)
