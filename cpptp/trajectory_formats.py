"""What a trajectory file says besides its samples: joint names, robot, period, units; ROS 2's layout.

cpptp's own files (CSV, JSON, NPZ; :mod:`cpptp.trajectory_files` reads and
writes them) name each column by its quantity, joint and unit, in the same
order in every format:

- CSV header ``t[s],q_<joint>[rad]…,qd_<joint>[rad/s]…,qdd_<joint>[rad/s^2]…,tau_<joint>[Nm]…``
  (``q0[rad]`` and so on where the trajectory has no joint names), then the
  rows, then one comment line per fact (``# robot = "ur5"``, values in JSON);
- JSON and NPZ fields ``joint_names``, ``robot``, ``period`` and ``units``
  beside the arrays.

The units are SI with angles in radians; a prismatic joint's values are in
m, m/s, m/s² and N although the column says rad and Nm (the files do not
know the joint types).  Files without these facts (written before them:
header ``t,q0,…``) still load, without joint names.

The ROS layout (:class:`TrajectoryFormat` ``ROS``) is the fields of ROS 2's
``trajectory_msgs/msg/JointTrajectory`` as plain JSON values, which
``rosidl_runtime_py.set_message_fields`` (or rosbridge) turns into the
message: no ROS package is needed to write or read it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from enum import Enum
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .errors import CpptpValueError
from .validation import finite_array

__all__ = ["TrajectoryFormat", "UNITS", "KEYS", "Metadata", "column_names", "parse_header",
           "uniform_period", "joint_trajectory", "from_joint_trajectory", "time_from_start",
           "check_joint_names", "PERIOD_TOLERANCE"]

#: The arrays of a trajectory, in file order.
KEYS = ("t", "q", "qd", "qdd", "tau")
#: The unit of each array, as the files write it (ASCII: ``rad/s^2``, not ``rad/s²``).
UNITS: Mapping[str, str] = {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "Nm"}
#: Largest gap of a sample time from ``k · period`` for the samples to count as uniform, s: half
#: a nanosecond, the resolution of a ROS time (``sec``, ``nanosec``), so that a ROS file's
#: times are as uniform as the motion it was written from.
PERIOD_TOLERANCE = 0.5e-9
#: Characters a joint name cannot hold in a CSV header: the separator, the unit's brackets,
#: the quote CSV readers strip, and line breaks.
_CSV_UNSAFE = re.compile(r'[,\[\]"\r\n]')
#: One column of the header: quantity, then ``_name`` or a 0-based index, then an optional unit.
_COLUMN = re.compile(r"^(?P<key>tau|qdd|qd|q)(?:_(?P<name>.+?)|(?P<index>\d+))(?:\[(?P<unit>[^\[\]]*)\])?$")
_TIME_COLUMN = re.compile(r"^t(?:\[(?P<unit>[^\[\]]*)\])?$")
_NS_PER_S = 10**9


class TrajectoryFormat(Enum):
    """The file formats of a trajectory: cpptp's CSV, JSON and NPZ, and ROS 2's JointTrajectory (JSON)."""

    CSV = "csv"
    JSON = "json"
    NPZ = "npz"
    ROS = "ros"

    @property
    def suffix(self) -> str:
        """The file name's suffix (``Trajectory.load`` reads a file by it): ``.json`` for ROS."""
        return ".json" if self is TrajectoryFormat.ROS else f".{self.value}"


class Metadata(NamedTuple):
    """What a file says about its samples besides them (each None where it does not say).

    Attributes
    ----------
    source : str
        Which solver produced the motion (``"file"`` where the file does not say).
    joint_names : tuple of str or None
        One name per joint.
    robot_name : str or None
        The robot's name.
    period : float or None
        The sampling period the file declares, s (checked against its times).
    """

    source: str = "file"
    joint_names: tuple[str, ...] | None = None
    robot_name: str | None = None
    period: float | None = None


def check_joint_names(value: object, n: int) -> tuple[str, ...] | None:
    """``joint_names`` as a tuple of ``n`` distinct non-empty strings, or None.

    Raises
    ------
    cpptp.errors.CpptpValueError
        Another count, a name that is not a non-empty string, or a repeated name.
    """
    if value is None:
        return None
    if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray):
        raise CpptpValueError(f"joint_names = {value!r} must be a sequence of {n} strings, one per joint")
    names = tuple(value)
    if len(names) != n:
        raise CpptpValueError(f"joint_names has {len(names)} names {list(names)}, the trajectory {n} joints")
    for k, name in enumerate(names):
        if not isinstance(name, str | np.str_) or not name:
            raise CpptpValueError(f"joint_names[{k}] = {name!r} must be a non-empty string")
    if len(set(names)) != n:
        twice = sorted({str(x) for x in names if names.count(x) > 1})
        raise CpptpValueError(f"joint_names must differ, {twice} appear more than once")
    return tuple(str(x) for x in names)


