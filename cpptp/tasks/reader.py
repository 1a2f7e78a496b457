"""Reading a :class:`~cpptp.tasks.Task` from a TOML file (:func:`load_task`) or its mapping (:func:`parse_task`).

Every key is checked: an unknown key, a wrong type or a bad value raises
:class:`~cpptp.tasks.TaskFileError` naming the key (``path.lower``), the
value and the file.  :mod:`cpptp.tasks` describes the format.
"""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path as FsPath
from typing import Any

from ..keywords import checked_keywords
from ..memory import grid_guard, memory_guard
from ..trajectory_files import FilePath
from .path_table import check_path_methods, path_fields
from .reads import TASK_KEYS, TOOL_LIMIT_UNITS, ScalarKey, TaskReader, is_number
from .scene_tables import scene_fields
from .task import (DEFAULT_METHODS, MPC_DEFAULTS, ComparisonMethod, MPCSolver, Task, TaskFileError,
                   Transcription)

if sys.version_info >= (3, 11):
    import tomllib
else:   # pragma: no cover - the conditional dependency of pyproject.toml
    import tomli as tomllib

__all__ = ["parse_task", "load_task", "TASK_NAME", "TASK_FILE_IPOPT_OPTIONS"]

#: The methods a task with ``[limits.tool]`` runs: the OCP does not know the tool limits.
TOOL_LIMITED_METHODS = frozenset({ComparisonMethod.DP_INITIAL, ComparisonMethod.PTP, ComparisonMethod.PTP_MULTISTART,
                                  ComparisonMethod.PTP_TIME_ENERGY})

#: The keys of ``[robot.limits]``: keywords of ``load`` / ``from_urdf`` (``"none"``: off).
ROBOT_LIMIT_KEYS = ("max_joint_jerk", "max_torque_rate")


#: What a task's ``name`` may be: a plain file-name stem (the command names its files
#: ``<name>_<method>.csv`` etc. under ``--out``), so that no name reaches outside that folder.
TASK_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,99}")

#: The IPOPT options a task file's ``[ocp] options.ipopt`` may set: numbers and choices of the
#: algorithm only.  Left out on purpose: every option that names a file or a library
#: (``output_file``, ``option_file_name``, ``hsllib``, ``pardisolib``, ...) and the choices that
#: make IPOPT load one (``linear_solver``, ``linear_system_scaling``).  A task file is data
#: that people exchange; the Python API (``cpptp.ocp.SolverOptions(ipopt=...)``) takes any option.
TASK_FILE_IPOPT_OPTIONS = frozenset({
    "tol", "acceptable_tol", "acceptable_iter", "acceptable_constr_viol_tol", "acceptable_dual_inf_tol",
    "acceptable_compl_inf_tol", "acceptable_obj_change_tol", "constr_viol_tol", "dual_inf_tol",
    "compl_inf_tol", "max_iter", "max_cpu_time", "max_wall_time", "mu_strategy", "mu_oracle", "mu_init",
    "mu_min", "mu_max", "bound_push", "bound_frac", "bound_relax_factor", "slack_bound_push",
    "slack_bound_frac", "nlp_scaling_method", "nlp_scaling_max_gradient", "obj_scaling_factor",
    "hessian_approximation", "limited_memory_max_history", "limited_memory_update_type",
    "warm_start_init_point", "warm_start_bound_push", "warm_start_bound_frac",
    "warm_start_mult_bound_push", "warm_start_slack_bound_push", "warm_start_slack_bound_frac",
    "print_level", "sb", "fixed_variable_treatment", "alpha_for_y", "recalc_y", "max_soc",
    "watchdog_shortened_iter_trigger", "expect_infeasible_problem", "start_with_resto",
    "required_infeasibility_reduction", "adaptive_mu_globalization", "honor_original_bounds",
})


