"""The ``cpptp`` command.

Subcommands on task files (``examples/tasks/*.toml``, see :mod:`cpptp.tasks`):

    cpptp solve TASK      time-optimal DP along the task's initial (straight) path
    cpptp ptp TASK        point to point by moving intermediate points (--multistart)
    cpptp ocp TASK        direct optimal control, minimum time (--hybrid: from the PtP motion)
    cpptp compare TASK    every method the task names, as one table (seed 002, Table II)
    cpptp mpc TASK        closed-loop NMPC from start to goal ([mpc]: plant, noise, solver)

each with ``--out DIR`` (trajectories as CSV/JSON/NPZ sampled every ``--period``
seconds, the rows as ``summary.json`` and ``comparison.csv``, figures with
``--plot``), ``--grid``, ``--json`` and ``--quiet``.

Subcommands on saved trajectories and shipped robots:

    cpptp robots [--json]
    cpptp audit TRAJECTORY --robot NAME|URDF [--tool-frame F] [--dt S] [--json]   (default: at the file's samples)
    cpptp replay TRAJECTORY --robot NAME|URDF [--dt S] [--torque-hold] [--json]
    cpptp show TRAJECTORY --robot NAME|URDF --output FIGURE.png

Exit codes: 0 success, 1 a limit is exceeded or a problem is infeasible or not
solved (the message says where and why), 2 bad input (the message names the
flag or key and the value); 141 when the reader of stdout closes it early
(``cpptp robots | head``), as for a command stopped by SIGPIPE.

The task subcommands are in :mod:`cpptp._cli_tasks`; this module holds the
parser, the subcommands on saved trajectories and shipped robots, and what
both share (exit codes, output, robot and file arguments).

argparse (standard library) parses the arguments: the command needs
subcommands, typed flags and usage errors with exit code 2, which it does
without another dependency.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from pathlib import Path

from .errors import CpptpError, CpptpValueError

#: Exit codes of every subcommand.
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
#: The shell's code for a writer stopped by SIGPIPE (128 + 13).
EXIT_BROKEN_PIPE = 141


class CliInputError(CpptpValueError):
    """A command-line flag has a value that cannot be used."""


def _positive_float(flag: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is not a number") from None
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} must be a finite number > 0")
        return value

    return parse


def _grid(flag: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is not an integer") from None
        if not 2 <= value <= 10**6:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} must lie in [2, 1000000]")
        return value

    return parse


def _robot(spec: str, tool_frame: str | None):
    """A shipped robot by name, or a URDF file (then ``--tool-frame`` is needed)."""
    from . import robots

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


def _joint(robot, k: int) -> str:
    """Joint ``k`` as the error messages name it: 0-based index and name."""
    return f"{k} ({robot.joint_names[k]})"


def _robot_of(args):
    """The robot of ``--robot`` (a name or URDF) or of ``--task`` (the task's, with its options)."""
    if args.task is None:
        return _robot(args.robot, args.tool_frame)
    from .tasks import build_robot, load_task

    if args.tool_frame is not None:
        raise CliInputError("--tool-frame goes with --robot URDF; a --task names its own robot")
    if not Path(args.task).is_file():
        raise CliInputError(f"--task {args.task!r}: no such task file")
    return build_robot(load_task(args.task))


def _trajectory(path: str):
    from .trajectory import Trajectory

    if not Path(path).is_file():
        raise CliInputError(f"TRAJECTORY {path!r}: no such file")
    return Trajectory.load(path)


def _clean(value):
    """``value``, or None where it is a non-finite float (JSON has no NaN)."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _emit(args, summary: dict, lines: list[str]) -> None:
    if args.json:
        print(json.dumps(summary, indent=2, allow_nan=True))
    elif not args.quiet:
        print("\n".join(lines))


# -- subcommands -------------------------------------------------------------------
def _cmd_robots(args) -> int:
    from . import robots

    rows = []
    for name in robots.available():
        robot = robots.load(name)
        lim = robot.limits
        rows.append({
            "name": name,
            "joints": list(robot.joint_names),
            "max_torque": lim.max_torque.tolist(),
            "max_joint_speed": lim.max_joint_speed.tolist(),
            "max_joint_acceleration": (None if lim.max_joint_acceleration is None
                                       else lim.max_joint_acceleration.tolist()),
            "lower_position": None if lim.lower_position is None else lim.lower_position.tolist(),
            "upper_position": None if lim.upper_position is None else lim.upper_position.tolist(),
        })

    def fmt(values):
        return "-" if values is None else ", ".join(f"{v:.4g}" for v in values)

    lines = []
    for row in rows:
        lines += [f"{row['name']} ({len(row['joints'])} joints: {', '.join(row['joints'])})",
                  f"  max torque [Nm]:               {fmt(row['max_torque'])}",
                  f"  max joint speed [rad/s]:       {fmt(row['max_joint_speed'])}",
                  f"  max joint acceleration [rad/s²]: {fmt(row['max_joint_acceleration'])}",
                  f"  position range [rad]:          {fmt(row['lower_position'])} .. "
                  f"{fmt(row['upper_position'])}"]
    _emit(args, {"robots": rows}, lines)
    return EXIT_OK


def _cmd_audit(args) -> int:
    robot = _robot_of(args)
    trajectory = _trajectory(args.trajectory)
    audit = trajectory.audit(robot, dt=args.dt, tolerance=args.tolerance)
    worst = audit.worst()
    summary = {
        "ok": audit.ok, "worst_ratio": audit.worst_ratio, "dt": None if args.dt is None else audit.dt,
        "samples": int(trajectory.t.size), "continuous": audit.continuous,
        "tolerance": audit.tolerance, "torque_mismatch": audit.torque_mismatch,
        "duration": trajectory.duration,
        "checks": [{"limit": c.limit, "joint": c.joint, "ratio": c.ratio, "time": c.time,
                    "value": c.value, "bound": c.bound} for c in audit.checks],
    }
    verdict = "every limit holds" if audit.ok else "LIMIT EXCEEDED"
    where = (f"at the file's {trajectory.t.size} samples" if args.dt is None
             else f"dt = {audit.dt:g} s, linear interpolation between the file's samples")
    lines = [f"{args.trajectory}: {verdict} ({where}, tolerance {audit.tolerance:g})",
             f"  worst ratio {audit.worst_ratio:.6f}: {worst.limit}, joint {_joint(robot, worst.joint)}, "
             f"t = {worst.time:.4f} s, value {worst.value:.6g} against {worst.bound:.6g}",
             f"  torque mismatch {audit.torque_mismatch:.3g} (relative to max torque)"]
    if not audit.continuous:
        jump = audit.worst_jump()
        unit = "rad" if jump.quantity == "position" else "rad/s"
        lines.append(f"  NOT CONTINUOUS: the {jump.quantity} of joint {_joint(robot, jump.joint)} jumps by "
                     f"{jump.jump:.3g} {unit} between t = {jump.time:.6g} s and {jump.time + jump.step:.6g} s "
                     f"(a continuous motion stays under {jump.tolerance:.3g} {unit} there)")
    from .trajectory import TORQUE_TOLERANCE

    if audit.torque_mismatch > TORQUE_TOLERANCE:
        lines.append(f"  the file's torques are not {robot.name}'s inverse dynamics (mismatch above "
                     f"{TORQUE_TOLERANCE:g}): is this the robot that planned it? --task TASK "
                     "audits with the task's robot, gears and rotor inertia included")
    _emit(args, summary, lines)
    return EXIT_OK if audit.ok else EXIT_FAILED


def _cmd_replay(args) -> int:
    from .simulate import simulate

    robot = _robot_of(args)
    trajectory = _trajectory(args.trajectory)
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
    _emit(args, {k: _clean(v) for k, v in summary.items()}, lines)
    if not sim.ok:
        print(f"cpptp replay: {sim.message}", file=sys.stderr)
    return EXIT_OK if sim.ok else EXIT_FAILED


def _cmd_show(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import normalised_motion

    robot = _robot_of(args)
    trajectory = _trajectory(args.trajectory)
    out = Path(args.output)
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise CliInputError(f"--output {args.output!r}: use a .png, .pdf or .svg file")
    if not out.parent.is_dir():
        raise CliInputError(f"--output {args.output!r}: folder {str(out.parent)!r} does not exist")
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
    fine = trajectory.resample(args.dt)
    for k in range(trajectory.n_dof):
        axes[0].plot(fine.t, fine.q[:, k], label=robot.joint_names[k])
    axes[0].set_ylabel("q [rad]")
    axes[0].legend(fontsize=7, ncol=3)
    normalised_motion(trajectory, robot, dt=args.dt, axes=axes[1:])
    fig.suptitle(f"{Path(args.trajectory).name}: t_e = {trajectory.duration:.4f} s")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    _emit(args, {"figure": str(out)}, [f"wrote {out}"])
    return EXIT_OK


# -- parser ------------------------------------------------------------------------
def _parser() -> argparse.ArgumentParser:
    # the task subcommands live in their own module, which imports this one's helpers
    from ._cli_tasks import _cmd_mpc, _cmd_task

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="machine-readable summary on stdout")
    common.add_argument("--quiet", action="store_true", help="print nothing but errors")

    robot = argparse.ArgumentParser(add_help=False)
    which = robot.add_mutually_exclusive_group(required=True)
    which.add_argument("--robot", metavar="NAME|URDF", help="a shipped robot (see `cpptp robots`) or a URDF file")
    which.add_argument("--task", metavar="TASK",
                       help="the robot of a task file, with its options (gears, rotor inertia, friction)")
    robot.add_argument("--tool-frame", default=None, help="tool frame of a URDF robot")

    parser = argparse.ArgumentParser(prog="cpptp", description=__doc__.split("\n\n")[0])
    from . import __version__

    parser.add_argument("--version", action="version", version=f"cpptp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def task_parser(written: str) -> argparse.ArgumentParser:
        task = argparse.ArgumentParser(add_help=False)
        task.add_argument("task", metavar="TASK", help="task file (TOML), e.g. examples/tasks/seed_arm.toml")
        task.add_argument("--out", default=None, metavar="DIR", help=f"write {written} here")
        task.add_argument("--period", type=_positive_float("--period"), default=1e-3,
                          help="sampling period of the written trajectories, s (a controller's period)")
        task.add_argument("--plot", action="store_true", help="also write figures under --out")
        return task

    methods = task_parser("the trajectories (CSV/JSON/NPZ), summary.json and comparison.csv")
    methods.add_argument("--grid", type=_grid("--grid"), default=None,
                         help="DP grid intervals of the motion handed out (task's dp.final_grid)")
    methods.add_argument("--search-grid", type=_grid("--search-grid"), default=None,
                         help="DP grid intervals of the PtP search (task's dp.grid)")
    for name, text in (("solve", "time-optimal DP along the task's initial path"),
                       ("ptp", "point to point by moving intermediate points (BOBYQA)"),
                       ("ocp", "direct optimal control, minimum time (CasADi + IPOPT)"),
                       ("compare", "every method of the task, as one table (seed 002, Table II)")):
        p = sub.add_parser(name, parents=[common, methods], help=text)
        if name == "ptp":
            p.add_argument("--multistart", action="store_true", help="several starts (task's ptp.starts)")
        if name == "ocp":
            p.add_argument("--hybrid", action="store_true", help="start from the PtP motion")
        p.set_defaults(run=_cmd_task)
    # The closed loop has no DP grid: --grid and --search-grid would be accepted and ignored.
    p = sub.add_parser("mpc", parents=[common, task_parser("the closed-loop trajectory (CSV/JSON/NPZ) "
                                                            "and summary.json")],
                       help="closed-loop NMPC from the task's start to its goal (seed 001, section 4)")
    p.set_defaults(run=_cmd_mpc)

    p = sub.add_parser("robots", parents=[common], help="the shipped robot models and their limits")
    p.set_defaults(run=_cmd_robots)

    p = sub.add_parser("audit", parents=[common, robot],
                       help="check a saved trajectory against a robot's limits at a fine time step")
    p.add_argument("trajectory", metavar="TRAJECTORY", help=".csv, .json or .npz file")
    p.add_argument("--dt", type=_positive_float("--dt"), default=None,
                   help="sampling period, s (default: the file's own samples; between them a "
                        "file is interpolated linearly, which is not the motion the solver made)")
    p.add_argument("--tolerance", type=_positive_float("--tolerance"), default=1e-6,
                   help="relative tolerance on each limit")
    p.set_defaults(run=_cmd_audit)

    p = sub.add_parser("replay", parents=[common, robot],
                       help="replay a saved trajectory's torques through forward dynamics")
    p.add_argument("trajectory", metavar="TRAJECTORY")
    p.add_argument("--dt", type=_positive_float("--dt"), default=1e-4, help="RK4 step, s")
    p.add_argument("--torque-hold", action="store_true", help="zero-order hold of the torque per step")
    p.set_defaults(run=_cmd_replay)

    p = sub.add_parser("show", parents=[common, robot],
                       help="plot a saved trajectory: positions, normalised speeds and torques")
    p.add_argument("trajectory", metavar="TRAJECTORY")
    p.add_argument("--output", "-o", required=True, help="figure file (.png, .pdf or .svg)")
    p.add_argument("--dt", type=_positive_float("--dt"), default=1e-3, help="sampling period, s")
    p.set_defaults(run=_cmd_show)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command; returns the exit code (see the module docstring)."""
    # Python hides a DeprecationWarning raised outside __main__, and the command's are
    # raised inside cpptp (an old key in a task file): show cpptp's own, once each.
    warnings.filterwarnings("default", message=".*is deprecated and will be removed in the next release",
                            category=DeprecationWarning)
    args = _parser().parse_args(argv)
    try:
        code = args.run(args)
        sys.stdout.flush()   # a closed stdout then fails here, not at interpreter exit
        return code
    except CpptpValueError as exc:
        print(f"cpptp {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except CpptpError as exc:
        print(f"cpptp {args.command}: failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except BrokenPipeError:
        # The reader of stdout went away (`cpptp robots | head`): stop quietly, as a
        # command killed by SIGPIPE does, and keep Python from a second error at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
