"""Controller-ready export (issue 17, items 4 and 5): exact sample times, the end held at rest,
joint names in files, ROS 2 JointTrajectory fields, ``cpptp export``, names and panels in figures.

Sample times are compared bitwise with ``k * period`` (one product each, as a
controller counts its cycles); a ROS file's times, which it stores as whole
nanoseconds, come back within one ulp of ``k * period``.
"""

import dataclasses
import json
import math

import numpy as np
import pytest
from cli_run import run

import cpptp
from cpptp import Trajectory, TrajectoryFormat
from cpptp.cp import DPOptions, solve
from cpptp.cp.profile import profile_trajectory
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load

SEED_START, SEED_GOAL = [-5.0, -4.0], [math.pi / 2, 0.0]
UR5_START = np.zeros(6)
UR5_GOAL = np.array([1.0, -0.5, 0.8, 0.3, -0.6, 1.2])
#: Periods of real controllers (1 kHz, 250 Hz, 125 Hz) and one that divides nothing, s.
PERIODS = (1e-3, 4e-3, 8e-3, 0.0123)


@pytest.fixture(scope="module")
def motions():
    """DP motions of the seed arm (g = 0 at its goal) and the UR5 (gravity at its goal): robot, goal, result."""
    arm, ur5 = Planar2DoF(), load("ur5")
    seed = solve(arm, JointPath([SEED_START, SEED_GOAL]), options=DPOptions(grid=400))
    straight = solve(ur5, JointPath([UR5_START, UR5_GOAL]), options=DPOptions(grid=400))
    assert seed.ok and straight.ok
    return {"seed": (arm, np.array(SEED_GOAL), seed), "ur5": (ur5, UR5_GOAL, straight)}


@pytest.mark.parametrize("which", ["seed", "ur5"])
@pytest.mark.parametrize("period", PERIODS)
def test_samples_are_whole_periods_and_the_end_is_held_at_rest(motions, which, period):
    robot, goal, res = motions[which]
    fine = res.trajectory.resample(period)
    k = np.arange(fine.t.size)
    assert fine.t.tolist() == [i * period for i in range(fine.t.size)]      # bitwise k * period
    assert fine.period == period
    # the motion's duration rounded up to a whole period: the last period reaches past its end
    assert (k[-1] - 1) * period < res.duration <= k[-1] * period
    assert round(fine.duration / period) * period == fine.duration
    # every sample past the end, and the last, holds the goal at rest: zero speed and acceleration,
    # the torque of gravity there (the robot's own inverse dynamics, recomputed here)
    held = fine.t >= res.duration
    assert held[-1] and np.all(fine.qd[held] == 0.0) and np.all(fine.qdd[held] == 0.0)
    np.testing.assert_allclose(fine.q[-1], goal, atol=1e-12)
    rest = robot.rnea(fine.q[-1], np.zeros(robot.n_dof), np.zeros(robot.n_dof))
    np.testing.assert_allclose(fine.tau[held], np.broadcast_to(rest, fine.tau[held].shape), rtol=1e-12, atol=1e-9)
    # before the end, the exact motion itself
    inside = ~held
    np.testing.assert_array_equal(fine.q[inside], res.trajectory.sampler.sample(fine.t[inside])[0])
    assert fine.audit(robot, dt=None).ok


def test_ur5_rest_torque_is_gravity_not_the_last_sample(motions):
    robot, _, res = motions["ur5"]
    fine = res.trajectory.resample(4e-3)
    rest = robot.rnea(fine.q[-1], np.zeros(6), np.zeros(6))
    assert np.abs(rest).max() > 1.0                                    # gravity holds the UR5 up
    assert np.abs(res.trajectory.tau[-1] - rest).max() > 1e-3            # the decelerating end differs
    np.testing.assert_allclose(fine.tau[-1], rest, rtol=1e-12)


def test_samples_alone_hold_the_last_torque_unless_given_the_robot():
    robot = Planar2DoF()
    t = np.linspace(0.0, 0.95, 20)
    q = np.column_stack([0.3 * t, -0.2 * t])
    qd = np.tile([0.3, -0.2], (t.size, 1))
    tau = robot.rnea_batch(q, qd, np.zeros_like(q))
    tr = Trajectory(t, q, qd, np.zeros_like(q), tau)
    fine = tr.resample(0.1)
    assert fine.t[-1] == 10 * 0.1 and fine.t.size == 11
    assert np.array_equal(fine.tau[-1], tau[-1])             # what the samples say, no more
    with_robot = tr.resample(0.1, robot=robot)
    np.testing.assert_allclose(with_robot.tau[-1], robot.rnea(q[-1], np.zeros(2), np.zeros(2)), rtol=1e-12)