#: Task fields that are one scalar key each, with the file's defaults.  The grids are
#: ``ptp.SEARCH_GRID`` and ``ptp.FINAL_GRID``, written out so that reading a task loads no solver;
#: the budget of 150 DP solves is the one of docs/ptp.md's example.
_SCALAR_FIELDS = {
    # the ends and at least one point between them to move
    "points": ScalarKey("path", "points", int, 4, 3),
    "grid": ScalarKey("dp", "grid", int, 300, 2),
    "final_grid": ScalarKey("dp", "final_grid", int, 1000, 2),
    "levels": ScalarKey("dp", "levels", int, None, 2),
    "max_evaluations": ScalarKey("ptp", "max_evaluations", int, 150, 1),
    # a relative tolerance must be > 0; 1e-12 is a floor far below what NLopt can resolve in a DP cost
    "relative_tolerance": ScalarKey("ptp", "relative_tolerance", float, 1e-4, 1e-12),
    "starts": ScalarKey("ptp", "starts", int, 8, 0),
    "seed": ScalarKey("ptp", "seed", int, 0, 0),
    "ocp_intervals": ScalarKey("ocp", "N", int, 100, 1),
}
#: The least memory any transcription takes per OCP interval, bytes: one joint, collocation of
#: degree 1 (``cpptp.ocp.transcription.COLLOCATION_BYTES_PER_POINT``, written out so that reading
#: a task loads no solver; tests/test_task_sizes.py checks they agree).
OCP_INTERVAL_FLOOR_BYTES = 15_000
#: The least memory a closed-loop run keeps per step, bytes: one joint, no audit
#: (``cpptp.mpc.closed_loop.STEP_RECORD_BYTES + STEP_RECORD_BYTES_PER_JOINT``, likewise).
MPC_STEP_FLOOR_BYTES = 224
#: Smallest accepted horizon, period and duration, s: they must be > 0 and TOML has no open bound.
_SHORTEST_TIME = 1e-9
#: The scalar keys of ``[mpc]`` (key, type, smallest value); the defaults are :data:`MPC_DEFAULTS`.
_MPC_SCALARS = (("horizon", float, _SHORTEST_TIME), ("period", float, _SHORTEST_TIME),
                ("duration", float, _SHORTEST_TIME), ("noise_std", float, 0.0), ("intervals", int, 1),
                ("seed", int, 0), ("speed_margin", float, 0.0))


def _endpoint(r: TaskReader, which: str) -> dict[str, list[float]]:
    """``[start]`` or ``[goal]`` (``which``): ``{"q": ...}`` or ``{"pose": ..., "q_guess": ...}``, as lists."""
    table = r.table(which)
    if "q" in table:
        if set(table) - {"q"}:
            raise TaskFileError(f"{r.source}: [{which}] gives q; pose and q_guess are for a pose target")
        return {"q": r.get(which, "q", "vector").tolist()}
    if "pose" not in table or "q_guess" not in table:
        raise TaskFileError(f"{r.source}: [{which}] needs q (joint angles) or pose and q_guess, got "
                            f"keys {sorted(table)}")
    return {"pose": r.get(which, "pose", "vector").tolist(), "q_guess": r.get(which, "q_guess", "vector").tolist()}


@checked_keywords
def parse_task(data: dict[str, Any], source: str = "<mapping>") -> Task:
    """A :class:`Task` from the mapping a TOML file parses to (``source``: the file, for the messages)."""
    r = TaskReader(data, source)
    r.table("")
    tool_limits = _tool_limits(r)     # before methods.run, which it restricts
    path = path_fields(r)
    methods = _method_fields(r)
    methods["methods"] = check_path_methods(source, path["space"], methods["methods"],
                                            given="run" in r.table("methods"))
    return Task(name=_task_name(r), description=r.get("", "description", str, ""),
                source=source, **_robot_fields(r), start=_endpoint(r, "start"), goal=_endpoint(r, "goal"),
                **path, **_scalar_fields(r), **methods, **_ocp_fields(r), mpc=_mpc_settings(r),
                tool_limits=tool_limits, **scene_fields(r.data, source))


def _robot_fields(r: TaskReader) -> dict[str, Any]:
    """The Task fields of ``[robot]``: a shipped name or a URDF (relative to the task file) with its tool frame."""
    robot = r.table("robot")
    name = r.get("robot", "name", str)
    urdf = r.get("robot", "urdf", str)
    if (name is None) == (urdf is None):
        raise TaskFileError(f"{r.source}: [robot] needs exactly one of name or urdf, got {sorted(robot)}")
    tool_frame = r.get("robot", "tool_frame", str)
    urdf_path = None
    if urdf is not None:
        urdf_path = FsPath(urdf)
        if not urdf_path.is_absolute() and r.source != "<mapping>":
            urdf_path = FsPath(r.source).parent / urdf_path
        if tool_frame is None:
            raise TaskFileError(f"{r.source}: robot.tool_frame is required with robot.urdf = {urdf!r}")
    return dict(robot_name=name, urdf=urdf_path, tool_frame=tool_frame, robot_options=_robot_options(r))


