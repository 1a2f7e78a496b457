"""The ``cpptp`` subcommands on task files: ``solve``, ``ptp``, ``ocp``, ``compare``, ``mpc``.

Run through :func:`cpptp.cli.main`; the parser, the exit codes and the
helpers shared with the subcommands on saved trajectories are in
:mod:`cpptp.cli`.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from .cli import EXIT_FAILED, EXIT_OK, CliInputError, _clean, _emit, _joint


def _task_methods(args):
    from .tasks import ComparisonMethod

    if args.command == "solve":
        return (ComparisonMethod.DP_STRAIGHT,)
    if args.command == "ptp":
        return (ComparisonMethod.PTP_MULTISTART,) if args.multistart else (ComparisonMethod.PTP,)
    if args.command == "ocp":
        return (ComparisonMethod.OCP_HYBRID,) if args.hybrid else (ComparisonMethod.OCP,)
    return None     # compare: the task's own list


def _load_task(args):
    import dataclasses

    from .tasks import load_task

    if not Path(args.task).is_file():
        raise CliInputError(f"TASK {args.task!r}: no such task file")
    task = load_task(args.task)
    changes = {}
    if getattr(args, "grid", None) is not None:
        changes["final_grid"] = args.grid
    if getattr(args, "search_grid", None) is not None:
        changes["grid"] = args.search_grid
    return dataclasses.replace(task, **changes) if changes else task


def _check_out(args) -> None:
    """Refuse a ``--out`` that cannot become a folder before any work is done."""
    if args.out is None:
        return
    path = Path(args.out)
    while not path.exists() and path != path.parent:
        path = path.parent
    if path.exists() and not path.is_dir():
        raise CliInputError(f"--out {args.out!r}: {str(path)!r} is a file, not a folder")


def _out_dir(args) -> Path:
    """The ``--out`` folder, made if missing; a path that is a file (or cannot be made) is bad input."""
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise CliInputError(f"--out {args.out!r} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliInputError(f"--out {args.out!r}: cannot make the folder: {exc.strerror}") from None
    return out


def _write_outputs(args, comparison) -> list[str]:
    """Trajectories, rows and figures under ``--out``; returns the files written.

    Every file is sampled and its name checked before the first is written, so
    that a bad name or period stops the command with nothing written.
    """
    out = _out_dir(args)
    files = [(out / "summary.json", comparison.to_json), (out / "comparison.csv", comparison.to_csv)]
    motions = {}
    for row in comparison.rows:
        trajectory = row.trajectory
        if trajectory is None:
            continue
        method = row.method.value
        motions[method] = trajectory
        sampled = trajectory.resample(args.period)
        stem = out / f"{comparison.task}_{method}"
        files += [(stem.with_suffix(".csv"), sampled.to_csv), (stem.with_suffix(".json"), sampled.to_json),
                  (stem.with_suffix(".npz"), sampled.to_npz)]
    _check_targets([path for path, _ in files])
    for path, write in files:
        write(path)
    written = [str(path) for path, _ in files]
    if args.plot and motions:
        written += _plot_motions(comparison.robot, motions, out, comparison.task)
    return written


def _check_targets(paths) -> None:
    """Refuse, before anything is written, a target name taken by something that is not a file."""
    for path in paths:
        if path.exists() and not path.is_file():
            raise CliInputError(f"--out: {str(path)!r} exists and is not a file; nothing was written")


def _plot_motions(robot, motions: dict, out: Path, task: str) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import normalised_motion

    written = []
    for method, trajectory in motions.items():
        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        normalised_motion(trajectory, robot, axes=axes)
        fig.suptitle(f"{task}, {method}: t_e = {trajectory.duration:.4f} s")
        fig.tight_layout()
        path = out / f"{task}_{method}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(str(path))
    return written


def _cmd_task(args) -> int:
    from .compare import compare

    task = _load_task(args)
    _check_out(args)
    # tqdm bars on stderr, only where a person watches it
    progress = not (args.quiet or args.json) and sys.stderr.isatty()
    comparison = compare(task, methods=_task_methods(args), progress=progress)
    written = _write_outputs(args, comparison) if args.out is not None else []
    failed = [r for r in comparison.rows if not r.ok]
    summary = {"task": comparison.task, "ok": not failed, "files": written, "rows": comparison.to_dict()["rows"]}
    lines = [str(comparison)] + ([f"wrote {len(written)} files under {args.out}"] if written else [])
    _emit(args, summary, lines)
    for row in failed:
        print(f"cpptp {args.command}: {row.method.value} did not succeed ({row.status}): {row.message}",
              file=sys.stderr)
    return EXIT_FAILED if failed else EXIT_OK


def _cmd_mpc(args) -> int:
    from . import mpc
    from .tasks import MPCSolver, build_plant, build_robot, goal_q, start_q
    from .trajectory_files import atomic_write

    task = _load_task(args)
    _check_out(args)
    settings = task.mpc
    model, plant = build_robot(task), build_plant(task)
    solver = {MPCSolver.IPOPT: mpc.Ipopt, MPCSolver.SQP: mpc.SQP,
              MPCSolver.REAL_TIME_ITERATION: mpc.RealTimeIteration}[settings["solver"]]()
    controller = mpc.NMPC(model, horizon=settings["horizon"], intervals=settings["intervals"],
                          target=goal_q(task, model), solver=solver, speed_margin=settings["speed_margin"])
    progress = not (args.quiet or args.json) and sys.stderr.isatty()
    run = mpc.simulate_closed_loop(controller, plant, start_q(task, model), duration=settings["duration"],
                                   period=settings["period"], noise_std=settings["noise_std"],
                                   seed=settings["seed"], progress=progress)
    trajectory = run.trajectory
    if trajectory is None:   # the plant diverged in the first step: no motion to audit or write
        print(f"cpptp mpc: the closed loop did not succeed ({run.status.name.lower()}): {run.message}",
              file=sys.stderr)
        return EXIT_FAILED
    audit = run.audit           # the plant's motion audited at 1 ms: what LIMITS_EXCEEDED says
    fallbacks = int(run.fallbacks)
    ok = bool(run.ok)
    summary = {"task": task.name, "ok": ok, "status": run.status.name.lower(),
               "message": run.message, "solver": settings["solver"].value, "steps": int(run.u.shape[0]),
               "final_error": run.final_error(),
               "max_error_last_second": float(run.max_error_after(max(settings["duration"] - 1.0, 0.0))),
               "median_solve_time": float(np.median(run.solve_time)), "max_solve_time": float(np.max(run.solve_time)),
               "fallbacks": fallbacks, "audit_ok": bool(audit.ok), "audit_worst": float(audit.worst_ratio),
               "energy": float(trajectory.energy()), "files": []}
    if args.out is not None:
        out = _out_dir(args)
        sampled = trajectory.resample(args.period)
        stem = out / f"{task.name}_mpc"
        files = [(stem.with_suffix(".csv"), sampled.to_csv), (stem.with_suffix(".json"), sampled.to_json),
                 (stem.with_suffix(".npz"), sampled.to_npz)]
        _check_targets([path for path, _ in files] + [out / "summary.json"])
        for path, write in files:
            write(path)
            summary["files"].append(str(path))
        if args.plot:
            summary["files"] += _plot_motions(plant, {"mpc": trajectory}, out, task.name)
        summary["files"].append(str(out / "summary.json"))
        text = json.dumps({k: _clean(v) for k, v in summary.items()}, indent=2, allow_nan=False)
        atomic_write(out / "summary.json", lambda f: f.write(text.encode()))
    lines = [f"{task.name}: closed loop {summary['status']} ({run.message})",
             f"  {summary['steps']} steps of {settings['period']:g} s with {settings['solver'].value}, "
             f"{fallbacks} fallbacks; solve time median {1e3 * summary['median_solve_time']:.2f} ms, "
             f"max {1e3 * summary['max_solve_time']:.2f} ms",
             f"  end error {summary['final_error']:.3e} (largest |x − target| over the states), "
             f"over the last second {summary['max_error_last_second']:.3e}",
             f"  audit at 1 ms: " + ("every limit holds" if audit.ok else
                                     f"LIMIT EXCEEDED, {audit.worst().limit} of joint "
                                     f"{_joint(plant, audit.worst().joint)} by {100 * (audit.worst_ratio - 1):.2f} %")
             + f"; energy {summary['energy']:.1f} J"]
    _emit(args, summary, lines)
    if not run.ok:
        print(f"cpptp mpc: the closed loop did not succeed ({summary['status']}): {run.message}", file=sys.stderr)
    return EXIT_OK if ok else EXIT_FAILED