def test_every_solver_path_names_the_joints_and_the_robot(motions):
    for robot, _, res in motions.values():
        assert res.trajectory.joint_names == robot.joint_names and res.trajectory.robot_name == robot.name
        fine = res.trajectory.resample(1e-3)
        assert fine.joint_names == robot.joint_names and fine.robot_name == robot.name
    arm, _, res = motions["seed"]
    again = profile_trajectory(arm, JointPath([SEED_START, SEED_GOAL]), res.s, res.x, "reference")
    assert again.joint_names == ("joint1", "joint2") and again.robot_name == "planar2dof"


@pytest.mark.parametrize("kind", ["csv", "json", "npz"])
def test_files_carry_names_robot_period_and_units(motions, tmp_path, kind):
    robot, _, res = motions["ur5"]
    fine = res.trajectory.resample(8e-3)
    path = tmp_path / f"m.{kind}"
    getattr(fine, f"to_{kind}")(path)
    back = Trajectory.load(path)
    assert back.joint_names == robot.joint_names and back.robot_name == "ur5" and back.period == 8e-3
    again = back.resample(8e-3, robot=robot)          # a whole number of periods: the same samples again
    for name in ("t", "q", "qd", "qdd", "tau"):
        assert np.array_equal(getattr(back, name), getattr(fine, name))
        assert np.array_equal(getattr(again, name), getattr(fine, name))
    if kind == "csv":
        lines = path.read_text().splitlines()
        assert lines[0].split(",")[:3] == ["t[s]", "q_shoulder_pan_joint[rad]", "q_shoulder_lift_joint[rad]"]
        assert lines[0].split(",")[-1] == "tau_wrist_3_joint[Nm]" and "qdd_elbow_joint[rad/s^2]" in lines[0]
        assert lines[-2:] == ['# robot = "ur5"', "# period = 0.008"]
    elif kind == "json":
        doc = json.loads(path.read_text())
        assert doc["units"] == {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "Nm"}
        assert doc["period"] == 8e-3 and doc["robot"] == "ur5" and doc["joint_names"] == list(robot.joint_names)
    else:
        with np.load(path) as archive:
            assert archive["units"].tolist() == ["s", "rad", "rad/s", "rad/s^2", "Nm"]
            assert archive["joint_names"].tolist() == list(robot.joint_names) and float(archive["period"]) == 8e-3


def test_old_files_still_load_without_names(motions, tmp_path):
    """Files as cpptp wrote them before joint names (header ``t,q0,...``, no facts) load; new ones with names."""
    _, _, res = motions["seed"]
    tr = res.trajectory
    n = tr.n_dof
    header = ",".join(["t"] + [f"{key}{k}" for key in ("q", "qd", "qdd", "tau") for k in range(n)])
    data = np.column_stack([tr.t, tr.q, tr.qd, tr.qdd, tr.tau])
    np.savetxt(tmp_path / "old.csv", data, delimiter=",", header=header, comments="", fmt="%.17g",
               footer='# source = "dp"')
    (tmp_path / "old.json").write_text(json.dumps({"source": "dp", **{k: getattr(tr, k).tolist()
                                                                     for k in ("t", "q", "qd", "qdd", "tau")}}))
    np.savez(tmp_path / "old.npz", t=tr.t, q=tr.q, qd=tr.qd, qdd=tr.qdd, tau=tr.tau, source=np.array("dp"))
    for kind in ("csv", "json", "npz"):
        old = Trajectory.load(tmp_path / f"old.{kind}")
        assert old.source == "dp" and old.joint_names is None and old.robot_name is None
        assert np.array_equal(old.tau, tr.tau) and np.array_equal(old.t, tr.t)
        tr.write(tmp_path / f"new.{kind}", kind)
        assert Trajectory.load(tmp_path / f"new.{kind}").joint_names == ("joint1", "joint2")


