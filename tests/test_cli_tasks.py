"""The ``cpptp`` subcommands on task files (solve, ptp, ocp, compare, mpc), run through a subprocess.

Their ``--json`` rows reload into the result protocol's fields of the
library's call, and the path in a row rebuilds its motion.
"""

import json
import math
import re

import numpy as np
import pytest
from cli_run import SEED_TASK, TASKS, run

from cpptp import Status
from cpptp.compare import ComparisonRow, compare
from cpptp.cp import DPOptions, solve
from cpptp.tasks import ComparisonMethod, build_robot, load_task


def test_solve_task_writes_trajectories_and_summary(tmp_path):
    out = run("solve", SEED_TASK, "--out", tmp_path, "--json", "--period", "4e-3", "--grid", "500")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["ok"] and [r["method"] for r in summary["rows"]] == ["dp_initial"]
    row = summary["rows"][0]
    # the same task solved by the library on the same grid
    from cpptp.tasks import build_robot, load_task, path_variables

    task = load_task(SEED_TASK)
    robot = build_robot(task)
    variables = path_variables(task, robot)
    expected = solve(robot, variables.path(variables.initial), options=DPOptions(grid=500))
    assert row["duration"] == pytest.approx(expected.duration, rel=1e-12)
    assert row["audit_worst"] <= 1 + 1e-6
    from cpptp import Trajectory

    saved = Trajectory.load(tmp_path / "seed_arm_dp_initial.npz")
    assert saved.period == 4e-3 and saved.t.tolist() == [k * 4e-3 for k in range(saved.t.size)]
    assert expected.duration <= saved.duration < expected.duration + 4e-3      # rounded up, held at rest
    assert saved.joint_names == robot.joint_names and np.all(saved.qd[-1] == 0.0)
    reloaded = json.loads((tmp_path / "summary.json").read_text())
    assert reloaded["rows"][0]["duration"] == pytest.approx(row["duration"], rel=1e-15)
    assert (tmp_path / "comparison.csv").read_text().startswith("task,method,status,ok,solver_status,duration,")


def test_ptp_task_is_not_slower_than_the_straight_path(tmp_path):
    out = run("ptp", SEED_TASK, "--json", "--quiet")
    assert out.returncode == 0, out.stderr
    ptp_row = json.loads(out.stdout)["rows"][0]
    straight = json.loads(run("solve", SEED_TASK, "--json").stdout)["rows"][0]
    assert ptp_row["method"] == "ptp" and ptp_row["ok"]
    assert ptp_row["duration"] <= straight["duration"] + 1e-9
    assert ptp_row["audit_worst"] <= 1 + 1e-6


