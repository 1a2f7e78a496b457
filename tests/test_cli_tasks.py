"""The ``cpptp`` subcommands on task files (solve, ptp, ocp, compare, mpc), run through a subprocess."""

import json
import math

import pytest
from cli_run import SEED_TASK, run

from cpptp.cp import DPOptions, solve


def test_solve_task_writes_trajectories_and_summary(tmp_path):
    out = run("solve", SEED_TASK, "--out", tmp_path, "--json", "--period", "4e-3", "--grid", "500")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["ok"] and [r["method"] for r in summary["rows"]] == ["dp_straight"]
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

    saved = Trajectory.load(tmp_path / "seed_arm_dp_straight.npz")
    assert saved.duration == pytest.approx(expected.duration, abs=1e-12)
    assert saved.t[1] == pytest.approx(4e-3)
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
    assert methods == ["dp_straight", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]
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
    text = text.replace('run = ["dp_straight", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]',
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
    out = run("compare", _narrow_range_task(tmp_path, ["dp_straight", "ptp", "ocp"]))
    assert out.returncode == 1, (out.stdout, out.stderr)
    rows = [line.split(" | ")[:2] for line in out.stdout.splitlines() if line.startswith("| ")][1:]
    assert rows == [["| dp_straight", "infeasible_position"], ["| ptp", "infeasible_initial"],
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
    out = run("mpc", SEED_TASK, "--out", tmp_path, "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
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
    assert out.returncode == 1 and summary["ok"] is False
    assert "exceeds a limit" in out.stderr and "joint1" in out.stderr
