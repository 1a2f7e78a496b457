"""What a :class:`~cpptp.tasks.Task` names, built: its robot, plant, end configurations, path variables and OCP pieces.

Each function takes the task (and, where the piece depends on it, the robot)
and raises :class:`~cpptp.tasks.TaskFileError` naming the task file and the
section of a value that the built object refuses.  Reading a task loads no
solver: the solver packages are imported here, by the function that needs
them.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from .task import PathSpace, Task, TaskFileError, Transcription

if TYPE_CHECKING:
    from ..cp import ToolLimits
    from ..ocp import Method, SolverOptions
    from ..paths import Path
    from ..ptp import JointSpaceVariables, TaskSpaceVariables
    from ..robots import Robot
    from ..scene import Scene

__all__ = ["NONE_OPTIONS", "build_robot", "build_plant", "start_q", "goal_q", "path_variables", "initial_path",
           "ocp_transcription", "ocp_solver_options", "tool_limits", "build_scene"]

#: The ``robot.options`` keys whose value ``"none"`` stands for ``None``: the
#: assumed parts of a shipped model a task file may drop, and the limits it may switch off.
NONE_OPTIONS = ("friction", "rotor_inertia", "max_joint_jerk", "max_torque_rate")


@checked_keywords
def build_robot(task: Task) -> Robot:
    """The robot of ``task``: from ``robot.name`` or ``robot.urdf``, with ``robot.options``.

    ``friction = "none"`` in the options builds the robot without friction,
    ``rotor_inertia = "none"`` without rotor inertia, ``max_joint_jerk`` and
    ``max_torque_rate = "none"`` (also in ``[robot.limits]``) without those
    limits (TOML has no null).
    """
    from ..robots import from_urdf, load

    opts = dict(task.robot_options)
    for key in NONE_OPTIONS:
        if opts.get(key) == "none":
            opts[key] = None
    try:
        if task.urdf is not None:
            # a task file with robot.urdf gives its tool_frame, one without it robot.name (the reader checks)
            return from_urdf(task.urdf, cast(str, task.tool_frame), **opts)
        if task.tool_frame is not None:
            opts["tool_frame"] = task.tool_frame
        return load(cast(str, task.robot_name), **opts)
    except CpptpValueError as exc:
        raise TaskFileError(f"{task.source}: [robot] {exc}") from exc


@checked_keywords
def build_plant(task: Task) -> Robot:
    """The robot the closed loop of ``cpptp mpc`` runs on: the task's robot with the
    ``[mpc.plant]`` overrides (model error), or the task's robot itself without them."""
    if not task.mpc.get("plant"):
        return build_robot(task)
    options = dict(task.robot_options, **task.mpc["plant"])
    try:
        return build_robot(dataclasses.replace(task, robot_options=options))
    except TaskFileError as exc:
        raise TaskFileError(f"{exc} (with mpc.plant = {task.mpc['plant']!r})") from exc


def _configuration(task: Task, robot: Robot, which: str) -> NDArray[np.float64]:
    """Joint angles of the ``start`` or ``goal`` (``which``), rad: as given, or by IK from the pose."""
    from ..paths import inverse_kinematics

    spec = task.start if which == "start" else task.goal
    try:
        if "q" in spec:
            return robot.check_state(f"{which}.q", spec["q"])
        return inverse_kinematics(robot, spec["pose"], spec["q_guess"])
    except CpptpValueError as exc:
        raise TaskFileError(f"{task.source}: {which}: {exc}") from exc


@checked_keywords
def start_q(task: Task, robot: Robot) -> NDArray[np.float64]:
    """Joint angles at the start, rad, shape (n,) (by IK from ``q_guess`` if given as a pose)."""
    return _configuration(task, robot, "start")


@checked_keywords
def goal_q(task: Task, robot: Robot) -> NDArray[np.float64]:
    """Joint angles at the goal, rad, shape (n,).

    For a task-space path the motion ends where the IK continuation of the
    path ends, which may be another IK solution of the same pose:
    :func:`cpptp.compare.compare` gives the OCP the path's end instead.
    """
    return _configuration(task, robot, "goal")


def _pose(task: Task, robot: Robot, which: str) -> NDArray[np.float64]:
    """Tool pose of the ``start`` or ``goal`` (``which``): as given, or by forward kinematics."""
    spec = task.start if which == "start" else task.goal
    if "pose" in spec:
        return np.array(spec["pose"], dtype=float)
    return robot.pose(_configuration(task, robot, which))


@checked_keywords
def path_variables(task: Task, robot: Robot) -> JointSpaceVariables | TaskSpaceVariables:
    """The :class:`cpptp.ptp.PathVariables` of the task's initial path on ``robot``.

    Joint space: :class:`cpptp.ptp.JointSpaceVariables` through the start,
    the points between and the goal; task space:
    :class:`cpptp.ptp.TaskSpaceVariables` through the poses, with the task's
    path options.  The ``pinned`` via points stay where they are.  A
    waypoint task has none (:class:`TaskFileError`): nothing moves its
    waypoints (:func:`initial_path`).
    """
    from ..paths import Path
    from ..ptp import JointSpaceVariables, TaskSpaceVariables

    if task.space is PathSpace.WAYPOINTS:
        raise TaskFileError(f"{task.source}: path.space = 'waypoints' has no PtP variables: its waypoints are "
                            "timed as given")
    pinned = [i + 1 for i in task.pinned]       # rows of the points, the start being row 0
    try:
        if task.space is PathSpace.JOINT:
            points = _line(start_q(task, robot), goal_q(task, robot), task.points, task.via, task)
            # bounds the file leaves out take JointSpaceVariables' own defaults
            bounds = {k: v for k, v in task.bounds.items() if k in ("lower", "upper")}
            return JointSpaceVariables(points, **bounds, pinned=pinned)
        poses = _line(_pose(task, robot, "start"), _pose(task, robot, "goal"), task.points, task.via, task)
        kwargs: dict[str, Any] = {k: tuple(v) for k, v in task.bounds.items() if k in ("normal", "binormal", "angles")}
        return TaskSpaceVariables(poses, robot, start_q(task, robot), path_options=task.path_options, pinned=pinned,
                                  **kwargs)
    except TaskFileError:
        raise
    except CpptpValueError as exc:
        raise TaskFileError(f"{task.source}: [path] {exc}") from exc


