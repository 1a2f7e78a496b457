"""The PtP-versus-OCP comparison: every row and column, reloadable, honest about failures."""

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")

from cpptp import ocp  # noqa: E402
from cpptp.compare import COLUMNS, Comparison, ComparisonRow, compare  # noqa: E402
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
    return compare(quick_task, methods=(ComparisonMethod.DP_STRAIGHT, ComparisonMethod.PTP))


@pytest.mark.slow
def test_every_row_and_column(table, quick_task):
    assert [r.method for r in table.rows] == [m.value for m in quick_task.methods]
    assert set(quick_task.methods) == {ComparisonMethod.DP_STRAIGHT, ComparisonMethod.PTP,
                                       ComparisonMethod.PTP_MULTISTART, ComparisonMethod.OCP,
                                       ComparisonMethod.OCP_HYBRID}
    for r in table.rows:
        assert r.ok, (r.method, r.message)
        for name in ("t_e", "energy", "control_energy", "robot_time", "build_time", "total_time", "audit_worst",
                     "replay_error"):
            assert np.isfinite(getattr(r, name)), (r.method, name)
        assert r.energy > 0 and r.control_energy > 0
        _assert_times_are_the_protocols(r, table.results[r.method])
        assert r.audit_worst <= 1 + 1e-3, r
        assert r.replay_error < 1e-3, r
    md = table.to_markdown().splitlines()
    assert len(md) == 2 + len(table.rows)
    assert all(line.count("|") == md[0].count("|") for line in md)
    dp, ptp, multi = (table.row(m) for m in (ComparisonMethod.DP_STRAIGHT, ComparisonMethod.PTP, ComparisonMethod.PTP_MULTISTART))
    assert dp.solves == 1 and dp.iterations == 0
    assert ptp.solves > 1 and table.row(ComparisonMethod.OCP).iterations > 0 and table.row(ComparisonMethod.OCP).solves == 0
    assert table.row(ComparisonMethod.OCP_HYBRID).guess_time == table.results[ComparisonMethod.PTP_MULTISTART.value].timing.total
    # the NLP is the OCP's build, not its set-up (the initial guess): it takes far longer here
    for m in (ComparisonMethod.OCP, ComparisonMethod.OCP_HYBRID):
        assert table.row(m).build_time > 10 * table.row(m).setup_time > 0.0
    # PtP is never slower than the path it started from (same final grid)
    assert ptp.t_e <= dp.t_e * (1 + 1e-9) and multi.t_e <= ptp.t_e * (1 + 1e-9)


def _assert_times_are_the_protocols(row, result):
    """The row's build, set-up and solve are the result's ``timing``; its total adds the robot and the guess."""
    timing = result.timing
    assert (row.build_time, row.setup_time, row.solve_time) == (timing.build, timing.setup, timing.solve)
    assert row.total_time == row.robot_time + timing.total + row.guess_time
    assert row.total_time >= row.robot_time + row.build_time + row.setup_time + row.solve_time + row.guess_time
    assert row.robot_time > 0.0       # the table built the task's robot itself
    if row.method.startswith(("dp", "ptp")):
        assert row.build_time == 0.0 and row.guess_time == 0.0 and row.setup_time > 0.0


def test_times_are_those_of_each_methods_timing(small_table):
    for row in small_table.rows:
        _assert_times_are_the_protocols(row, small_table.results[row.method])
    robot_times = {row.robot_time for row in small_table.rows}
    assert len(robot_times) == 1
    header = small_table.to_markdown().splitlines()[0]
    assert "| robot [s] | build [s] | set-up [s] | solve [s] | guess [s] | total [s] |" in header


def test_rows_are_measured_on_the_motion_not_taken_from_the_solver(small_table, quick_task):
    table = small_table
    dp = table.results[ComparisonMethod.DP_STRAIGHT.value]
    traj = dp.trajectory
    assert table.row(ComparisonMethod.DP_STRAIGHT).energy == pytest.approx(traj.energy(dt=1e-3), rel=1e-12)
    robot = build_robot(quick_task)
    again = solve(robot, JointPath(path_variables(quick_task, robot).base),
                  options=DPOptions(grid=quick_task.final_grid))
    assert table.row(ComparisonMethod.DP_STRAIGHT).t_e == pytest.approx(again.duration, rel=1e-12)


