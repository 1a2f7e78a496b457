"""The ``cpptp mpc`` subcommand: the closed-loop NMPC of a task file, from its start to its goal.

The controller plans on the task's robot; the plant is the task's robot with
the ``[mpc.plant]`` overrides (model error).  The summary carries the closed
loop's protocol fields (``status``, ``message``, ``duration``, ``cost``,
``timing``) and what the loop measured (end error, solver times, fallbacks,
the 1 ms audit of the plant's motion, energy); with ``--out`` the plant's
trajectory is written as CSV, JSON and NPZ sampled every ``--period`` s,
beside ``summary.json``.
"""

from __future__ import annotations

import sys
from argparse import Namespace
from typing import TYPE_CHECKING, Any

import numpy as np

from .arguments import task_of
from .files import DEFAULT_PERIOD, motion_files, plot_motions
from .output import EXIT_FAILED, EXIT_OK, emit, joint_label
from .output_folder import OutputFolder

if TYPE_CHECKING:
    from ..mpc import ClosedLoopResult
    from ..robots import Robot
    from ..tasks import Task

__all__ = ["run_mpc"]


def _closed_loop(task: Task, progress: bool) -> tuple[ClosedLoopResult, Robot]:
    """The closed loop of ``task``'s ``[mpc]`` settings; returns the run and its plant."""
    from .. import mpc
    from ..tasks import MPCSolver, build_plant, build_robot, goal_q, start_q

    settings = task.mpc
    model, plant = build_robot(task), build_plant(task)
    solver = {MPCSolver.IPOPT: mpc.Ipopt, MPCSolver.SQP: mpc.SQP,
              MPCSolver.REAL_TIME_ITERATION: mpc.RealTimeIteration}[settings["solver"]]()
    controller = mpc.NMPC(model, horizon=settings["horizon"], intervals=settings["intervals"],
                          target=goal_q(task, model), solver=solver, speed_margin=settings["speed_margin"])
    run = mpc.simulate_closed_loop(controller, plant, start_q(task, model), duration=settings["duration"],
                                   period=settings["period"], noise_std=settings["noise_std"],
                                   seed=settings["seed"], progress=progress)
    return run, plant


def _summary(task: Task, run: ClosedLoopResult) -> dict[str, Any]:
    """The JSON summary of the closed loop ``run`` of ``task`` (``files`` still empty)."""
    settings, timing = task.mpc, run.timing
    audit, trajectory = run.audit, run.trajectory
    assert audit is not None and trajectory is not None    # a run with a motion, audited at audit_dt's default
    return {"task": task.name, "ok": bool(run.ok), "status": run.status.value, "message": run.message,
            "duration": float(run.duration), "cost": float(run.cost),
            "timing": {"build": timing.build, "setup": timing.setup, "solve": timing.solve, "total": timing.total},
            "solver": settings["solver"].value, "steps": int(run.u.shape[0]), "final_error": run.final_error(),
            "max_error_last_second": float(run.max_error_after(max(settings["duration"] - 1.0, 0.0))),
            "median_solve_time": float(np.median(run.solve_time)), "max_solve_time": float(np.max(run.solve_time)),
            "fallbacks": int(run.fallbacks), "audit_ok": bool(audit.ok),
            "audit_worst": float(audit.worst_ratio), "energy": float(trajectory.energy()), "files": []}


def _write_outputs(args: Namespace, folder: OutputFolder, task: Task, run: ClosedLoopResult, plant: Robot,
                   summary: dict[str, Any]) -> None:
    """The plant's motion, its figure (``--plot``) and ``summary.json`` under ``--out``; lists them in ``files``."""
    period = DEFAULT_PERIOD if args.period is None else args.period
    trajectory = run.trajectory
    assert trajectory is not None                  # run_mpc writes a run with a motion
    files = motion_files(trajectory, f"{task.name}_mpc", period)
    if args.plot:
        # no tool limits: cpptp mpc refuses a task that sets them (run_mpc)
        files += plot_motions(plant, {"mpc": trajectory}, task.name, None, period)
    summary["files"] = folder.publish(files, {k: v for k, v in summary.items() if k != "files"})


def _lines(task: Task, run: ClosedLoopResult, plant: Robot, summary: dict[str, Any]) -> list[str]:
    """The text of ``cpptp mpc``: the status, the steps and solver times, the errors, the audit and energy."""
    settings, audit = task.mpc, run.audit
    assert audit is not None                       # audited at audit_dt's default
    verdict = ("every limit holds" if audit.ok else
               f"LIMIT EXCEEDED, {audit.worst().limit} of joint {joint_label(plant, audit.worst().joint)} "
               f"by {100 * (audit.worst_ratio - 1):.2f} %")
    return [f"{task.name}: closed loop {summary['status']} ({run.message})",
            f"  {summary['steps']} steps of {settings['period']:g} s with {settings['solver'].value}, "
            f"{summary['fallbacks']} fallbacks; solve time median {1e3 * summary['median_solve_time']:.2f} ms, "
            f"max {1e3 * summary['max_solve_time']:.2f} ms",
            f"  end error {summary['final_error']:.3e} (largest |x − target| over the states), "
            f"over the last second {summary['max_error_last_second']:.3e}",
            f"  audit at 1 ms: {verdict}; energy {summary['energy']:.1f} J"]


def run_mpc(args: Namespace) -> int:
    """``cpptp mpc TASK``: exit 1 where the closed loop did not succeed."""
    task = task_of(args.task)
    if task.tool_limits:
        from ..tasks import TaskFileError

        raise TaskFileError(f"{task.source}: [limits.tool] is set, and the NMPC of cpptp mpc does not know the "
                            f"tool limits; run cpptp solve, ptp or compare on it")
    if task.scene is not None:
        from ..tasks import TaskFileError

        raise TaskFileError(f"{task.source}: the task has [[obstacles]] (or [scene]), and the NMPC of cpptp mpc "
                            f"does not avoid them; run cpptp solve or compare on it")
    folder = None if args.out is None else OutputFolder(args.out, args.overwrite)   # refused before the work
    progress = not (args.quiet or args.json) and sys.stderr.isatty()
    run, plant = _closed_loop(task, progress)
    if run.trajectory is None:   # the plant diverged in the first step: no motion to audit or write
        print(f"cpptp mpc: the closed loop did not succeed ({run.status.value}): {run.message}", file=sys.stderr)
        return EXIT_FAILED
    summary = _summary(task, run)   # run.audit: the plant's motion at 1 ms, what LIMITS_EXCEEDED says
    if folder is not None:
        _write_outputs(args, folder, task, run, plant, summary)
    emit(args, summary, _lines(task, run, plant, summary))
    if not run.ok:
        print(f"cpptp mpc: the closed loop did not succeed ({summary['status']}): {run.message}", file=sys.stderr)
    return EXIT_OK if run.ok else EXIT_FAILED
