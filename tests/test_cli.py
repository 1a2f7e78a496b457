"""The ``cpptp`` command on shipped robots and saved trajectories, run through a subprocess as a user runs it.

The subcommands on task files are tested in tests/test_cli_tasks.py.
"""

import json
import math
import subprocess
import sys

import pytest
from cli_run import SEED_TASK, TASKS, run

from cpptp.cp import DPOptions, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """The seed task's time-optimal motion saved in each file format."""
    folder = tmp_path_factory.mktemp("traj")
    res = solve(Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]]), options=DPOptions(grid=400))
    assert res.status.ok
    fine = res.trajectory.resample(1e-3)
    files = {}
    for suffix, write in (("csv", fine.to_csv), ("json", fine.to_json), ("npz", fine.to_npz)):
        files[suffix] = folder / f"seed.{suffix}"
        write(files[suffix])
    return res, files


def test_robots_lists_shipped_models_with_limits():
    out = run("robots", "--json")
    assert out.returncode == 0, out.stderr
    rows = {r["name"]: r for r in json.loads(out.stdout)["robots"]}
    assert {"planar2dof", "ur5"} <= set(rows)
    assert rows["planar2dof"]["max_torque"] == [1000.0, 1000.0]
    assert rows["planar2dof"]["max_joint_speed"] == pytest.approx([1.5 * math.pi] * 2)
    assert len(rows["ur5"]["joints"]) == 6


@pytest.mark.parametrize("suffix", ["csv", "json", "npz"])
def test_audit_of_saved_motion_reports_the_audit(saved, suffix):
    res, files = saved
    out = run("audit", files[suffix], "--robot", "planar2dof", "--json", "--dt", "1e-3")
    summary = json.loads(out.stdout)
    # The saved file holds 1 ms samples: the command's audit is linear interpolation of
    # those, so compare it with the library's audit of the same loaded file.
    from cpptp import Trajectory

    expected = Trajectory.load(files[suffix]).audit(Planar2DoF(), dt=1e-3)
    assert summary["ok"] == expected.ok
    assert out.returncode == (0 if expected.ok else 1)
    assert summary["worst_ratio"] == pytest.approx(expected.worst_ratio, rel=1e-12)
    assert res.duration <= summary["duration"] < res.duration + 1e-3       # saved at k * 1 ms, end held
    assert {c["limit"] for c in summary["checks"]} >= {"torque", "speed"}


def test_audit_exits_1_when_a_limit_is_exceeded(saved):
    _, files = saved
    # The same motion played 10 % faster: speeds 1.11 x and torques 1.45 x their limits.
    from cpptp import Trajectory

    tr = Trajectory.load(files["npz"])
    fast = Trajectory(tr.t * 0.9, tr.q, tr.qd / 0.9, tr.qdd / 0.81, tr.tau, "scaled")
    path = files["npz"].with_name("fast.npz")
    fast.to_npz(path)
    out = run("audit", path, "--robot", "planar2dof")
    assert out.returncode == 1, out.stdout + out.stderr
    assert "LIMIT EXCEEDED" in out.stdout


def test_replay_ends_near_the_target(saved):
    _, files = saved
    out = run("replay", files["npz"], "--robot", "planar2dof", "--json", "--dt", "1e-3")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    # Torques linearly interpolated between 1 ms samples: the replay stays close, not exact.
    assert summary["final_position_error"] < 2e-2
    assert summary["torque_hold"] is False


def test_show_writes_a_figure(saved, tmp_path):
    _, files = saved
    figure = tmp_path / "seed.png"
    out = run("show", files["json"], "--robot", "planar2dof", "-o", figure)
    assert out.returncode == 0, out.stderr
    assert figure.stat().st_size > 10_000
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, needle", [
    (("audit", "missing.csv", "--robot", "planar2dof"), "missing.csv"),
    (("audit", "{csv}", "--robot", "nosuchbot"), "nosuchbot"),
    (("audit", "{csv}", "--robot", "arm.urdf"), "arm.urdf"),
    (("audit", "{csv}", "--robot", "planar2dof", "--dt", "-1"), "--dt"),
    (("audit", "{csv}", "--robot", "planar2dof", "--dt", "fast"), "--dt"),
    (("audit", "{csv}", "--robot", "planar2dof", "--period", "0"), "--period"),
    (("show", "{csv}", "--robot", "planar2dof", "-o", "fig.png", "--period", "-1e-3"), "--period"),
    (("replay", "{csv}", "--robot", "ur5"), "joints"),
    (("show", "{csv}", "--robot", "planar2dof", "-o", "fig.txt"), "--output"),
    (("robots", "--colour"), "--colour"),
    (("nosuchcommand",), "nosuchcommand"),
])
def test_bad_input_exits_2_naming_the_flag(saved, args, needle):
    _, files = saved
    args = [a.replace("{csv}", str(files["csv"])) for a in args]
    out = run(*args)
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    assert needle in out.stderr


