"""The OCP's obstacle constraints: smooth, conservative distances from the links' spheres to the obstacles.

Each obstacle of a :class:`cpptp.scene.Scene` becomes a primitive whose
signed distance to a point is written in CasADi, smoothed so that IPOPT can
differentiate it, and shifted down by the largest error of the smoothing,
so that it never exceeds the exact distance (:func:`smooth_distance`):

- a sphere: ``sqrt(|p − c|² + ε²) − ε − r``;
- a box (half sides ``b``), in its frame: ``z_i = sqrt(p_i² + ε²) − b_i``;
  outside ``sqrt(Σ h(z_i)²)`` with ``h(z) = (z + sqrt(z² + δ²)) / 2``, a
  smooth ``max(z, 0)`` at most ``δ/2`` above it; inside ``−h(−m)`` with
  ``m`` a log-sum-exp of the ``z_i`` just under their maximum; minus
  ``√3 (ε + δ/2) + ε``;
- a cylinder: the same in two coordinates, radial and axial;
- a capsule: ``sqrt(x² + y² + h(sqrt(z² + ε²) − l)² + ε²) − r − (2ε + δ/2)``;
- a mesh: its bounding box (conservative: the box holds the mesh).

Sphere ``s`` of :mod:`cpptp.ocp.link_spheres` (centre ``c_s(q)``, radius
``R_s``) then keeps ``D_s,o(q) = smooth_distance(o, c_s(q)) − R_s ≥ d_safe``
(a lower bound of its object's distance to ``o``).  Between two nodes
``t_a, t_b`` (``h = t_e / N``) the centre moves at most at ``L_s = Σ_k C[s, k]
V_k``, where ``V_k = (|q̇_k(t_a)| + |q̇_k(t_b)| + a_max,k h) / 2`` bounds the
joint's speed on the interval under its acceleration limit; so the distance
there is at least ``(D(t_a) + D(t_b) − L_s h) / 2`` (:mod:`cpptp.scene.bound`),
and that is what the NLP keeps above ``d_safe``, once per interval, collision
object and obstacle, through a soft minimum over the object's spheres that
is never above their minimum (it implies the node values).  A robot without acceleration
limits takes the larger end speed (smoothed) instead, which is an estimate.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..robots.base import Robot
from ..robots.pinocchio_robot import PinocchioRobot
from ..robots.symbolic import joint_placements
from ..scene import Box, Capsule, Cylinder, Mesh, Scene, Sphere
from ..scene.obstacles import Obstacle, placement
from .link_spheres import LinkSpheres, link_spheres

__all__ = ["SMOOTHING", "Primitive", "ObstaclePrimitive", "obstacle_primitive", "smooth_distance",
           "CollisionModel"]

#: ``ε`` and ``δ`` of the module's smoothing, m; the distances lie at most a few of them under the exact ones.
SMOOTHING = 1e-3
#: Width of the log-sum-exp inside a box, m.
_LSE_WIDTH = 1e-3
#: Smoothing of ``|q̇|`` in the speed bound between nodes, rad/s (it only adds to the bound).
_SPEED_SMOOTHING = 1e-3


class Primitive(enum.Enum):
    """The shape a constraint sees of an obstacle."""

    SPHERE = "sphere"
    BOX = "box"
    CYLINDER = "cylinder"
    CAPSULE = "capsule"


@dataclass(frozen=True)
class ObstaclePrimitive:
    """One obstacle as the constraints see it.

    Attributes
    ----------
    kind : Primitive
    name : str
        The scene's name of the obstacle.
    rotation : ndarray (3, 3)
        Its frame in the robot's base frame.
    centre : ndarray (3,)
        Its centre, m, in the base frame.
    dims : ndarray
        Sphere ``(r,)``; box half sides ``(b_x, b_y, b_z)``; cylinder and
        capsule ``(r, l)`` with ``l`` the half length, m.
    """

    kind: Primitive
    name: str
    rotation: NDArray[np.float64]
    centre: NDArray[np.float64]
    dims: NDArray[np.float64]


def obstacle_primitive(obstacle: Obstacle, name: str) -> ObstaclePrimitive:
    """The primitive of a scene obstacle; a :class:`~cpptp.scene.Mesh` becomes its bounding box."""
    pose = placement(obstacle.position, obstacle.rpy)
    rotation = np.asarray(pose.rotation, dtype=float)
    centre = np.asarray(pose.translation, dtype=float)
    if isinstance(obstacle, Sphere):
        return ObstaclePrimitive(Primitive.SPHERE, name, rotation, centre, np.array([obstacle.radius]))
    if isinstance(obstacle, Box):
        return ObstaclePrimitive(Primitive.BOX, name, rotation, centre, 0.5 * np.asarray(obstacle.size))
    if isinstance(obstacle, (Cylinder, Capsule)):
        kind = Primitive.CYLINDER if isinstance(obstacle, Cylinder) else Primitive.CAPSULE
        return ObstaclePrimitive(kind, name, rotation, centre, np.array([obstacle.radius, 0.5 * obstacle.length]))
    assert isinstance(obstacle, Mesh)
    shape = obstacle.shape()
    shape.computeLocalAABB()
    low, high = np.asarray(shape.aabb_local.min_, dtype=float), np.asarray(shape.aabb_local.max_, dtype=float)
    return ObstaclePrimitive(Primitive.BOX, name, rotation, centre + rotation @ (0.5 * (low + high)),
                             0.5 * (high - low))


def _soft_abs(x: ca.SX) -> ca.SX:
    """``sqrt(x² + ε²)``: at least ``|x|``, at most ``ε`` above it."""
    return ca.sqrt(x * x + SMOOTHING ** 2)


def _soft_positive(z: ca.SX) -> ca.SX:
    """``(z + sqrt(z² + δ²)) / 2``: above ``max(z, 0)`` by at most ``δ / 2``, positive, increasing."""
    return 0.5 * (z + ca.sqrt(z * z + SMOOTHING ** 2))


def _box_like(z: list[ca.SX]) -> ca.SX:
    """The smooth signed distance of a point whose per-axis excesses (smoothed, ``z_i``) are ``z``."""
    count = len(z)
    outside = ca.sqrt(sum(_soft_positive(zi) ** 2 for zi in z))
    top = z[0]
    for zi in z[1:]:
        top = ca.fmax(top, zi)
    # log-sum-exp shifted by the maximum (exact, stable) and by its largest excess: never above the maximum
    largest = top + _LSE_WIDTH * ca.log(sum(ca.exp((zi - top) / _LSE_WIDTH) for zi in z)) \
        - _LSE_WIDTH * math.log(count)
    inside = -_soft_positive(-largest)
    return outside + inside - (math.sqrt(count) * 1.5 + 1.0) * SMOOTHING


def smooth_distance(obstacle: ObstaclePrimitive, point: ca.SX) -> ca.SX:
    """A smooth lower bound, m, of the signed distance from ``point`` (3,) to ``obstacle`` (see the module)."""
    local = ca.DM(obstacle.rotation.T) @ (point - ca.DM(obstacle.centre))
    x, y, z = local[0], local[1], local[2]
    dims = obstacle.dims
    if obstacle.kind is Primitive.SPHERE:
        return ca.sqrt(ca.sumsqr(local) + SMOOTHING ** 2) - SMOOTHING - float(dims[0])
    if obstacle.kind is Primitive.BOX:
        return _box_like([_soft_abs(coordinate) - float(b) for coordinate, b in zip((x, y, z), dims)])
    radius, half = float(dims[0]), float(dims[1])
    if obstacle.kind is Primitive.CYLINDER:
        return _box_like([ca.sqrt(x * x + y * y + SMOOTHING ** 2) - radius, _soft_abs(z) - half])
    axial = _soft_positive(_soft_abs(z) - half)
    return ca.sqrt(x * x + y * y + axial * axial + SMOOTHING ** 2) - radius - 2.5 * SMOOTHING


class CollisionModel:
    """The obstacle constraints of one robot in one scene (built by :class:`cpptp.ocp.PreparedOCP`).

    Parameters
    ----------
    robot : PinocchioRobot
    scene : cpptp.scene.Scene
    safety_distance : float
        m, >= 0, checked by the caller.

    Attributes
    ----------
    spheres : LinkSpheres
    obstacles : list of ObstaclePrimitive
    lower_bounds : casadi.Function
        ``q (n,) -> (S, O)``: each sphere's smooth, conservative distance to
        each obstacle, ``smooth_distance − R_s``, m.
    """

    def __init__(self, robot: Robot, scene: Scene, safety_distance: float) -> None:
        self.robot = robot
        self.scene = scene
        self.safety_distance = float(safety_distance)
        self.spheres: LinkSpheres = link_spheres(robot, scene)      # a robot without a model is refused here
        assert isinstance(robot, PinocchioRobot)
        self.obstacles = [obstacle_primitive(o, name) for o, name in zip(scene.obstacles, scene.names)]
        n = robot.n_dof
        q = ca.SX.sym("q", n)
        frames = joint_placements(robot, q)
        rows = []
        sp = self.spheres
        for s in range(sp.count):
            rotation, origin = frames[int(sp.joint[s]) - 1]
            centre = origin + rotation @ ca.DM(sp.centre[s])
            rows.append(ca.horzcat(*[smooth_distance(o, centre) - float(sp.radius[s]) for o in self.obstacles]))
        table = ca.vertcat(*rows) if rows else ca.SX(0, len(self.obstacles))
        self.lower_bounds = ca.Function("sphere_distances", [q], [table])

    @property
    def active(self) -> bool:
        """Whether there is anything to constrain (moving spheres and obstacles)."""
        return self.spheres.count > 0 and len(self.obstacles) > 0

    def distances(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """The sphere model's distances, m, at configurations ``q (K, n)``: shape (K, S, O)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        return np.stack([np.asarray(self.lower_bounds(row), dtype=float) for row in q])

    def rows(self, X: ca.MX, duration: ca.MX, N: int) -> tuple[ca.MX, NDArray[np.float64], NDArray[np.float64]]:
        """The constraint rows on node states ``X`` (2n, N+1) and ``duration``: ``(g, lbg, ubg)``.

        Per interval, collision object and obstacle, one row: the soft minimum
        (:func:`_soft_min`, never above the minimum) over the object's spheres
        of ``(D(t_i) + D(t_{i+1}) − L h) / 2``, kept ``≥ d_safe`` (see the
        module).  One row per object rather than per sphere keeps IPOPT's
        matrices five times smaller; one SX function of an interval, mapped
        over the N intervals, keeps CasADi's graph small.
        """
        n = self.robot.n_dof
        n_obs = len(self.obstacles)
        q_a, q_b, v_a, v_b = (ca.SX.sym(name, n) for name in ("q_a", "q_b", "v_a", "v_b"))
        step = ca.SX.sym("h")
        start, end = ca.sqrt(v_a ** 2 + _SPEED_SMOOTHING ** 2), ca.sqrt(v_b ** 2 + _SPEED_SMOOTHING ** 2)
        amax = self.robot.limits.max_joint_acceleration
        if amax is not None:
            speed = 0.5 * (start + end + ca.DM(np.asarray(amax, dtype=float)) * step)
        else:
            speed = 0.5 * (start + end) + ca.sqrt((0.5 * (start - end)) ** 2 + _SPEED_SMOOTHING ** 2)
        rate = ca.DM(self.spheres.speed) @ speed                 # (S,): m/s per sphere
        lower = 0.5 * (self.lower_bounds(q_a) + self.lower_bounds(q_b) - ca.repmat(rate * step, 1, n_obs))
        groups = [np.flatnonzero(self.spheres.owner == owner) for owner in np.unique(self.spheres.owner)]
        rows = [_soft_min([lower[int(i), o] for i in members]) for o in range(n_obs) for members in groups]
        interval = ca.Function("obstacle_rows", [q_a, q_b, v_a, v_b, step], [ca.vertcat(*rows)])
        spans = ca.repmat(duration / N, 1, N)
        g = interval.map(N)(X[:n, :-1], X[:n, 1:], X[n:, :-1], X[n:, 1:], spans)     # (rows, N)
        size = len(rows) * N
        return ca.vec(g), np.full(size, self.safety_distance), np.full(size, np.inf)


def _soft_min(values: list[ca.SX]) -> ca.SX:
    """``m − κ log Σ exp(−(v − m) / κ)`` with ``m`` the minimum: smooth, never above the minimum."""
    if len(values) == 1:
        return values[0]
    low = values[0]
    for v in values[1:]:
        low = ca.fmin(low, v)
    return low - _LSE_WIDTH * ca.log(sum(ca.exp(-(v - low) / _LSE_WIDTH) for v in values))
