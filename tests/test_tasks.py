"""Tasks as TOML files: the shipped tasks load, errors name the key and the value."""

from pathlib import Path

import numpy as np
import pytest

from cpptp import CpptpValueError
from cpptp.ptp import JointSpaceVariables, TaskSpaceVariables
from cpptp.tasks import (ComparisonMethod, PathSpace, TaskFileError, Transcription, build_robot, initial_path, load_task,
                         ocp_transcription, parse_task, path_variables, start_q)

TASKS = Path(__file__).resolve().parents[1] / "examples" / "tasks"

SEED = {
    "name": "t", "robot": {"name": "planar2dof"}, "start": {"q": [-5.0, -4.0]},
    "goal": {"q": [1.5707963267948966, 0.0]}, "path": {"points": 4, "lower": -1.0, "upper": 1.0},
}


def with_(base, section, **values):
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    if section:
        out.setdefault(section, {}).update(values)
    else:
        out.update(values)
    return out


@pytest.mark.parametrize("path", sorted(TASKS.glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_tasks_load_and_build(path):
    task = load_task(path)
    assert task.name and task.methods
    robot = build_robot(task)
    if task.space is PathSpace.WAYPOINTS:
        # no PtP variables: the list is timed as given; its path starts at the start
        np.testing.assert_allclose(initial_path(task, robot).q(0.0), start_q(task, robot), atol=1e-12)
        return
    variables = path_variables(task, robot)
    assert variables.size >= 1
    np.testing.assert_allclose(variables.points(variables.initial)[0] if task.space is PathSpace.JOINT
                               else robot.pose(start_q(task, robot))[:3],
                               start_q(task, robot) if task.space is PathSpace.JOINT
                               else variables.base[0, :3], atol=1e-9)
    ocp_transcription(task)


@pytest.mark.parametrize("path", sorted(TASKS.glob("ur5_*.toml")), ids=lambda p: p.stem)
def test_ur5_tasks_plan_for_the_robot_of_the_api(path):
    """Issue 16: the task files' UR5 is ``load("ur5")``, rotor inertia included; "none" drops it."""
    from cpptp.robots import load

    task = load_task(path)
    robot, shipped = build_robot(task), load("ur5")
    np.testing.assert_array_equal(robot.armature, shipped.armature)
    assert (robot.armature > 0).all()
    for name in ("max_torque", "max_joint_speed", "max_joint_acceleration"):
        np.testing.assert_array_equal(getattr(robot.limits, name), getattr(shipped.limits, name))
    np.testing.assert_array_equal(robot.friction.coulomb, shipped.friction.coulomb)
    q = start_q(task, robot)
    np.testing.assert_array_equal(robot.mass_matrix(q), shipped.mass_matrix(q))
    bare = with_({"name": "u", "robot": {"name": "ur5"}, "start": {"q": q.tolist()}, "goal": {"q": q.tolist()}},
                 "robot", options={"rotor_inertia": "none"})
    np.testing.assert_array_equal(build_robot(parse_task(bare)).armature, 0.0)


def test_seed_task_reads_what_the_file_says():
    task = load_task(TASKS / "seed_arm.toml")
    assert task.space is PathSpace.JOINT and task.grid == 300 and task.final_grid == 1000
    assert task.transcription is Transcription.HERMITE_SIMPSON and task.ocp_intervals == 100
    assert task.methods[0] is ComparisonMethod.DP_INITIAL
    v = path_variables(task, build_robot(task))
    assert isinstance(v, JointSpaceVariables) and v.size == 4
    np.testing.assert_array_equal(v.lower, -1.0)


def test_pose_endpoints_go_through_inverse_kinematics():
    from cpptp.robots import load

    ur5 = load("ur5")
    qa = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
    qb = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])
    data = {"name": "u", "robot": {"name": "ur5"},
            "start": {"pose": ur5.pose(qa).tolist(), "q_guess": (qa + 0.01).tolist()},
            "goal": {"q": qb.tolist()},
            "path": {"space": "task", "points": 3, "normal": [-0.1, 0.1], "binormal": [-0.1, 0.1]}}
    task = parse_task(data)
    np.testing.assert_allclose(start_q(task, ur5), qa, atol=1e-9)
    v = path_variables(task, ur5)
    assert isinstance(v, TaskSpaceVariables) and v.size == 2


