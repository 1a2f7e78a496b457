"""The ``cpptp`` subcommands on shipped robots and saved trajectories: ``robots``, ``audit``, ``replay``, ``show``,
``export``."""

from __future__ import annotations

import sys
from argparse import Namespace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .arguments import robot_of, task_scene, task_tool_limits, trajectory_of
from ..errors import CpptpValueError
from .output import EXIT_FAILED, EXIT_OK, CliInputError, emit, joint_label
from ..tool_audit import TOOL_JOINT

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..audit import Audit
    from ..robots import Robot
    from ..trajectory import Trajectory

__all__ = ["run_robots", "run_audit", "run_replay", "run_show", "run_export"]


def _limits_row(name: str) -> dict[str, Any]:
    """The joints and limits of the shipped robot ``name``, as JSON values."""
    from .. import robots

    robot = robots.load(name)
    lim = robot.limits

    def listed(values: NDArray[Any] | None) -> list[float] | None:
        return None if values is None else values.tolist()

    return {"name": name, "joints": list(robot.joint_names), "max_torque": lim.max_torque.tolist(),
            "max_joint_speed": lim.max_joint_speed.tolist(),
            "max_joint_acceleration": listed(lim.max_joint_acceleration),
            "lower_position": listed(lim.lower_position), "upper_position": listed(lim.upper_position)}


def run_robots(args: Namespace) -> int:
    """``cpptp robots``: the shipped robot models and their limits."""
    from .. import robots

    rows = [_limits_row(name) for name in robots.available()]

    def fmt(values: list[float] | None) -> str:
        return "-" if values is None else ", ".join(f"{v:.4g}" for v in values)

    lines = []
    for row in rows:
        lines += [f"{row['name']} ({len(row['joints'])} joints: {', '.join(row['joints'])})",
                  f"  max torque [Nm]:               {fmt(row['max_torque'])}",
                  f"  max joint speed [rad/s]:       {fmt(row['max_joint_speed'])}",
                  f"  max joint acceleration [rad/s²]: {fmt(row['max_joint_acceleration'])}",
                  f"  position range [rad]:          {fmt(row['lower_position'])} .. "
                  f"{fmt(row['upper_position'])}"]
    emit(args, {"robots": rows}, lines)
    return EXIT_OK


def _audit_lines(args: Namespace, robot: Robot, trajectory: Trajectory, audit: Audit) -> list[str]:
    """The text of ``cpptp audit``: the verdict, the worst check, and what else needs a word."""
    from ..trajectory import TORQUE_TOLERANCE

    worst = audit.worst()
    verdict = "every limit holds" if audit.ok else "LIMIT EXCEEDED"
    where = (f"at the file's {trajectory.t.size} samples" if args.dt is None
             else f"dt = {audit.dt:g} s, linear interpolation between the file's samples")
    if args.period is not None:
        where += f"; jerk and torque rate as a controller at {args.period:g} s sees them"
    on = "the tool" if worst.joint == TOOL_JOINT else f"joint {joint_label(robot, worst.joint)}"
    lines = [f"{args.trajectory}: {verdict} ({where}, tolerance {audit.tolerance:g})",
             f"  worst ratio {audit.worst_ratio:.6f}: {worst.limit}, {on}, "
             f"t = {worst.time:.4f} s, value {worst.value:.6g} against {worst.bound:.6g}",
             f"  torque mismatch {audit.torque_mismatch:.3g} (relative to max torque)"]
    if not audit.continuous:
        jump = audit.worst_jump()
        unit = "rad" if jump.quantity == "position" else "rad/s"
        lines.append(f"  NOT CONTINUOUS: the {jump.quantity} of joint {joint_label(robot, jump.joint)} jumps by "
                     f"{jump.jump:.3g} {unit} between t = {jump.time:.6g} s and {jump.time + jump.step:.6g} s "
                     f"(a continuous motion stays under {jump.tolerance:.3g} {unit} there)")
    if audit.torque_mismatch > TORQUE_TOLERANCE:
        lines.append(f"  the file's torques are not {robot.name}'s inverse dynamics (mismatch above "
                     f"{TORQUE_TOLERANCE:g}): is this the robot that planned it? --task TASK "
                     "audits with the task's robot, gears and rotor inertia included")
    return lines


