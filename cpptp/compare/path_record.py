"""What rebuilds a comparison row's path and its DP motion: :class:`PathRecord`.

A PtP row's motion is the DP along the path through its optimised
intermediate points; the record keeps those points with everything the path
and the DP need besides the robot, so that ``cp.solve(robot,
record.path(robot), record.dp_options())`` gives the row's motion again.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..tasks import PathSpace

if TYPE_CHECKING:
    from ..cp import CPResult, DPOptions
    from ..paths import ContinuationScheme, Path, WaypointPath
    from ..ptp import JointSpaceVariables, PtPResult, TaskSpaceVariables
    from ..robots import Robot

__all__ = ["PathRecord", "initial_path_record", "search_path_record", "waypoint_path_record"]


@checked_keywords
@dataclass(frozen=True, eq=False)
class PathRecord:
    """A path through interpolation points, and the DP options of the motion along it.

    Attributes
    ----------
    space : PathSpace
        ``JOINT``: :class:`cpptp.paths.JointPath` through ``points``;
        ``TASK``: :class:`cpptp.paths.TaskPath` through the poses ``points``,
        followed by IK continuation from ``q_start``; ``WAYPOINTS``:
        :class:`cpptp.paths.WaypointPath` through ``points`` with ``options``
        (``max_deviation``, ``pinned``), timed by ``cp.solve_sections``.
    points : ndarray, shape (m+1, dim)
        Interpolation points, ends included: joint angles, rad, or tool poses
        ``(x, y, z, α, β, γ)`` (or planar ``(x, y)``), m and rad.  Rows ``1 …
        m−1`` are the intermediate points the PtP search moved.
    theta : ndarray, shape (size,)
        The decision vector of the search's path variables that gives
        ``points`` (zeros: the initial path).
    degree : int
        Spline degree of the path.
    q_start : ndarray, shape (n,), or None
        Joint angles the IK continuation of a task path starts from, rad (None for a joint path).
    options : dict
        Keyword arguments of :class:`cpptp.paths.TaskPath` the path was built with
        (``continuation`` a :class:`cpptp.paths.ContinuationScheme` object); empty for a joint path.
    dp : dict
        Keyword arguments of :class:`cpptp.cp.DPOptions` the row's duration was solved with
        (``grid``, ``levels``, ``energy_weight``, ``enforcement`` as a
        :class:`cpptp.cp.LimitEnforcement`, ``relative_tolerance``).
    """

    space: PathSpace
    points: NDArray[np.float64]
    theta: NDArray[np.float64]
    degree: int
    q_start: NDArray[np.float64] | None = None
    options: dict[str, Any] = field(default_factory=dict)
    dp: dict[str, Any] = field(default_factory=dict)

    def path(self, robot: Robot) -> Path:
        """The path, on ``robot`` (a task path's IK runs on it; a joint or waypoint path only takes its joints)."""
        from ..paths import JointPath, TaskPath, WaypointPath

        if self.space is PathSpace.JOINT:
            return JointPath(self.points, self.degree)
        if self.space is PathSpace.WAYPOINTS:
            return WaypointPath(self.points, **self.options)
        # a task path's record has its q_start (one read without it: TaskPath names it)
        return TaskPath(self.points, robot, cast("NDArray[np.float64]", self.q_start), self.degree, **self.options)

    def dp_options(self) -> DPOptions:
        """The :class:`cpptp.cp.DPOptions` of :attr:`dp`."""
        from ..cp import DPOptions

        return DPOptions(**self.dp)

    def to_dict(self) -> dict[str, Any]:
        """The record as JSON values (arrays as lists, enums by their value, a continuation scheme as
        ``{"scheme": "batched", "coarse_stride": 8}`` or ``{"scheme": "step_by_step"}``)."""
        return {"space": self.space.value, "points": self.points.tolist(), "theta": self.theta.tolist(),
                "degree": self.degree, "q_start": None if self.q_start is None else self.q_start.tolist(),
                "options": {k: _plain(v) for k, v in self.options.items()},
                "dp": {k: _plain(v) for k, v in self.dp.items()}}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PathRecord:
        """The record :meth:`to_dict` wrote."""
        from ..cp import LimitEnforcement

        try:
            options = dict(data["options"])
            if "continuation" in options:
                options["continuation"] = _scheme(options["continuation"])
            dp = dict(data["dp"])
            if "enforcement" in dp:
                dp["enforcement"] = LimitEnforcement(dp["enforcement"])
            if isinstance(dp.get("grid"), list):
                dp["grid"] = np.array(dp["grid"], dtype=float)
            q_start = data["q_start"]
            return cls(space=PathSpace(data["space"]), points=np.array(data["points"], dtype=float),
                       theta=np.array(data["theta"], dtype=float), degree=int(data["degree"]),
                       q_start=None if q_start is None else np.array(q_start, dtype=float), options=options, dp=dp)
        except (KeyError, TypeError, ValueError) as exc:
            raise CpptpValueError(f"not a path record written by PathRecord.to_dict: {exc!r}") from exc


def _schemes() -> dict[str, type[ContinuationScheme]]:
    """The continuation schemes by the name a record gives them."""
    from ..paths import Batched, StepByStep

    return {"step_by_step": StepByStep, "batched": Batched}


def _plain(value: object) -> object:
    """``value`` as a JSON value: an enum by its value, an array as a list, a continuation scheme as a dict."""
    from ..paths import ContinuationScheme

    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, ContinuationScheme):
        name = next(name for name, kind in _schemes().items() if type(value) is kind)
        return {"scheme": name, **dataclasses.asdict(cast(Any, value))}      # the schemes are dataclasses
    return value


