"""The two pages: one motion (:func:`motion_page`) and several motions' tool paths (:func:`tool_paths_page`).

Both return the page's text; :meth:`cpptp.Trajectory.to_html` and the
command write it.  The motion is sampled at the animation's frames
(``k / fps``, and its end), the tool path at up to 4000 equal steps; the
meshes go into the page once, the frames only move them.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..keywords import checked_keywords
from ..robots.base import Robot
from ..validation import describe
from .bodies import DEFAULT_LINK_RADIUS, RobotDrawing, robot_drawing
from .checks import DEFAULT_FPS, ViewerError, check_fps, check_motion, frame_times
from .page import Page
from .shapes import scene_obstacles, shape_parts

if TYPE_CHECKING:
    from ..trajectory import Trajectory

__all__ = ["motion_page", "tool_paths_page"]

#: Colour of the obstacles (0xRRGGBB), and their opacity: the links stay visible behind them.
OBSTACLE_COLOR, OBSTACLE_OPACITY = 0xe07b39, 0.55
#: Colours of the tool paths, one per motion (matplotlib's tab10).
PATH_COLORS = (0x1f77b4, 0xd62728, 0x2ca02c, 0x9467bd, 0x8c564b, 0xe377c2, 0x7f7f7f, 0xbcbd22, 0x17becf,
               0xff7f0e)
#: How many points, at most, draw a tool path.
MAX_PATH_POINTS = 4000


def _tool_path(robot: Robot, trajectory: Trajectory, frames: int) -> NDArray[np.float64]:
    """The tool's position (m, base frame) at ``4 · frames`` equal steps of the motion (200 to 4000)."""
    count = int(np.clip(4 * frames, 200, MAX_PATH_POINTS))
    assert trajectory.sampler is not None
    q = trajectory.sampler.sample(np.linspace(0.0, trajectory.duration, count))[0]
    return np.array([robot.forward_kinematics(config)[0] for config in q])


def _obstacles(page: Page, obstacles: list[tuple[str, Any, NDArray[np.float64]]]) -> list[NDArray[np.float64]]:
    """Draw the obstacles (:func:`~cpptp.viewer.shapes.scene_obstacles`) under ``/cell/obstacles``; their centres."""
    centres = []
    for name, shape, placement in obstacles:
        path = f"/cell/obstacles/{name.replace('/', '_')}"     # a "/" would nest meshcat paths
        page.add_parts(path, shape_parts(shape, f"obstacle {name!r}"), OBSTACLE_COLOR, OBSTACLE_OPACITY)
        page.set_transform(path, placement)
        centres.append(placement[:3, 3])
    return centres


def _camera(page: Page, points: Sequence[NDArray[np.float64]]) -> None:
    """Look at the base from the front right, far enough to see the robot, its tool paths and the obstacles."""
    reach = max([0.3] + [float(np.max(np.linalg.norm(p.reshape(-1, 3), axis=1))) for p in points if p.size])
    reach = min(reach, 5.0)            # a large floor plate should not push the robot out of sight
    page.look_from(reach * np.array([1.3, -2.3, 1.1]))


def _drawing(robot: Robot, scene: object | None, urdf: str | os.PathLike[str] | None,
             package_dirs: Sequence[str] | None, link_radius: float) -> RobotDrawing:
    """The robot's drawing: ``urdf`` (else the scene's, where it has one) gives the meshes."""
    if scene is not None and urdf is None and getattr(scene, "urdf", None) is not None:
        urdf = scene.urdf          # type: ignore[attr-defined]
        package_dirs = package_dirs if package_dirs is not None else getattr(scene, "package_dirs", None)
    return robot_drawing(robot, urdf, package_dirs, link_radius)


def _check_title(title: object) -> None:
    if title is not None and not isinstance(title, str):
        raise ViewerError(f"title = {describe(title)} must be a str or None")


def _add_robot(page: Page, drawing: RobotDrawing, placements: NDArray[np.float64]) -> None:
    """The robot's bodies under ``/cell/robot``, placed as at its first frame."""
    page.set_transform("/cell", drawing.base)
    for body, placement in zip(drawing.bodies, placements):
        page.add_parts(f"/cell/robot/{body.name}", body.parts, body.color, body.opacity)
        page.set_transform(f"/cell/robot/{body.name}", placement[0])


