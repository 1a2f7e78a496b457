"""The table of a comparison: one :class:`ComparisonRow` per method, as Markdown, CSV and JSON.

:func:`cpptp.compare.compare` runs the methods and fills it.  The rows speak
the result protocol's names (``status``, ``message``, ``duration``,
``cost``, ``timing``, ``solver_status``) and add what the comparison
measured.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Union, cast

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..result import Timing
from ..status import Status
from ..tasks import ComparisonMethod
from ..trajectory_files import FilePath, atomic_write
from .path_record import PathRecord

if TYPE_CHECKING:
    from ..cp import CPResult, SectionsResult
    from ..ocp import OCPResult
    from ..ptp import PtPResult
    from ..result import MultiStartResult
    from ..robots import Robot
    from ..trajectory import Trajectory

    #: What one method of a comparison returns.
    MethodResult = Union[CPResult, SectionsResult, PtPResult, MultiStartResult, OCPResult]

__all__ = ["ComparisonRow", "Comparison", "COLUMNS"]

#: The fields of :class:`Timing`, in its order.
_TIMING_FIELDS = ("build", "setup", "solve", "total")


@checked_keywords
@dataclass(frozen=True, eq=False)
class ComparisonRow:
    """One method on one task: its result, its figures in the result protocol's names, and what compare measured.

    Times in s, energies in J (eq. 8) and Nm² s.

    Attributes
    ----------
    task : str
    method : ComparisonMethod
    status : cpptp.Status
        The result's ``status`` (``Status.FAILED`` where the method raised; ``message``
        then holds the exception).  The files hold its ``value``.
    ok : bool
        Whether the method ended with a motion (its status ok and a trajectory).
    solver_status : str or None
        The underlying solver's own status, as the result's ``solver_status`` gives it: the OCP's
        IPOPT outcome, a PtP search's NLopt return code (``""`` where NLopt did not run); None
        where the result has none (DP, multi-start).
    duration : float
        Duration of the motion handed out, s (nan without one).
    search_duration : float
        PtP: duration on the search grid; DP: the same as ``duration``; OCP: nan.
    cost : float
        The method's objective: DP/PtP eq. 6, OCP its problem's cost.
    energy : float
        ``∫ Σ |τ_k q̇_k| dt`` (docs/theory.md eq. 8), J.
    control_energy : float
        ``∫ τᵀ τ dt``, Nm² s.
    robot_time : float
        Building the task's robot model (the same in every row; 0 where
        :func:`cpptp.compare.compare` was given the robot).
    timing : cpptp.Timing or None
        The result's own ``timing`` (None where the method raised): ``build``
        a reusable model of the problem (OCP: the CasADi NLP and IPOPT's
        solver objects; 0 for DP and PtP), ``setup`` this solve's preparation
        (DP: the projection onto the path; PtP: the initial path's DP; OCP:
        the initial guess), ``solve`` (DP: the dynamic programme; PtP: the
        search and the re-solve; OCP: IPOPT with its restarts and the replays
        between nodes), ``total`` the whole call.
    guess_time : float
        ``timing.total`` of the method whose motion is this row's initial
        guess (hybrid and time–energy OCP rows), 0 elsewhere.
    end_to_end_time : float
        ``robot_time + timing.total + guess_time`` (``timing.total`` also holds
        the checks of the arguments and the result's assembly, for the OCP the
        sampling of its trajectory, so it exceeds the sum of the three parts).
    solves : int
        DP solves (PtP: all runs), 0 for the OCP.
    iterations : int
        IPOPT iterations, 0 for DP/PtP.
    audit_worst : float
        Largest ``|value| / limit`` over every limit at 1 ms.
    replay_error : float
        ``max_k |q_sim,k(t_e) − q_k(t_e)|`` of the open-loop replay, rad.
    clearance : float
        On a task with a scene: the smallest signed distance between any link
        and any obstacle, m (negative: they overlap by that much), proved
        along the row's motion by its audit at 1 ms, or along the path the
        DP refused (``constraint_violated``) where there is no motion; nan
        without a scene, or without either.
    message : str
        The result's message, and what the audit or the replay found where they did not pass.
    path : PathRecord or None
        The path of a DP or PtP row's motion (its optimised intermediate points), enough to
        rebuild it; None for the OCP's free motion.
    result : CPResult, SectionsResult, PtPResult, MultiStartResult, OCPResult or None
        The solver's own result (None where the method raised, or in a table read from a file).
    """

    task: str
    method: ComparisonMethod
    status: Status
    ok: bool
    solver_status: str | None
    duration: float
    search_duration: float
    cost: float
    energy: float
    control_energy: float
    robot_time: float
    timing: Timing | None
    guess_time: float
    end_to_end_time: float
    solves: int
    iterations: int
    audit_worst: float
    replay_error: float
    message: str
    path: PathRecord | None = None
    clearance: float = float("nan")
    result: MethodResult | None = field(default=None, repr=False)

    @property
    def trajectory(self) -> Trajectory | None:
        """The motion of :attr:`result` (a multi-start's: its best run's), None without one."""
        return None if self.result is None else self.result.trajectory

    def to_dict(self) -> dict[str, Any]:
        """The row as JSON values: enums by their value, ``timing`` and ``path`` nested, nan as None.

        :attr:`result` is not written.
        """
        return {"task": self.task, "method": self.method.value, "status": self.status.value, "ok": self.ok,
                "solver_status": self.solver_status, "duration": _number(self.duration),
                "search_duration": _number(self.search_duration), "cost": _number(self.cost),
                "energy": _number(self.energy), "control_energy": _number(self.control_energy),
                "robot_time": _number(self.robot_time),
                "timing": None if self.timing is None else {k: getattr(self.timing, k) for k in _TIMING_FIELDS},
                "guess_time": _number(self.guess_time), "end_to_end_time": _number(self.end_to_end_time),
                "solves": self.solves, "iterations": self.iterations, "audit_worst": _number(self.audit_worst),
                "replay_error": _number(self.replay_error), "clearance": _number(self.clearance),
                "message": self.message,
                "path": None if self.path is None else self.path.to_dict()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ComparisonRow:
        """The row :meth:`to_dict` wrote (None numbers as nan; no :attr:`result`)."""
        floats = ("duration", "search_duration", "cost", "energy", "control_energy", "robot_time", "guess_time",
                  "end_to_end_time", "audit_worst", "replay_error", "clearance")
        data = {"clearance": None, **data}     # a row written before the clearance column
        timing, path = data["timing"], data["path"]
        return cls(task=data["task"], method=ComparisonMethod(data["method"]), status=Status(data["status"]),
                   ok=bool(data["ok"]), solver_status=data["solver_status"],
                   **cast("dict[str, Any]", {k: math.nan if data[k] is None else float(data[k]) for k in floats}),
                   timing=None if timing is None else Timing(**{k: timing[k] for k in _TIMING_FIELDS}),
                   solves=int(data["solves"]), iterations=int(data["iterations"]), message=data["message"],
                   path=None if path is None else PathRecord.from_dict(path))

    def columns(self) -> dict[str, Any]:
        """The row as one line of the CSV table: ``{column: value}`` over :data:`COLUMNS`."""
        flat = self.to_dict()
        timing = flat.pop("timing") or {}
        flat.update({f"timing.{k}": timing.get(k) for k in _TIMING_FIELDS})
        return {k: flat[k] for k in COLUMNS}


#: The columns of the CSV table: the scalar fields of :class:`ComparisonRow`, ``timing``
#: flattened to ``timing.build`` … ``timing.total`` (the path is in the JSON only).
COLUMNS = ("task", "method", "status", "ok", "solver_status", "duration", "search_duration", "cost", "energy",
           "control_energy", "robot_time", *(f"timing.{k}" for k in _TIMING_FIELDS), "guess_time",
           "end_to_end_time", "solves", "iterations", "audit_worst", "replay_error", "clearance", "message")

_HEADER = ("method", "status", "duration [s]", "search duration [s]", "energy [J]", "control energy [Nm²s]",
           "robot [s]", "build [s]", "setup [s]", "solve [s]", "guess [s]", "end to end [s]", "DP solves",
           "IPOPT it", "audit 1 ms", "replay end [rad]", "clearance [m]")


def _number(value: float) -> float | None:
    """``value``, or None where it is not finite (JSON has no nan)."""
    return value if math.isfinite(value) else None


def _fmt(value: float | None, spec: str) -> str:
    """``value`` formatted by ``spec``, or a dash where it is None or a non-finite float."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return format(value, spec)


