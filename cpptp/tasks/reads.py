"""The keys a task file may have and checked reads of them (:class:`TaskReader`).

Every failure raises :class:`~cpptp.tasks.TaskFileError` naming the file, the
key (``path.lower``) and the value.
"""

from __future__ import annotations

import enum
import math
from typing import Any, NamedTuple, NoReturn, TypeVar, cast

import numpy as np
from numpy.typing import NDArray

from .path_table import PATH_KEYS
from .task import TaskFileError

_E = TypeVar("_E", bound=enum.Enum)


#: The limits of ``[limits.tool]`` and their units (the fields of :class:`cpptp.cp.ToolLimits`).
TOOL_LIMIT_UNITS = {"max_speed": "m/s", "max_acceleration": "m/s²", "max_angular_speed": "rad/s"}
TASK_KEYS = {
    "": {"name", "description", "robot", "start", "goal", "path", "dp", "ptp", "ocp", "methods", "mpc", "limits",
         "obstacles", "scene"},
    "robot": {"name", "urdf", "tool_frame", "options", "limits"},
    "start": {"q", "pose", "q_guess"},
    "goal": {"q", "pose", "q_guess"},
    "path": set(PATH_KEYS),
    "dp": {"grid", "final_grid", "levels"},
    "ptp": {"max_evaluations", "relative_tolerance", "starts", "seed"},
    "ocp": {"transcription", "N", "degree", "scheme", "integrator", "effort", "options"},
    "methods": {"run", "energy_weight"},
    "limits": {"tool"},
    "limits.tool": {"frame", *TOOL_LIMIT_UNITS},
    "mpc": {"horizon", "intervals", "period", "duration", "noise_std", "seed", "solver", "plant", "speed_margin"},
}


class ScalarKey(NamedTuple):
    """One scalar key of a task file: where it is, its type, its default and its smallest value."""

    section: str
    key: str
    kind: type
    default: int | float | None
    minimum: int | float


class TaskReader:
    """Checked reads from the mapping of a task file; every failure names the file, the key and the value."""

    def __init__(self, data: dict[str, Any], source: str) -> None:
        self.data, self.source = data, source

    def fail(self, key: str, value: object, why: str) -> NoReturn:
        """Raise the :class:`TaskFileError` of ``key = value``, saying ``why`` it is refused."""
        raise TaskFileError(f"{self.source}: {key} = {value!r} {why}")

    def table(self, key: str) -> dict[str, Any]:
        """The table ``[key]`` (``""``: the top level), empty where absent, after refusing unknown keys."""
        value = self.data.get(key, {}) if key else self.data
        if not isinstance(value, dict):
            self.fail(key, value, "must be a table")
        unknown = sorted(set(value) - TASK_KEYS[key])
        if unknown:
            where = f"[{key}]" if key else "the top level"
            raise TaskFileError(f"{self.source}: unknown key {(key + '.' if key else '') + unknown[0]!r} "
                                f"in {where}; allowed: {sorted(TASK_KEYS[key])}")
        return value

    def get(self, section: str, key: str, kind: type | str, default: Any = None, required: bool = False,
            minimum: float | None = None) -> Any:
        """``section.key`` checked as ``kind`` (int, float, str, dict, "vector", "bound"), else ``default``."""
        table = self.table(section)
        full = f"{section}.{key}" if section else key
        if key not in table:
            if required:
                raise TaskFileError(f"{self.source}: {full} is required")
            return default
        value = table[key]
        if kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                self.fail(full, value, "must be an integer")
        elif kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                self.fail(full, value, "must be a finite number")
            value = float(value)
        elif kind is str:
            if not isinstance(value, str):
                self.fail(full, value, "must be a string")
        elif kind == "vector":
            value = self.vector(full, value)
        elif kind == "bound":
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                value = self.vector(full, [value])[0]
            else:
                value = self.vector(full, value)
        elif kind is dict and not isinstance(value, dict):
            self.fail(full, value, "must be a table")
        if minimum is not None and value < minimum:
            self.fail(full, value, f"must be >= {minimum}")
        return value

    def scalar(self, spec: ScalarKey) -> Any:
        """The value of the scalar key ``spec`` describes, its default where absent."""
        return self.get(spec.section, spec.key, spec.kind, spec.default, minimum=spec.minimum)

    def vector(self, key: str, value: object, rows: bool = False) -> NDArray[np.float64]:
        """``value`` as a finite float array: a list of numbers, or with ``rows`` a list of equal rows."""
        ok = isinstance(value, list) and value and all(
            (isinstance(v, list) and v and all(is_number(x) for x in v)) if rows else is_number(v)
            for v in value)
        if not ok:
            self.fail(key, value, "must be a list of lists of numbers" if rows else "must be a list of numbers")
        if rows and len({len(row) for row in cast("list[list[Any]]", value)}) > 1:
            self.fail(key, value, "must have rows of equal length")
        arr = np.array(value, dtype=float)
        if not np.isfinite(arr).all():
            self.fail(key, value, "must be finite")
        if rows and arr.ndim != 2:
            self.fail(key, value, "must have rows of equal length")
        return arr

    def enum(self, section: str, key: str, cls: type[_E], default: _E) -> _E:
        """The member of ``cls`` that ``section.key`` names, else ``default``."""
        raw = self.get(section, key, str, None)
        return default if raw is None else self.member(f"{section}.{key}", raw, cls)

    def member(self, key: str, raw: object, cls: type[_E]) -> _E:
        """The member of ``cls`` whose value is ``raw``; ``key`` names it in the message."""
        try:
            return cls(raw)
        except ValueError:
            self.fail(key, raw, f"is not one of {[m.value for m in cls]}")


def is_number(x: object) -> bool:
    """A TOML integer or float (not a bool)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool)
