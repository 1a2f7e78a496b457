"""Tool limits (issue 17, item 2): cp.ToolLimits held by the DP and PtP, checked by the audit.

The physics is checked independently of the solver's rows: the tool's position
from forward kinematics at 1 ms samples of the returned motion, differenced in
time (the speed by central differences, the acceleration by second differences),
and the audit's own tool checks from the sampled joint motion.
"""

import json
import math

import numpy as np
import pytest
from cli_run import TASKS, run

from cpptp import CpptpValueError
from cpptp.cp import DPOptions, LimitEnforcement, ToolLimits, solve
from cpptp.paths import JointPath, TaskPath
from cpptp.ptp import JointSpaceVariables, multistart
from cpptp.ptp import solve as ptp_solve
from cpptp.robots import Planar2DoF, load
from cpptp.tasks import ComparisonMethod, TaskFileError, parse_task

Q0 = np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0])
#: The tool line: 0.2 m in x, 0.2 m in y, -0.1 m in z from the pose of Q0 (0.3 m long).
SHIFT = np.array([0.2, 0.2, -0.1])
CAP = 0.25
DT = 1e-3


@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


@pytest.fixture(scope="module")
def line(ur5):
    p0 = ur5.pose(Q0)
    p1 = p0.copy()
    p1[:3] += SHIFT
    return TaskPath([p0, p1], ur5, Q0)


@pytest.fixture(scope="module")
def capped(ur5, line):
    return solve(ur5, line, tool_limits=ToolLimits(max_speed=CAP))


def fk_positions(robot, trajectory, dt=DT):
    """Tool positions (K, 3) from forward kinematics at the samples every ``dt`` of ``trajectory``, and t."""
    fine = trajectory.resample(dt)
    return fine.t, np.array([robot.forward_kinematics(q)[0] for q in fine.q])


def fd_speed(t, p):
    """|dp/dt| by central differences at the interior samples of a uniform ``t``."""
    h = t[1] - t[0]
    return np.linalg.norm(p[2:] - p[:-2], axis=1) / (2 * h)


def fd_acceleration(t, p):
    """|d²p/dt²| by second differences at the interior samples of a uniform ``t``."""
    h = t[1] - t[0]
    return np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=1) / h ** 2


def test_ur5_tool_line_keeps_the_speed_cap_at_every_millisecond(ur5, line, capped):
    assert capped.ok, capped.message
    free = solve(ur5, line)
    limits = ToolLimits(max_speed=CAP)
    # the cap binds: the free motion is well above it, and the capped one is longer than L / cap
    assert free.trajectory.audit(ur5, tool_limits=limits).worst("tool speed").value > 2 * CAP
    assert capped.duration >= np.linalg.norm(SHIFT) / CAP
    audit = capped.trajectory.audit(ur5, dt=DT, tool_limits=limits)
    assert audit.ok, str(audit)
    check = audit.worst("tool speed")
    assert check.joint == -1 and check.bound == CAP
    assert check.value <= CAP * (1 + 1e-6)
    # independent of the Jacobian: forward kinematics at 1 ms, central differences (error O(h²) ~ 1e-7 m/s)
    t, p = fk_positions(ur5, capped.trajectory)
    assert fd_speed(t, p).max() <= CAP * (1 + 1e-5)


def test_a_straight_line_with_only_a_speed_cap_runs_at_the_cap(ur5, capped):
    """The cap binds over the whole middle: on a straight line |p'| is constant, so the speed bound on
    x = ṡ² is flat and the time-optimal profile sits on it exactly (u = 0 there, no margins between grid
    points); 1e-9 is round-off of the MVC's bisection (1e-13) and of the Jacobian."""
    t, p = fk_positions(ur5, capped.trajectory)
    fine = capped.trajectory.resample(DT)
    jac_speed = np.array([np.linalg.norm(ur5.jacobian(q)[:3] @ v) for q, v in zip(fine.q, fine.qd)])
    t_e = capped.duration
    middle = (fine.t > 0.25 * t_e) & (fine.t < 0.75 * t_e)
    np.testing.assert_allclose(jac_speed[middle], CAP, rtol=1e-9)
    # the same from forward kinematics alone (central differences: O(h²) of a constant speed, ~1e-9)
    speed = fd_speed(t, p)
    np.testing.assert_allclose(speed[middle[1:-1]], CAP, rtol=1e-6)
    # wherever it is below the cap another limit binds (it speeds up and brakes as fast as the joints
    # allow): at every 1 ms sample but those in the one grid interval on either side of each switch
    lim = ur5.limits
    use = np.max(np.hstack([np.abs(ur5.rnea_batch(fine.q, fine.qd, fine.qdd)) / lim.max_torque,
                            np.abs(fine.qdd) / lim.max_joint_acceleration]), axis=1)
    free = (jac_speed < CAP * (1 - 1e-6)) & (use < 0.99)
    assert free.sum() <= 0.01 * fine.t.size, fine.t[free]