def test_audit_defaults_to_the_files_own_samples(tmp_path):
    """A motion saved at a controller period passes the audit at its samples; --dt interpolates."""
    res = solve(Planar2DoF(), JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]]), options=DPOptions(grid=400))
    path = tmp_path / "period.npz"
    res.trajectory.resample(4e-3).to_npz(path)
    out = run("audit", path, "--robot", "planar2dof", "--json")
    assert out.returncode == 0, out.stdout + out.stderr
    summary = json.loads(out.stdout)
    assert summary["ok"] and summary["dt"] is None
    assert summary["samples"] == res.trajectory.resample(4e-3).t.size
    assert summary["worst_ratio"] <= 1.0 + 1e-9
    text = run("audit", path, "--robot", "planar2dof")
    assert "at the file's" in text.stdout
    fine = run("audit", path, "--robot", "planar2dof", "--dt", "1e-3")
    assert "linear interpolation" in fine.stdout


def test_closed_stdout_stops_quietly():
    """``cpptp robots | head``: the reader has gone, so exit 141 without a traceback."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        out = subprocess.run([sys.executable, "-m", "cpptp", "robots"], stdout=write_end,
                             stderr=subprocess.PIPE, text=True, timeout=300)
    finally:
        os.close(write_end)
    assert out.returncode == 141, out.stderr
    assert "Traceback" not in out.stderr and "BrokenPipeError" not in out.stderr


def test_audit_and_replay_take_the_robot_of_a_task(saved):
    _, files = saved
    by_name = json.loads(run("audit", files["npz"], "--robot", "planar2dof", "--json").stdout)
    by_task = run("audit", files["npz"], "--task", SEED_TASK, "--json")
    assert by_task.returncode == (0 if by_name["ok"] else 1), by_task.stderr
    assert json.loads(by_task.stdout)["worst_ratio"] == by_name["worst_ratio"]
    replay = run("replay", files["npz"], "--task", SEED_TASK, "--json")
    assert replay.returncode == 0, replay.stderr
    both = run("audit", files["npz"], "--task", SEED_TASK, "--robot", "planar2dof")
    assert both.returncode == 2 and "--robot" in both.stderr


def test_audit_names_a_torque_mismatch(saved, tmp_path):
    """A file audited with another robot model: the text says the torques are not its dynamics."""
    _, files = saved
    from cpptp import Trajectory

    tr = Trajectory.load(files["npz"])
    other = Trajectory(tr.t, tr.q, tr.qd, tr.qdd, 0.5 * tr.tau, "halved torques")
    path = tmp_path / "halved.npz"
    other.to_npz(path)
    out = run("audit", path, "--robot", "planar2dof")
    assert out.returncode == 1
    assert "not planar2dof's inverse dynamics" in out.stdout


def test_audit_says_when_a_file_jumps(saved, tmp_path):
    """Positions that jump by 0.1 rad mid-motion: the audit exits 1 and says where."""
    _, files = saved
    from cpptp import Trajectory

    tr = Trajectory.load(files["npz"])
    q = tr.q.copy()
    q[tr.t.size // 2:, 0] += 0.1
    jumping = Trajectory(tr.t, q, tr.qd, tr.qdd, tr.tau, "jumping")
    path = tmp_path / "jumping.npz"
    jumping.to_npz(path)
    out = run("audit", path, "--robot", "planar2dof")
    assert out.returncode == 1
    assert "NOT CONTINUOUS: the position of joint 0 (joint1)" in out.stdout
    assert json.loads(run("audit", path, "--robot", "planar2dof", "--json").stdout)["continuous"] is False


def test_replay_that_diverges_exits_1_with_its_message(tmp_path):
    """The UR5 without rotor inertia is too stiff for a 1 ms RK4 step: DIVERGED, not bad input."""
    from cpptp.robots import load

    ur5 = load("ur5", rotor_inertia=None)
    res = solve(ur5, JointPath([[0.0, -1.5, 1.5, -1.5, -1.5, 0.0], [0.15, -1.4, 1.35, -1.4, -1.35, 0.2]]),
                options=DPOptions(grid=300))
    assert res.ok
    path = tmp_path / "ur5.npz"
    res.trajectory.resample(1e-3).to_npz(path)
    # a task file is how the command line names that robot (TOML has no null)
    task = tmp_path / "bare_ur5.toml"
    task.write_text('name = "bare_ur5"\n[robot]\nname = "ur5"\noptions = { rotor_inertia = "none" }\n'
                    '[start]\nq = [0.0, -1.5, 1.5, -1.5, -1.5, 0.0]\n[goal]\nq = [0.15, -1.4, 1.35, -1.4, -1.35, 0.2]\n')
    out = run("replay", path, "--task", task, "--dt", "1e-3", "--json")
    assert out.returncode == 1, out.stderr
    summary = json.loads(out.stdout)
    assert summary["status"] == "diverged" and summary["ok"] is False
    assert "diverged" in out.stderr.lower() or "non-finite" in out.stderr.lower()
    fine = run("replay", path, "--task", task, "--dt", "2e-4", "--json")
    assert fine.returncode == 0, fine.stderr


def _seed_task(tmp_path, extra):
    """The seed task with ``extra`` TOML appended (limits its robot or tool), written under ``tmp_path``.

    Its methods are the DP's only: a task with ``[limits.tool]`` refuses the OCP rows.
    """
    text = SEED_TASK.read_text()
    methods = 'run = ["dp_initial", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]'
    assert methods in text
    task = tmp_path / "seed_limits.toml"
    task.write_text(text.replace(methods, 'run = ["dp_initial"]') + "\n" + extra)
    return task


def test_audit_period_checks_jerk_as_the_controller_sees_it(saved, tmp_path):
    # The jerk-free DP motion steps its acceleration: 500 rad/s³ fails at 1 ms, 1e9 holds.
    _, files = saved
    for limit, code in ((500.0, 1), (1e9, 0)):
        task = _seed_task(tmp_path, f"[robot.limits]\nmax_joint_jerk = [{limit}, {limit}]\n")
        out = run("audit", files["npz"], "--task", task, "--period", "1e-3", "--json")
        assert out.returncode == code, out.stdout + out.stderr
        summary = json.loads(out.stdout)
        assert summary["period"] == 1e-3
        jerk = [c for c in summary["checks"] if c["limit"] == "jerk"]
        assert len(jerk) == 2 and {c["joint_name"] for c in jerk} == {"joint1", "joint2"}
        assert (max(c["ratio"] for c in jerk) > 1.0) == (code == 1)


def test_audit_task_checks_its_tool_limits(saved, tmp_path):
    _, files = saved
    task = _seed_task(tmp_path, "[limits.tool]\nmax_speed = 0.5\n")
    out = run("audit", files["npz"], "--task", task, "--json")
    assert out.returncode == 1, out.stdout + out.stderr
    tool = [c for c in json.loads(out.stdout)["checks"] if c["limit"] == "tool speed"]
    assert len(tool) == 1 and tool[0]["joint_name"] is None and tool[0]["ratio"] > 1.0
    text = run("audit", files["npz"], "--task", task)
    assert "tool speed, the tool" in text.stdout


def _png_height(path):
    """Pixel height from a PNG's IHDR chunk."""
    return int.from_bytes(path.read_bytes()[20:24], "big")


def test_show_figure_has_the_task_tool_and_jerk_panels(saved, tmp_path):
    # One more panel per limit the task sets: the figure grows by one panel's height each.
    _, files = saved
    heights = {}
    for name, extra in (("plain", ""), ("tool", "[limits.tool]\nmax_speed = 0.5\n"),
                        ("both", "[limits.tool]\nmax_speed = 0.5\n[robot.limits]\nmax_joint_jerk = [500.0, 500.0]\n")):
        figure = tmp_path / f"{name}.png"
        out = run("show", files["npz"], "--task", _seed_task(tmp_path, extra), "--period", "1e-3", "-o", figure)
        assert out.returncode == 0, out.stderr
        heights[name] = _png_height(figure)
    assert heights["plain"] < heights["tool"] < heights["both"]
