"""The viewer's error and the checks of its arguments: the frame rate, the motion against the robot.

Every check runs before a mesh is read or a frame computed, so that a bad
argument costs nothing and names itself.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import CpptpValueError
from ..robots.base import Robot, check_robot
from ..validation import describe, real

if TYPE_CHECKING:
    from ..trajectory import Trajectory

__all__ = ["ViewerError", "DEFAULT_FPS", "MAX_FPS", "MAX_FRAMES", "check_fps", "check_motion", "frame_times"]


class ViewerError(CpptpValueError):
    """A page of the browser viewer cannot be made from these arguments (the message names which)."""


#: Frames per second of a page's animation where none is given: smooth to the eye, a few kB per second.
DEFAULT_FPS = 30.0
#: The most frames per second a page takes: a screen shows no more, and each frame is stored for every link.
MAX_FPS = 240.0
#: The most frames of one page (about 11 minutes at 30 frames/s): each costs about 60 bytes per link.
MAX_FRAMES = 20_000


def check_fps(fps: object) -> float:
    """``fps`` as a float in ``(0, MAX_FPS]`` frames/s; anything else is a :class:`ViewerError` naming it."""
    return real("fps", fps, lower=0.0, lower_open=True, upper=MAX_FPS, unit="frames/s", error=ViewerError)


def frame_times(duration: float, fps: float, name: str = "trajectory") -> NDArray[np.float64]:
    """The animation's frames, s: ``k / fps`` from 0, and the motion's end ``duration`` (s) as the last.

    Raises
    ------
    ViewerError
        More than :data:`MAX_FRAMES` frames (the message gives the largest ``fps`` that fits).
    """
    count = math.floor(duration * fps + 1e-9) + 1
    if count > MAX_FRAMES:
        raise ViewerError(f"fps = {fps:g} frames/s gives {count} frames for the {duration:.6g} s {name}, more "
                          f"than the {MAX_FRAMES} a page holds: use fps <= {(MAX_FRAMES - 1) / duration:.4g}")
    times = np.arange(count, dtype=float) / fps
    if duration - times[-1] > 1e-9:
        times = np.append(times, duration)
    else:
        times[-1] = duration
    return times


def check_motion(name: str, trajectory: Trajectory, robot: object) -> Robot:
    """``robot`` if it can have made ``trajectory``: a :class:`~cpptp.robots.Robot` with its joints.

    Raises
    ------
    ViewerError
        ``robot`` is no robot, or the joint count or (where the motion names
        them) the joint names differ.
    """
    checked = check_robot("robot", robot, error=ViewerError)
    if not hasattr(trajectory, "sampler") or not hasattr(trajectory, "n_dof"):
        raise ViewerError(f"{name} = {describe(trajectory)} is not a cpptp.Trajectory")
    if trajectory.n_dof != checked.n_dof:
        raise ViewerError(f"{name} has {trajectory.n_dof} joints, robot {checked.name!r} {checked.n_dof}: "
                          "is this the robot that made it?")
    names = trajectory.joint_names
    if names is not None and tuple(names) != tuple(checked.joint_names):
        raise ViewerError(f"{name} names its joints {list(names)}, robot {checked.name!r} "
                          f"{list(checked.joint_names)}: is this the robot that made it?")
    return checked