def column_names(n: int, joint_names: Sequence[str] | None) -> list[str]:
    """The CSV header's columns: ``t[s]``, then ``q_<name>[rad]`` … per quantity and joint.

    Raises
    ------
    cpptp.errors.CpptpValueError
        A joint name a CSV header cannot hold (a comma, bracket, quote or line
        break, or space at either end).
    """
    for k, name in enumerate(joint_names or ()):
        if _CSV_UNSAFE.search(name) or name != name.strip():
            raise CpptpValueError(f"joint_names[{k}] = {name!r} cannot be a CSV column name (no commas, "
                                  f"brackets, quotes, line breaks or outer spaces); write JSON or NPZ")
    labels = [f"_{name}" for name in joint_names] if joint_names is not None else [str(k) for k in range(n)]
    return [f"t[{UNITS['t']}]"] + [f"{key}{label}[{UNITS[key]}]" for key in KEYS[1:] for label in labels]


def parse_header(header: Sequence[str]) -> tuple[int, tuple[str, ...] | None]:
    """The joint count and names of a CSV header (``column_names``'s or the unnamed ``t,q0,…``).

    Raises
    ------
    ValueError
        With what is wrong: a column count that is not ``1 + 4 n``, a column out
        of order, a unit other than cpptp's, or joint names that differ
        between the quantities.
    """
    if len(header) < 5 or (len(header) - 1) % 4:
        raise ValueError(f"header has {len(header)} columns {list(header[:6])}...; expected 1 + 4 n: "
                         f"t, q_<joint>.., qd_<joint>.., qdd_<joint>.., tau_<joint>.. (or t, q0.., qd0.., ...)")
    n = (len(header) - 1) // 4
    time = _TIME_COLUMN.match(header[0])
    if time is None:
        raise ValueError(f"header column 0 is {header[0]!r}, expected 't[s]' (or 't')")
    _check_unit(0, header[0], "t", time["unit"])
    labels: list[list[str]] = []
    for block, key in enumerate(KEYS[1:]):
        row = []
        for k in range(n):
            column = 1 + block * n + k
            cell = _COLUMN.match(header[column])
            if cell is None or cell["key"] != key:
                raise ValueError(f"header column {column} is {header[column]!r}, expected {key}_<joint name>"
                                 f"[{UNITS[key]}] (joint {k} of {n}; or {key}{k})")
            if cell["index"] is not None and int(cell["index"]) != k:
                raise ValueError(f"header column {column} is {header[column]!r}, expected {key}{k}")
            _check_unit(column, header[column], key, cell["unit"])
            row.append(cell["name"] if cell["index"] is None else "")
        labels.append(row)
    named = [bool(x) for x in labels[0]]
    if any(row != labels[0] for row in labels):
        raise ValueError(f"header names the joints {labels[0]} for q but {next(r for r in labels if r != labels[0])} "
                         f"for another quantity; each quantity lists the same joints in the same order")
    if any(named) and not all(named):
        raise ValueError(f"header names some joints {labels[0]} and numbers others; name all or none")
    return n, tuple(labels[0]) if all(named) else None


def _check_unit(column: int, cell: str, key: str, unit: str | None) -> None:
    if unit is not None and unit != UNITS[key]:
        raise ValueError(f"header column {column} is {cell!r}: unit {unit!r}, but cpptp reads {key} in "
                         f"{UNITS[key]!r} (convert the file)")


def uniform_period(t: NDArray[np.float64]) -> float | None:
    """``t[1]`` where every ``t[k]`` lies within :data:`PERIOD_TOLERANCE` of ``k · t[1]``, else None, s."""
    step = float(t[1])
    gaps = np.abs(t - step * np.arange(t.size))
    return step if float(gaps.max()) <= PERIOD_TOLERANCE else None


def check_declared_period(declared: object, t: NDArray[np.float64]) -> float | None:
    """A file's declared ``period`` (a number, or None), which its times must follow.

    Raises
    ------
    ValueError
        A period that is not a positive number, or times that are not every period.
    """
    if declared is None:
        return None
    if isinstance(declared, bool) or not isinstance(declared, int | float | np.floating | np.integer):
        raise ValueError(f"period = {declared!r} must be a number of seconds or null")
    period = float(declared)
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f"period = {period!r} s must be finite and > 0")
    found = uniform_period(t)
    if found is None or abs(found - period) * max(t.size - 1, 1) > PERIOD_TOLERANCE:
        raise ValueError(f"declares period = {period!r} s, but its sample times are not every {period!r} s "
                         f"(t[1] = {float(t[1])!r} s, t[-1] = {float(t[-1])!r} s)")
    return period