def _cells(r: ComparisonRow) -> list[str]:
    """The Markdown cells of row ``r``, in the order of the header."""
    timing = r.timing
    parts = [None, None, None] if timing is None else [timing.build, timing.setup, timing.solve]
    return [r.method.value, r.status.value, _fmt(r.duration, ".5f"), _fmt(r.search_duration, ".5f"), _fmt(r.energy, ".1f"),
            _fmt(r.control_energy, ".4g"), _fmt(r.robot_time, ".3f"), *(_fmt(p, ".3f") for p in parts),
            _fmt(r.guess_time, ".3f"), _fmt(r.end_to_end_time, ".3f"), str(r.solves), str(r.iterations),
            _fmt(r.audit_worst, ".6f"), _fmt(r.replay_error, ".1e"), _fmt(r.clearance, ".4f")]


@checked_keywords
@dataclass(frozen=True, eq=False)
class Comparison:
    """The rows of one task, with the results behind them.

    Attributes
    ----------
    task : str
    rows : list of ComparisonRow
        One per method, in the order run; each holds its solver result (not serialised).
    robot : Robot or None
        The robot the task was run on (not serialised).
    """

    task: str
    rows: list[ComparisonRow]
    robot: Robot | None = field(default=None, repr=False)

    def row(self, method: ComparisonMethod) -> ComparisonRow:
        """The row of ``method``; raises :class:`cpptp.CpptpValueError` if the table has none."""
        for r in self.rows:
            if r.method is method:
                return r
        raise CpptpValueError(f"no row for method {method!r}; rows: {[r.method.value for r in self.rows]}")

    def to_markdown(self) -> str:
        """The table as Markdown, one line per row, non-finite numbers as a dash."""
        lines = ["| " + " | ".join(_HEADER) + " |", "|" + "---|" * len(_HEADER)]
        lines += ["| " + " | ".join(_cells(r)) + " |" for r in self.rows]
        return "\n".join(lines)

    def __str__(self) -> str:
        return f"{self.task}\n\n{self.to_markdown()}"

    def to_dict(self) -> dict[str, Any]:
        """``{"task": ..., "rows": [ComparisonRow.to_dict(), ...]}``: what :meth:`to_json` writes."""
        return {"task": self.task, "rows": [r.to_dict() for r in self.rows]}

    def to_csv(self, path: FilePath) -> None:
        """One line per row, the :data:`COLUMNS` (written atomically)."""
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=COLUMNS)
        writer.writeheader()
        for r in self.rows:
            writer.writerow(r.columns())
        atomic_write(path, lambda f: f.write(buf.getvalue().encode("utf-8")))

    def to_json(self, path: FilePath) -> None:
        """:meth:`to_dict` as JSON (non-finite numbers as null; written atomically)."""
        text = json.dumps(self.to_dict(), indent=1, allow_nan=False)
        atomic_write(path, lambda f: f.write(text.encode("utf-8")))

    @classmethod
    def load_json(cls, path: FilePath) -> Comparison:
        """The rows written by :meth:`to_json` (without the solver results)."""
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        try:
            return cls(doc["task"], [ComparisonRow.from_dict(d) for d in doc["rows"]])
        except (KeyError, TypeError, ValueError) as exc:
            raise CpptpValueError(f"{path}: not a comparison written by Comparison.to_json ({exc!r})") from exc
