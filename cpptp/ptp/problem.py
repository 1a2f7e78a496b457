"""The objective of a point-to-point search: :class:`PtPProblem` and its :class:`Evaluation`.

The cost of a decision vector ``theta`` is the DP cost (time-optimal or
time–energy, :func:`cpptp.cp.solve`) of the path through the moved points; a
path without an admissible profile gets a graded, finite penalty.  Sphere
obstacles give the tool point's clearance ``dist(tool(s), obstacle) − d_safe``;
a :class:`cpptp.scene.Scene` gives every link's, ``d(s) − d_safe`` with ``d``
a lower bound proved between samples (:meth:`cpptp.scene.Scene.check_path`,
coarse during the search: :data:`SEARCH_CLEARANCE_TOLERANCE`).  NLopt drives
it (:mod:`cpptp.ptp.nlopt_search`); :func:`cpptp.ptp.solve` and
:func:`cpptp.ptp.multistart` build it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..keywords import checked_keywords
from ..validation import finite_array
from ..cp import CPResult, DPOptions, ToolLimits
from ..cp import solve as cp_solve
from ..cp.tool_limits import check_tool_limits
from ..errors import CpptpValueError
from ..paths import Path
from ..robots.base import Robot, check_robot
from ..scene import Clearance, Scene
from .result import SEARCH_GRID
from .variables import PathVariables

#: Penalty of a path that cannot be built (IK, singularity, coinciding points), in units of
#: ``penalty_base``: as bad as the worst graded infeasible path (``1 + grade`` with grade <= 2).
UNBUILDABLE_PENALTY = 3.0
#: How far, m, the search's scene clearance may lie under the smallest sampled distance: 5 mm
#: bisects far less than the final check's 1 mm (cpptp.scene.DEFAULT_TOLERANCE), and the value
#: stays a proved lower bound, so a path the search accepts is clear.
SEARCH_CLEARANCE_TOLERANCE = 5e-3
#: First samples of ``s`` of the search's scene clearance (the path's knots are added, and
#: the bound bisects where it needs): the final check starts from 101.
SEARCH_CLEARANCE_SAMPLES = 33
#: Budget of configurations of one search clearance: past it the bound is still a lower bound.
SEARCH_CLEARANCE_BUDGET = 2000


@checked_keywords
@dataclass(frozen=True)
class SphereObstacle:
    """A sphere the tool point must keep away from.

    Attributes
    ----------
    center : ndarray, shape (3,) (or (2,) for planar robots)
        m.
    radius : float
        m.
    """

    center: NDArray[np.float64]
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", finite_array("center", self.center, (None,)))
        if self.center.size not in (2, 3):
            raise CpptpValueError(f"center must have 2 or 3 coordinates, got {self.center.size}")
        object.__setattr__(self, "radius", check.nonnegative("radius", self.radius, unit="m"))

    def distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance of ``points`` (shape (K, dim)) from the sphere's surface, m."""
        return np.linalg.norm(points[:, :self.center.size] - self.center, axis=1) - self.radius


#: What ``obstacles`` arguments take: one obstacle, several, or none (``()`` or None).
Obstacles = SphereObstacle | Iterable[SphereObstacle] | None


def _tool_positions(robot: Robot, path: Path, samples: int) -> NDArray[np.float64]:
    """Tool point at ``samples`` values of ``s`` from 0 to 1, shape (samples, min(task_dim, 3)), m."""
    s = np.linspace(0.0, 1.0, samples)
    if hasattr(path, "pose"):
        return np.asarray(path.pose(s))[:, :min(robot.task_dim, 3)]
    q = path.q(s)
    dim = min(robot.task_dim, 3)
    return np.array([robot.forward_kinematics(qi)[0][:dim] for qi in q])


@checked_keywords
@dataclass(frozen=True, eq=False)
class Evaluation:
    """One evaluation of the PtP objective.

    Attributes
    ----------
    cost : float
        DP cost (eq. 6) if feasible, else the graded penalty, s.
    feasible : bool
        The path could be built and has an admissible profile.
    clearance : float
        Smallest ``dist − d_safe`` over the sphere obstacles (tool point)
        and the scene (every link; its proved lower bound), m (``inf``
        without either, ``-inf`` if the path could not be built).
    path : Path or None
        None where the path could not be built (then ``cp`` is None too).
    cp : CPResult or None
    reason : str
        Why an infeasible path was penalised.
    link_clearance : cpptp.scene.Clearance or None
        The search's (coarse) scene clearance of ``path``, with the closest
        pair; None without a scene or a path.
    """

    cost: float
    feasible: bool
    clearance: float
    path: Path | None = field(repr=False)
    cp: CPResult | None = field(repr=False)
    reason: str = ""
    link_clearance: Clearance | None = field(default=None, repr=False)