def time_from_start(t: NDArray[np.float64]) -> list[dict[str, int]]:
    """ROS ``builtin_interfaces/Duration`` of each time ``t`` (s): ``{"sec", "nanosec"}``, to the nearest ns.

    ``nanosec`` lies in ``[0, 10⁹)``; ``sec · 10⁹ + nanosec`` is ``t · 10⁹`` rounded.
    """
    total = np.rint(np.asarray(t, dtype=float) * _NS_PER_S).astype(np.int64)
    sec, nanosec = np.divmod(total, _NS_PER_S)
    return [{"sec": int(s), "nanosec": int(ns)} for s, ns in zip(sec, nanosec)]


def joint_trajectory(joint_names: Sequence[str], t: NDArray[np.float64], q: NDArray[np.float64],
                     qd: NDArray[np.float64], qdd: NDArray[np.float64], tau: NDArray[np.float64]) -> dict[str, Any]:
    """The fields of a ROS 2 ``trajectory_msgs/msg/JointTrajectory`` as JSON values.

    ``header`` is left empty (stamp 0, ``frame_id ""``: a joint trajectory
    needs no frame; a stamp of 0 tells a ROS 2 controller to start at once);
    each point has ``positions``, ``velocities``, ``accelerations`` and
    ``effort`` (rad, rad/s, rad/s², Nm) and ``time_from_start``.
    """
    stamps = time_from_start(t)
    points = [{"positions": q[k].tolist(), "velocities": qd[k].tolist(), "accelerations": qdd[k].tolist(),
               "effort": tau[k].tolist(), "time_from_start": stamps[k]} for k in range(t.size)]
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": list(joint_names), "points": points}


def is_joint_trajectory(doc: Mapping[str, Any]) -> bool:
    """Whether a JSON object is in the ROS layout (``joint_names`` and ``points``, no ``t``)."""
    return "points" in doc and "joint_names" in doc and "t" not in doc


def from_joint_trajectory(doc: Mapping[str, Any]) -> tuple[list[NDArray[np.float64]], tuple[str, ...]]:
    """The arrays ``[t, q, qd, qdd, tau]`` and joint names of a ROS JointTrajectory's fields.

    Raises
    ------
    ValueError
        A field missing or of the wrong kind, naming the point and the field;
        cpptp needs all four of positions, velocities, accelerations and
        effort at every point (ROS allows them empty).
    """
    names, points = doc["joint_names"], doc["points"]
    if not isinstance(names, list) or not all(isinstance(x, str) for x in names):
        raise ValueError(f"joint_names must be a list of strings, got {str(names)[:60]}")
    if not isinstance(points, list) or len(points) < 2:
        raise ValueError(f"points must be a list of at least 2 points, got {str(points)[:60]}")
    n = len(names)
    fields = ("positions", "velocities", "accelerations", "effort")
    columns: dict[str, list[Any]] = {f: [] for f in fields}
    times = []
    for i, point in enumerate(points):
        if not isinstance(point, dict):
            raise ValueError(f"points[{i}] is a {type(point).__name__}, not an object")
        for f in fields:
            row = point.get(f)
            if not isinstance(row, list) or len(row) != n:
                size = len(row) if isinstance(row, list) else type(row).__name__
                raise ValueError(f"points[{i}].{f} has {size} values, expected {n} (one per joint of "
                                 f"joint_names): cpptp needs positions, velocities, accelerations and effort")
            columns[f].append(row)
        stamp = point.get("time_from_start")
        if (not isinstance(stamp, dict) or not all(isinstance(stamp.get(k), int) and not isinstance(stamp.get(k), bool)
                                                    for k in ("sec", "nanosec"))):
            raise ValueError(f"points[{i}].time_from_start = {str(stamp)[:60]} must be {{'sec': int, 'nanosec': int}}")
        if not 0 <= stamp["nanosec"] < _NS_PER_S:
            raise ValueError(f"points[{i}].time_from_start.nanosec = {stamp['nanosec']} must lie in [0, 1e9)")
        # one correctly rounded division: the nearest double to the time the point states
        times.append((stamp["sec"] * _NS_PER_S + stamp["nanosec"]) / _NS_PER_S)
    arrays = [np.asarray(times, dtype=float)]
    arrays += [finite_array(f"points[].{f}", columns[f], (len(points), n)) for f in fields]
    return arrays, tuple(names)