@pytest.mark.parametrize("section, values, key, shown", [
    ("", {"colour": "red"}, "colour", "allowed"),
    ("path", {"lowr": -1.0}, "path.lowr", "allowed"),
    ("path", {"points": 2}, "path.points", "= 2 "),
    ("path", {"points": "four"}, "path.points", "'four'"),
    ("path", {"normal": [-0.1, 0.1]}, "path.normal", "[-0.1, 0.1]"),
    ("path", {"space": "cartesian"}, "path.space", "'cartesian'"),
    ("path", {"lower": [1.0, "a"]}, "path.lower", "[1.0, 'a']"),
    ("dp", {"grid": 0}, "dp.grid", "= 0 "),
    ("dp", {"grid": 1.5}, "dp.grid", "1.5"),
    ("ptp", {"starts": -1}, "ptp.starts", "-1"),
    ("ocp", {"transcription": "pseudospectral"}, "ocp.transcription", "'pseudospectral'"),
    ("methods", {"run": ["ptp", "magic"]}, "methods.run", "'magic'"),
    ("methods", {"run": ["ptp_time_energy"]}, "methods.energy_weight", "ptp_time_energy"),
    ("start", {"pose": [0.0, 0.0]}, "[start]", "pose"),
])
def test_errors_name_the_key_and_the_value(section, values, key, shown):
    with pytest.raises(TaskFileError) as info:
        parse_task(with_(SEED, section, **values), "mine.toml")
    text = str(info.value)
    assert key in text and shown in text and "mine.toml" in text


def test_bad_values_found_when_building_name_the_section(tmp_path):
    bad = with_(SEED, "path", lower=0.5)          # lower must be <= 0
    with pytest.raises(TaskFileError, match=r"\[path\].*lower"):
        path_variables(parse_task(bad, "x.toml"), build_robot(parse_task(bad)))
    robot = with_(SEED, "robot", name="r2d2")
    with pytest.raises(TaskFileError, match=r"\[robot\].*r2d2"):
        build_robot(parse_task(robot, "x.toml"))
    assert issubclass(TaskFileError, CpptpValueError)


def test_file_errors(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text('name = "x"\n[robot\n')
    with pytest.raises(TaskFileError, match="broken.toml.*TOML"):
        load_task(broken)
    with pytest.raises(TaskFileError, match="cannot be read"):
        load_task(tmp_path / "missing.toml")
    urdf = tmp_path / "t.toml"
    urdf.write_text('name = "x"\n[robot]\nurdf = "arm.urdf"\n[start]\nq = [0.0]\n[goal]\nq = [1.0]\n')
    with pytest.raises(TaskFileError, match="robot.tool_frame"):
        load_task(urdf)


def test_robot_limits_set_and_switch_off_jerk_and_torque_rate():
    """Issue 17: ``[robot.limits]`` sets the jerk and torque-rate limits of any robot; "none" drops the Panda's."""
    arm = build_robot(parse_task(with_(SEED, "robot", limits={"max_joint_jerk": [500.0, 400],
                                                               "max_torque_rate": 2e4})))
    np.testing.assert_array_equal(arm.limits.max_joint_jerk, [500.0, 400.0])
    np.testing.assert_array_equal(arm.limits.max_torque_rate, [2e4, 2e4])
    assert build_robot(parse_task(SEED)).limits.max_joint_jerk is None
    pytest.importorskip("pinocchio")
    q = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    panda = {"name": "p", "robot": {"name": "panda"}, "start": {"q": q}, "goal": {"q": q}}
    assert build_robot(parse_task(panda)).limits.max_joint_jerk is not None
    off = build_robot(parse_task(with_(panda, "robot", limits={"max_joint_jerk": "none",
                                                               "max_torque_rate": "none"})))
    assert off.limits.max_joint_jerk is None and off.limits.max_torque_rate is None
    assert build_robot(parse_task(with_(panda, "robot", options={"max_torque_rate": "none"}))
                       ).limits.max_torque_rate is None


@pytest.mark.parametrize("limits, options, shown", [
    ({"max_jerk": 1.0}, {}, "robot.limits.max_jerk"),
    ({"max_joint_jerk": "fast"}, {}, "robot.limits.max_joint_jerk = 'fast'"),
    ({"max_joint_jerk": [1.0, True]}, {}, "robot.limits.max_joint_jerk = [1.0, True]"),
    ({"max_torque_rate": 1.0}, {"max_torque_rate": 2.0}, "both set"),
])
def test_robot_limits_errors_name_the_key(limits, options, shown):
    with pytest.raises(TaskFileError) as info:
        parse_task(with_(SEED, "robot", limits=limits, options=options), "mine.toml")
    assert shown in str(info.value) and "mine.toml" in str(info.value)
    bad = with_(SEED, "robot", limits={"max_joint_jerk": -1.0})
    with pytest.raises(TaskFileError, match=r"\[robot\].*max_joint_jerk.*-1.0"):
        build_robot(parse_task(bad, "x.toml"))
