"""A work cell, :class:`Scene`, and the clearance of a path or a motion in it (:class:`Clearance`).

The clearance is the smallest signed distance, m, between any robot link and
any obstacle, and between the self-collision pairs, along the whole path,
not only at its samples: between two samples the distance is bounded by how
far any point of each link can move (:mod:`cpptp.scene.bound`), and intervals
are bisected until that bound is within ``tolerance`` of the smallest sample.

Examples
--------
>>> from cpptp.robots import load
>>> from cpptp.paths import JointPath
>>> from cpptp.scene import Box, Scene
>>> ur5 = load("ur5")
>>> cell = Scene(obstacles=[Box(size=(0.2, 0.2, 0.6), position=(0.45, 0.0, 0.3), name="fixture")])
>>> path = JointPath([[0, -1.5, 1.5, 0, 0, 0], [1.5, -1.5, 1.5, 0, 0, 0]])
>>> cell.check_path(ur5, path, safety_distance=0.01).status  # doctest: +SKIP
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..paths import Path
from ..paths.base import check_path as check_path_argument
from ..status import Status
from ..trajectory import Trajectory
from ..validation import boolean, describe, file_path, finite_array, instance, integer, nonnegative, positive
from .bound import Refined, refine
from .cell import Cell, build_cell
from .obstacles import Box, Capsule, Cylinder, Mesh, Obstacle, SceneError, Sphere

__all__ = ["Scene", "Clearance", "DEFAULT_TOLERANCE", "DEFAULT_LINK_RADIUS", "clearance_result"]

#: How far, m, the proved clearance may lie under the smallest sampled distance.
DEFAULT_TOLERANCE = 1e-3
#: Radius, m, of the capsules along the links of a robot without collision geometry.
DEFAULT_LINK_RADIUS = 0.05
_OBSTACLE_TYPES = (Box, Sphere, Cylinder, Capsule, Mesh)


@checked_keywords
@dataclass(frozen=True)
class Clearance:
    """The clearance of a path (or motion) in a scene.

    Attributes
    ----------
    status : cpptp.Status
        ``OK``: ``distance >= safety_distance`` is proved along the whole
        curve.  ``CONSTRAINT_VIOLATED``: it is not (``message`` says whether
        a sample itself collides or comes too close, or only the bound
        between samples).  ``NOT_CONVERGED``: the sample budget ran out
        before the bound reached ``tolerance`` (``distance`` still is a
        lower bound).
    message : str
        What was found, naming the pair, ``s`` (or ``t``) and the depth.
    distance : float
        A proved lower bound, m, of every pair's signed distance along the
        curve (negative: penetration); within ``tolerance`` of the true
        minimum when converged.
    sampled_distance : float
        The smallest distance at an evaluated point, m (>= the true minimum).
    s : float
        Where ``sampled_distance`` is: the path parameter (or time, s, for a motion).
    pair : tuple of str
        ``(link, obstacle)`` or ``(link, link)`` there.
    safety_distance : float
        The distance checked against, m.
    tolerance : float
        m, as above.
    n_samples : int
        Configurations evaluated.
    """

    status: Status
    message: str
    distance: float
    sampled_distance: float
    s: float
    pair: tuple[str, str]
    safety_distance: float = 0.0
    tolerance: float = DEFAULT_TOLERANCE
    n_samples: int = 0

    @property
    def ok(self) -> bool:
        """``status.ok``."""
        return self.status.ok

    @property
    def depth(self) -> float:
        """Penetration depth, m: ``max(0, -sampled_distance)``."""
        return max(0.0, -self.sampled_distance)


@checked_keywords
class Scene:
    """A work cell: obstacles fixed in the robot's base frame, and how the robot's own geometry is taken.

    Parameters
    ----------
    obstacles : sequence of Box, Sphere, Cylinder, Capsule, Mesh
        In metres and radians in the robot's base frame.  Unnamed ones are
        named ``"<kind><index>"`` (``"box0"``, ``"sphere1"``); names must differ.
    srdf : str or os.PathLike, optional
        An SRDF file whose ``<disable_collisions link1 link2>`` remove self-collision pairs.
    urdf : str or os.PathLike, optional
        The robot's URDF, whose ``<collision>`` elements (meshes included)
        give the links' geometry; the robot must be built from it
        (:func:`cpptp.robots.from_urdf`).  Default: capsules of
        ``link_radius`` along the links (:func:`cpptp.scene.links.capsule_geometry`).
    package_dirs : sequence of str, optional
        Where ``package://`` mesh names are found.  Default: the URDF's
        folder and three of its parents, and example-robot-data's ``share``
        folder where it is installed.
    link_radius : float
        Capsule radius, m (> 0), without ``urdf``.
    self_collision : bool, optional
        Also check the links against each other (not on one link, not on
        two links joined by a joint, not the SRDF's pairs).  Default: with
        ``urdf`` only; capsules are too coarse for it (along a compact
        wrist they touch in common configurations), ``True`` checks them
        anyway, skipping links two joints apart as well.
    convex_hulls : bool
        Replace every mesh (the URDF's and :class:`Mesh` obstacles) by its
        convex hull, which holds it: a clearance proved on hulls holds for
        the meshes, and GJK on hulls is a thousand times faster than on two
        meshes' triangle trees.  ``False`` for a concave fixture whose hull
        would close a gap the robot passes through.

    Raises
    ------
    SceneError
        A bad obstacle, duplicate names, a missing file (named).
    """

    def __init__(self, obstacles: Sequence[Obstacle] = (), srdf: str | os.PathLike[str] | None = None, *,
                 urdf: str | os.PathLike[str] | None = None, package_dirs: Sequence[str] | None = None,
                 link_radius: float = DEFAULT_LINK_RADIUS, self_collision: bool | None = None,
                 convex_hulls: bool = True) -> None:
        if isinstance(obstacles, _OBSTACLE_TYPES):
            obstacles = [obstacles]
        if isinstance(obstacles, (str, bytes)) or not isinstance(obstacles, Sequence):
            raise SceneError(f"obstacles = {describe(obstacles)} must be a list of Box, Sphere, Cylinder, "
                             "Capsule or Mesh")
        names: list[str] = []
        for index, obstacle in enumerate(obstacles):
            if not isinstance(obstacle, _OBSTACLE_TYPES):
                raise SceneError(f"obstacles[{index}] = {describe(obstacle)} is not a Box, Sphere, Cylinder, "
                                 "Capsule or Mesh")
            name = obstacle.name or f"{type(obstacle).__name__.lower()}{index}"
            if name in names:
                raise SceneError(f"obstacles[{index}]: name {name!r} is used twice")
            names.append(name)
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        self.names: tuple[str, ...] = tuple(names)
        self.srdf = None if srdf is None else file_path("srdf", srdf, must_exist=True, error=SceneError)
        self.urdf = None if urdf is None else file_path("urdf", urdf, must_exist=True, error=SceneError)
        if package_dirs is not None and (isinstance(package_dirs, (str, bytes))
                                         or not all(isinstance(d, str) for d in package_dirs)):
            raise SceneError(f"package_dirs = {describe(package_dirs)} must be a list of folder names")
        self.package_dirs = None if package_dirs is None else list(package_dirs)
        self.link_radius = positive("link_radius", link_radius, unit="m", error=SceneError)
        if self_collision is None:
            self_collision = self.urdf is not None
        self.self_collision = boolean("self_collision", self_collision, error=SceneError)
        self.convex_hulls = boolean("convex_hulls", convex_hulls, error=SceneError)
        self._cells: list[tuple[object, Cell]] = []

    def __repr__(self) -> str:
        return f"Scene(obstacles={list(self.names)}, srdf={self.srdf!r}, urdf={self.urdf!r})"

    def __getstate__(self) -> dict[str, object]:
        # the built cells hold Pinocchio and coal objects that do not pickle; a copy (a process
        # pool's) rebuilds its own on first use
        state = self.__dict__.copy()
        state["_cells"] = []
        return state

    def cell(self, robot: object) -> Cell:
        """The robot's collision model in this scene (built on first use, then kept)."""
        for known, cell in self._cells:
            if known is robot:
                return cell
        cell = build_cell(robot, self.obstacles, self.names, self.srdf, self.urdf, self.package_dirs,
                          self.link_radius, self.self_collision, self.convex_hulls)
        self._cells.append((robot, cell))
        return cell

    def distances(self, robot: object, q: ArrayLike) -> dict[tuple[str, str], float]:
        """Every checked pair's signed distance, m, at one configuration ``q`` (n_dof,)."""
        cell = self.cell(robot)
        config = finite_array("q", q, (cell.model.nq,), error=SceneError)
        values = cell.distances(config[None, :])[0]
        out: dict[tuple[str, str], float] = {}
        for name, value in zip(cell.pair_names, values):
            out[name] = min(float(value), out.get(name, np.inf))
        return out

    def clearance(self, robot: object, path: Path, s: ArrayLike | None = None,
                  tolerance: float = DEFAULT_TOLERANCE, max_samples: int = 100_000) -> Clearance:
        """The smallest signed distance along ``path``, proved between samples (see the module).

        Parameters
        ----------
        robot : PinocchioRobot
            A URDF robot (the planar seed arm has no geometry: refused).
        path : cpptp.paths.Path
            The joint path ``q(s)``, ``s ∈ [0, 1]``.
        s : array (K,), optional
            First samples, increasing in [0, 1], K >= 2 (default 101 equal
            steps); the path's interior knots are added.
        tolerance : float
            m, > 0: how far the proved bound may lie under the smallest sample.
        max_samples : int
            Budget of evaluated configurations (status ``NOT_CONVERGED`` past it).

        Notes
        -----
        Between two samples ``|q_k'(s)|`` is bounded by ``max(|q_k'(s_a)|,
        |q_k'(s_b)|) + h²/8 · max|q_k'''|``, the last taken at both ends, just
        inside them and in the middle: exact for a spline of degree 4 or less
        (a JointPath), whose ``q'''`` is linear between its knots, which are
        always samples; an estimate for other paths.
        """
        return self.check_path(robot, path, safety_distance=0.0, s=s, tolerance=tolerance,
                               max_samples=max_samples)

    def check_path(self, robot: object, path: Path, safety_distance: float = 0.0,
                   s: ArrayLike | None = None, tolerance: float = DEFAULT_TOLERANCE,
                   max_samples: int = 100_000) -> Clearance:
        """:meth:`clearance`, and whether every pair keeps ``safety_distance`` (m, >= 0) along ``path``.

        Status ``CONSTRAINT_VIOLATED`` names the pair, ``s`` and the depth
        where the path comes closer than ``safety_distance`` (or collides);
        :meth:`clearance` is ``check_path`` with ``safety_distance = 0``.
        """
        cell = self.cell(robot)
        path = check_path_argument("path", path, cell.model.nq)
        safety = nonnegative("safety_distance", safety_distance, unit="m")
        tol = positive("tolerance", tolerance, unit="m")
        budget = integer("max_samples", max_samples, lower=2)
        grid = _grid(s, path)

        def speeds(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
            h = b - a
            count = a.size
            # each derivative in one call over all the points (a spline call's overhead dominates)
            ends = np.abs(path.dq(np.concatenate((a, b)))).reshape(2, count, -1).max(axis=0)
            # the third derivative at the ends, just inside them (at a knot, dddq gives one side's
            # value; the piece inside the interval has its own limit there) and in the middle
            inset = 1e-9 * h
            points = np.concatenate((0.5 * (a + b), a, b, a + inset, b - inset))
            third = np.abs(path.dddq(points)).reshape(5, count, -1).max(axis=0)
            return ends + (h * h / 8.0)[:, None] * third

        q = _remembered(path.q)
        found = refine(lambda x, pairs: cell.distances(q(x), pairs), speeds, cell.pair_bounds, grid, tol,
                       safety, budget, lambda x: cell.sphere_bounds(q(x)))
        return clearance_result(found, cell, safety, tol, "s")

    def audit(self, trajectory: Trajectory, robot: object, dt: float = 1e-3, safety_distance: float = 0.0,
              tolerance: float = DEFAULT_TOLERANCE, max_samples: int = 1_000_000) -> Clearance:
        """Whether every link keeps ``safety_distance`` (m) from every obstacle (and itself) along a motion.

        :func:`cpptp.scene.audit_clearance` (see it for the bound in time); a
        method, so that code below this package (``Trajectory.audit``) can
        check a scene it is handed without importing :mod:`cpptp.scene`.
        """
        trajectory = instance("trajectory", trajectory, Trajectory, "a cpptp.Trajectory", error=SceneError)
        step = positive("dt", dt, unit="s")
        safety = nonnegative("safety_distance", safety_distance, unit="m")
        tol = positive("tolerance", tolerance, unit="m")
        budget = integer("max_samples", max_samples, lower=2)
        cell = self.cell(robot)
        if trajectory.n_dof != cell.model.nq:
            raise SceneError(f"trajectory has {trajectory.n_dof} joints, robot {cell.model.nq}")
        duration = trajectory.duration
        times = np.unique(np.concatenate((np.arange(0.0, duration, step), trajectory.t, [duration])))
        sampler = trajectory.sampler
        assert sampler is not None

        def speeds(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
            q_ab, qd_ab, qdd_ab, _ = sampler.sample(np.concatenate((a, b)))         # one call for both ends
            (qa, qb), (qda, qdb), (qdda, qddb) = (np.split(v, 2) for v in (q_ab, qd_ab, qdd_ab))
            h = (b - a)[:, None]
            bound = np.maximum(np.abs(qda), np.abs(qdb)) + 0.5 * h * np.maximum(np.abs(qdda), np.abs(qddb))
            return np.maximum(bound, np.abs(qb - qa) / h)

        q = _remembered(lambda t: sampler.sample(t)[0])
        found = refine(lambda t, pairs: cell.distances(q(t), pairs), speeds, cell.pair_bounds, times, tol,
                       safety, budget, lambda t: cell.sphere_bounds(q(t)))
        return clearance_result(found, cell, safety, tol, "t")


def _remembered(configurations: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                ) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """``configurations`` that answers the same array object (the broad phase's, then coal's) once."""
    last: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []

    def q(x: NDArray[np.float64]) -> NDArray[np.float64]:
        if not last or last[0][0] is not x:
            last[:] = [(x, configurations(x))]
        return last[0][1]
    return q


def _grid(s: ArrayLike | None, path: Path) -> NDArray[np.float64]:
    if s is None:
        grid = np.linspace(0.0, 1.0, 101)
    else:
        grid = finite_array("s", s, (None,))
        if grid.size < 2 or np.any(np.diff(grid) <= 0) or grid[0] < 0 or grid[-1] > 1:
            raise CpptpValueError(f"s must be at least 2 increasing values in [0, 1], got {describe(s)}")
    knots = np.asarray(path.interior_knots, dtype=float)
    knots = knots[(knots > grid[0]) & (knots < grid[-1])]
    return np.unique(np.concatenate((grid, knots)))


def clearance_result(found: Refined, cell: Cell, safety: float, tolerance: float, axis: str) -> Clearance:
    """The :class:`Clearance` of a refinement ``found`` (``axis``: ``"s"`` or ``"t"``, for the message)."""
    row, column = np.unravel_index(int(np.argmin(found.distances)), found.distances.shape)
    sampled = float(found.distances[row, column])
    where = float(found.x[row])
    pair = cell.pair_names[int(found.pairs[column])]
    unit = " s" if axis == "t" else ""
    at = f"{pair[0]!r} and {pair[1]!r} at {axis} = {where:.6g}{unit}"
    bound_text = f"clearance >= {found.lower:.6g} m proved between samples"
    limit = safety
    if sampled < 0:
        status, text = Status.CONSTRAINT_VIOLATED, f"collision: {at}, depth {-sampled:.6g} m"
    elif sampled < safety:
        status, text = Status.CONSTRAINT_VIOLATED, (f"closer than safety_distance = {safety:g} m: {at}, "
                                                    f"distance {sampled:.6g} m")
    elif found.lower < limit and not found.converged:
        status, text = Status.NOT_CONVERGED, (f"sample budget spent: {bound_text} only (under {limit:g} m); "
                                              f"closest sample {sampled:.6g} m, {at}")
    elif found.lower < limit:
        status, text = Status.CONSTRAINT_VIOLATED, (f"the samples keep {limit:g} m (closest {sampled:.6g} m, "
                                                    f"{at}) but only {bound_text}")
    elif not found.converged:
        status, text = Status.NOT_CONVERGED, (f"sample budget spent before the tolerance: {bound_text}; "
                                              f"closest sample {sampled:.6g} m, {at}")
    else:
        status, text = Status.OK, f"{bound_text}; closest {sampled:.6g} m, {at}"
    return Clearance(status=status, message=text, distance=float(found.lower), sampled_distance=sampled,
                     s=where, pair=pair, safety_distance=limit, tolerance=tolerance, n_samples=int(found.x.size))