def test_tool_acceleration_against_finite_differences(ur5, line):
    """Linear in (s̈, ṡ²) like the torques: the polygon rows keep |a| <= a_max; on a straight line
    (a_n = 0, the polygon's vertex) the whole limit is used.  Second differences at 1 ms are exact
    for the piecewise-parabolic s(t) up to O(h²) and smear each jump of s̈ over one step, never
    above the larger side."""
    a_max = 1.0
    limits = ToolLimits(max_speed=CAP, max_acceleration=a_max)
    res = solve(ur5, line, tool_limits=limits)
    assert res.ok, res.message
    audit = res.trajectory.audit(ur5, dt=DT, tool_limits=limits)
    assert audit.ok, str(audit)
    worst = audit.worst("tool acceleration")
    assert worst.value <= a_max * (1 + 1e-6)
    assert worst.value >= a_max * (1 - 1e-3)      # on a straight line the limit is used in full
    t, p = fk_positions(ur5, res.trajectory)
    accel = fd_acceleration(t, p)
    assert accel.max() <= a_max * (1 + 1e-4)
    assert accel.max() == pytest.approx(worst.value, rel=1e-3)
    # where no joint limit binds the tool line is a 1-D problem with the trapezoid as its optimum,
    # t_e = L / v_max + v_max / a_max; the DP's s is the line's arc length over L, so its x is exactly
    # linear in s on each phase and only the two switches, inside one grid interval each, cost O(Δs²)
    assert res.duration == pytest.approx(np.linalg.norm(SHIFT) / CAP + CAP / a_max, rel=1e-5)


def test_planar_arm_tool_limits_on_a_curved_line():
    """The seed arm, closed-form kinematics: a curved tool path, all three limits."""
    arm = Planar2DoF()
    q0 = arm.inverse_kinematics([0.6, 0.2])
    path = TaskPath([[0.6, 0.2], [0.3, 0.55], [-0.2, 0.6]], arm, q0)
    limits = ToolLimits(max_speed=0.5, max_acceleration=1.5, max_angular_speed=1.2)
    free = solve(arm, path)
    res = solve(arm, path, tool_limits=limits)
    assert free.ok and res.ok, res.message
    assert res.duration > free.duration
    audit = res.trajectory.audit(arm, dt=DT, tool_limits=limits)
    assert audit.ok, str(audit)
    assert {c.limit for c in audit.checks if c.joint == -1} == {"tool speed", "tool acceleration",
                                                               "tool angular speed"}
    fine = res.trajectory.resample(DT)
    hand = np.array([np.append(arm.hand_position(q), 0.0) for q in fine.q])
    angle = fine.q.sum(axis=1)                      # the hand's orientation, rad
    assert fd_speed(fine.t, hand).max() <= 0.5 * (1 + 1e-4)
    assert fd_acceleration(fine.t, hand).max() <= 1.5 * (1 + 1e-3)
    omega = np.abs(angle[2:] - angle[:-2]) / (2 * DT)
    assert omega.max() <= 1.2 * (1 + 1e-4)
    # the speed and acceleration caps bind (the polygon gives at least cos(pi/16) of a_max on a curve)
    assert audit.worst("tool speed").ratio > 0.999
    assert audit.worst("tool acceleration").ratio >= math.cos(math.pi / 16)