def run_audit(args: Namespace) -> int:
    """``cpptp audit``: a saved trajectory against a robot's limits; exit 1 where one is exceeded.

    With ``--task``, the task's ``[limits.tool]`` are checked too; ``--period``
    counts the jumps of ``q̈`` and of the torque as a controller at that
    period sees them (:meth:`cpptp.Trajectory.audit`).
    """
    robot = robot_of(args)
    trajectory = trajectory_of(args.trajectory)
    audit = trajectory.audit(robot, dt=args.dt, tolerance=args.tolerance, period=args.period,
                             tool_limits=task_tool_limits(args, robot))
    summary = {
        "ok": audit.ok, "worst_ratio": audit.worst_ratio, "dt": None if args.dt is None else audit.dt,
        "period": args.period, "samples": int(trajectory.t.size), "continuous": audit.continuous,
        "tolerance": audit.tolerance, "torque_mismatch": audit.torque_mismatch,
        "duration": trajectory.duration,
        # a tool check has no joint (TOOL_JOINT): its joint_name is None, not the last joint's
        "checks": [{"limit": c.limit, "joint": c.joint,
                    "joint_name": None if c.joint == TOOL_JOINT else robot.joint_names[c.joint], "ratio": c.ratio,
                    "time": c.time, "value": c.value, "bound": c.bound} for c in audit.checks],
    }
    emit(args, summary, _audit_lines(args, robot, trajectory, audit))
    return EXIT_OK if audit.ok else EXIT_FAILED


def run_replay(args: Namespace) -> int:
    """``cpptp replay``: a saved trajectory's torques through forward dynamics; exit 1 where it diverges."""
    from ..simulate import simulate

    robot = robot_of(args)
    trajectory = trajectory_of(args.trajectory)
    sim = simulate(robot, trajectory, dt=args.dt, torque_hold=args.torque_hold)
    summary = {"ok": sim.ok, "status": sim.status.value, "message": sim.message,
               "final_position_error": sim.final_position_error,
               "final_speed_error": sim.final_speed_error,
               "max_position_error": sim.max_position_error,
               "duration": trajectory.duration, "dt": args.dt, "torque_hold": args.torque_hold}
    lines = [f"{args.trajectory}: replayed through {robot.name}'s forward dynamics (RK4, dt = {args.dt:g} s)",
             f"  end position error {sim.final_position_error:.3e} rad, "
             f"end speed error {sim.final_speed_error:.3e} rad/s",
             f"  largest position error {sim.max_position_error:.3e} rad"]
    if not sim.ok:
        lines = [f"{args.trajectory}: the replay through {robot.name}'s forward dynamics {sim.status.value}: "
                 f"{sim.message}"]
    emit(args, summary, lines)
    if not sim.ok:
        print(f"cpptp replay: {sim.message}", file=sys.stderr)
    return EXIT_OK if sim.ok else EXIT_FAILED


def _checked_file(flag: str, value: str, suffixes: tuple[str, ...]) -> Path:
    """The file ``flag`` names, refused before any work where its suffix or folder is wrong."""
    out = Path(value)
    if out.suffix.lower() not in suffixes:
        kinds = suffixes[0] if len(suffixes) == 1 else f"{', '.join(suffixes[:-1])} or {suffixes[-1]}"
        raise CliInputError(f"{flag} {value!r}: use a {kinds} file")
    if not out.parent.is_dir():
        raise CliInputError(f"{flag} {value!r}: folder {str(out.parent)!r} does not exist")
    if out.is_dir():
        raise CliInputError(f"{flag} {value!r} is a folder, not a file name")
    return out


