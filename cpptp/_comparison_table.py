"""The table of a comparison: one :class:`ComparisonRow` per method, as Markdown, CSV and JSON.

Re-exported by :mod:`cpptp.compare`, which runs the methods and fills it.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from dataclasses import dataclass

import numpy as np

from .errors import CpptpValueError
from .result import warn_deprecated
from .tasks import ComparisonMethod


@dataclass(frozen=True)
class ComparisonRow:
    """One method on one task.  Times in s, energies in J (eq. 8) and Nm² s.

    The build, set-up and solve times are the fields of the method's own
    :class:`cpptp.Timing` (docs/results.md), so that the table and the
    protocol say the same; ``robot_time`` and ``guess_time`` are the
    comparison's own.

    Attributes
    ----------
    task, method : str
    status : str
        The method's own status (``ok``/``converged``/``solved``/...).
    ok : bool
    t_e : float
        Duration of the motion handed out, s.
    t_e_search : float
        PtP: duration on the search grid; DP: the same as ``t_e``; OCP: nan.
    cost : float
        The method's objective: DP/PtP eq. 6, OCP its problem's cost.
    energy : float
        ``∫ Σ |τ_k q̇_k| dt`` (docs/theory.md eq. 8), J.
    control_energy : float
        ``∫ τᵀ τ dt``, Nm² s.
    robot_time : float
        Building the task's robot model (the same in every row; 0 where
        :func:`cpptp.compare.compare` was given the robot).
    build_time : float
        ``timing.build``: a reusable model of the problem (OCP: the CasADi NLP
        and IPOPT's solver objects); 0 for DP and PtP.
    setup_time : float
        ``timing.setup``: this solve's preparation (DP: the projection onto
        the path; PtP: the initial path's DP; OCP: the initial guess).
    solve_time : float
        ``timing.solve``: DP: the dynamic programme; PtP: the search and the
        re-solve; OCP: IPOPT with its restarts and the replays between nodes.
    guess_time : float
        ``timing.total`` of the method whose motion is this row's initial
        guess (hybrid and time–energy OCP rows), 0 elsewhere.
    total_time : float
        ``robot_time + timing.total + guess_time``: end to end (``timing.total``
        also holds the checks of the arguments and the result's assembly, for
        the OCP the sampling of its trajectory, so it exceeds the sum of the
        three parts).
    solves : int
        DP solves (PtP: all runs), 0 for the OCP.
    iterations : int
        IPOPT iterations, 0 for DP/PtP.
    audit_worst : float
        Largest ``|value| / limit`` over every limit at 1 ms.
    replay_error : float
        ``max_k |q_sim,k(t_e) − q_k(t_e)|`` of the open-loop replay, rad.
    message : str
    """

    task: str
    method: str
    status: str
    ok: bool
    t_e: float
    t_e_search: float
    cost: float
    energy: float
    control_energy: float
    robot_time: float
    build_time: float
    setup_time: float
    solve_time: float
    guess_time: float
    total_time: float
    solves: int
    iterations: int
    audit_worst: float
    replay_error: float
    message: str


COLUMNS = tuple(f.name for f in dataclasses.fields(ComparisonRow))
_HEADER = ("method", "status", "t_e [s]", "t_e search [s]", "energy [J]", "control energy [Nm²s]",
           "robot [s]", "build [s]", "set-up [s]", "solve [s]", "guess [s]", "total [s]", "DP solves", "IPOPT it",
           "audit 1 ms", "replay end [rad]")


def _fmt(value, spec: str) -> str:
    """``value`` formatted by ``spec``, or a dash where it is a non-finite float."""
    if isinstance(value, float) and not np.isfinite(value):
        return "—"
    return format(value, spec)


@dataclass(frozen=True, eq=False)
class Comparison:
    """The rows of one task, with the motions behind them.

    Attributes
    ----------
    task : str
    rows : list of ComparisonRow
    results : dict
        ComparisonMethod value → the solver's own result object (not serialised).
    robot : Robot or None
        The robot the task was run on (not serialised).
    """

    task: str
    rows: list
    results: dict = dataclasses.field(default_factory=dict, repr=False)
    robot: object = dataclasses.field(default=None, repr=False)

    def row(self, method) -> ComparisonRow:
        """The row of ``method`` (a :class:`ComparisonMethod` or its value); raises if the table has none."""
        key = method.value if isinstance(method, ComparisonMethod) else str(method)
        for r in self.rows:
            if r.method == key:
                return r
        raise CpptpValueError(f"no row for method {key!r}; rows: {[r.method for r in self.rows]}")

    def to_markdown(self) -> str:
        """The table as Markdown, one line per row, non-finite numbers as a dash."""
        lines = ["| " + " | ".join(_HEADER) + " |", "|" + "---|" * len(_HEADER)]
        for r in self.rows:
            cells = [r.method, r.status, _fmt(r.t_e, ".5f"), _fmt(r.t_e_search, ".5f"), _fmt(r.energy, ".1f"),
                     _fmt(r.control_energy, ".4g"), _fmt(r.robot_time, ".3f"), _fmt(r.build_time, ".3f"),
                     _fmt(r.setup_time, ".3f"),
                     _fmt(r.solve_time, ".3f"), _fmt(r.guess_time, ".3f"), _fmt(r.total_time, ".3f"),
                     str(r.solves), str(r.iterations), _fmt(r.audit_worst, ".6f"), _fmt(r.replay_error, ".1e")]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines)

    def __str__(self) -> str:
        return f"{self.task}\n\n{self.to_markdown()}"

    def to_dicts(self) -> list:
        """One ``{column: value}`` dict per row."""
        return [dataclasses.asdict(r) for r in self.rows]

    def to_csv(self, path) -> None:
        """One line per row, the columns of :class:`ComparisonRow` (written atomically)."""
        from .trajectory import _atomic_write

        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=COLUMNS)
        writer.writeheader()
        for d in self.to_dicts():
            writer.writerow(d)
        _atomic_write(path, lambda f: f.write(buf.getvalue().encode("utf-8")))

    def to_json(self, path) -> None:
        """``{"task": ..., "rows": [...]}`` (non-finite numbers as null; written atomically)."""
        from .trajectory import _atomic_write

        def clean(v):
            """``v``, or None for a non-finite float (JSON has no nan)."""
            return None if isinstance(v, float) and not np.isfinite(v) else v

        doc = {"task": self.task, "rows": [{k: clean(v) for k, v in d.items()} for d in self.to_dicts()]}
        _atomic_write(path, lambda f: f.write(json.dumps(doc, indent=1).encode("utf-8")))

    @classmethod
    def load_json(cls, path) -> "Comparison":
        """The rows written by :meth:`to_json` (without the solver results).

        A file of the previous release (no ``robot_time``: its ``build_time``
        was the robot's, its ``setup_time`` the OCP's build and set-up
        together, its DP and PtP ``solve_time`` the whole call) loads with a
        ``DeprecationWarning``: ``robot_time``, ``guess_time`` and
        ``total_time`` as written, the three parts NaN, since they cannot be
        told apart.
        """
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        try:
            types = {f.name: f.type for f in dataclasses.fields(ComparisonRow)}
            rows = []
            for d in doc["rows"]:
                if "robot_time" not in d:
                    d = _previous_release_row(d, path)
                vals = {k: (float("nan") if d[k] is None and types[k] == "float" else d[k]) for k in COLUMNS}
                rows.append(ComparisonRow(**vals))
        except (KeyError, TypeError) as exc:
            raise CpptpValueError(f"{path}: not a comparison written by Comparison.to_json ({exc!r})") from exc
        return cls(doc["task"], rows)


def _previous_release_row(d: dict, path) -> dict:
    """A row of the previous release's JSON in today's columns (see :meth:`Comparison.load_json`)."""
    warn_deprecated(f"{path}: a comparison without robot_time (its build_time was the robot's, its "
                    "setup_time the OCP's build and set-up)",
                    "a comparison written again by this release; the build, set-up and solve times load as NaN",
                    stacklevel=4)
    return dict(d, robot_time=d["build_time"], build_time=None, setup_time=None, solve_time=None)