def test_another_frame_of_a_urdf_robot(ur5, line, capped):
    same = solve(ur5, line, tool_limits=ToolLimits(frame="tool0", max_speed=CAP))
    assert same.duration == capped.duration
    wrist = ToolLimits(frame="wrist_2_link", max_speed=0.1)
    res = solve(ur5, line, tool_limits=wrist)
    assert res.ok, res.message
    audit = res.trajectory.audit(ur5, tool_limits=wrist)
    assert audit.ok and audit.worst("tool speed").ratio > 0.999


@pytest.mark.parametrize("kwargs, words", [
    ({"max_speed": -1.0}, ["max_speed", "-1.0", "m/s"]),
    ({"max_speed": 0.0}, ["max_speed", "0.0"]),
    ({"max_acceleration": float("nan")}, ["max_acceleration", "nan"]),
    ({"max_angular_speed": "fast"}, ["max_angular_speed", "fast"]),
    ({"max_speed": float("inf")}, ["max_speed", "inf"]),
    ({"frame": 3}, ["frame", "3"]),
    ({"frame": ""}, ["frame"]),
    ({"max_sped": 1.0}, ["max_sped"]),
])
def test_bad_tool_limits_are_named(kwargs, words):
    with pytest.raises(CpptpValueError) as info:
        ToolLimits(**kwargs)
    for word in words:
        assert word in str(info.value)


def test_bad_frames_and_arguments_are_named(ur5, line, seed_path):
    with pytest.raises(CpptpValueError, match=r"tool_limits.frame 'nope' is not a frame.*tool0"):
        solve(ur5, line, tool_limits=ToolLimits(frame="nope", max_speed=1.0))
    with pytest.raises(CpptpValueError, match=r"tool_limits.frame = 'hand'.*only its tool frame"):
        solve(Planar2DoF(), seed_path, tool_limits=ToolLimits(frame="hand", max_speed=1.0))
    with pytest.raises(CpptpValueError, match=r"tool_limits = \{'max_speed': 1\} must be None or a cpptp.cp.ToolLim"):
        solve(Planar2DoF(), seed_path, tool_limits={"max_speed": 1})
    res = solve(Planar2DoF(), seed_path, DPOptions(grid=100))
    with pytest.raises(CpptpValueError, match="tool_limits"):
        res.trajectory.audit(Planar2DoF(), tool_limits=0.3)


def test_ptp_with_tool_limits_returns_a_motion_that_keeps_them():
    arm = Planar2DoF()
    start, goal = np.array([-1.0, 1.2]), np.array([1.0, 0.6])
    variables = JointSpaceVariables(np.linspace(start, goal, 4), lower=-0.5, upper=0.5)
    limits = ToolLimits(max_speed=0.6, max_acceleration=3.0)
    free = ptp_solve(arm, variables, DPOptions(grid=100), max_evaluations=30, final_grid=300)
    assert free.ok and not free.trajectory.audit(arm, tool_limits=limits).ok     # the limits matter here
    res = ptp_solve(arm, variables, DPOptions(grid=100), max_evaluations=30, final_grid=300, tool_limits=limits)
    assert res.ok, res.message
    audit = res.trajectory.audit(arm, dt=DT, tool_limits=limits)
    assert audit.ok, str(audit)
    assert res.duration > free.duration
    # the search saw the limits too: its path re-solved with them gives its own search figure
    again = solve(arm, JointPath(res.points), DPOptions(grid=100), tool_limits=limits)
    assert again.duration == pytest.approx(res.search_duration, rel=1e-12)
    # the multi-start's runs and its final re-solve alike
    best = multistart(arm, variables, starts=1, options=DPOptions(grid=100), max_evaluations=15, final_grid=300,
                      tool_limits=limits).best
    assert best.ok and best.trajectory.audit(arm, dt=DT, tool_limits=limits).ok


def test_a_task_file_with_tool_limits_runs_in_cpptp_solve():
    out = run("solve", TASKS / "ur5_tool_speed.toml", "--json")
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)["rows"][0]
    assert row["method"] == "dp_initial" and row["ok"]
    assert "tool speed" in row["message"] and "of 0.25 m/s" in row["message"]
    assert 0.999 < row["audit_worst"] <= 1 + 1e-6          # the cap binds and holds
    assert row["duration"] >= 0.33 / CAP