@checked_keywords
def motion_page(trajectory: Trajectory, robot: Robot, scene: object | None = None, *,
                urdf: str | os.PathLike[str] | None = None, package_dirs: Sequence[str] | None = None,
                fps: float = DEFAULT_FPS, link_radius: float = DEFAULT_LINK_RADIUS, title: str | None = None) -> str:
    """The HTML page of one motion: the robot moving, the obstacles, the tool path, play/pause/scrub controls.

    Parameters
    ----------
    trajectory : cpptp.Trajectory
        The motion (its joints the robot's).
    robot : PinocchioRobot or Planar2DoF
        The robot that moves (see :mod:`cpptp.viewer.bodies` for how each is drawn).
    scene : cpptp.scene.Scene, optional
        Its obstacles are drawn, and its ``urdf`` (where it has one) gives the links' meshes.
    urdf : str or os.PathLike, optional
        The robot's URDF, whose ``<visual>`` meshes are drawn; default the
        scene's, else cylinders along the links.
    package_dirs : sequence of str, optional
        Where ``package://`` mesh names are found.
    fps : float
        Frames per second of the animation, in ``(0, 240]``.
    link_radius : float
        m: the cylinders along the links of a robot drawn without meshes.
    title : str, optional
        The page's title; default the robot's name and the motion's source.

    Returns
    -------
    str
        The page, self-contained (open it from disk, offline); ``#t=0.35``
        after its address opens it paused at 0.35 s.

    Raises
    ------
    ViewerError
        A bad ``fps`` or ``link_radius``, a robot that did not make the
        motion (joint count or names), a robot the viewer cannot draw, a
        ``scene`` that is not one, an unreadable URDF or mesh.
    """
    checked = check_motion("trajectory", trajectory, robot)
    rate = check_fps(fps)
    _check_title(title)
    times = frame_times(trajectory.duration, rate)
    obstacles = [] if scene is None else scene_obstacles(scene)     # not a scene: refused before any mesh
    drawing = _drawing(checked, scene, urdf, package_dirs, link_radius)
    assert trajectory.sampler is not None
    placements = drawing.placements(trajectory.sampler.sample(times)[0])
    page = Page()
    _add_robot(page, drawing, placements)
    for body, placement in zip(drawing.bodies, placements):
        page.animate(f"/cell/robot/{body.name}", times * rate, rate, matrices=placement)
    tool = _tool_path(checked, trajectory, times.size)
    page.add_line("/cell/tool_path", tool, PATH_COLORS[0])
    centres = _obstacles(page, obstacles)
    _camera(page, [tool, placements[:, 0, :3, 3]] + centres)
    heading = title if title is not None else f"{checked.name}: {trajectory.source} motion"
    caption = [f"{trajectory.duration:.4g} s, {times.size} frames at {rate:g} frames/s; links: {drawing.description}",
               "Open Controls, then Animations: play, pause, time"]
    return page.html(heading, caption, [("tool path", PATH_COLORS[0])])


@checked_keywords
def tool_paths_page(trajectories: Mapping[str, Trajectory], robot: Robot, scene: object | None = None, *,
                    urdf: str | os.PathLike[str] | None = None, package_dirs: Sequence[str] | None = None,
                    fps: float = DEFAULT_FPS, link_radius: float = DEFAULT_LINK_RADIUS,
                    title: str | None = None) -> str:
    """One page with the tool paths of several motions side by side, each with a marker moving in time.

    The robot stands at the first motion's start; each motion's path has its
    own colour (the legend names them with their durations), and its marker
    runs along it in the motion's own time, so that a faster motion arrives
    first.  Parameters and errors as :func:`motion_page`; ``trajectories``
    maps a name (a method) to a motion, at least one.
    """
    if not isinstance(trajectories, Mapping) or not trajectories:
        raise ViewerError(f"trajectories = {describe(trajectories)} must be a non-empty dict of name: Trajectory")
    if len(trajectories) > len(PATH_COLORS):
        raise ViewerError(f"trajectories has {len(trajectories)} motions; a page tells {len(PATH_COLORS)} apart")
    checked = robot
    for name, trajectory in trajectories.items():
        checked = check_motion(f"trajectories[{name!r}]", trajectory, robot)
    rate = check_fps(fps)
    _check_title(title)
    frames = {name: frame_times(trajectory.duration, rate, f"trajectories[{name!r}]")
              for name, trajectory in trajectories.items()}
    obstacles = [] if scene is None else scene_obstacles(scene)
    drawing = _drawing(checked, scene, urdf, package_dirs, link_radius)
    import coal

    first = next(iter(trajectories.values()))
    placements = drawing.placements(first.q[:1])
    page = Page()
    _add_robot(page, drawing, placements)
    legend, points = [], [placements[:, 0, :3, 3]]
    for index, (name, trajectory) in enumerate(trajectories.items()):
        color = PATH_COLORS[index]
        tool = _tool_path(checked, trajectory, frames[name].size)
        page.add_line(f"/cell/tool_paths/{index}", tool, color)
        marker = f"/cell/markers/{index}"
        page.add_parts(marker, shape_parts(coal.Sphere(0.025), "a marker"), color)
        assert trajectory.sampler is not None
        at_frames = trajectory.sampler.sample(frames[name])[0]
        positions = np.array([checked.forward_kinematics(config)[0] for config in at_frames])
        page.set_transform(marker, np.vstack([np.column_stack([np.eye(3), positions[0]]), [0, 0, 0, 1]]))
        page.animate(marker, frames[name] * rate, rate, positions=positions)
        legend.append((f"{name}: {trajectory.duration:.4g} s", color))
        points.append(tool)
    points += _obstacles(page, obstacles)
    _camera(page, points)
    heading = title if title is not None else f"{checked.name}: tool paths of {len(trajectories)} motions"
    caption = [f"links: {drawing.description}", "Open Controls, then Animations: play, pause, time"]
    return page.html(heading, caption, legend)