def _write_figure(args: Namespace, robot: Robot, trajectory: Trajectory, out: Path) -> None:
    """The figure of ``cpptp show --output``: positions; normalised speeds, accelerations, torques."""
    # a Figure of its own, not pyplot's: the command runs in a worker thread (cli.main)
    from matplotlib.figure import Figure

    from ..errors import TrajectoryFileError
    from ..plot import joint_labels, motion_panels, normalised_motion
    from ..trajectory_files import atomic_write

    tool_limits, period = task_tool_limits(args, robot), args.period
    panels = motion_panels(robot, tool_limits, period)
    fig = Figure(figsize=(7, 2.3 * (1 + len(panels))))
    axes = fig.subplots(1 + len(panels), 1, sharex=True)
    fine = trajectory.resample(args.dt)
    names = joint_labels(trajectory, robot, trajectory.n_dof)
    for k in range(trajectory.n_dof):
        axes[0].plot(fine.t, fine.q[:, k], label=names[k])
    axes[0].set_ylabel("q [rad]")
    axes[0].legend(fontsize=7, ncol=3)
    normalised_motion(trajectory, robot, dt=args.dt, axes=axes[1:], tool_limits=tool_limits, period=period)
    fig.suptitle(f"{Path(args.trajectory).name}: duration {trajectory.duration:.4f} s")
    fig.tight_layout()
    try:     # whole or not at all: a read-only folder or a full disk leaves no half a figure
        atomic_write(out, lambda f: fig.savefig(f, format=out.suffix.lower()[1:]))
    except TrajectoryFileError as exc:
        raise CliInputError(f"--output {args.output!r}: {exc}") from None


def _write_page(args: Namespace, robot: Robot, trajectory: Trajectory, out: Path) -> None:
    """The page of ``cpptp show --html``: the meshes of ``--robot URDF``, the obstacles of ``--task``."""
    from ..errors import TrajectoryFileError
    from ..viewer import DEFAULT_FPS

    urdf = args.robot if args.robot is not None and args.robot.lower().endswith(".urdf") else None
    try:
        trajectory.to_html(out, robot, task_scene(args.task) if args.task is not None else None, urdf=urdf,
                           fps=DEFAULT_FPS if args.fps is None else args.fps,
                           title=f"{Path(args.trajectory).name} on {robot.name}")
    except TrajectoryFileError as exc:
        raise CliInputError(f"--html {args.html!r}: {exc}") from None


def run_show(args: Namespace) -> int:
    """``cpptp show``: a figure (``--output``) and/or a 3-D page for the browser (``--html``) of a saved trajectory."""
    if args.output is None and args.html is None:
        raise CliInputError("give --output FIGURE (.png, .pdf or .svg), --html PAGE.html, or both: "
                            "show writes nothing else")
    figure = None if args.output is None else _checked_file("--output", args.output, (".png", ".pdf", ".svg"))
    page = None if args.html is None else _checked_file("--html", args.html, (".html",))
    robot = robot_of(args)
    trajectory = trajectory_of(args.trajectory)
    written: dict[str, str] = {}
    if figure is not None:
        _write_figure(args, robot, trajectory, figure)
        written["figure"] = str(figure)
    if page is not None:
        _write_page(args, robot, trajectory, page)
        written["page"] = str(page)
    emit(args, written, [f"wrote {path}" for path in written.values()])
    return EXIT_OK


def _export_names(args: Namespace, trajectory: Trajectory, robot: Robot | None) -> Trajectory:
    """``trajectory`` with the joint and robot names of ``robot`` where the file has none; refused where they differ."""
    import dataclasses

    if robot is None:
        return trajectory
    if robot.n_dof != trajectory.n_dof:
        raise CliInputError(f"MOTION {args.trajectory!r} has {trajectory.n_dof} joints, {robot.name} "
                            f"{robot.n_dof}: is this the robot that made it?")
    if trajectory.joint_names is not None and trajectory.joint_names != robot.joint_names:
        raise CliInputError(f"MOTION {args.trajectory!r} names its joints {list(trajectory.joint_names)}, "
                            f"{robot.name} {list(robot.joint_names)}: is this the robot that made it?")
    return dataclasses.replace(trajectory, joint_names=robot.joint_names,
                               robot_name=trajectory.robot_name or robot.name)


