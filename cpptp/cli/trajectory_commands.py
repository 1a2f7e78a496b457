"""The ``cpptp`` subcommands on shipped robots and saved trajectories: ``robots``, ``audit``, ``replay``, ``show``."""

from __future__ import annotations

import sys
from argparse import Namespace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .arguments import robot_of, trajectory_of
from .output import EXIT_FAILED, EXIT_OK, CliInputError, emit, joint_label

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..audit import Audit
    from ..robots import Robot
    from ..trajectory import Trajectory

__all__ = ["run_robots", "run_audit", "run_replay", "run_show"]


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
    lines = [f"{args.trajectory}: {verdict} ({where}, tolerance {audit.tolerance:g})",
             f"  worst ratio {audit.worst_ratio:.6f}: {worst.limit}, joint {joint_label(robot, worst.joint)}, "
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
    """``cpptp audit``: a saved trajectory against a robot's limits; exit 1 where one is exceeded."""
    robot = robot_of(args)
    trajectory = trajectory_of(args.trajectory)
    audit = trajectory.audit(robot, dt=args.dt, tolerance=args.tolerance)
    summary = {
        "ok": audit.ok, "worst_ratio": audit.worst_ratio, "dt": None if args.dt is None else audit.dt,
        "samples": int(trajectory.t.size), "continuous": audit.continuous,
        "tolerance": audit.tolerance, "torque_mismatch": audit.torque_mismatch,
        "duration": trajectory.duration,
        "checks": [{"limit": c.limit, "joint": c.joint, "ratio": c.ratio, "time": c.time,
                    "value": c.value, "bound": c.bound} for c in audit.checks],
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


def run_show(args: Namespace) -> int:
    """``cpptp show``: a figure of a saved trajectory (positions, normalised speeds and torques)."""
    # a Figure of its own, not pyplot's: the command runs in a worker thread (cli.main)
    from matplotlib.figure import Figure

    from ..errors import TrajectoryFileError
    from ..plot import normalised_motion
    from ..trajectory_files import atomic_write

    robot = robot_of(args)
    trajectory = trajectory_of(args.trajectory)
    out = Path(args.output)
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise CliInputError(f"--output {args.output!r}: use a .png, .pdf or .svg file")
    if not out.parent.is_dir():
        raise CliInputError(f"--output {args.output!r}: folder {str(out.parent)!r} does not exist")
    if out.is_dir():
        raise CliInputError(f"--output {args.output!r} is a folder, not a file name")
    fig = Figure(figsize=(7, 7))
    axes = fig.subplots(3, 1, sharex=True)
    fine = trajectory.resample(args.dt)
    for k in range(trajectory.n_dof):
        axes[0].plot(fine.t, fine.q[:, k], label=robot.joint_names[k])
    axes[0].set_ylabel("q [rad]")
    axes[0].legend(fontsize=7, ncol=3)
    normalised_motion(trajectory, robot, dt=args.dt, axes=axes[1:])
    fig.suptitle(f"{Path(args.trajectory).name}: duration {trajectory.duration:.4f} s")
    fig.tight_layout()
    try:     # whole or not at all: a read-only folder or a full disk leaves no half a figure
        atomic_write(out, lambda f: fig.savefig(f, format=out.suffix.lower()[1:]))
    except TrajectoryFileError as exc:
        raise CliInputError(f"--output {args.output!r}: {exc}") from None
    emit(args, {"figure": str(out)}, [f"wrote {out}"])
    return EXIT_OK