def _robot_options(r: TaskReader) -> dict[str, Any]:
    """``robot.options`` with the keys of ``[robot.limits]`` (:data:`ROBOT_LIMIT_KEYS`) added.

    A limit is a number, a list of numbers (one per joint) or ``"none"`` (off);
    its value is checked where the robot is built.
    """
    options = dict(r.get("robot", "options", dict, {}))
    limits = r.get("robot", "limits", dict, {})
    unknown = sorted(set(limits) - set(ROBOT_LIMIT_KEYS))
    if unknown:
        raise TaskFileError(f"{r.source}: unknown key 'robot.limits.{unknown[0]}' in [robot.limits]; "
                            f"allowed: {list(ROBOT_LIMIT_KEYS)}")
    for key, value in limits.items():
        full = f"robot.limits.{key}"
        if key in options:
            raise TaskFileError(f"{r.source}: {full} and robot.options.{key} are both set; give it once")
        numbers = value if isinstance(value, list) else [value]
        if value != "none" and not (numbers and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                    for v in numbers)):
            r.fail(full, value, 'must be a number, a list of numbers (one per joint) or "none" (no limit)')
        options[key] = value
    return options


def _method_fields(r: TaskReader) -> dict[str, Any]:
    """The Task fields of ``[methods]``: the methods to run and ``k_E`` (required by the time–energy rows)."""
    names = r.table("methods").get("run")
    if names is None:
        # with tool limits the default drops the OCP rows, which would not hold them
        methods = tuple(m for m in DEFAULT_METHODS if m in TOOL_LIMITED_METHODS or "tool" not in r.table("limits"))
    else:
        if not isinstance(names, list) or not names or not all(isinstance(m, str) for m in names):
            r.fail("methods.run", names, "must be a list of method names")
        methods = tuple(r.member("methods.run", m, ComparisonMethod) for m in names)
        if "tool" in r.table("limits"):
            refused = [m.value for m in methods if m not in TOOL_LIMITED_METHODS]
            if refused:
                r.fail("methods.run", names, f"names {refused}, which do not hold [limits.tool] (the OCP does "
                       f"not know the tool limits); run {sorted(m.value for m in TOOL_LIMITED_METHODS)}")
    energy_weight = r.get("methods", "energy_weight", float, None, minimum=0.0)
    time_energy = {ComparisonMethod.PTP_TIME_ENERGY, ComparisonMethod.OCP_TIME_ENERGY} & set(methods)
    if time_energy and energy_weight is None:
        raise TaskFileError(f"{r.source}: methods.run asks for {sorted(m.value for m in time_energy)}: "
                            "methods.energy_weight (k_E) is required")
    return dict(methods=methods, energy_weight=energy_weight)


def _scalar_fields(r: TaskReader) -> dict[str, Any]:
    """The scalar keys of :data:`_SCALAR_FIELDS`; a DP grid no machine could hold is refused here, naming its key."""
    values = {name: r.scalar(spec) for name, spec in _SCALAR_FIELDS.items()}
    for name in ("grid", "final_grid"):
        # one joint: the least memory a grid point can take, so only grids too large for any robot go
        grid_guard(values[name], 1, name=f"{r.source}: dp.{name}", error=TaskFileError)
    memory_guard(f"{r.source}: ocp.N", values["ocp_intervals"], float(values["ocp_intervals"]),
                 OCP_INTERVAL_FLOOR_BYTES, "OCP intervals (at least this on one joint)", error=TaskFileError)
    return values


def _task_name(r: TaskReader) -> str:
    """``name``, a plain file-name stem (:data:`TASK_NAME`): no folder, no dot, no absolute path."""
    name: str = r.get("", "name", str, required=True)
    if not TASK_NAME.fullmatch(name):
        r.fail("name", name, "must be a plain name (letters, digits, '_' and '-', at most 100, starting with a "
                             "letter or digit): the command names its files after it under --out")
    return name


def _checked_ipopt(r: TaskReader, options: dict[str, Any]) -> dict[str, Any]:
    """``[ocp] options`` with its ``ipopt`` table limited to :data:`TASK_FILE_IPOPT_OPTIONS`."""
    ipopt = options.get("ipopt")
    if ipopt is None:
        return options
    if not isinstance(ipopt, dict):
        r.fail("ocp.options.ipopt", ipopt, "must be a table of IPOPT options")
    for key, value in ipopt.items():
        bare = key.removeprefix("ipopt.")
        if bare not in TASK_FILE_IPOPT_OPTIONS:
            r.fail(f"ocp.options.ipopt.{key}", value,
                   "is not an option a task file may set (options that name files or load libraries are "
                   "refused; pass them through cpptp.ocp.SolverOptions(ipopt=...) in Python); allowed: "
                   + ", ".join(sorted(TASK_FILE_IPOPT_OPTIONS)))
        if isinstance(value, (dict, list)):
            r.fail(f"ocp.options.ipopt.{key}", value, "must be a number or a string")
        # IPOPT's own registry decides the value (a type, a range, its strings) before any solve;
        # imported here, so that a task without IPOPT options is read without loading CasADi
        from ..ocp.ipopt_options import ipopt_option_refusal

        why = ipopt_option_refusal(key, value)
        if why is not None:
            r.fail(f"ocp.options.ipopt.{key}", value, why)
    return options