@pytest.mark.parametrize("which", ["small_table", pytest.param("table", marks=pytest.mark.slow)])
def test_json_and_csv_reload(which, request, tmp_path):
    table = request.getfixturevalue(which)
    table.to_json(tmp_path / "t.json")
    back = Comparison.load_json(tmp_path / "t.json")
    assert back.task == table.task and len(back.rows) == len(table.rows)
    for a, b in zip(table.rows, back.rows):
        for name in COLUMNS:
            x, y = getattr(a, name), getattr(b, name)
            if isinstance(x, float) and math.isnan(x):
                assert math.isnan(y)
            else:
                assert x == y, name
    table.to_csv(tmp_path / "t.csv")
    with open(tmp_path / "t.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["method"] for r in rows] == [r.method for r in table.rows]
    assert list(rows[0]) == list(COLUMNS)


def test_a_failing_method_is_a_row_with_its_status(quick_task):
    # an OCP that cannot converge in 3 iterations: a row that says so, the table goes on
    task = dataclasses.replace(quick_task, methods=(ComparisonMethod.OCP, ComparisonMethod.DP_STRAIGHT),
                               ocp_options={"max_iter": 3})
    out = compare(task)
    bad = out.row(ComparisonMethod.OCP)
    assert not bad.ok and bad.status != "solved" and bad.message
    assert math.isnan(bad.energy) and math.isnan(bad.audit_worst)
    assert out.row(ComparisonMethod.DP_STRAIGHT).ok
    assert isinstance(out.results[ComparisonMethod.OCP.value], ocp.OCPResult)
    # a failed solve still says where its time went, as its result does
    _assert_times_are_the_protocols(bad, out.results[ComparisonMethod.OCP.value])
    assert bad.build_time > 0.0 and bad.guess_time == 0.0


def test_a_file_of_the_previous_release_loads_with_a_warning(small_table, tmp_path):
    """Its setup_time held the OCP's build and set-up together: the parts load as NaN, not as guesses."""
    import json

    small_table.to_json(tmp_path / "new.json")
    doc = json.loads((tmp_path / "new.json").read_text())
    for row in doc["rows"]:
        row["build_time"] = row.pop("robot_time")      # the old columns: no robot_time
    (tmp_path / "old.json").write_text(json.dumps(doc))
    with pytest.warns(DeprecationWarning, match=r"old\.json: a comparison without robot_time"):
        back = Comparison.load_json(tmp_path / "old.json")
    for a, b in zip(small_table.rows, back.rows):
        assert (b.robot_time, b.total_time, b.t_e) == (a.robot_time, a.total_time, a.t_e)
        assert math.isnan(b.build_time) and math.isnan(b.setup_time) and math.isnan(b.solve_time)


@pytest.mark.slow
def test_time_energy_rows(quick_task):
    task = dataclasses.replace(quick_task, methods=(ComparisonMethod.PTP_TIME_ENERGY, ComparisonMethod.OCP_TIME_ENERGY),
                               energy_weight=1.0)
    out = compare(task)
    ptp, opt = out.row(ComparisonMethod.PTP_TIME_ENERGY), out.row(ComparisonMethod.OCP_TIME_ENERGY)
    assert ptp.ok and opt.ok, (ptp.message, opt.message)
    # the OCP's free motion is a lower bound of eq. 6 over all paths, up to discretisation
    assert opt.cost <= ptp.cost * 1.01
    assert opt.guess_time == out.results[ComparisonMethod.PTP_TIME_ENERGY.value].timing.total


def test_bad_arguments():
    from cpptp import CpptpValueError

    with pytest.raises(CpptpValueError, match="task"):
        compare("seed_arm.toml")
    task = parse_task({"name": "t", "robot": {"name": "planar2dof"}, "start": {"q": [0.0, 0.0]},
                       "goal": {"q": [1.0, 0.5]}})
    with pytest.raises(CpptpValueError, match="methods"):
        compare(task, methods=["ptp"])


def test_row_fields_match_the_columns():
    assert COLUMNS == tuple(f.name for f in dataclasses.fields(ComparisonRow))


def test_progress_must_be_a_bool():
    from cpptp.errors import CpptpValueError
    from cpptp.tasks import load_task

    task = load_task(__import__("pathlib").Path(__file__).resolve().parents[1] / "examples/tasks/seed_arm.toml")
    with pytest.raises(CpptpValueError, match="progress"):
        compare(task, methods=[ComparisonMethod.DP_STRAIGHT], progress="yes")


def test_a_diverging_replay_is_retried_at_the_suggested_step(tmp_path):
    """The shipped UR5 without rotor inertia diverges under RK4 at 1 ms; the row's replay retries."""
    from cpptp.compare import REPLAY_DT, _replay
    from cpptp.cp import DPOptions, solve
    from cpptp.paths import JointPath
    from cpptp.robots import load
    from cpptp.simulate import simulate

    ur5 = load("ur5")
    res = solve(ur5, JointPath([[0.0, -1.5, 1.5, -1.5, -1.5, 0.0], [0.15, -1.4, 1.35, -1.4, -1.35, 0.2]]),
                options=DPOptions(grid=300))
    from cpptp import Trajectory

    res.trajectory.resample(1e-3).to_npz(tmp_path / "ur5.npz")
    motion = Trajectory.load(tmp_path / "ur5.npz")   # 1 ms samples, linear in between
    assert not simulate(ur5, motion, dt=REPLAY_DT).ok
    sim = _replay(ur5, motion, REPLAY_DT)
    assert sim.ok and sim.final_position_error < 1e-2
