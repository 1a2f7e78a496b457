"""The ``cpptp`` command.

Subcommands on task files (``examples/tasks/*.toml``, see :mod:`cpptp.tasks`):

    cpptp solve TASK      time-optimal DP along the task's initial (straight) path
    cpptp ptp TASK        point to point by moving intermediate points (--multistart)
    cpptp ocp TASK        direct optimal control, minimum time (--hybrid: from the PtP motion)
    cpptp compare TASK    every method the task names, as one table (seed 002, Table II)
    cpptp mpc TASK        closed-loop NMPC from start to goal ([mpc]: plant, noise, solver)
    cpptp batch TASK_OR_DIR... --out DIR   many tasks (or --random N), serially or on Dask
                          (--workers N, --scheduler ADDRESS), their rows in one resumable table

each with ``--json`` and ``--quiet``, and ``--out DIR``: the trajectories as
CSV/JSON/NPZ sampled every ``--period`` seconds (default 1 ms), the rows as
``summary.json`` (with the manifest of the files) and ``comparison.csv``,
figures with ``--plot``, all moved into place at once
(:mod:`~cpptp.cli.output_folder`; an ``--out`` that holds files is refused
without ``--overwrite``); ``--period``, ``--plot`` and ``--overwrite``
without ``--out`` are bad input.  ``solve``,
``ptp``, ``ocp`` and ``compare`` take ``--grid`` (the DP grid of the motion
handed out), ``ptp``, ``ocp`` and ``compare`` ``--search-grid`` (the PtP
search's); ``ocp`` takes either only with ``--hybrid``.  Their ``--json``
rows and ``summary.json`` speak the result protocol's names (``status``,
``solver_status``, ``message``, ``duration``, ``cost``, ``timing`` with
``build``, ``setup``, ``solve``, ``total``) and carry, for a DP or PtP row,
the path that rebuilds its motion (:class:`cpptp.compare.PathRecord`).

Subcommands on saved trajectories and shipped robots:

    cpptp robots [--json]
    cpptp audit TRAJECTORY --robot NAME|URDF [--tool-frame F] [--dt S] [--json]   (default: at the file's samples)
    cpptp replay TRAJECTORY --robot NAME|URDF [--dt S] [--torque-hold] [--json]
    cpptp show TRAJECTORY --robot NAME|URDF --output FIGURE.png
    cpptp export MOTION --period P --format csv|json|npz|ros [--robot NAME|URDF] --output FILE

Exit codes: 0 success, 1 a limit is exceeded or a problem is infeasible or not
solved (the message says where and why), 2 bad input (the message names the
flag or key and the value); 130 when stopped by Ctrl-C (within a second,
nothing written under ``--out``); 141 when the reader of stdout closes it
early (``cpptp robots | head``), as for a command stopped by SIGPIPE.

The package, from the bottom up: :mod:`~cpptp.cli.output` (exit codes, the
input error, printing), :mod:`~cpptp.cli.arguments` (the robot, trajectory
and task an argument names), :mod:`~cpptp.cli.output_folder` (the ``--out``
folder: staged, moved into place, its manifest) and :mod:`~cpptp.cli.files`
(the files a run writes there); the subcommands in :mod:`~cpptp.cli.trajectory_commands`,
:mod:`~cpptp.cli.task_commands`, :mod:`~cpptp.cli.mpc_command` and :mod:`~cpptp.cli.batch_command`; the
parser and :func:`main` in :mod:`~cpptp.cli.main`.
"""

from __future__ import annotations

from .main import main, run_command

__all__ = ["main", "run_command"]