@pytest.mark.slow
def test_compare_task_has_every_row_and_figures(tmp_path):
    out = run("compare", SEED_TASK, "--out", tmp_path, "--plot", "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    methods = [r["method"] for r in summary["rows"]]
    assert methods == ["dp_initial", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]
    rows = {r["method"]: r for r in summary["rows"]}
    # the free-path OCP bounds every path-constrained motion from below (0.1 %: see test_compare)
    assert rows["ocp_hybrid"]["duration"] <= rows["ptp_multistart"]["duration"] * (1 + 1e-3)
    for method in methods:
        assert (tmp_path / f"seed_arm_{method}.png").stat().st_size > 10_000


def _bad_task(tmp_path, old, new):
    text = SEED_TASK.read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize("old, new, needle", [
    ("grid = 300", "grid = -3", "dp.grid"),
    ("grid = 300", "grdi = 300", "grdi"),
    ('name = "planar2dof"', 'name = "planar3dof"', "planar3dof"),
    ("q = [-5.0, -4.0]", "q = [-5.0]", "start"),
    ('transcription = "hermite_simpson"', 'transcription = "hermite"', "ocp.transcription"),
    ("lower = -1.0", 'lower = "low"', "path.lower"),
])
def test_bad_task_file_exits_2_naming_the_key(tmp_path, old, new, needle):
    out = run("solve", _bad_task(tmp_path, old, new))
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert needle in out.stderr


def _narrow_range_task(tmp_path, methods):
    """The seed task on an arm whose range is cut to [-6, 1] rad: the goal's joint 0 (pi/2) is outside."""
    text = SEED_TASK.read_text().replace(
        'name = "planar2dof"\n',
        'name = "planar2dof"\noptions = { lower_position = [-6.0, -6.0], upper_position = [1.0, 1.0] }\n')
    text = text.replace('run = ["dp_initial", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]',
                        f"run = {methods!r}".replace("'", '"'))
    assert "upper_position" in text and f"run = {methods!r}".replace("'", '"') in text
    path = tmp_path / "narrow.toml"
    path.write_text(text)
    return path


GOAL_OUTSIDE = ("goal position of joint 0 (joint1) = 1.5707963267948966 rad is outside [-6.0, 1.0] rad, "
                "beyond its upper_position 1.0")


def test_ocp_with_a_goal_outside_the_range_exits_1_with_the_message(tmp_path):
    out = run("ocp", _narrow_range_task(tmp_path, ["ocp"]), "--json")
    assert out.returncode == 1, (out.stdout, out.stderr)
    row, = json.loads(out.stdout)["rows"]
    assert row["status"] == "infeasible_position" and not row["ok"] and row["duration"] is None
    assert row["iterations"] == 0 and GOAL_OUTSIDE in row["message"]
    assert f"ocp did not succeed (infeasible_position): {GOAL_OUTSIDE}" in out.stderr


def test_compare_with_a_goal_outside_the_range_prints_every_row_and_exits_1(tmp_path):
    """Each method says so by its status; the table is printed (it used to exit 2 without one)."""
    out = run("compare", _narrow_range_task(tmp_path, ["dp_initial", "ptp", "ocp"]))
    assert out.returncode == 1, (out.stdout, out.stderr)
    rows = [line.split(" | ")[:2] for line in out.stdout.splitlines() if line.startswith("| ")][1:]
    assert rows == [["| dp_initial", "infeasible_position"], ["| ptp", "infeasible_initial"],
                    ["| ocp", "infeasible_position"]]
    assert "joint 0 (joint1)" in out.stderr and GOAL_OUTSIDE in out.stderr


@pytest.mark.parametrize("args, needle", [
    (("solve", "no_such_task.toml"), "no_such_task.toml"),
    (("solve", SEED_TASK, "--grid", "1"), "--grid"),
    (("solve", SEED_TASK, "--grid", "many"), "--grid"),
    (("solve", SEED_TASK, "--period", "0"), "--period"),
    (("ocp", SEED_TASK, "--multistart"), "--multistart"),
    (("mpc", SEED_TASK, "--grid", "7"), "--grid"),            # no DP grid in the closed loop
    (("mpc", SEED_TASK, "--search-grid", "9"), "--search-grid"),
])
def test_bad_task_flags_exit_2(args, needle):
    out = run(*args)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert needle in out.stderr


@pytest.mark.slow
def test_mpc_task_reaches_the_goal_on_the_mismatched_plant(tmp_path):
    out = run("mpc", SEED_TASK, "--out", tmp_path, "--json", "--plot")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert (tmp_path / "seed_arm_mpc.png").read_bytes()[:4] == b"\x89PNG"
    assert summary["ok"] and summary["solver"] == "rti" and summary["steps"] == 250
    # seed 001's closed-loop claim on the plant with b1, b2 = 180, 45 (see tests/test_mpc.py)
    assert summary["final_error"] < 1e-2
    assert summary["audit_ok"]
    from cpptp import Trajectory
    from cpptp.robots import Planar2DoF

    saved = Trajectory.load(tmp_path / "seed_arm_mpc.npz")
    assert saved.duration == pytest.approx(5.0)
    assert saved.q[-1] == pytest.approx([math.pi / 2, 0.0], abs=1e-2)
    assert json.loads((tmp_path / "summary.json").read_text())["final_error"] == summary["final_error"]
    assert Planar2DoF(b1=180, b2=45).n_dof == saved.n_dof


@pytest.mark.parametrize("old, new, needle", [
    ('solver = "rti"', 'solver = "fast"', "mpc.solver"),
    ("period = 0.02", "period = 2.0", "mpc.period"),
    ("noise_std = 0.0", "noise_std = -0.1", "mpc.noise_std"),
    ("plant = { b1 = 180.0, b2 = 45.0 }", "plant = { b9 = 180.0 }", "b9"),
])
def test_bad_mpc_section_exits_2_naming_the_key(tmp_path, old, new, needle):
    out = run("mpc", _bad_task(tmp_path, old, new))
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert needle in out.stderr


@pytest.mark.parametrize("command", ["solve", "mpc"])
def test_out_that_is_a_file_exits_2_naming_it(tmp_path, command):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    out = run(command, SEED_TASK, "--out", target)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "--out" in out.stderr and "taken" in out.stderr and "Traceback" not in out.stderr
    assert target.read_text() == "not a folder"


def test_mpc_exits_1_when_the_plants_motion_exceeds_a_limit(tmp_path):
    """Measurement noise of 0.05 pushes the plant past its speed limit between samples."""
    text = SEED_TASK.read_text().replace("noise_std = 0.0", "noise_std = 0.05").replace(
        "duration = 5.0", "duration = 1.5")
    task = tmp_path / "noisy.toml"
    task.write_text(text)
    out = run("mpc", task, "--json")
    summary = json.loads(out.stdout)
    assert not summary["audit_ok"] and summary["audit_worst"] > 1.0
    # the closed loop's protocol fields
    assert summary["duration"] == pytest.approx(1.5) and set(summary["timing"]) == {"build", "setup", "solve", "total"}
    assert out.returncode == 1 and summary["ok"] is False
    assert "exceeds a limit" in out.stderr and "joint1" in out.stderr


# -- the rows speak the result protocol and rebuild their paths ----------------------

def _assert_reloads_as_the_result(data: dict, result, robot) -> None:
    """The ``--json`` row ``data`` reloads into ``result``'s protocol fields; its path rebuilds its duration."""
    row = ComparisonRow.from_dict(data)
    assert (row.status, row.ok, row.message) == (result.status, result.ok, result.message)
    assert (row.duration, row.cost) == (result.duration, result.cost)
    ocp_row = row.method in (ComparisonMethod.OCP, ComparisonMethod.OCP_HYBRID, ComparisonMethod.OCP_TIME_ENERGY)
    ptp_row = row.method in (ComparisonMethod.PTP, ComparisonMethod.PTP_TIME_ENERGY)
    # the solver's own code: IPOPT's outcome, NLopt's return code; DP and the multi-start have none
    assert row.solver_status == (result.solver_status if ocp_row or ptp_row
                                 else None)
    # wall times differ between two calls; which of them there are does not
    assert set(data["timing"]) == {"build", "setup", "solve", "total"}
    assert 0.0 <= row.timing.build and 0.0 < row.timing.setup and 0.0 < row.timing.solve < row.timing.total
    assert (row.path is None) == ocp_row
    if row.path is not None:
        assert solve(robot, row.path.path(robot), row.path.dp_options()).duration == row.duration


@pytest.mark.parametrize("command, method", [("solve", ComparisonMethod.DP_INITIAL), ("ptp", ComparisonMethod.PTP)])
def test_json_rows_reload_into_the_results_fields(command, method):
    out = run(command, SEED_TASK, "--json")
    assert out.returncode == 0, out.stderr
    data, = json.loads(out.stdout)["rows"]
    task = load_task(SEED_TASK)
    expected = compare(task, methods=(method,)).row(method).result
    _assert_reloads_as_the_result(data, expected, build_robot(task))
    if command == "ptp":
        # the optimised intermediate points: the search moved them off the straight line
        assert data["path"]["points"] == expected.points.tolist() and any(data["path"]["theta"])


@pytest.mark.slow
def test_compare_json_rows_reload_into_the_results_fields(tmp_path):
    """Every row of ``cpptp compare --json`` on a quick version of the seed task, OCP rows included."""
    text = SEED_TASK.read_text()
    for old, new in (("grid = 300", "grid = 100"), ("final_grid = 1000", "final_grid = 300"),
                     ("max_evaluations = 150", "max_evaluations = 40"), ("starts = 8", "starts = 2"),
                     ("N = 100", "N = 40")):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "quick.toml"
    path.write_text(text)
    out = run("compare", path, "--json", "--out", tmp_path / "out")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)["rows"]
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["rows"] == rows
    table = compare(load_task(path))
    assert [r["method"] for r in rows] == [r.method.value for r in table.rows]
    for data, row in zip(rows, table.rows):
        _assert_reloads_as_the_result(data, row.result, table.robot)


