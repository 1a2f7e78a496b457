"""The ``[path]`` table of a task file: its space, via points (some pinned), bounds and a waypoint tube.

- ``space = "joint"`` or ``"task"``: the initial path of the PtP search, a
  spline through ``points`` evenly on the straight line, or through the
  ``via`` rows (``points`` and ``via`` together are refused: which would
  the file mean?).  ``pinned`` lists the via rows the search leaves where
  they are (0-based indices into ``via``).
- ``space = "waypoints"``: a planner's waypoint list, ``start``, the ``via``
  rows and ``goal``, timed as given: straight joint segments, corners
  blended inside ``max_deviation`` (rad) of the polyline
  (:class:`cpptp.paths.WaypointPath`); ``pinned`` via rows are passed
  exactly, at rest.  Only ``dp_initial`` and the plain ``ocp`` row apply:
  no PtP search moves a planner's waypoints.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .task import ComparisonMethod, PathSpace, TaskFileError

if TYPE_CHECKING:
    from .reads import TaskReader

__all__ = ["PATH_KEYS", "WAYPOINT_METHODS", "path_fields", "check_path_methods"]

#: The keys of ``[path]``.
PATH_KEYS = frozenset({"space", "points", "via", "pinned", "max_deviation", "lower", "upper", "normal", "binormal",
                       "angles", "options"})
#: The keys each space takes (``space`` itself aside).
_SPACE_KEYS = {
    PathSpace.JOINT: {"points", "via", "pinned", "lower", "upper"},
    PathSpace.TASK: {"points", "via", "pinned", "normal", "binormal", "angles", "options"},
    PathSpace.WAYPOINTS: {"via", "pinned", "max_deviation"},
}
#: The rows a task with ``space = "waypoints"`` runs: the DP along the waypoint path, and the OCP
#: from its own guess; the PtP rows (and the OCP rows that start from them) would move the waypoints.
WAYPOINT_METHODS = (ComparisonMethod.DP_INITIAL, ComparisonMethod.OCP)


def path_fields(r: TaskReader) -> dict[str, Any]:
    """The Task fields of ``[path]`` but ``points``: space, via, pinned, max_deviation, bounds, TaskPath options."""
    space = r.enum("path", "space", PathSpace, PathSpace.JOINT)
    path = r.table("path")
    wrong = sorted(set(path) - _SPACE_KEYS[space] - {"space"})
    if wrong:
        raise TaskFileError(f"{r.source}: path.{wrong[0]} = {path[wrong[0]]!r} does not apply to "
                            f"path.space = {space.value!r} (it takes {sorted(_SPACE_KEYS[space])})")
    if "points" in path and "via" in path:
        raise TaskFileError(f"{r.source}: path.points = {path['points']!r} and path.via are both given: "
                            "points spreads the path's points on the straight line, via gives them; give one")
    bounds = {}
    for key in ("lower", "upper", "normal", "binormal", "angles"):
        value = r.get("path", key, "bound")
        if value is not None:
            if key in ("normal", "binormal", "angles") and np.size(value) != 2:
                r.fail(f"path.{key}", path[key], "must be [low, high]")
            bounds[key] = value if np.ndim(value) == 0 else np.asarray(value).tolist()
    via = r.vector("path.via", path["via"], rows=True) if "via" in path else None
    max_deviation = None
    if space is PathSpace.WAYPOINTS:
        max_deviation = r.get("path", "max_deviation", float, required=True, minimum=0.0)
    return dict(space=space, via=via, pinned=_pinned(r, path.get("pinned"), via), max_deviation=max_deviation,
                bounds=bounds, path_options=dict(r.get("path", "options", dict, {})))


def _pinned(r: TaskReader, value: object, via: np.ndarray | None) -> tuple[int, ...]:
    """``path.pinned``: distinct 0-based indices of ``via`` rows (none where absent)."""
    if value is None:
        return ()
    if via is None:
        r.fail("path.pinned", value, "needs path.via: it lists via rows (0-based) that stay where they are")
    if not isinstance(value, list) or not all(isinstance(i, int) and not isinstance(i, bool) for i in value):
        r.fail("path.pinned", value, "must be a list of integers (0-based rows of path.via)")
    for k, i in enumerate(value):
        if not 0 <= i < via.shape[0]:
            r.fail(f"path.pinned[{k}]", i, f"is not a row of path.via (0 to {via.shape[0] - 1})")
        if i in value[:k]:
            r.fail(f"path.pinned[{k}]", i, "is given twice")
    return tuple(sorted(value))


def check_path_methods(source: str, space: PathSpace, methods: tuple[ComparisonMethod, ...], given: bool
                       ) -> tuple[ComparisonMethod, ...]:
    """``methods`` of a task whose path lives in ``space``: a waypoint task keeps :data:`WAYPOINT_METHODS`.

    Without ``methods.run`` (``given`` False) the default drops the others;
    named in ``methods.run`` they are refused, naming them.
    """
    if space is not PathSpace.WAYPOINTS:
        return methods
    refused = [m.value for m in methods if m not in WAYPOINT_METHODS]
    if refused and given:
        raise TaskFileError(f"{source}: methods.run = {[m.value for m in methods]} names {refused}, which move "
                            f"the path's points; a path.space = 'waypoints' task runs "
                            f"{[m.value for m in WAYPOINT_METHODS]}")
    return tuple(m for m in methods if m in WAYPOINT_METHODS)