def infeasibility_grade(res: CPResult) -> float:
    """How infeasible a path is, in [0, 2]: larger is worse.

    No admissible speed at some grid points: ``1 +`` their share.  Otherwise
    (the end or the start cannot be reached): the ``s`` from where the rest of
    the path cannot be completed, since the backward sweep fails the earlier
    (larger ``s``) the less of the path is controllable.
    """
    share = float(np.mean(res.mvc < 0))
    if share > 0.0:
        return 1.0 + share
    return float(res.fail_s or 0.0)


@checked_keywords
class PtPProblem:
    """The PtP objective and obstacle clearance of a parameterisation, with a cache.

    Parameters are those of :func:`cpptp.ptp.solve`; ``options`` is complete (its
    ``grid`` None means :data:`SEARCH_GRID`).  ``penalty_base`` is the cost of
    the initial path times ``penalty_factor``.  An infeasible path costs
    ``penalty_base × (1 + g)`` with the grade ``g`` in [0, 2]
    (:func:`infeasibility_grade`); a path that cannot be built (IK,
    singularity, coinciding points) costs ``penalty_base ×`` :data:`UNBUILDABLE_PENALTY` (3).
    With a ``scene``, every evaluation also checks the links' clearance
    (:meth:`scene_clearance`), on the scene's collision model built once.
    """

    def __init__(self, robot: Robot, variables: PathVariables, options: DPOptions | None = None,
                 obstacles: Obstacles = (), safety_distance: float = 0.0, clearance_samples: int = 200,
                 penalty_factor: float = 10.0, tool_limits: ToolLimits | None = None,
                 scene: Scene | None = None) -> None:
        options = search_options(options)
        #: The tool limits of every evaluation (:func:`cpptp.cp.solve`'s ``tool_limits``).
        self.tool_limits = check_tool_limits("tool_limits", tool_limits)
        check_robot("robot", robot)
        check.instance("variables", variables, PathVariables,
                       "a cpptp.ptp PathVariables (JointSpaceVariables or TaskSpaceVariables)")
        safety_distance = check.nonnegative("safety_distance", safety_distance, unit="m")
        penalty_factor = check.real("penalty_factor", penalty_factor, lower=1.0, lower_open=True)
        self.obstacles = _checked_obstacles(obstacles, min(robot.task_dim, 3))
        #: The work cell every link keeps ``safety_distance`` from (None: no scene).
        self.scene: Scene | None = None
        if scene is not None:
            self.scene = check.instance("scene", scene, Scene, "a cpptp.scene.Scene")
            self.scene.cell(robot)        # built once here (a robot without geometry is refused, named)
        clearance_samples = check.integer("clearance_samples", clearance_samples, lower=2)
        self.robot, self.variables = robot, variables
        #: The DP options of every evaluation.
        self.options = options
        self.safety_distance = float(safety_distance)
        self.clearance_samples = int(clearance_samples)
        self.penalty_factor = float(penalty_factor)
        self.history: list[float] = []
        self._cache: dict[bytes, Evaluation] = {}
        path0 = variables.path_for_grid(variables.initial, options.grid)
        if path0.n_dof != robot.n_dof:
            raise CpptpValueError(f"variables move the {path0.n_dof} joints of their path, the robot "
                                  f"{robot.name!r} has {robot.n_dof}")
        cp0 = cp_solve(robot, path0, options, tool_limits=self.tool_limits)
        links0 = self.scene_clearance(path0)
        self.initial = Evaluation(cost=cp0.cost if cp0.ok else np.inf, feasible=cp0.ok,
                                  clearance=self._margin(path0, links0), path=path0, cp=cp0,
                                  reason="" if cp0.ok else cp0.message, link_clearance=links0)
        self.penalty_base = self.penalty_factor * cp0.cost if cp0.ok else np.inf
        self._cache[np.clip(variables.initial, variables.lower, variables.upper).tobytes()] = self.initial

    def clearance(self, path: Path) -> float:
        """Smallest ``dist − d_safe`` of the tool point over all obstacles, m."""
        if not self.obstacles:
            return float("inf")
        pts = _tool_positions(self.robot, path, self.clearance_samples)
        return float(min(ob.distance(pts).min() for ob in self.obstacles) - self.safety_distance)

    def scene_clearance(self, path: Path) -> Clearance | None:
        """The search's clearance of every link along ``path`` in the scene (None without one).

        Coarse but proved: :data:`SEARCH_CLEARANCE_SAMPLES` first samples,
        bisected until the bound is within :data:`SEARCH_CLEARANCE_TOLERANCE`
        of the closest sample or proves ``safety_distance``; its ``distance``
        is a lower bound of every pair's distance along the whole path.
        """
        if self.scene is None:
            return None
        return self.scene.check_path(self.robot, path, safety_distance=self.safety_distance,
                                     s=np.linspace(0.0, 1.0, SEARCH_CLEARANCE_SAMPLES),
                                     tolerance=SEARCH_CLEARANCE_TOLERANCE, max_samples=SEARCH_CLEARANCE_BUDGET)

    def end_collision(self) -> str | None:
        """Where the start or the goal (fixed by every path) is closer than ``safety_distance`` in the
        scene, in words naming the pair and the distance; None where both keep it (or no scene)."""
        if self.scene is None:
            return None
        path0 = self.initial.path
        assert path0 is not None       # the initial path is always built
        for label, q in (("start", path0.q(0.0)), ("goal", path0.q(1.0))):
            distances = self.scene.distances(self.robot, np.asarray(q, dtype=float).reshape(-1))
            pair, distance = min(distances.items(), key=lambda item: item[1])
            if distance < self.safety_distance:
                what = f"depth {-distance:.6g} m" if distance < 0 else f"distance {distance:.6g} m"
                return (f"the {label} configuration is closer than safety_distance = {self.safety_distance:g} m "
                        f"in the scene: {pair[0]!r} and {pair[1]!r}, {what}; no path through it can keep clear")
        return None

    def _margin(self, path: Path, links: Clearance | None) -> float:
        """Smallest of the tool's sphere clearance and the links' proved scene clearance, less ``d_safe``, m."""
        margin = self.clearance(path)
        if links is not None:
            margin = min(margin, links.distance - self.safety_distance)
        return float(margin)

    def evaluate(self, theta: ArrayLike) -> Evaluation:
        """Cost of ``theta`` (clipped onto the bounds); cached by value."""
        theta = np.clip(np.asarray(theta, dtype=float), self.variables.lower, self.variables.upper)
        key = theta.tobytes()
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        try:
            path = self.variables.path_for_grid(theta, self.options.grid)
        except CpptpValueError as exc:   # PathError, or points that coincide at a bound
            out = Evaluation(cost=UNBUILDABLE_PENALTY * self.penalty_base, feasible=False, clearance=-np.inf,
                             path=None, cp=None, reason=str(exc))
        else:
            res = cp_solve(self.robot, path, self.options, tool_limits=self.tool_limits)
            links = self.scene_clearance(path)
            if res.ok:
                out = Evaluation(cost=res.cost, feasible=True, clearance=self._margin(path, links), path=path,
                                 cp=res, link_clearance=links)
            else:
                out = Evaluation(cost=self.penalty_base * (1.0 + infeasibility_grade(res)), feasible=False,
                                 clearance=self._margin(path, links), path=path, cp=res, reason=res.message,
                                 link_clearance=links)
        self._cache[key] = out
        self.history.append(out.cost)
        return out


