"""The objects the ``cpptp`` arguments name: a robot (``--robot``, ``--task``), a saved trajectory, a task file.

Each function refuses a name that does not exist with a :class:`CliInputError`
naming the flag and the value.
"""

from __future__ import annotations

import dataclasses
from argparse import Namespace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .output import CliInputError

if TYPE_CHECKING:
    from ..robots import Robot
    from ..scene import Scene
    from ..tool_audit import ToolLimits
    from ..tasks import Task
    from ..trajectory import Trajectory

__all__ = ["robot_named", "robot_of", "trajectory_of", "task_of", "task_scene", "task_tool_limits"]


def robot_named(spec: str, tool_frame: str | None) -> Robot:
    """A shipped robot by name, or a URDF file (then ``--tool-frame`` is needed)."""
    from .. import robots

    if spec.lower().endswith(".urdf"):
        if not Path(spec).is_file():
            raise CliInputError(f"--robot {spec!r}: no such URDF file")
        if tool_frame is None:
            raise CliInputError(f"--robot {spec!r} is a URDF file: give its tool frame with --tool-frame")
        return robots.from_urdf(spec, tool_frame)
    if spec.lower() not in robots.available():
        raise CliInputError(f"--robot {spec!r} is neither a shipped robot {list(robots.available())} "
                            "nor a .urdf file")
    kwargs = {} if tool_frame is None or spec.lower() == "planar2dof" else {"tool_frame": tool_frame}
    return robots.load(spec, **kwargs)


def robot_of(args: Namespace) -> Robot:
    """The robot of ``--robot`` (a name or URDF) or of ``--task`` (the task's, with its options)."""
    if args.task is None:
        return robot_named(args.robot, args.tool_frame)
    from ..tasks import build_robot, load_task

    if args.tool_frame is not None:
        raise CliInputError("--tool-frame goes with --robot URDF; a --task names its own robot")
    if not Path(args.task).is_file():
        raise CliInputError(f"--task {args.task!r}: no such task file")
    return build_robot(load_task(args.task))


def trajectory_of(path: str) -> Trajectory:
    """The :class:`cpptp.Trajectory` saved in file ``path`` (the TRAJECTORY argument)."""
    from ..trajectory import Trajectory

    if not Path(path).is_file():
        raise CliInputError(f"TRAJECTORY {path!r}: no such file")
    return Trajectory.load(path)


def task_of(path: str, final_grid: int | None = None, search_grid: int | None = None) -> Task:
    """The task in file ``path`` (the TASK argument), with the grids of ``--grid`` and ``--search-grid``.

    ``final_grid`` replaces the task's ``dp.final_grid`` and ``search_grid``
    its ``dp.grid`` where not None (intervals).
    """
    from ..tasks import load_task

    if not Path(path).is_file():
        raise CliInputError(f"TASK {path!r}: no such task file")
    task = load_task(path)
    changes: dict[str, Any] = {}
    if final_grid is not None:
        changes["final_grid"] = final_grid
    if search_grid is not None:
        changes["grid"] = search_grid
    return dataclasses.replace(task, **changes) if changes else task


def task_scene(path: str) -> Scene | None:
    """The work cell of the task in file ``path`` (``--task``), or None where the task names no obstacles.

    A task's scene comes from its ``[[obstacles]]`` tables (``Task.scene``).
    """
    from ..tasks import load_task

    if not Path(path).is_file():
        raise CliInputError(f"--task {path!r}: no such task file")
    return load_task(path).scene


def task_tool_limits(args: Namespace, robot: Robot) -> ToolLimits | None:
    """The ``[limits.tool]`` of ``--task`` (its frame checked against ``robot``), or None without a task or limits."""
    if args.task is None:
        return None
    from ..tasks import load_task, tool_limits

    return tool_limits(load_task(args.task), robot)