TOOL_TASK = {"name": "t", "robot": {"name": "planar2dof"}, "start": {"q": [-1.0, 1.2]},
             "goal": {"q": [1.0, 0.6]}, "limits": {"tool": {"max_speed": 0.6}}}


def test_task_files_read_limits_tool_and_refuse_the_ocp():
    task = parse_task(TOOL_TASK)
    assert task.tool_limits == {"max_speed": 0.6}
    assert ComparisonMethod.OCP not in task.methods and ComparisonMethod.DP_INITIAL in task.methods
    with pytest.raises(TaskFileError, match=r"methods.run .*'ocp'.*limits.tool"):
        parse_task({**TOOL_TASK, "methods": {"run": ["dp_initial", "ocp"]}})
    for tool, words in [({"max_speed": -2}, "limits.tool.max_speed = -2"),
                        ({"max_speed": True}, "limits.tool.max_speed = True"),
                        ({"max_sped": 1.0}, "limits.tool.max_sped"),
                        ({"frame": "tool0"}, "sets no limit"),
                        ({"frame": 4, "max_speed": 1.0}, "limits.tool.frame = 4")]:
        with pytest.raises(TaskFileError, match=words):
            parse_task({**TOOL_TASK, "limits": {"tool": tool}})
    from cpptp.compare import compare
    with pytest.raises(TaskFileError, match=r"limits.tool.*\['ocp'\]"):
        compare(task, methods=[ComparisonMethod.OCP])


def test_tool_limits_hold_between_grid_points():
    """On a coarse grid the limits met at the grid points only are exceeded between them (the speed bound
    curves with |p'(s)|); the default enforcement adds margins until the 0.1 ms audit passes."""
    arm = Planar2DoF()
    path = TaskPath([[0.6, 0.2], [0.3, 0.55], [-0.2, 0.6]], arm, arm.inverse_kinematics([0.6, 0.2]))
    limits = ToolLimits(max_speed=0.5, max_acceleration=1.5, max_angular_speed=1.2)
    grid_only = solve(arm, path, DPOptions(grid=30, enforcement=LimitEnforcement.GRID_POINTS), tool_limits=limits)
    assert grid_only.trajectory.audit(arm, dt=1e-4, tool_limits=limits).worst("tool speed").ratio > 1 + 1e-5
    res = solve(arm, path, DPOptions(grid=30), tool_limits=limits)
    assert res.ok and res.stats.rounds > 1
    audit = res.trajectory.audit(arm, dt=1e-4, tool_limits=limits)
    assert audit.ok, str(audit)


def test_ur5_curved_tool_path_with_rotation_keeps_all_three():
    ur5 = load("ur5")
    p0 = ur5.pose(Q0)
    p1 = p0.copy()
    p1[:3] += SHIFT
    p1[3] += 0.4                           # and turns the tool by 0.4 rad
    middle = 0.5 * (p0 + p1)
    middle[2] += 0.1
    path = TaskPath([p0, middle, p1], ur5, Q0)
    limits = ToolLimits(max_speed=0.3, max_acceleration=1.0, max_angular_speed=0.3)
    res = solve(ur5, path, DPOptions(grid=200), tool_limits=limits)
    assert res.ok, res.message
    audit = res.trajectory.audit(ur5, dt=DT, tool_limits=limits)
    assert audit.ok, str(audit)
    assert audit.worst("tool angular speed").ratio > 0.999
    # the angular speed from the rotations of forward kinematics: |log(R_k^T R_{k+2})| / 2h
    fine = res.trajectory.resample(DT)
    rot = [ur5.forward_kinematics(q)[1] for q in fine.q]
    angle = np.array([np.arccos(np.clip((np.trace(a.T @ b) - 1) / 2, -1, 1)) for a, b in zip(rot[:-2], rot[2:])])
    assert (angle / (2 * DT)).max() <= 0.3 * (1 + 1e-4)


def test_cpptp_mpc_and_ocp_refuse_a_task_with_tool_limits():
    for command in (["mpc"], ["ocp"]):
        out = run(*command, TASKS / "ur5_tool_speed.toml")
        assert out.returncode == 2, (command, out.stdout, out.stderr)
        assert "limits.tool" in out.stderr and "ur5_tool_speed.toml" in out.stderr
