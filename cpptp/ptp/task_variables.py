"""Task-space decision variables of the point-to-point search (docs/theory.md section 6, seed 002 section 3).

Each intermediate position moves only along the normal ``n`` and binormal
``b`` of the initial path there (two numbers per point, :func:`path_frames`)
and each intermediate orientation only in two Cardan angles; a redundant
robot's held joint (or arm angle) can move too.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..keywords import checked_keywords
from ..validation import describe
from ..errors import CpptpValueError
from ..paths import ArmAngle, Batched, HeldJoint, TaskPath
from ..robots.base import Robot, check_robot
from .variables import PathVariables, _bounds, _pair, _pinned_rows

#: Bounds of the displacement along the normal and the binormal where none is given, m.
DEFAULT_OFFSET_BOUNDS = (-0.2, 0.2)
#: Bounds of the change of a held joint's value at each intermediate pose where none is given, rad.
DEFAULT_HELD_BOUNDS = (-0.5, 0.5)


@checked_keywords
def path_frames(path: TaskPath, s: ArrayLike, reference: ArrayLike = (0.0, 0.0, 1.0)
                ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Tangent, normal and binormal of a task path's positions at ``s`` (shape (K,)).

    The normal is the Frenet normal where the path curves; on a straight
    stretch (curvature below 1e-9 of ``|p'|²``) it is the direction
    perpendicular to the tangent closest to ``reference`` (world z by
    default; world x if the tangent is parallel to it).  Returns three
    arrays of shape ``(K, 3)``; for planar paths the third column is zero and
    the binormal is ``±z``.
    """
    s = np.atleast_1d(np.asarray(s, dtype=float))
    dim = path.robot.task_dim
    d1 = path.spline(s, 1)[:, :min(dim, 3)]
    d2 = path.spline(s, 2)[:, :min(dim, 3)]
    if dim == 2:
        d1 = np.column_stack([d1, np.zeros(len(s))])
        d2 = np.column_stack([d2, np.zeros(len(s))])
        reference = (0.0, 0.0, 1.0)
    speed = np.linalg.norm(d1, axis=1)
    if np.any(speed <= 1e-12 * max(float(speed.max()), 1e-300)):
        k = int(np.argmin(speed))
        raise CpptpValueError(f"the tool position does not move at s = {s[k]:.6g} (|p'| = {speed[k]:.3g}): "
                              f"no normal or binormal to move an intermediate point along")
    t = d1 / speed[:, None]
    normals = []
    for k in range(len(s)):
        curv = d2[k] - (d2[k] @ t[k]) * t[k]
        if dim != 2 and np.linalg.norm(curv) > 1e-9 * (d1[k] @ d1[k]):
            n = curv / np.linalg.norm(curv)
        elif dim == 2:
            n = np.cross([0.0, 0.0, 1.0], t[k])
        else:
            r = np.asarray(reference, dtype=float)
            if abs(r @ t[k]) > 0.99 * np.linalg.norm(r):
                r = np.array([1.0, 0.0, 0.0])
            n = r - (r @ t[k]) * t[k]
            n /= np.linalg.norm(n)
        normals.append(n)
    n = np.array(normals)
    return t, n, np.cross(t, n)


def _angle_indices(value: object) -> tuple[int, ...]:
    """Two distinct Cardan angle indices (0: α, 1: β, 2: γ)."""
    indices: tuple[int, ...]
    try:   # a TypeError where value is not iterable
        indices = tuple(check.integer(f"angle_indices[{k}]", i, lower=0, upper=2)
                        for k, i in enumerate(cast("Iterable[object]", value)))
    except TypeError:
        indices = ()
    if len(indices) != 2 or indices[0] == indices[1]:
        raise CpptpValueError(f"angle_indices = {describe(value)} must be two different ones of 0 (α), "
                              f"1 (β), 2 (γ)")
    return indices


