"""Point-to-point tasks as small TOML files (examples in ``examples/tasks/``).

A task names the robot, the start and goal (joint configurations, or tool
poses with a joint guess), the intermediate points of the initial path and
their bounds, the DP grid, the PtP and OCP settings and which methods
:func:`cpptp.compare.compare` runs::

    name = "seed_arm"
    [robot]
    name = "planar2dof"            # or: urdf = "path/to/robot.urdf", tool_frame = "tool0"
    [start]
    q = [-5.0, -4.0]               # or: pose = [x, y, z, α, β, γ], q_guess = [...]
    [goal]
    q = [1.5707963267948966, 0.0]
    [path]
    space = "joint"                # or "task" (normal, binormal, angles bounds)
    points = 4                     # straight line through 4 points: 2 free ones
    lower = -1.0
    upper = 1.0
    [dp]
    grid = 300
    final_grid = 1000
    [ptp]
    max_evaluations = 150
    starts = 8
    seed = 0
    [ocp]
    transcription = "collocation"  # or "hermite_simpson", "multiple_shooting"
    N = 100
    [methods]
    run = ["dp_initial", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]
    energy_weight = 1.0            # k_E of the rows "ptp_time_energy", "ocp_time_energy" (needed if run names them)
    [mpc]                          # optional: the closed loop of `cpptp mpc`
    horizon = 1.0                  # s, with intervals = 50, period = 0.02, duration = 5.0
    solver = "rti"                 # or "ipopt", "sqp"
    noise_std = 0.0
    plant = { b1 = 180.0, b2 = 45.0 }   # plant model overrides (model error)
    [scene]                        # optional: the work cell (cpptp.tasks.scene_tables)
    safety_distance = 0.02         # m, every link from every obstacle
    [[obstacles]]                  # one table per obstacle, in the robot's base frame
    type = "box"                   # or "sphere", "cylinder", "capsule", "mesh"
    size = [0.2, 0.3, 0.4]         # m (radius, length, file, scale for the others)
    position = [-0.6, -0.1, 0.15]  # m, and rpy = [roll, pitch, yaw] rad

Every key is checked: an unknown key, a wrong type or a bad value raises
:class:`TaskFileError` naming the key (``path.lower``), the value and the file.

The package has four parts: :mod:`cpptp.tasks.task` (the record
:class:`Task` and the enums of its fields), :mod:`cpptp.tasks.reader`
(:func:`load_task`, :func:`parse_task`), :mod:`cpptp.tasks.scene_tables` (the
``[[obstacles]]`` and ``[scene]`` tables, read into a :class:`cpptp.scene.Scene`)
and :mod:`cpptp.tasks.build` (the
robot, plant, end configurations, path variables and OCP pieces a task
names)::

    task = load_task("examples/tasks/seed_arm.toml")
    robot = build_robot(task)
    variables = path_variables(task, robot)
"""


from __future__ import annotations

from .build import (build_plant, build_robot, build_scene, goal_q, initial_path, ocp_solver_options, ocp_transcription,
                    path_variables, start_q, tool_limits)
from .reader import TASK_FILE_IPOPT_OPTIONS, TASK_NAME, load_task, parse_task
from .task import (DEFAULT_METHODS, MPC_DEFAULTS, ComparisonMethod, MPCSolver, PathSpace, Task, TaskFileError,
                   Transcription)

__all__ = ["Task", "TaskFileError", "PathSpace", "ComparisonMethod", "Transcription", "MPCSolver",
           "DEFAULT_METHODS", "MPC_DEFAULTS", "parse_task", "load_task", "build_robot", "build_plant", "start_q",
           "goal_q", "path_variables", "initial_path", "ocp_transcription", "ocp_solver_options", "TASK_NAME",
           "TASK_FILE_IPOPT_OPTIONS", "tool_limits", "build_scene"]