@checked_keywords
def initial_path(task: Task, robot: Robot, variables: JointSpaceVariables | TaskSpaceVariables | None = None
                 ) -> Path:
    """The task's initial path on ``robot``: the PtP variables' path at ``theta = 0``, or the waypoint path.

    A waypoint task's path is :class:`cpptp.paths.WaypointPath` through the
    start, ``via`` and the goal, its corners blended within
    ``max_deviation``, its pinned via points stops.  ``variables``: those
    of :func:`path_variables` where already built.
    """
    from ..paths import WaypointPath

    if task.space is not PathSpace.WAYPOINTS:
        v = path_variables(task, robot) if variables is None else variables
        return v.path(v.initial)
    assert task.max_deviation is not None          # the reader requires it for waypoints
    points = _line(start_q(task, robot), goal_q(task, robot), 2, task.via, task)
    try:
        return WaypointPath(points, max_deviation=task.max_deviation, pinned=[i + 1 for i in task.pinned])
    except CpptpValueError as exc:
        raise TaskFileError(f"{task.source}: [path] {exc}") from exc


@checked_keywords
def ocp_transcription(task: Task) -> Method:
    """The ``cpptp.ocp`` transcription object of ``[ocp]`` (the OCP's ``method`` argument)."""
    from .. import ocp

    s = task.ocp_settings
    kw: dict[str, Any]
    try:
        if task.transcription is Transcription.COLLOCATION:
            kw = {k: s[k] for k in ("degree", "scheme") if k in s}
            return ocp.Collocation(task.ocp_intervals, **kw)
        if task.transcription is Transcription.HERMITE_SIMPSON:
            return ocp.HermiteSimpson(task.ocp_intervals)
        kw = {"integrator": s["integrator"]} if "integrator" in s else {}
        return ocp.MultipleShooting(task.ocp_intervals, **kw)
    except CpptpValueError as exc:
        raise TaskFileError(f"{task.source}: [ocp] {exc}") from exc


@checked_keywords
def ocp_solver_options(task: Task) -> SolverOptions:
    """The ``cpptp.ocp.SolverOptions`` of ``ocp.options``."""
    from .. import ocp

    try:
        return ocp.SolverOptions(**task.ocp_options)
    except (CpptpValueError, TypeError) as exc:
        raise TaskFileError(f"{task.source}: ocp.options = {task.ocp_options!r}: {exc}") from exc


def _line(a: NDArray[np.float64], b: NDArray[np.float64], points: int,
          via: NDArray[np.float64] | None, task: Task) -> NDArray[np.float64]:
    """The initial path's points from ``a`` to ``b``: through ``via``, or ``points`` evenly on the line."""
    if via is not None:
        if via.shape[1] != a.shape[0]:
            what = "pose coordinates" if task.space is PathSpace.TASK else "joint angles"
            raise TaskFileError(f"{task.source}: path.via has rows of {via.shape[1]} numbers, but the path's "
                                f"points are {a.shape[0]} {what} (as start and goal)")
        return np.vstack([a, via, b])
    return np.array([a + (b - a) * f for f in np.linspace(0.0, 1.0, points)])


@checked_keywords
def tool_limits(task: Task, robot: Robot | None = None) -> ToolLimits | None:
    """The :class:`cpptp.cp.ToolLimits` of ``[limits.tool]`` (None without it).

    With ``robot``, its frame is checked against the robot's model here
    (:class:`TaskFileError` naming ``limits.tool.frame``), before any method runs.
    """
    from ..cp import ToolLimits
    from ..tool_audit import tool_kinematics

    if not task.tool_limits:
        return None
    try:
        limits = ToolLimits(**task.tool_limits)
        if robot is not None:
            tool_kinematics(robot, limits)
    except CpptpValueError as exc:
        raise TaskFileError(f"{task.source}: [limits.tool] {exc}") from exc
    return limits


@checked_keywords
def build_scene(task: Task, robot: Robot) -> Scene | None:
    """The task's :class:`cpptp.scene.Scene` with its collision model for ``robot`` built (None without one).

    Built here, before any method runs, so that a cell the robot cannot
    have (the planar seed arm has no geometry; an obstacle named like a
    link; an SRDF Pinocchio cannot read) is a :class:`TaskFileError` naming
    the file, not a failure of the first row, and so that no row's timing
    holds the build.
    """
    if task.scene is None:
        return None
    try:
        task.scene.cell(robot)
    except CpptpValueError as exc:
        raise TaskFileError(f"{task.source}: [[obstacles]] / [scene]: {exc}") from exc
    return task.scene