def _task_space_bounds(m1: int, normal: tuple[Any, Any], binormal: tuple[Any, Any] | None,
                       angles: tuple[Any, Any] | None, angle_indices: Sequence[int]
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(lower, upper)`` of ``theta`` for ``m1`` intermediate poses, each of shape ``(size,)``.

    ``normal``, ``binormal`` and ``angles`` are checked pairs ``(lower, upper)`` (``binormal``
    None for a planar path, ``angles`` None where the orientation stays), m and rad;
    ``theta`` holds the normal offsets, then the binormal ones, then two angles per pose.
    """
    lows: list[NDArray[np.float64]] = []
    highs: list[NDArray[np.float64]] = []

    def add(name: str, bounds: tuple[Any, Any], count: int, per: str, where: Callable[[int], str]) -> None:
        """Append the lower and upper bounds ``bounds`` of ``count`` variables (``where(j)``: whose)."""
        accepted = f"a number or one per {per} (shape ({count},))"
        for k, (bound, sign, out) in enumerate(zip(bounds, (-1, +1), (lows, highs))):
            side = ("lower", "upper")[k]

            def label(idx: tuple[int, ...], side: str = side) -> str:
                return f"{side} bound, {where(idx[0])}"

            out.append(_bounds(f"{name}[{k}]", bound, (count,), sign, accepted, label))

    add("normal", normal, m1, "intermediate pose", lambda j: f"poses row {j + 1}")
    if binormal is not None:
        add("binormal", binormal, m1, "intermediate pose", lambda j: f"poses row {j + 1}")
        if angles is not None:
            add("angles", angles, 2 * m1, "moved angle of each intermediate pose (2 per pose)",
                lambda j: f"poses row {j // 2 + 1}, angle {'αβγ'[angle_indices[j % 2]]}")
    return np.concatenate(lows), np.concatenate(highs)


def _check_held(robot: Robot, held: object, path_options: Mapping[str, Any]) -> None:
    """``held`` of :class:`TaskSpaceVariables`: one of the robot's joints or an ArmAngle, on a robot with one
    redundant joint, not given beside a ``redundancy`` in ``path_options`` (checked before any path is built)."""
    if robot.n_dof != robot.task_dim + 1:
        raise CpptpValueError(f"held = {describe(held)} needs a robot with one redundant joint "
                              f"(n_dof = task_dim + 1); {robot!r} has n_dof {robot.n_dof}, task_dim "
                              f"{robot.task_dim}")
    if "redundancy" in path_options:
        raise CpptpValueError(f"held = {describe(held)} and path_options['redundancy'] are both "
                              "given: what is held is the redundancy; give one of them")
    if isinstance(held, ArmAngle):
        return
    if not isinstance(held, str) or held not in robot.joint_names:
        raise CpptpValueError(f"held = {describe(held)} is neither an ArmAngle nor a joint of {robot!r}; its "
                              f"joints are {', '.join(map(repr, robot.joint_names))}")


@checked_keywords
class TaskSpaceVariables(PathVariables):
    """Intermediate poses move along the initial path's normal and binormal, and in two angles.

    Parameters
    ----------
    poses : array, shape (m+1, 6) or (m+1, 2)
        Initial poses ``(x, y, z, α, β, γ)`` (m, rad) or planar ``(x, y)``.
    robot : Robot
    q_start : array, shape (n,)
        Joint angles at the first pose (picks the IK branch).
    normal, binormal : (float, float)
        Bounds ``(lower, upper)`` of the displacement along ``n`` and ``b``, m
        (``lower <= 0 <= upper``; each a number or one per intermediate pose;
        seed 002 Table I: ``(−0.2, 0.4)`` and ``(−0.5, 0.2)``; default
        ``(−0.2, 0.2)``).  A planar path has only ``normal``: ``binormal`` must
        be left out (None) there.
    angles : (float, float) or None
        Bounds of the change of each moved Cardan angle, rad; ``None`` keeps
        the orientation (and must be None for a planar robot).
    angle_indices : (int, int)
        Which Cardan angles move (0: α, 1: β, 2: γ).
    degree : int
        Spline degree.
    path_options : dict
        Extra keyword arguments for :class:`TaskPath`.  The paths the search
        evaluates (:meth:`path_for_grid`) take ``grid_points = N + 1`` and
        ``continuation = Batched()`` unless these say otherwise.
    held : str or ArmAngle, optional
        On a robot with one redundant joint (``n_dof = task_dim + 1``, the
        Panda): the redundancy becomes ``HeldJoint(held, values)`` (a joint's
        name) or the ``ArmAngle`` given with its ``values`` replaced, and its
        value at each intermediate pose moves too (the last ``m − 1`` entries
        of ``theta``).  ``theta = 0`` holds it on the values the initial
        path (``path_options``' redundancy, by default ``NullSpace()``) has
        at the poses; the first and last values stay.
    held_bounds : (float, float)
        Bounds ``(lower, upper)`` of the change of the held value at each
        intermediate pose, rad (a number or one per intermediate pose;
        ``lower <= 0 <= upper``).
    pinned : sequence of int
        Rows of ``poses`` (``1 … m−1``) the path passes as given: none of
        their entries is in ``theta`` (nor their held value), which then
        holds the free poses' entries only, in the order above.
    """

    def __init__(self, poses: ArrayLike, robot: Robot, q_start: ArrayLike,
                 normal: tuple[ArrayLike, ArrayLike] = DEFAULT_OFFSET_BOUNDS,
                 binormal: tuple[ArrayLike, ArrayLike] | None = None,
                 angles: tuple[ArrayLike, ArrayLike] | None = None, angle_indices: Sequence[int] = (0, 1),
                 degree: int = 4, path_options: Mapping[str, Any] | None = None, held: str | ArmAngle | None = None,
                 held_bounds: tuple[ArrayLike, ArrayLike] = DEFAULT_HELD_BOUNDS, pinned: Sequence[int] = ()) -> None:
        robot = check_robot("robot", robot)
        planar = robot.task_dim == 2
        if planar:
            # a planar path has no binormal and no angles: a given bound would be silently unused
            for name, value in (("binormal", binormal), ("angles", angles)):
                if value is not None:
                    raise CpptpValueError(
                        f"{name} = {describe(value)} is given for a planar robot (task_dim 2, "
                        f"{type(robot).__name__}): a planar path moves its intermediate points along "
                        f"the normal only; leave {name} out")
        elif binormal is None:
            binormal = DEFAULT_OFFSET_BOUNDS
        normal = _pair("normal", normal, "m")
        binormal = None if planar else _pair("binormal", binormal, "m")
        if angles is not None:
            angles = _pair("angles", angles, "rad")
            angle_indices = _angle_indices(angle_indices)
        if path_options is not None and not isinstance(path_options, Mapping):
            raise CpptpValueError(f"path_options = {describe(path_options)} must be a dict of TaskPath "
                                  f"keyword arguments, not a {type(path_options).__name__}")
        self.robot = robot
        self.q_start = check.state("q_start", q_start, robot.n_dof)
        self.degree = degree
        self.path_options = dict(path_options or {})
        if held is not None:
            _check_held(robot, held, self.path_options)
        initial = TaskPath(poses, robot, self.q_start, degree, **self.path_options)
        self.base = initial.poses.copy()
        m1 = self.base.shape[0] - 2
        if m1 < 1:
            raise CpptpValueError(f"poses needs at least 3 rows (one intermediate pose), got {m1 + 2}")
        _, n, b = path_frames(initial, initial.s_points[1:-1])
        self.normals, self.binormals = n[:, :robot.task_dim if planar else 3], b[:, :3]
        self.planar = planar
        self.angle_indices = angle_indices if angles is not None else None
        self.moves_angles = angles is not None
        self.lower, self.upper = _task_space_bounds(m1, normal, binormal, angles, angle_indices)
        self.held = held
        self.held_values: NDArray[np.float64] | None = None
        if held is not None:
            self._hold(initial, held, _pair("held_bounds", held_bounds, "rad"))
        self.pinned = _pinned_rows(pinned, self.base.shape[0])
        if len(self.pinned) == m1:
            raise CpptpValueError(f"pinned = {list(self.pinned)} pins every intermediate pose (rows 1 to {m1}): "
                                  "the search would have nothing to move")
        # theta holds the free poses' entries: the pose of each entry of the full layout (normal
        # offsets, binormal ones, two angles per pose, held values), the pinned poses' dropped
        poses_rows = np.arange(1, m1 + 1)
        rows = np.concatenate([poses_rows, [] if planar else poses_rows,
                               np.repeat(poses_rows, 2) if self.moves_angles else [],
                               poses_rows if held is not None else []])
        assert rows.size == self.lower.size
        self._free = ~np.isin(rows, self.pinned)
        self.lower, self.upper = self.lower[self._free], self.upper[self._free]

    def _full(self, theta: NDArray[np.float64]) -> NDArray[np.float64]:
        """The entries of every intermediate pose for a checked ``theta`` (zeros at the pinned ones)."""
        full = np.zeros(self._free.size)
        full[self._free] = theta
        return full

    def _hold(self, initial: TaskPath, held: str | ArmAngle, bounds: tuple[Any, Any]) -> None:
        """Append the held value's intermediate changes to ``theta``; take its values at the poses."""
        robot = self.robot
        m1 = self.base.shape[0] - 2
        accepted = f"a number or one per intermediate pose (shape ({m1},))"
        lows, highs = [self.lower], [self.upper]
        for k, (bound, sign, out) in enumerate(zip(bounds, (-1, +1), (lows, highs))):
            side = ("lower", "upper")[k]

            def label(idx: tuple[int, ...], side: str = side) -> str:
                return f"{side} bound, poses row {idx[0] + 1}"

            out.append(_bounds(f"held_bounds[{k}]", bound, (m1,), sign, accepted, label))
        self.lower, self.upper = np.concatenate(lows), np.concatenate(highs)
        q = initial.q(initial.s_points)
        if isinstance(held, ArmAngle):
            angle = dataclasses.replace(held, values=0.0).bind(robot, self.q_start, initial.s_points, self.degree)
            self.held_values = angle.values_gradients(q, np.stack([robot.jacobian(qk) for qk in q]))[0]
        else:
            self.held_values = q[:, robot.joint_names.index(held)]

    def _options(self, theta: NDArray[np.float64], options: dict[str, Any]) -> dict[str, Any]:
        """``options`` with the held joint's redundancy for ``theta`` (checked) where there is one."""
        if self.held_values is None:
            return options
        values = self.held_values.copy()
        values[1:-1] += self._full(theta)[-(len(values) - 2):]
        if isinstance(self.held, ArmAngle):
            return dict(options, redundancy=dataclasses.replace(self.held, values=values))
        return dict(options, redundancy=HeldJoint(cast("str", self.held), values))

    def points(self, theta: ArrayLike) -> NDArray[np.float64]:
        theta = self._full(self.check(theta))
        m1 = self.base.shape[0] - 2
        pts = self.base.copy()
        pts[1:-1, :self.normals.shape[1]] += theta[:m1, None] * self.normals
        if not self.planar:
            pts[1:-1, :3] += theta[m1:2 * m1, None] * self.binormals
            if self.moves_angles:
                d = theta[2 * m1:4 * m1].reshape(m1, 2)
                for c, idx in enumerate(cast("Sequence[int]", self.angle_indices)):   # set with moves_angles
                    pts[1:-1, 3 + idx] += d[:, c]
        return pts

    def path(self, theta: ArrayLike) -> TaskPath:
        theta = self.check(theta)
        return TaskPath(self.points(theta), self.robot, self.q_start, self.degree,
                        **self._options(theta, self.path_options))

    def path_for_grid(self, theta: ArrayLike, grid: object) -> TaskPath:
        """The IK continuation runs on the DP's uniform grid of ``N`` intervals (unless
        ``path_options`` sets ``grid_points``), so that the projection finds ``q, q', q''``
        at every grid point already solved instead of solving IK there again, and with
        ``Batched()`` (unless ``path_options`` sets ``continuation``):
        the nodes of the step-by-step continuation to within 1e-12 rad (1.4e-13 measured), in about
        half the time."""
        theta = self.check(theta)
        options = self._options(theta, dict(self.path_options))
        options.setdefault("continuation", Batched())
        if isinstance(grid, (int, np.integer)) and not isinstance(grid, bool) and grid >= 1 \
                and "grid_points" not in options:
            options["grid_points"] = int(grid) + 1
        return TaskPath(self.points(theta), self.robot, self.q_start, self.degree, **options)
