"""The ``cpptp`` parser and :func:`main`: arguments to a subcommand, its errors to exit codes.

argparse (standard library) parses the arguments: the command needs
subcommands, typed flags and usage errors with exit code 2, which it does
without another dependency.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
from collections.abc import Callable
from typing import NamedTuple, NoReturn

from ..errors import CpptpError, CpptpValueError
from ..interrupts import stop_on_interrupt
from ..trajectory_formats import TrajectoryFormat
from .mpc_command import run_mpc
from .output import EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_FAILED, EXIT_INTERRUPTED, CliInputError
from .output_folder import discard_staging
from .task_commands import run_methods
from .trajectory_commands import run_audit, run_export, run_replay, run_robots, run_show

__all__ = ["main", "parser", "run_command"]

#: How long an interrupted command waits for its work to stop by itself, s.
_STOP_GRACE = 0.5


class _Needs(NamedTuple):
    """A flag (``dest``, ``flag``) that acts only with another (``other_dest``, ``other``), and ``why``."""

    dest: str
    flag: str
    other_dest: str
    other: str
    why: str

    def check(self, args: argparse.Namespace) -> None:
        """Refuse ``args`` where the flag is given without the one it needs."""
        given = getattr(args, self.dest) not in (None, False)
        if given and getattr(args, self.other_dest) in (None, False):
            raise CliInputError(f"{self.flag} needs {self.other}: {self.why}")


#: The flags of the task subcommands that act on what is written under ``--out``.
_NEED_OUT = (_Needs("period", "--period", "out", "--out DIR", "it is the sampling period of the trajectories "
                    "written there"),
             _Needs("plot", "--plot", "out", "--out DIR", "the figures are written there"),
             _Needs("overwrite", "--overwrite", "out", "--out DIR", "it replaces the folder --out names"))
#: The DP grids of ``cpptp ocp``, which only its PtP guess (``--hybrid``) solves on.
_NEED_HYBRID = (_Needs("grid", "--grid", "hybrid", "--hybrid", "only the PtP motion of the hybrid OCP's guess "
                       "has a DP grid"),
                _Needs("search_grid", "--search-grid", "hybrid", "--hybrid", "only the PtP search of the hybrid "
                       "OCP's guess has a DP grid"))


def _positive_float(flag: str) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is not a number") from None
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} must be a finite number > 0")
        return value

    return parse


def _grid(flag: str) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} is not an integer") from None
        if not 2 <= value <= 10**6:
            raise argparse.ArgumentTypeError(f"{flag} = {text!r} must lie in [2, 1000000]")
        return value

    return parse


def _task_parent(written: str) -> argparse.ArgumentParser:
    """The arguments of every task subcommand: TASK, ``--out`` (writing ``written``), ``--period``, ``--plot``."""
    task = argparse.ArgumentParser(add_help=False)
    task.add_argument("task", metavar="TASK", help="task file (TOML), e.g. examples/tasks/seed_arm.toml")
    task.add_argument("--out", default=None, metavar="DIR", help=f"write {written} here")
    task.add_argument("--period", type=_positive_float("--period"), default=None,
                      help="sampling period of the trajectories written under --out, s (a controller's "
                           "period; default 1e-3)")
    task.add_argument("--plot", action="store_true",
                      help="also write figures and 3-D pages (HTML, for the browser) under --out")
    task.add_argument("--overwrite", action="store_true",
                      help="replace an --out folder that holds files, as a whole (else it is refused)")
    return task


def _add_task_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser],
                       common: argparse.ArgumentParser) -> None:
    """``solve``, ``ptp``, ``ocp``, ``compare`` and ``mpc``."""
    methods = _task_parent("the trajectories (CSV/JSON/NPZ), summary.json and comparison.csv")
    methods.add_argument("--grid", type=_grid("--grid"), default=None,
                         help="DP grid intervals of the motion handed out (task's dp.final_grid)")
    methods.add_argument("--no-replay", action="store_true",
                         help="skip the open-loop replay of each motion (its column is empty; the audit stays)")
    search = argparse.ArgumentParser(add_help=False)
    search.add_argument("--search-grid", type=_grid("--search-grid"), default=None,
                        help="DP grid intervals of the PtP search (task's dp.grid)")
    for name, text in (("solve", "time-optimal DP along the task's initial path"),
                       ("ptp", "point to point by moving intermediate points (BOBYQA)"),
                       ("ocp", "direct optimal control, minimum time (CasADi + IPOPT)"),
                       ("compare", "every method of the task, as one table (seed 002, Table II)")):
        # the straight path's DP has no search: --search-grid would be accepted and ignored
        parents = [common, methods] + ([] if name == "solve" else [search])
        p = sub.add_parser(name, parents=parents, help=text)
        p.set_defaults(run=run_methods, needs=_NEED_OUT, search_grid=None)
        if name == "ptp":
            p.add_argument("--multistart", action="store_true", help="several starts (task's ptp.starts)")
        if name == "ocp":
            p.add_argument("--hybrid", action="store_true", help="start from the PtP motion")
            p.set_defaults(needs=_NEED_OUT + _NEED_HYBRID)
    # The closed loop has no DP grid: --grid and --search-grid would be accepted and ignored.
    p = sub.add_parser("mpc", parents=[common, _task_parent("the closed-loop trajectory (CSV/JSON/NPZ) "
                                                            "and summary.json")],
                       help="closed-loop NMPC from the task's start to its goal (seed 001, section 4)")
    p.set_defaults(run=run_mpc, needs=_NEED_OUT)


#: ``--period`` of ``cpptp audit`` and ``show``.
_RATE_PERIOD_HELP = ("controller period, s, at which a robot's jerk and torque-rate limits are checked: a jump "
                     "of the acceleration or torque counts as jump / period (default: continuous time, where "
                     "every jump fails); with --task, the task's [limits.tool] are checked too")


def _add_trajectory_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser],
                             common: argparse.ArgumentParser) -> None:
    """``robots``, ``audit``, ``replay``, ``show`` and ``export``."""
    robot = _robot_parent(required=True)

    p = sub.add_parser("robots", parents=[common], help="the shipped robot models and their limits")
    p.set_defaults(run=run_robots, needs=())

    p = sub.add_parser("audit", parents=[common, robot],
                       help="check a saved trajectory against a robot's limits at a fine time step")
    p.add_argument("trajectory", metavar="TRAJECTORY", help=".csv, .json or .npz file")
    p.add_argument("--dt", type=_positive_float("--dt"), default=None,
                   help="sampling period, s (default: the file's own samples; between them a "
                        "file is interpolated linearly, which is not the motion the solver made)")
    p.add_argument("--tolerance", type=_positive_float("--tolerance"), default=1e-6,
                   help="relative tolerance on each limit")
    p.add_argument("--period", type=_positive_float("--period"), default=None,
                   help=_RATE_PERIOD_HELP)
    p.set_defaults(run=run_audit, needs=())

    p = sub.add_parser("replay", parents=[common, robot],
                       help="replay a saved trajectory's torques through forward dynamics")
    p.add_argument("trajectory", metavar="TRAJECTORY")
    p.add_argument("--dt", type=_positive_float("--dt"), default=1e-4, help="RK4 step, s")
    p.add_argument("--torque-hold", action="store_true", help="zero-order hold of the torque per step")
    p.set_defaults(run=run_replay, needs=())

    p = sub.add_parser("show", parents=[common, robot],
                       help="plot a saved trajectory (positions, normalised speeds and torques) and/or "
                            "write a 3-D page of it for the browser")
    p.add_argument("trajectory", metavar="TRAJECTORY")
    p.add_argument("--output", "-o", default=None, help="figure file (.png, .pdf or .svg)")
    p.add_argument("--html", default=None, metavar="PAGE.html",
                   help="a self-contained 3-D page of the motion (robot, obstacles, tool path, play/pause/scrub)")
    p.add_argument("--fps", type=_positive_float("--fps"), default=None,
                   help="frames per second of the --html page's animation (default 30, at most 240)")
    p.add_argument("--dt", type=_positive_float("--dt"), default=1e-3, help="sampling period of the figure, s")
    p.add_argument("--period", type=_positive_float("--period"), default=None,
                   help=_RATE_PERIOD_HELP + " (the figure's jerk and torque-rate panels)")
    p.set_defaults(run=run_show, needs=(_Needs("fps", "--fps", "html", "--html PAGE.html",
                                               "it is the frame rate of that page"),))

    p = sub.add_parser("export", parents=[common, _robot_parent(required=False)],
                       help="a saved motion at a controller's period, as CSV, JSON, NPZ or ROS JointTrajectory")
    p.add_argument("trajectory", metavar="MOTION", help=".csv, .json or .npz file")
    p.add_argument("--period", type=_positive_float("--period"), required=True,
                   help="sampling period, s (the controller's cycle): samples at k * period, the end "
                        "rounded up to a whole period and held at rest")
    p.add_argument("--format", choices=[f.value for f in TrajectoryFormat], required=True,
                   help="csv, json, npz (cpptp's files, joint names and units in them) or ros (the fields "
                        "of trajectory_msgs/JointTrajectory as JSON)")
    p.add_argument("--output", "-o", required=True, help="file to write (.csv, .json or .npz, as the format)")
    p.set_defaults(run=run_export, needs=())


def _robot_parent(required: bool) -> argparse.ArgumentParser:
    """``--robot NAME|URDF`` or ``--task TASK`` (one of them, ``required`` or not), and ``--tool-frame``."""
    robot = argparse.ArgumentParser(add_help=False)
    which = robot.add_mutually_exclusive_group(required=required)
    which.add_argument("--robot", metavar="NAME|URDF", help="a shipped robot (see `cpptp robots`) or a URDF file")
    which.add_argument("--task", metavar="TASK",
                       help="the robot of a task file, with its options (gears, rotor inertia, friction)")
    robot.add_argument("--tool-frame", default=None, help="tool frame of a URDF robot")
    return robot


def parser() -> argparse.ArgumentParser:
    """The parser of the ``cpptp`` command: every subcommand, its flags and the function that runs it."""
    from .. import __version__

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="machine-readable summary on stdout")
    common.add_argument("--quiet", action="store_true", help="print nothing but errors")
    top = argparse.ArgumentParser(prog="cpptp", description="The ``cpptp`` command.")
    top.add_argument("--version", action="version", version=f"cpptp {__version__}")
    sub = top.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_task_commands(sub, common)
    _add_trajectory_commands(sub, common)
    from .batch_command import add_batch_command

    add_batch_command(sub, common)
    return top


def _run(args: argparse.Namespace) -> int:
    """Run the subcommand of ``args``: its exit code, errors turned into theirs."""
    try:
        for need in args.needs:
            need.check(args)
        code: int = args.run(args)
        if sys.stdout is not None:    # None where the command started with stdout closed
            sys.stdout.flush()   # a reader that went away then fails here, not at interpreter exit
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


class _Work(threading.Thread):
    """The subcommand, run beside the main thread so that Ctrl-C is answered while it runs.

    CasADi builds its solvers, and Numba's kernels run, without reaching a
    line of Python for seconds; the main thread, waiting, answers SIGINT at
    once (both let other threads run).
    """

    def __init__(self, args: argparse.Namespace) -> None:
        super().__init__(name="cpptp-command", daemon=True)
        self.args = args
        self.code = EXIT_FAILED
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            self.code = _run(self.args)
        except BaseException as exc:      # handed to the main thread, which raises it there
            self.error = exc


def main(argv: list[str] | None = None) -> int:
    """Run the command on ``argv`` (default: ``sys.argv[1:]``); returns the exit code (see :mod:`cpptp.cli`).

    Ctrl-C stops it within a second (IPOPT at its next iteration, or the
    work left behind), with one line on stderr and exit code 130; nothing
    of an interrupted run is left under ``--out``.
    """
    args = parser().parse_args(argv)
    work = _Work(args)
    try:
        with stop_on_interrupt():
            work.start()
            while work.is_alive():
                work.join(0.1)
    except KeyboardInterrupt:
        work.join(_STOP_GRACE)       # most work stops by itself (cpptp.interrupts), staging removed
        discard_staging()            # the rest: what it staged goes now, and it writes no more
        where = f"; nothing was written under {args.out}" if getattr(args, "out", None) else ""
        if getattr(args, "resumable_out", False):     # a batch: its finished tasks stay, the next run resumes
            where = f"; {args.out} keeps the finished tasks' rows (the same command resumes)"
        print(f"cpptp {args.command}: interrupted{where}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if work.error is not None:
        raise work.error
    return work.code


def run_command() -> NoReturn:
    """The ``cpptp`` executable: :func:`main`, then exit with its code.

    An interrupted run ends the process at once: its work may still be
    running in C++ (a CasADi build), or have stopped holding solver objects
    that Python's shutdown would destroy half-way (CasADi then aborts).
    """
    code = main()
    if code == EXIT_INTERRUPTED or any(isinstance(t, _Work) and t.is_alive() for t in threading.enumerate()):
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
        os._exit(code)
    sys.exit(code)