def run_export(args: Namespace) -> int:
    """``cpptp export``: a saved motion at a controller's period, as CSV, JSON, NPZ or a ROS JointTrajectory.

    Samples at ``k · period``, the end rounded up to a whole period and held
    at rest (:meth:`cpptp.Trajectory.resample`); with a robot, its torque at
    rest and its joint names (where the file has none), and the export is
    audited at its period: exit 1 where a limit is exceeded (the file is
    written all the same, for a look).
    """
    from ..errors import TrajectoryFileError
    from ..trajectory_formats import TrajectoryFormat

    robot = robot_of(args) if args.robot is not None or args.task is not None else None
    if robot is None and args.tool_frame is not None:
        raise CliInputError("--tool-frame goes with --robot URDF")
    layout = TrajectoryFormat(args.format)
    out = Path(args.output)
    if out.suffix.lower() != layout.suffix:
        raise CliInputError(f"--output {args.output!r}: --format {layout.value} writes a {layout.suffix} file "
                            f"(cpptp reads a trajectory file by its suffix); name it *{layout.suffix}")
    trajectory = _export_names(args, trajectory_of(args.trajectory), robot)
    if layout is TrajectoryFormat.ROS and trajectory.joint_names is None:
        raise CliInputError(f"--format ros: MOTION {args.trajectory!r} has no joint names (a file written before "
                            "cpptp wrote them), and a JointTrajectory names its joints: give --robot or --task")
    if args.period > trajectory.duration:
        raise CliInputError(f"--period {args.period:g} s is longer than the {trajectory.duration:.6g} s motion: "
                            f"use --period <= {trajectory.duration:.6g}; nothing was written")
    try:
        sampled = trajectory.resample(args.period, robot=robot)
    except CpptpValueError as exc:
        raise CliInputError(f"--period {args.period:g}: {exc}; nothing was written") from None
    try:
        sampled.write(out, layout)
    except TrajectoryFileError as exc:
        raise CliInputError(f"--output {args.output!r}: {exc}") from None
    summary: dict[str, Any] = {"output": str(out), "format": layout.value, "period": args.period,
                               "samples": int(sampled.t.size), "duration": sampled.duration,
                               "motion_duration": trajectory.duration,
                               "joint_names": None if sampled.joint_names is None else list(sampled.joint_names),
                               "robot": sampled.robot_name, "audit": None}
    lines = [f"wrote {out}: {sampled.t.size} samples every {args.period:g} s, {sampled.duration:.6g} s "
             f"(the {trajectory.duration:.6g} s motion, its end held at rest to a whole period)"]
    if robot is None:
        emit(args, summary, lines)
        return EXIT_OK
    audit = sampled.audit(robot, dt=args.period)
    worst = audit.worst()
    summary["audit"] = {"ok": audit.ok, "worst_ratio": audit.worst_ratio, "continuous": audit.continuous,
                        "torque_mismatch": audit.torque_mismatch}
    verdict = "every limit holds" if audit.ok else "LIMIT EXCEEDED"
    lines.append(f"  audit at {args.period:g} s on {robot.name}: {verdict} (worst ratio {audit.worst_ratio:.6f}: "
                 f"{worst.limit}, joint {joint_label(robot, worst.joint)}, t = {worst.time:.4f} s)")
    emit(args, summary, lines)
    if not audit.ok:
        print(f"cpptp export: the exported motion fails the audit at its period on {robot.name} "
              f"({worst.limit} of joint {joint_label(robot, worst.joint)}, ratio {audit.worst_ratio:.6g}, "
              f"continuous {audit.continuous}); {out} was written all the same", file=sys.stderr)
    return EXIT_OK if audit.ok else EXIT_FAILED