def _scheme(data: dict[str, Any]) -> ContinuationScheme:
    """The continuation scheme :func:`_plain` wrote as ``data``."""
    fields = dict(data)
    return _schemes()[fields.pop("scheme")](**fields)


def _dp_fields(options: DPOptions) -> dict[str, Any]:
    """The fields of a :class:`cpptp.cp.DPOptions`, as keyword arguments that rebuild it."""
    return dict(grid=options.grid, levels=options.levels, energy_weight=options.energy_weight,
                enforcement=options.enforcement, relative_tolerance=options.relative_tolerance)


def initial_path_record(space: PathSpace, variables: JointSpaceVariables | TaskSpaceVariables,
                        cp: CPResult) -> PathRecord:
    """The record of the initial path of ``variables`` (``theta = 0``), as ``variables.path`` builds it.

    ``cp`` is the :class:`cpptp.cp.CPResult` of the motion along it (its ``options``).
    """
    theta = variables.initial
    options = {} if space is PathSpace.JOINT else dict(cast("TaskSpaceVariables", variables).path_options)
    return _record(space, variables, theta, variables.points(theta), options, cp)


def waypoint_path_record(path: WaypointPath, options: DPOptions) -> PathRecord:
    """The record of a waypoint task's path, timed by ``cp.solve_sections(robot, path, options)``."""
    return PathRecord(space=PathSpace.WAYPOINTS, points=np.array(path.waypoints, dtype=float), theta=np.zeros(0),
                      degree=0, options={"max_deviation": float(path.max_deviation), "pinned": list(path.pinned)},
                      dp=_dp_fields(options))


def search_path_record(space: PathSpace, variables: JointSpaceVariables | TaskSpaceVariables,
                       result: PtPResult) -> PathRecord:
    """The record of a :class:`cpptp.ptp.PtPResult`'s path: its best ``theta``, as the search built it.

    The search builds each path for its DP grid
    (:meth:`cpptp.ptp.TaskSpaceVariables.path_for_grid`): a task path's IK
    continuation runs on the grid's points and ``Batched()`` unless the path
    options say otherwise.
    """
    options: dict[str, Any] = {}
    if space is PathSpace.TASK:
        from ..paths import Batched

        options = dict(cast("TaskSpaceVariables", variables).path_options)
        options.setdefault("continuation", Batched())
        assert result.options is not None          # a search's result carries its DP options
        grid = result.options.grid
        if isinstance(grid, (int, np.integer)) and not isinstance(grid, bool) and grid >= 1:
            options.setdefault("grid_points", int(grid) + 1)
    return _record(space, variables, result.theta, result.points, options, result.cp)


def _record(space: PathSpace, variables: JointSpaceVariables | TaskSpaceVariables, theta: ArrayLike,
            points: ArrayLike, options: dict[str, Any], cp: CPResult | None) -> PathRecord:
    """A :class:`PathRecord` of ``variables``' path at ``theta`` through ``points``, with ``cp``'s DP options."""
    return PathRecord(space=space, points=np.array(points, dtype=float), theta=np.array(theta, dtype=float),
                      degree=int(variables.degree),
                      q_start=(None if space is PathSpace.JOINT
                               else np.array(cast("TaskSpaceVariables", variables).q_start, dtype=float)),
                      options=options, dp={} if cp is None or cp.options is None else _dp_fields(cp.options))
