"""Projection of the robot dynamics onto the path parameter (docs/theory.md section 3).

Per joint ``k`` and grid point ``i``::

    tau_k = a_k u + b_k x + c_k + d_k sqrt(x) + r_k,     x = ṡ², u = s̈,

with ``a = M q'``, ``b = M q'' + C(q, q') q'`` and ``c = g`` (rigid body only: the
robot's :meth:`~cpptp.robots.Robot.rigid_path_terms` (:func:`~cpptp.robots.base.rigid_path_terms_rows`),
by default ``c = rnea(q, 0, 0)``,
``a = rnea(q, 0, q') − c``, ``b = rnea(q, q', q'') − c``; a URDF robot's in one
compiled pass over the points), the viscous term ``d_k = viscous_k q'_k`` and the Coulomb
term ``r_k = coulomb_k sign(q'_k)`` (valid for ``ṡ > 0``).  Everything
downstream (the DP, the plots) works on these arrays and never sees the robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..keywords import checked_keywords
from ..memory import grid_guard
from ..validation import finite_array
from ..errors import CpptpValueError
from ..paths.base import Path, check_path
from ..paths.waypoints import WaypointPath
from ..robots.base import Robot, check_robot, joint_count_hint, rigid_path_terms_rows
from ..samplers import Samples

#: The constraint rows of :meth:`PathDynamics.constraint_rows`: ``A, B, C, D`` (N+1, R) and ``lo, hi`` (R,).
ConstraintRows = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                       NDArray[np.float64], NDArray[np.float64]]


@dataclass(frozen=True, eq=False)
class ExtraLimits:
    """Limits beyond the joints' on the grid of a :class:`PathDynamics` (the tool's: :mod:`cpptp.cp.tool_limits`).

    Attributes
    ----------
    A, B : ndarray, shape (N+1, R')
        Rows ``lo <= A u + B x <= hi`` (no constant, viscous or Coulomb part),
        appended after the joints' rows of :meth:`PathDynamics.constraint_rows`.
    lo, hi : ndarray, shape (R',)
        Their bounds.
    speed : ndarray, shape (N+1, m)
        Speed-type limits ``|speed| sqrt(x) <= max_speed``, appended after the
        joint speeds of :meth:`PathDynamics.speed_rows`.
    max_speed : ndarray, shape (m,)
        Their bounds (> 0).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    speed: NDArray[np.float64]
    max_speed: NDArray[np.float64]


@checked_keywords
@dataclass(frozen=True, eq=False)
class PathDynamics:
    """The dynamics of a robot projected onto a path, on a grid of ``N+1`` points.

    Attributes
    ----------
    s : ndarray, shape (N+1,)
        Grid of the path parameter, increasing from 0 to 1.
    q, dq, ddq : ndarray, shape (N+1, n)
        ``q(s)``, ``q'(s)``, ``q''(s)`` at the grid points (rad, rad, rad).
    a, b, c : ndarray, shape (N+1, n)
        Coefficients of eq. (4), Nm: ``a = M q'``, ``b = M q'' + C(q, q') q'``, ``c = g``.
    viscous : ndarray, shape (N+1, n)
        ``d_k q'_k``, multiplies ``sqrt(x)``, Nm s.
    coulomb : ndarray, shape (N+1, n)
        ``r_k sign(q'_k)``, Nm.
    max_torque, max_joint_speed : ndarray, shape (n,)
        Limits, Nm and rad/s.
    max_joint_acceleration : ndarray, shape (n,), or None
        Limit, rad/s².
    extra : ExtraLimits or None
        Limits beyond the joints' (the tool's), in the rows and speeds after the joints'.
    """

    s: NDArray[np.float64]
    q: NDArray[np.float64]
    dq: NDArray[np.float64]
    ddq: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    c: NDArray[np.float64]
    viscous: NDArray[np.float64]
    coulomb: NDArray[np.float64]
    max_torque: NDArray[np.float64]
    max_joint_speed: NDArray[np.float64]
    max_joint_acceleration: NDArray[np.float64] | None = None
    extra: ExtraLimits | None = None

    @property
    def n_grid(self) -> int:
        """Number of grid points ``N + 1``."""
        return self.s.size

    @property
    def n_dof(self) -> int:
        return self.a.shape[1]

    def torque(self, index: ArrayLike, x: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
        """Joint torques of eq. (4) at grid points ``index`` for ``x = ṡ²`` and ``u = s̈``.

        ``index``, ``x`` and ``u`` broadcast; returns shape ``(..., n)``, Nm.
        """
        i = np.asarray(index)
        x = np.asarray(x, dtype=float)[..., None]
        u = np.asarray(u, dtype=float)[..., None]
        return self.a[i] * u + self.b[i] * x + self.c[i] + self.viscous[i] * np.sqrt(x) + self.coulomb[i]

    def speed_bound(self) -> NDArray[np.float64]:
        """Largest ``x`` allowed by the joint-speed limits at each grid point, shape (N+1,).

        ``inf`` where the path does not move any joint (nor the tool, with ``extra``).
        """
        coefficient, limit = self.speed_rows()
        with np.errstate(divide="ignore", over="ignore"):     # inf: no bound from that joint
            bound = (limit / np.abs(coefficient)) ** 2
        return row_min(bound)

    def speed_rows(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Speed-type limits ``|c| sqrt(x) <= limit``: ``c`` (N+1, n+m) and ``limit`` (n+m,).

        The joints' (``q'`` against ``max_joint_speed``) and then the ``m`` of ``extra``.
        """
        if self.extra is None:
            return self.dq, self.max_joint_speed
        return (np.ascontiguousarray(np.concatenate([self.dq, self.extra.speed], axis=1)),
                np.concatenate([self.max_joint_speed, self.extra.max_speed]))

    @property
    def n_rows(self) -> int:
        """Number ``R`` of rows of :meth:`constraint_rows`: the torques, the accelerations (if limited), ``extra``'s."""
        return (self.n_dof * (1 if self.max_joint_acceleration is None else 2)
                + (0 if self.extra is None else self.extra.A.shape[1]))

    def row_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The bounds ``lo, hi`` (R,) of :meth:`constraint_rows`' rows."""
        lo, hi = [-self.max_torque], [self.max_torque]
        if self.max_joint_acceleration is not None:
            lo.append(-self.max_joint_acceleration)
            hi.append(self.max_joint_acceleration)
        if self.extra is not None:
            lo.append(self.extra.lo)
            hi.append(self.extra.hi)
        return np.concatenate(lo), np.concatenate(hi)

    def interval_rows(self) -> NDArray[np.float64]:
        """The rows of :meth:`constraint_rows` with the Coulomb part of ``C`` apart, shape (5, N+1, R).

        Planes ``A``, ``B``, ``C`` less the Coulomb part, ``D``, and the Coulomb
        part (zero outside the torque rows): the check between grid points
        (:class:`cpptp.cp.intervals.IntervalCheck`) treats the Coulomb part,
        piecewise constant in ``s`` (it switches where a joint reverses), apart
        from the smooth rest.  ``C`` less it is ``(c + coulomb) − coulomb``, to
        the bit what :meth:`constraint_rows`' ``C`` less the Coulomb part is.
        """
        n = self.n_dof
        rows = self._filled_rows(5)
        rows[2, :, :n] -= self.coulomb
        rows[4, :, :n] = self.coulomb
        return rows

    def dp_rows(self) -> NDArray[np.float64]:
        """The rows ``A, B, C, D`` of :meth:`constraint_rows` stacked as the DP's kernels take them, shape (4, N+1, R).

        To the bit :func:`cpptp.cp.kernels.stack_rows` of :meth:`constraint_rows`' rows, filled
        in place: without the four arrays in between, which (like this one on a UR5 grid of 1000
        intervals with acceleration limits) are written into fresh pages.
        """
        return self._filled_rows(4)

    def _filled_rows(self, planes: int) -> NDArray[np.float64]:
        """``A, B, C, D`` of :meth:`constraint_rows` in planes 0–3 of a new (planes, N+1, R) array,
        planes from 2 on zero outside the torque rows (plane 4, where asked for, left to the caller
        in the torque rows)."""
        n = self.n_dof
        # empty, then zeros where due: np.zeros (calloc) of a large block faults in fresh pages at the first write
        rows = np.empty((planes, self.n_grid, self.n_rows))
        rows[2:, :, n:] = 0.0
        rows[0, :, :n] = self.a
        rows[1, :, :n] = self.b
        np.add(self.c, self.coulomb, out=rows[2, :, :n])
        rows[3, :, :n] = self.viscous
        end = n
        if self.max_joint_acceleration is not None:
            rows[0, :, n:2 * n] = self.dq
            rows[1, :, n:2 * n] = self.ddq
            end = 2 * n
        if self.extra is not None:
            rows[0, :, end:] = self.extra.A
            rows[1, :, end:] = self.extra.B
        return rows

    def constraint_rows(self) -> ConstraintRows:
        """Stack torque and acceleration limits as rows ``lo <= A u + B x + C + D sqrt(x) <= hi``.

        Returns
        -------
        A, B, C, D : ndarray, shape (N+1, R)
            Row coefficients; the first ``n`` rows are the torques, then the joint
            accelerations (where limited), then those of ``extra``.
        lo, hi : ndarray, shape (R,)
            Row bounds.
        """
        A, B = [self.a], [self.b]
        C, D = [self.c + self.coulomb], [self.viscous]
        if self.max_joint_acceleration is not None:
            A.append(self.dq)
            B.append(self.ddq)
            C.append(np.zeros_like(self.dq))
            D.append(np.zeros_like(self.dq))
        if self.extra is not None:
            A.append(self.extra.A)
            B.append(self.extra.B)
            C.append(np.zeros_like(self.extra.A))
            D.append(np.zeros_like(self.extra.A))
        a, b, c, d = (np.ascontiguousarray(np.concatenate(m, axis=1)) for m in (A, B, C, D))
        lower, upper = self.row_bounds()
        return a, b, c, d, lower, upper


#: A joint whose ``|q'|`` is below this fraction of the largest ``|q'|`` at that
#: point is standing still (spline round-off gives such joints ~1e-15, whose sign
#: would otherwise switch full Coulomb friction on and off at random).
STILL_RTOL = 1e-9
#: Cap on ``x = ṡ²`` where no joint moves (no speed limit binds), 1/s².
X_CAP = 1e12


def row_max(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """The largest entry of each row of ``values`` (..., n), shape (...,); NaN where a row has one.

    ``values.max(axis=-1)`` exactly (signed zeros and infinities included; which NaN,
    where a row holds several, may differ), by a running maximum of the ``n`` columns:
    NumPy reduces along a short last axis element by element (about 40 µs for
    1001 rows of 6, against 6 µs for the columns).
    """
    return _by_columns(np.maximum, values)


def row_min(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """The smallest entry of each row of ``values`` (..., n), shape (...,): ``values.min(axis=-1)`` exactly
    (see :func:`row_max`)."""
    return _by_columns(np.minimum, values)


def row_all(values: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Whether every entry of each row of ``values`` (..., n) is true, shape (...,): ``np.all(values, axis=-1)``
    exactly (see :func:`row_max`; True for an empty row)."""
    if values.shape[-1] == 0:
        return np.ones(values.shape[:-1], dtype=np.bool_)
    return _by_columns(np.logical_and, values)


_Rows = TypeVar("_Rows", NDArray[np.float64], NDArray[np.bool_])


def _by_columns(running: np.ufunc, values: _Rows) -> _Rows:
    """``running.reduce(values, axis=-1)`` as ``n − 1`` calls of ``running`` on whole columns."""
    if values.shape[-1] == 0:
        return cast("_Rows", running.reduce(values, axis=-1))     # NumPy's error for an empty row
    out = values[..., 0].copy()
    for column in range(1, values.shape[-1]):
        running(out, values[..., column], out=out)
    return out


def motion_sign(dq: ArrayLike) -> NDArray[np.float64]:
    """``sign(q')`` per row of shape ``(K, n)``, 0 for joints standing still (see STILL_RTOL)."""
    dq = np.asarray(dq, dtype=float)
    size = np.abs(dq)
    return np.where(size > STILL_RTOL * row_max(size)[..., None], np.sign(dq), 0.0)


def path_motion(robot: Robot, path: Path, s: NDArray[np.float64], sd: NDArray[np.float64],
                sdd: NDArray[np.float64]) -> Samples:
    """The joint motion ``q, q̇, q̈, τ`` (each (K, n)) of the path state ``s, ṡ, s̈`` (each (K,)) along ``path``.

    ``q̇ = q' ṡ``, ``q̈ = q' s̈ + q'' ṡ²`` and ``τ`` by ``robot.rnea_batch``;
    the samplers of every path-parameter profile share it (no checks).
    """
    q, dq, ddq = path.evaluate(s)
    dq = dq * np.abs(motion_sign(dq))   # joints standing still get exactly zero speed
    qd = dq * sd[:, None]
    qdd = dq * sdd[:, None] + ddq * (sd * sd)[:, None]
    return q, qd, qdd, robot.rnea_batch(q, qd, qdd)


@checked_keywords
def make_grid(grid: ArrayLike) -> NDArray[np.float64]:
    """An ``s`` grid from a count of intervals ``N`` (uniform) or an explicit array.

    An explicit grid must start at 0, end at 1 and increase strictly.
    """
    if np.ndim(grid) == 0:
        ok = isinstance(grid, (int, np.integer)) and not isinstance(grid, (bool, np.bool_))
        if isinstance(grid, (float, np.floating)) and np.isfinite(grid) and float(grid).is_integer():
            ok = True
        count = cast("int | float", grid)     # where ok: an integer or a float of integral value
        if not ok or int(count) < 2:
            raise CpptpValueError(f"grid = {check.describe(grid)} must be an integer number of intervals >= 2, "
                                  f"or an array")
        return np.linspace(0.0, 1.0, int(count) + 1)
    s = finite_array("grid", grid, (None,))
    if s.size < 3:
        raise CpptpValueError(f"grid must have at least 3 points, got {s.size}")
    if s[0] != 0.0 or s[-1] != 1.0:
        raise CpptpValueError(f"grid must run from 0 to 1, got grid[0] = {float(s[0])!r}, "
                              f"grid[-1] = {float(s[-1])!r}")
    steps = np.diff(s)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise CpptpValueError(f"grid must increase strictly: grid[{i}] = {float(s[i])!r}, grid[{i + 1}] = {float(s[i + 1])!r}")
    return s


#: Lowest continuity order ``k`` (``q ∈ C^k``) the projection accepts: ``q'`` and ``q''``
#: enter ``a``, ``b`` and ``q̈ = q' s̈ + q'' ṡ²``, so where either jumps inside an
#: interval the DP's limits, held between grid points for smooth coefficients, break
#: (a corner of a degree-1 path makes the joint speed jump; degree 2 makes ``q̈`` jump).
MIN_PATH_CONTINUITY = 2


def check_path_continuity(name: str, path: Path) -> None:
    """Refuse a path whose ``q'`` or ``q''`` jumps (``path.continuity_order < 2``).

    Raises
    ------
    cpptp.errors.CpptpValueError
        Naming the path's class, its degree, its interior knots and the remedy.
    """
    order = path.continuity_order
    if order >= MIN_PATH_CONTINUITY:
        return
    knots = np.asarray(path.interior_knots, dtype=float)
    degree = getattr(path, "degree", None)
    jumps = "q' jumps at its knots, so would the joint speeds" if order < 1 else \
        "q'' jumps at its knots, so would the joint accelerations"
    what = f"a degree-{degree} {type(path).__name__}" if degree is not None else f"a {type(path).__name__}"
    where = (f" with {knots.size} interior knot{'s' if knots.size != 1 else ''} "
             f"(s = {np.array2string(knots[:5], precision=4, separator=', ')}{' ...' if knots.size > 5 else ''})"
             if knots.size else "")
    remedy = (f"use degree >= {MIN_PATH_CONTINUITY + 1} (e.g. the default 4), or at most degree + 1 points "
              f"(one polynomial piece)" if degree is not None else
              f"it stops at waypoints {list(path.stops)}: time its sections rest to rest with "
              f"cpptp.cp.solve_sections" if isinstance(path, WaypointPath) else
              f"use a path whose continuity_order is >= {MIN_PATH_CONTINUITY}")
    raise CpptpValueError(
        f"{name} is {what}{where}: only C^{order} ({jumps}); the DP needs q' and q'' continuous "
        f"(C^{MIN_PATH_CONTINUITY}): {remedy}")


@checked_keywords
def project(robot: Robot, path: Path, grid: ArrayLike = 1000) -> PathDynamics:
    """Project ``robot``'s dynamics onto ``path`` on ``grid`` (count or array of s).

    Parameters
    ----------
    robot : cpptp.robots.Robot
    path : cpptp.paths.Path
        Must have the robot's number of joints and ``q'``, ``q''`` continuous
        (``path.continuity_order >= 2``: a spline of degree >= 3, or one piece).
    grid : int or array_like
        ``N`` uniform intervals, or the grid points themselves (0 … 1).

    Returns
    -------
    PathDynamics

    Raises
    ------
    cpptp.errors.CpptpValueError
        Bad arguments; a path below ``C²`` (see :func:`check_path_continuity`).
    """
    check_robot("robot", robot)
    check_path("path", path)
    check_path_continuity("path", path)
    if path.n_dof != robot.n_dof:
        raise CpptpValueError(f"path has {path.n_dof} joints, robot {robot.name!r} has {robot.n_dof}"
                              f"{joint_count_hint(robot, path.n_dof)}")
    grid_guard(grid, robot.n_dof)
    return project_at(robot, path, make_grid(grid))


def project_at(robot: Robot, path: Path, s: NDArray[np.float64]) -> PathDynamics:
    """The projection at arbitrary path parameters ``s`` (shape (K,), in [0, 1], not checked).

    Used for the midpoints of a grid's intervals, where limits are checked
    between grid points; :func:`project` is the checked entry point.
    """
    q, dq, ddq = path.evaluate(s)
    a, b, c = rigid_path_terms_rows(robot, q, dq, ddq)
    fr = robot.friction
    lim = robot.limits
    return PathDynamics(
        s=s, q=q, dq=dq, ddq=ddq, a=a, b=b, c=c,
        viscous=fr.viscous * dq, coulomb=fr.coulomb * motion_sign(dq),
        max_torque=lim.max_torque.copy(), max_joint_speed=lim.max_joint_speed.copy(),
        max_joint_acceleration=None if lim.max_joint_acceleration is None else lim.max_joint_acceleration.copy(),
    )


def project_at_pair(robot: Robot, path: Path, s: NDArray[np.float64],
                    t: NDArray[np.float64]) -> tuple[PathDynamics, PathDynamics]:
    """:func:`project_at` at ``s`` (K,) and at ``t`` (L,), to the bit, in one pass over the ``K + L`` points.

    One path evaluation and one compiled pass of the robot's terms instead of
    two of each (every point's projection depends on that point alone); the
    grid and its midpoints of :func:`cpptp.cp.solve`'s check between grid
    points.  The two share no memory, but each one's arrays are row slices of
    the ``K + L`` rows the pass made: the first keeps the second's alive (a
    ``CPResult.dynamics`` holds its midpoints' rows too, about 0.4 MB more on
    the UR5 at N = 1000).
    """
    both = project_at(robot, path, np.concatenate([s, t]))
    k = s.size

    def part(rows: slice, points: NDArray[np.float64]) -> PathDynamics:
        acceleration = both.max_joint_acceleration
        return PathDynamics(s=points, q=both.q[rows], dq=both.dq[rows], ddq=both.ddq[rows], a=both.a[rows],
                            b=both.b[rows], c=both.c[rows], viscous=both.viscous[rows], coulomb=both.coulomb[rows],
                            max_torque=both.max_torque.copy(), max_joint_speed=both.max_joint_speed.copy(),
                            max_joint_acceleration=None if acceleration is None else acceleration.copy())

    return part(slice(0, k), s), part(slice(k, None), t)