def _ocp_fields(r: TaskReader) -> dict[str, Any]:
    """The Task fields of ``[ocp]`` but ``N``: the transcription, its settings and IPOPT's options."""
    settings = {}
    for key, kind in (("degree", int), ("scheme", str), ("integrator", str), ("effort", float)):
        value = r.get("ocp", key, kind)
        if value is not None:
            settings[key] = value
    return dict(transcription=r.enum("ocp", "transcription", Transcription, Transcription.COLLOCATION),
                ocp_settings=settings, ocp_options=_checked_ipopt(r, dict(r.get("ocp", "options", dict, {}))))


def _tool_limits(r: TaskReader) -> dict[str, Any]:
    """``[limits.tool]``: ``frame`` (a string) and the limits of :data:`TOOL_LIMIT_UNITS` (numbers > 0)."""
    tool = r.table("limits").get("tool", {})
    if not isinstance(tool, dict):
        r.fail("limits.tool", tool, "must be a table")
    unknown = sorted(set(tool) - TASK_KEYS["limits.tool"])
    if unknown:
        raise TaskFileError(f"{r.source}: unknown key 'limits.tool.{unknown[0]}' in [limits.tool]; "
                            f"allowed: {sorted(TASK_KEYS['limits.tool'])}")
    values: dict[str, Any] = {}
    if "frame" in tool:
        if not isinstance(tool["frame"], str) or not tool["frame"]:
            r.fail("limits.tool.frame", tool["frame"], "must be the name of a frame of the robot")
        values["frame"] = tool["frame"]
    for key, unit in TOOL_LIMIT_UNITS.items():
        if key in tool:
            value = tool[key]
            if not is_number(value) or not math.isfinite(value) or value <= 0 or value > 1e100:
                r.fail(f"limits.tool.{key}", value, f"must be a finite number > 0 ({unit})")
            values[key] = float(value)
    if "tool" in r.table("limits") and not set(values) & set(TOOL_LIMIT_UNITS):
        raise TaskFileError(f"{r.source}: [limits.tool] sets no limit; give one of {sorted(TOOL_LIMIT_UNITS)}")
    return values


def _mpc_settings(r: TaskReader) -> dict[str, Any]:
    """The ``[mpc]`` settings, :data:`MPC_DEFAULTS` where the file gives none."""
    mpc = dict(MPC_DEFAULTS)
    for key, kind, minimum in _MPC_SCALARS:
        value = r.get("mpc", key, kind, None, minimum=minimum)
        if value is not None:
            mpc[key] = value
    mpc["solver"] = r.enum("mpc", "solver", MPCSolver, MPC_DEFAULTS["solver"])
    mpc["plant"] = dict(r.get("mpc", "plant", dict, {}))
    if mpc["period"] > mpc["horizon"]:
        r.fail("mpc.period", mpc["period"], f"must not exceed mpc.horizon = {mpc['horizon']!r}")
    memory_guard(f"{r.source}: mpc.duration", mpc["duration"], max(mpc["duration"] / mpc["period"], 1.0),
                 MPC_STEP_FLOOR_BYTES, f"steps of mpc.period = {mpc['period']!r} s (at least this on one joint)",
                 error=TaskFileError)
    # the horizon's shooting intervals: as many as an OCP's at least
    memory_guard(f"{r.source}: mpc.intervals", mpc["intervals"], float(mpc["intervals"]), OCP_INTERVAL_FLOOR_BYTES,
                 "shooting intervals (at least this on one joint)", error=TaskFileError)
    return mpc


@checked_keywords
def load_task(path: FilePath) -> Task:
    """Read a task from a TOML file.

    Raises
    ------
    TaskFileError
        For a file that is not valid TOML, an unknown key, or a bad value; the
        message names the file, the key and the value.
    """
    path = FsPath(path)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise TaskFileError(f"task file {str(path)!r} cannot be read: {exc}") from exc
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise TaskFileError(f"{path}: not a valid TOML file: {exc}") from exc
    return parse_task(data, str(path))
