"""A path with fewer joints than the robot: the message names the gripper's joints to lock (issue 20, item 5)."""

import ast
import re

import numpy as np
import pytest

from cpptp import cp
from cpptp.errors import CpptpValueError
from cpptp.paths import JointPath
from cpptp.robots import from_urdf, load
from urdf_texts import inertial, joint, link, robot, write


def _arm_with_gripper(fingers: str = "prismatic") -> str:
    """Six revolute joints ``j1``..``j6``, then two fingers of the given joint type on the last link."""
    parts = [link("l0")]
    for k in range(1, 7):
        parts += [joint(f"j{k}", f"l{k - 1}", f"l{k}", axis=("0 0 1", "0 1 0")[k % 2]), link(f"l{k}", inertial())]
    parts += [joint("tool_fixed", "l6", "tool", kind="fixed"), link("tool", inertial("0.1", x="0"))]
    for side, axis in (("left", "0 1 0"), ("right", "0 -1 0")):
        parts += [joint(f"hand_{side}", "l6", f"pad_{side}", axis=axis, kind=fingers),
                  link(f"pad_{side}", inertial("0.05", x="0"))]
    return robot(*parts)


@pytest.fixture
def gripper_arm(tmp_path):
    return from_urdf(write(tmp_path, "arm.urdf", _arm_with_gripper()), "tool")


def test_a_six_joint_path_on_an_arm_with_a_gripper_names_the_fingers(gripper_arm):
    assert gripper_arm.n_dof == 8
    assert gripper_arm.gripper_joints() == ("hand_left", "hand_right")
    path = JointPath([np.zeros(6), np.full(6, 0.3)])
    with pytest.raises(CpptpValueError) as exc:
        cp.solve(gripper_arm, path)
    message = str(exc.value)
    assert "path has 6 joints, the robot has 8" in message
    assert "locked_joints={'hand_left': 0.0, 'hand_right': 0.0}" in message
    with pytest.raises(CpptpValueError, match="locked_joints=\\{'hand_left'"):
        cp.project(gripper_arm, path, 50)


def test_the_suggested_locked_joints_load_a_robot_the_path_fits(gripper_arm, tmp_path):
    path = JointPath([np.zeros(6), np.full(6, 0.3)])
    with pytest.raises(CpptpValueError) as exc:
        cp.solve(gripper_arm, path)
    suggested = ast.literal_eval(re.search(r"locked_joints=(\{.*?\})", str(exc.value)).group(1))
    locked = from_urdf(write(tmp_path, "arm.urdf", _arm_with_gripper()), "tool", locked_joints=suggested,
                       max_torque=1000.0)
    assert locked.n_dof == 6
    res = cp.solve(locked, path, options=cp.DPOptions(grid=50))
    assert res.ok, res.message


def test_no_hint_without_gripper_like_joints(tmp_path):
    arm = from_urdf(write(tmp_path, "arm.urdf", _arm_with_gripper("revolute")), "tool")
    assert arm.gripper_joints() == ()
    with pytest.raises(CpptpValueError) as exc:
        cp.solve(arm, JointPath([np.zeros(6), np.full(6, 0.3)]))
    assert "locked_joints" not in str(exc.value)
    assert load("ur5").gripper_joints() == ()


def test_a_gripper_short_of_the_missing_joints_says_locking_it_is_not_enough(gripper_arm):
    """Five joints on the 8-joint arm: locking the two fingers leaves six, and the message says so."""
    path = JointPath([np.zeros(5), np.full(5, 0.3)])
    with pytest.raises(CpptpValueError) as exc:
        cp.solve(gripper_arm, path)
    message = str(exc.value)
    assert "'hand_left', 'hand_right'" in message
    assert "that leaves 6 joints, the path has 5: other joints must be locked too" in message