def test_multistart_message_counts_the_runs_stopped_by_their_budget_apart(tmp_path):
    """On a budget of 12 evaluations most runs stop there: the message does not count them as converged."""
    path = tmp_path / "budget.toml"
    text = SEED_TASK.read_text()
    assert "max_evaluations = 150" in text
    path.write_text(text.replace("max_evaluations = 150", "max_evaluations = 12"))
    out = run("ptp", path, "--multistart", "--json")
    assert out.returncode == 0, out.stderr
    row, = json.loads(out.stdout)["rows"]
    runs = compare(load_task(path), methods=(ComparisonMethod.PTP_MULTISTART,)).rows[0].result.runs
    budget = sum(r.status is Status.MAX_EVALUATIONS for r in runs)
    converged = sum(r.ok for r in runs) - budget
    assert budget > 0 and converged > 0
    counts = re.search(r"best of (\d+) runs \((\d+) converged, (\d+) stopped at their evaluation budget, "
                       r"(\d+) failed\)", row["message"])
    assert counts is not None, row["message"]
    assert [int(c) for c in counts.groups()] == [len(runs), converged, budget, len(runs) - converged - budget]


# -- flags that act on what --out holds ---------------------------------------------

@pytest.mark.parametrize("command", ["solve", "ptp", "ocp", "compare", "mpc"])
@pytest.mark.parametrize("flag", [("--plot",), ("--period", "4e-3")])
def test_a_flag_for_out_without_out_exits_2_naming_it(command, flag):
    out = run(command, SEED_TASK, *flag)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert f"{flag[0]} needs --out DIR" in out.stderr and out.stdout == ""