def obstacle_tuple(obstacles: Obstacles) -> tuple[SphereObstacle, ...]:
    """``obstacles`` as a tuple: one :class:`SphereObstacle` or None (no obstacle) is accepted too.

    Anything that is not a sequence of obstacles raises, naming ``obstacles``;
    the entries themselves are checked by :func:`_checked_obstacles`.
    """
    if obstacles is None:
        return ()
    if isinstance(obstacles, SphereObstacle):
        return (obstacles,)
    if isinstance(obstacles, (str, bytes, dict)) or not hasattr(obstacles, "__iter__"):
        raise CpptpValueError(f"obstacles = {check.describe(obstacles)} must be a SphereObstacle or a "
                              f"sequence of them, not a {type(obstacles).__name__}")
    return tuple(obstacles)


def _checked_obstacles(obstacles: Obstacles, dim: int) -> tuple[SphereObstacle, ...]:
    """``obstacles`` as a tuple, each a :class:`SphereObstacle` in the tool's ``dim`` coordinates."""
    obstacles = obstacle_tuple(obstacles)
    for k, ob in enumerate(obstacles):
        if not isinstance(ob, SphereObstacle):
            raise CpptpValueError(f"obstacles[{k}] must be a SphereObstacle, got {ob!r}")
        if ob.center.size != dim:
            raise CpptpValueError(f"obstacles[{k}].center has {ob.center.size} coordinates, the "
                                  f"robot's tool moves in {dim}")
    return obstacles


def search_options(options: DPOptions | None) -> DPOptions:
    """The DP options of a search: ``options`` (None: ``DPOptions(grid=SEARCH_GRID)``), a grid of None
    made :data:`SEARCH_GRID`; anything but a :class:`cpptp.cp.DPOptions` raises, naming ``options``."""
    if options is None:
        return DPOptions(grid=SEARCH_GRID)
    if not isinstance(options, DPOptions):
        raise CpptpValueError(f"options = {check.describe(options)} must be a cpptp.cp.DPOptions")
    return options if options.grid is not None else options.replace(grid=SEARCH_GRID)