@pytest.mark.parametrize("which", ["seed", "ur5"])
def test_ros_json_reloads_with_the_robots_joint_names(motions, tmp_path, which):
    robot, _, res = motions[which]
    period = 4e-3
    fine = res.trajectory.resample(period)
    path = tmp_path / "ros.json"
    fine.to_json(path, format="ros")
    doc = json.loads(path.read_text())
    assert set(doc) == {"header", "joint_names", "points"}
    assert doc["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert set(doc["points"][0]) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
    fine.to_json(tmp_path / "enum.json", format=TrajectoryFormat.ROS)
    assert json.loads((tmp_path / "enum.json").read_text()) == doc
    back = Trajectory.load(path)
    assert back.source == "ros" and back.joint_names == robot.joint_names and back.period == pytest.approx(period)
    for name in ("q", "qd", "qdd", "tau"):
        assert np.array_equal(getattr(back, name), getattr(fine, name))
    # nanoseconds back to seconds: within one ulp of k * period
    assert np.all(np.abs(back.t - fine.t) <= np.spacing(fine.t))
    assert back.audit(robot, dt=period).ok


@pytest.mark.parametrize("period, period_ns", [(1e-3, 1_000_000), (8e-3, 8_000_000), (0.0123, 12_300_000)])
def test_time_from_start_is_whole_nanoseconds_of_k_periods(motions, period, period_ns):
    _, _, res = motions["seed"]           # 2.24 s: points past a whole second
    points = res.trajectory.resample(period).to_joint_trajectory()["points"]
    stamps = [p["time_from_start"] for p in points]
    assert stamps[-1]["sec"] == 2
    assert all(isinstance(s["sec"], int) and isinstance(s["nanosec"], int) and 0 <= s["nanosec"] < 10**9
               for s in stamps)
    assert [s["sec"] * 10**9 + s["nanosec"] for s in stamps] == [k * period_ns for k in range(len(points))]


# -- the command -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def saved(motions, tmp_path_factory):
    """Each motion saved as ``cpptp solve --out`` saves it: 1 ms samples in NPZ."""
    folder = tmp_path_factory.mktemp("export")
    files = {}
    for which, (_, _, res) in motions.items():
        files[which] = folder / f"{which}.npz"
        res.trajectory.resample(1e-3).to_npz(files[which])
    return files


@pytest.mark.parametrize("which, robot", [("seed", "planar2dof"), ("ur5", "ur5")])
@pytest.mark.parametrize("kind", ["csv", "json", "npz", "ros"])
def test_export_writes_a_motion_that_passes_the_audit_at_its_period(motions, saved, tmp_path, which, robot, kind):
    period = 4e-3
    out = tmp_path / f"out.{'json' if kind == 'ros' else kind}"
    done = run("export", saved[which], "--period", period, "--format", kind, "--robot", robot, "--output", out,
               "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert summary["audit"]["ok"] and summary["format"] == kind and summary["output"] == str(out)
    exported = Trajectory.load(out)
    assert exported.t.tolist() == [k * period for k in range(exported.t.size)] or kind == "ros"
    assert exported.joint_names == motions[which][0].joint_names
    assert np.all(exported.qd[-1] == 0.0) and exported.duration >= motions[which][2].duration
    assert exported.audit(motions[which][0], dt=period).ok
    audited = run("audit", out, "--robot", robot, "--dt", period, "--json")
    assert audited.returncode == 0 and json.loads(audited.stdout)["ok"], audited.stdout + audited.stderr


def test_export_without_a_robot_keeps_the_files_names(saved, tmp_path):
    out = tmp_path / "x.json"
    done = run("export", saved["ur5"], "--period", "8e-3", "--format", "ros", "--output", out)
    assert done.returncode == 0, done.stderr
    assert "samples every 0.008 s" in done.stdout
    assert Trajectory.load(out).joint_names == load("ur5").joint_names


@pytest.mark.parametrize("args, needle", [
    (("--period", "0", "--format", "csv"), "--period"),
    (("--period", "abc", "--format", "csv"), "--period"),
    (("--period", "-1e-3", "--format", "csv"), "--period"),
    (("--period", "100", "--format", "csv"), "--period 100 s is longer than"),
    (("--format", "csv"), "--period"),
    (("--period", "1e-3", "--format", "xml"), "--format"),
    (("--period", "1e-3",), "--format"),
    (("--period", "1e-3", "--format", "ros", "--output-suffix", "csv"), "--output"),
    (("--period", "1e-3", "--format", "npz", "--robot", "ur5"), "is this the robot"),
])
def test_export_bad_input_exits_2_naming_the_flag(saved, tmp_path, args, needle):
    args = list(args)
    suffix = "json" if "ros" in args else "npz" if "npz" in args else "csv"
    if "--output-suffix" in args:
        i = args.index("--output-suffix")
        suffix = args[i + 1]
        del args[i:i + 2]
    done = run("export", saved["seed"], *args, "--output", tmp_path / f"x.{suffix}")
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    assert needle in done.stderr
    assert not (tmp_path / f"x.{suffix}").exists()


def test_export_ros_of_a_file_without_names_needs_a_robot(motions, tmp_path):
    _, _, res = motions["seed"]
    unnamed = dataclasses.replace(res.trajectory.resample(1e-3), joint_names=None)
    unnamed.to_npz(tmp_path / "old.npz")
    done = run("export", tmp_path / "old.npz", "--period", "1e-3", "--format", "ros", "--output", tmp_path / "x.json")
    assert done.returncode == 2 and "--format ros" in done.stderr and "--robot" in done.stderr
    named = run("export", tmp_path / "old.npz", "--period", "1e-3", "--format", "ros", "--robot", "planar2dof",
                "--output", tmp_path / "x.json")
    assert named.returncode == 0, named.stderr
    assert Trajectory.load(tmp_path / "x.json").joint_names == ("joint1", "joint2")


def test_audit_text_names_the_joint_by_index_and_name(motions):
    robot, _, res = motions["ur5"]
    audit = res.trajectory.audit(robot, dt=1e-3)
    worst = audit.worst()
    assert f"{worst.limit} joint {worst.joint} ({robot.joint_names[worst.joint]}) at t=" in str(audit)
    assert audit.joint_names == robot.joint_names


def test_audit_json_names_each_checked_joint(saved):
    done = run("audit", saved["ur5"], "--robot", "ur5", "--json")
    checks = json.loads(done.stdout)["checks"]
    assert {c["joint_name"] for c in checks} == set(load("ur5").joint_names)
    assert all(c["joint_name"] == load("ur5").joint_names[c["joint"]] for c in checks)


# -- figures -----------------------------------------------------------------------------------

def test_motion_figure_has_an_acceleration_panel_where_the_robot_limits_it(motions):
    from matplotlib.figure import Figure

    from cpptp import plot

    robot, _, res = motions["ur5"]
    assert plot.motion_panels(robot) == ("speed", "acceleration", "torque")
    assert plot.motion_panels(motions["seed"][0]) == ("speed", "torque")       # the seed arm has none
    axes = plot.normalised_motion(res.trajectory, robot, dt=1e-3, axes=Figure().subplots(3, 1))
    assert [ax.get_ylabel() for ax in axes] == ["speed / limit", "acceleration / limit", "torque / limit"]
    for ax in axes:
        assert [text.get_text() for text in ax.get_legend().get_texts()] == list(robot.joint_names)
    # the acceleration panel is q̈ / max_joint_acceleration, compared with the exact sampler at 1 ms
    fine_t = axes[1].get_lines()[0].get_xdata()
    qdd = res.trajectory.sampler.sample(np.minimum(fine_t, res.duration))[2]
    qdd[fine_t >= res.duration] = 0.0
    for k, line in enumerate(axes[1].get_lines()[:robot.n_dof]):
        np.testing.assert_allclose(line.get_ydata(), qdd[:, k] / robot.limits.max_joint_acceleration[k],
                                   atol=1e-12)
    with pytest.raises(cpptp.CpptpValueError, match=r"axes has 2 Axes.*3 panels"):
        plot.normalised_motion(res.trajectory, robot, axes=Figure().subplots(2, 1))


def test_figures_name_the_joints(motions):
    from matplotlib.figure import Figure

    from cpptp.plot import phase_plane
    from cpptp.plot.ptp import joint_angles

    _, _, res = motions["seed"]
    ax = joint_angles(res.trajectory, ax=Figure().subplots())
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["joint1", "joint2"]
    ax = phase_plane(res, ax=Figure().subplots())
    assert "speed limit joint1" in [t.get_text() for t in ax.get_legend().get_texts()]