@pytest.mark.parametrize("args, needle", [
    (("ocp", SEED_TASK, "--grid", "200"), "--grid needs --hybrid"),
    (("ocp", SEED_TASK, "--search-grid", "200"), "--search-grid needs --hybrid"),
    (("solve", SEED_TASK, "--search-grid", "200"), "unrecognized arguments: --search-grid"),
])
def test_a_grid_the_method_has_not_exits_2_naming_it(args, needle):
    out = run(*args)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert needle in out.stderr


def test_csv_table_has_the_protocols_columns(tmp_path):
    out = run("solve", SEED_TASK, "--out", tmp_path, "--quiet")
    assert out.returncode == 0 and out.stdout == "", out.stderr
    header, line = (tmp_path / "comparison.csv").read_text().splitlines()[:2]
    assert header.split(",")[:6] == ["task", "method", "status", "ok", "solver_status", "duration"]
    assert {"timing.build", "timing.setup", "timing.solve", "timing.total", "end_to_end_time"} <= set(header.split(","))
    assert "t_e" not in header.split(",") and line.startswith("seed_arm,dp_initial,ok,True,,2.2358")


def test_a_period_longer_than_the_motion_names_the_flag_and_writes_nothing(tmp_path):
    # issue 16: it was reported as the resampler's `dt`
    out = run("solve", SEED_TASK, "--out", tmp_path, "--period", "100", "--grid", "200")
    assert out.returncode == 2
    assert "--period 100 s is longer than the" in out.stderr and "seed_arm_dp_initial" in out.stderr
    assert list(tmp_path.iterdir()) == []


def test_panda_task_motion_keeps_franka_rate_limits_at_1_khz(tmp_path):
    # The shipped Panda sets Franka's jerk and torque-rate limits: the DP row meets them by default,
    # and its written motion passes the audit of a 1 kHz controller (cpptp audit --period).
    task = TASKS / "panda_line.toml"
    out = run("solve", task, "--out", tmp_path / "out", "--json")
    assert out.returncode == 0, out.stdout + out.stderr
    motion = tmp_path / "out" / "panda_line_dp_initial.npz"
    audit = run("audit", motion, "--task", task, "--period", "1e-3", "--json")
    assert audit.returncode == 0, audit.stdout + audit.stderr
    checks = {c["limit"] for c in json.loads(audit.stdout)["checks"]}
    assert {"jerk", "torque rate"} <= checks
