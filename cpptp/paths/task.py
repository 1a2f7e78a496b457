"""Task-space paths: a spline of tool poses, joint path by IK continuation (docs/theory.md 2).

The tool pose ``w(s)`` is a B-spline through the given poses (position and
Cardan angles, or planar ``(x, y)``) on a chordal parameter.  ``q(s)`` follows
it by inverse kinematics continued along ``s`` from ``q_start``, staying on
one branch; ``q'`` and ``q''`` come exactly from docs/theory.md eqs. (2)–(3):

    q'  = J⁻¹ w,                 w  = [p'; E(α, β) θ'],
    q'' = J⁻¹ (w' − J̇ q'),       w' = [p''; E'(θ, θ') θ' + E θ''],

with ``θ = (α, β, γ)`` and ``J̇ q' = robot.drift(q, q')``.
"""

from __future__ import annotations

import math
from typing import Literal, cast, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..errors import CpptpValueError, PathError
from ..keywords import checked_keywords
from ..memory import memory_guard
from ..rotations import cardan_rate_matrices, cardan_rate_matrix_derivatives, matrices_from_cardan
from .base import Path
from ..robots.base import ToolKinematics
from .continuation import (STEP_NEWTON_ITERATIONS, ContinuationScheme, IKContinuation, PathArrays, PathPoint,
                           StepByStep)
from .ik import IK_TOL, IKResult, kinematics, task_rows
from .ik_batch import newton_ik_batch
from .redundancy import AugmentedKinematics, NullSpace, Redundancy, RedundancyCoordinate, start_on_self_motion
from .spline import InterpolatingSpline, check_degree, check_points, chordal_parameters

#: Smallest ``max_joint_step``, rad (the continuation would need millions of IK points).
MIN_JOINT_STEP = 1e-6
#: Step in ``s`` of the fourth-order differences of ``q''`` that give ``q'''``
#: (round-off about 1e-12 / DDDQ_STEP against truncation about DDDQ_STEP**4).
DDDQ_STEP = 1e-3
#: ``s`` this close to a continuation point takes that point's ``q, q', q''`` without a new
#: IK solve: the Taylor error, ``|q'| NODE_MATCH_TOL`` < 1e-12 rad for ``|q'| < 100`` rad,
#: is below the IK tolerance (round-off between two ``linspace`` grids is ~1e-16).
NODE_MATCH_TOL = 1e-14
#: Peak memory of the IK continuation per grid point and joint, bytes: measured 516 (seed arm)
#: and 248 (UR5) at grid_points = 4001 by benchmarks/memory_estimates.py; with a margin.
GRID_POINT_BYTES_PER_JOINT = 800


def _positive(name: str, value: object, allow_zero: bool = False) -> float:
    return (check.nonnegative if allow_zero else check.positive)(name, value)


def _continuous_cardan(angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cardan angles made continuous along the poses, same rotations.

    Every rotation has two Cardan forms, ``(α, β, γ)`` and
    ``(α + π, π − β, γ + π)``, each up to 2π shifts; for every pose after the
    first the form nearest the previous pose (max-norm) is kept.
    """
    out = np.array(angles, dtype=float)
    for j in range(1, len(out)):
        prev = out[j - 1]
        best = None
        a, b, g = out[j]
        for cand in (np.array([a, b, g]), np.array([a + math.pi, math.pi - b, g + math.pi])):
            cand = cand + 2.0 * math.pi * np.round((prev - cand) / (2.0 * math.pi))
            if best is None or np.max(np.abs(cand - prev)) < np.max(np.abs(best - prev)):
                best = cand
        out[j] = best
    return out


@checked_keywords
class TaskPath(IKContinuation, Path):
    """A tool path through task-space poses, followed in joint space by IK continuation.

    Parameters
    ----------
    poses : array, shape (m+1, 6) or (m+1, 2)
        ``(x, y, z, α, β, γ)`` in m and rad with ``R = Rx(α) Ry(β) Rz(γ)``, or
        ``(x, y)`` in m for a planar robot (``robot.task_dim == 2``).  The angle
        columns are made continuous along the points (2π shifts and the second
        Cardan form ``(α + π, π − β, γ + π)``, whichever is nearest the previous
        pose), so that a step from ``3.1`` to ``−3.1`` rad turns by 0.08 rad,
        not 6.2; the adjusted
        poses (same rotations) are kept in :attr:`poses`.
    robot : Robot
        ``n_dof`` equal to ``task_dim`` (6 for the UR5, 2 for Planar2DoF), or
        one more (7 for the Panda): then ``redundancy`` picks ``q(s)`` among
        the configurations reaching each pose.
    q_start : array, shape (n_dof,)
        Joint angles at (or near) the first pose; picks the IK branch.
        ``q(0)`` is the Newton solution from ``q_start``.
    degree : int, default 4
        Degree of the task-space spline (see :class:`JointPath` for the knots
        and for what fewer than ``degree + 1`` poses give: two poses, a
        straight line in position and in Cardan angles).
    length_scale : float, default 0.1
        m per rad: the chord between poses is
        ``sqrt(|Δp|² + length_scale² |Δθ|²)``.  0 gives the seed's chord on
        positions only (then a pure reorientation between two poses is a zero
        chord and raises).  Ignored for planar poses.
    grid_points : int, default 201
        Uniform ``s`` grid of the IK continuation (refined where the joints
        move fast).  Evaluation at any ``s`` warm-starts Newton from the
        nearest grid solution (second-order Taylor predictor).
    max_joint_step : float, default 0.1
        Largest joint change, rad (max-norm), between neighbouring continuation
        points; a larger one is a branch jump.
    singular_tolerance : float, default 1e-6
        Smallest admissible singular value of the task Jacobian.
    ik_tolerance : float, default 1e-12
        Pose tolerance of every IK solution (max-norm, m and rad).
    start_tolerance : float, default 0.5
        Largest distance (rad, max-norm) between ``q_start`` and the IK
        solution found from it at ``s = 0``; further raises (another branch).
    continuation : ContinuationScheme, default StepByStep()
        How the continuation walks its grid: :class:`~cpptp.paths.StepByStep`,
        or :class:`~cpptp.paths.Batched`, which solves most continuation steps
        at once, with the nodes of ``StepByStep()`` to within 1e-12 rad
        (1.4e-13 measured) and its refinements and errors (docs/paths.md);
        the PtP search builds its paths so.
    redundancy : Redundancy, optional
        For a robot with ``n_dof = task_dim + 1`` only (default there:
        :class:`~cpptp.paths.NullSpace`, the self-motion keeping the distance
        from the joint limits best): :class:`~cpptp.paths.NullSpace` or
        :class:`~cpptp.paths.HeldJoint` (:mod:`cpptp.paths.redundancy`).  The
        continuation, the evaluation and eqs. (2)–(3) then run on the
        augmented task ``[pose; r(q)]`` with its square Jacobian.  At ``s = 0``
        the first pose is solved from ``q_start`` (``start_tolerance`` bounds
        that step), then the redundancy is resolved from there.

    Raises
    ------
    PathError
        At construction, with the ``s`` where it happens, for an unreachable
        pose, a branch jump or a singular Jacobian along the path; bad
        arguments raise :class:`CpptpValueError`.

    Notes
    -----
    ``dddq`` is a fourth-order finite difference of ``ddq`` with step 1e-3
    (central, one-sided within 2e-3 of the ends; 4 or 5 extra IK evaluations
    per point); the DP does not use it.  Where ``q'''`` jumps (a knot of a
    cubic spline) it smooths the jump.
    """

    def __init__(self, poses: ArrayLike, robot: ToolKinematics, q_start: ArrayLike, degree: int = 4,
                 length_scale: float = 0.1, *, grid_points: int = 201, max_joint_step: float = 0.1,
                 singular_tolerance: float = 1e-6, ik_tolerance: float = IK_TOL, start_tolerance: float = 0.5,
                 continuation: ContinuationScheme = StepByStep(), redundancy: Redundancy | None = None) -> None:
        for attr in ("task_dim", "n_dof", "jacobian", "drift", "forward_kinematics"):
            if not hasattr(robot, attr):
                raise CpptpValueError(f"robot must be a cpptp Robot, got {robot!r} (no {attr})")
        self.robot = robot
        self._rows = task_rows(robot)
        self._kin = kinematics(robot)
        dim = robot.task_dim
        if robot.n_dof not in (dim, dim + 1):
            raise CpptpValueError(
                f"TaskPath needs robot.n_dof == robot.task_dim or task_dim + 1 (one redundant joint), got "
                f"n_dof {robot.n_dof} and task_dim {dim}")
        if robot.n_dof == dim and redundancy is not None:
            raise CpptpValueError(
                f"redundancy = {redundancy!r} is for a robot with one joint more than task dimensions; "
                f"{robot!r} has n_dof {robot.n_dof} = task_dim {dim}: leave redundancy out")
        self.degree = check_degree(degree)
        self.length_scale = _positive("length_scale", length_scale, allow_zero=True)
        self.singular_tolerance = _positive("singular_tolerance", singular_tolerance)
        self.max_joint_step = _positive("max_joint_step", max_joint_step)
        if self.max_joint_step < MIN_JOINT_STEP:
            raise CpptpValueError(f"max_joint_step = {max_joint_step!r} rad must be >= {MIN_JOINT_STEP} rad "
                                  "(the continuation would need millions of IK points)")
        self.ik_tolerance = _positive("ik_tolerance", ik_tolerance)
        self.start_tolerance = _positive("start_tolerance", start_tolerance)
        if isinstance(grid_points, bool) or not isinstance(grid_points, (int, np.integer)) or grid_points < 2:
            raise CpptpValueError(f"grid_points must be an integer >= 2, got {grid_points!r}")
        memory_guard("grid_points", grid_points, float(grid_points), GRID_POINT_BYTES_PER_JOINT * dim,
                     "continuation points")
        poses = check_points("poses", poses, dim)
        weights = None
        if dim == 6:
            poses[:, 3:] = _continuous_cardan(poses[:, 3:])
            weights = np.array([1.0, 1.0, 1.0] + [self.length_scale] * 3)
        self.poses = poses
        self.s_points = chordal_parameters(poses, "poses", weights)
        self.spline = InterpolatingSpline(self.s_points, poses, self.degree)
        self.q_start = robot.check_state("q_start", q_start)
        self.continuation: ContinuationScheme = check.instance(
            "continuation", continuation, ContinuationScheme,
            "a ContinuationScheme (cpptp.paths.StepByStep() or cpptp.paths.Batched())")
        #: The redundancy's extra equation ``r(q) = r*(s)`` (None for ``n_dof == task_dim``).
        self.redundancy: Redundancy | None = None
        self._coordinate: RedundancyCoordinate | None = None
        self._task_kin = self._kin
        if robot.n_dof == dim + 1:
            self.redundancy = check.instance("redundancy", NullSpace() if redundancy is None else redundancy,
                                             Redundancy, "a Redundancy (cpptp.paths.NullSpace() or HeldJoint(joint, values))")
            self._coordinate = self.redundancy.bind(robot, self.q_start, self.s_points, self.degree)
            self._kin = AugmentedKinematics(self._task_kin, self._coordinate)
        self._continue(int(grid_points), self.continuation)

    # -- task-space spline ---------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return self.robot.n_dof

    def pose(self, s: ArrayLike) -> NDArray[np.float64]:
        """Spline pose ``w(s)``: shape ``(task_dim,)`` or ``(K, task_dim)`` (m, rad)."""
        from .base import check_s

        arr, scalar = check_s(s)
        out = self.spline(arr, 0)
        return out[0] if scalar else out

    def _targets(self, s: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """Target positions ``(K, 3|2)`` and rotations ``(K, 3, 3)`` (or None)."""
        z = self.spline(s, 0)
        dim = 3 if self.robot.task_dim == 6 else 2
        position = z[:, :dim]
        if self._coordinate is not None:     # the redundancy's target r*(s) rides as a last column
            position = np.concatenate([position, self._coordinate.targets(s, 0)[:, None]], axis=1)
        return position, (matrices_from_cardan(z[:, 3:]) if dim == 3 else None)

    @overload
    def _twists(self, s: NDArray[np.float64], need_second: Literal[True]
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    @overload
    def _twists(self, s: NDArray[np.float64], need_second: bool
                ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]: ...
    def _twists(self, s: NDArray[np.float64], need_second: bool
                ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """``w`` and (if asked) ``w'``, each ``(K, n_dof)``: docs/theory.md eq. (2)-(3) right sides,
        with ``r*'`` and ``r*''`` last on a redundant robot."""
        w, wp = self._task_twists(s, need_second)
        coordinate = self._coordinate
        if coordinate is None:
            return w, wp
        w = np.concatenate([w, coordinate.targets(s, 1)[:, None]], axis=1)
        if wp is not None:
            wp = np.concatenate([wp, coordinate.targets(s, 2)[:, None]], axis=1)
        return w, wp

    def _task_twists(self, s: NDArray[np.float64], need_second: bool
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """The tool's ``w`` and (if asked) ``w'``, each ``(K, task_dim)``."""
        z1 = self.spline(s, 1)
        z2 = self.spline(s, 2) if need_second else None
        if self.robot.task_dim != 6:
            return z1, z2
        z0 = self.spline(s, 0)
        ang, rate = z0[:, 3:], z1[:, 3:]
        e_mat = cardan_rate_matrices(ang)
        w = z1.copy()
        w[:, 3:] = np.einsum("kij,kj->ki", e_mat, rate)
        if z2 is None:   # not need_second
            return w, None
        wp = z2.copy()
        wp[:, 3:] = (np.einsum("kij,kj->ki", cardan_rate_matrix_derivatives(ang, rate), rate)
                     + np.einsum("kij,kj->ki", e_mat, z2[:, 3:]))
        return w, wp

    def _start_solution(self, data: PathPoint) -> IKResult:
        if self._coordinate is None:
            return super()._start_solution(data)
        return start_on_self_motion(self.robot, self._task_kin, cast("AugmentedKinematics", self._kin), data,
                                    self.q_start, self.ik_tolerance, self.start_tolerance)

    # -- joint derivatives at a solved point -------------------------------------------
    @overload
    def _joint_rates(self, s: float, q: NDArray[np.float64], w: NDArray[np.float64], wp: NDArray[np.float64],
                     jac: NDArray[np.float64] | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    @overload
    def _joint_rates(self, s: float, q: NDArray[np.float64], w: NDArray[np.float64], wp: None,
                     jac: NDArray[np.float64] | None = None) -> tuple[NDArray[np.float64], None]: ...
    def _joint_rates(self, s: float, q: NDArray[np.float64], w: NDArray[np.float64], wp: NDArray[np.float64] | None,
                     jac: NDArray[np.float64] | None = None
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """``q'`` (and ``q''`` if ``wp`` is given) at one point by eqs. (2)-(3)."""
        if jac is None:
            jac = self._kin.pose_jacobian(q)[2]
        try:
            dq = cast("NDArray[np.float64]", np.linalg.solve(jac, w))
            ddq = None
            if wp is not None:
                ddq = cast("NDArray[np.float64]", np.linalg.solve(jac, wp - self._kin.drift(q, dq)))
        except np.linalg.LinAlgError:
            raise PathError(f"TaskPath: singular Jacobian at s = {s:.12g} (q = {q.tolist()})") from None
        return dq, ddq

    @staticmethod
    def _batched_solve(s: NDArray[np.float64], q: NDArray[np.float64], jac: NDArray[np.float64],
                       rhs: NDArray[np.float64]) -> NDArray[np.float64]:
        """Solve ``jac[k] x[k] = rhs[k]`` for all ``k``; PathError naming ``s`` if singular."""
        try:
            return cast("NDArray[np.float64]", np.linalg.solve(jac, rhs[..., None])[..., 0])
        except np.linalg.LinAlgError:
            for k in range(len(s)):
                if np.linalg.matrix_rank(jac[k]) < jac.shape[1]:
                    raise PathError(
                        f"TaskPath: singular Jacobian at s = {s[k]:.12g} (q = {q[k].tolist()})") from None
            raise

    def _path_arrays(self, s: NDArray[np.float64]) -> PathArrays:
        """Targets and twists at ``s`` (K,): positions, rotations (or None), ``w`` and ``w'``, each of K rows."""
        pos, rot = self._targets(s)
        w, wp = self._twists(s, True)
        return pos, rot, w, wp

    @staticmethod
    def _path_rows(arrays: PathArrays) -> list[PathPoint]:
        """The arrays of :meth:`_path_arrays` as one ``(position, rotation, w, w')`` tuple per point."""
        pos, rot, w, wp = arrays
        return [(pos[k], None if rot is None else rot[k], w[k], wp[k]) for k in range(len(pos))]

    def _path_data(self, s: NDArray[np.float64]) -> list[PathPoint]:
        """Targets and twists at ``s`` (K,): a list of ``(position, rotation, w, w')`` per point."""
        return self._path_rows(self._path_arrays(s))

    def _joint_rates_batch(self, q: NDArray[np.float64], w: NDArray[np.float64], wp: NDArray[np.float64],
                           jac: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """:meth:`_joint_rates` at K points at once, ``(q', q'')`` each (K, n); None if a Jacobian is singular."""
        try:
            dq = cast("NDArray[np.float64]", np.linalg.solve(jac, w[..., None])[..., 0])
            ddq = cast("NDArray[np.float64]", np.linalg.solve(jac, (wp - self._kin.drifts(q, dq))[..., None])[..., 0])
        except np.linalg.LinAlgError:
            return None
        return dq, ddq


    # -- evaluation ---------------------------------------------------------------------
    def _nearest_nodes(self, s: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.bool_]]:
        """Index of the continuation point nearest each ``s`` (K,), and whether it is ``s`` itself."""
        nodes = self.s_grid
        idx = np.clip(np.searchsorted(nodes, s), 1, len(nodes) - 1)
        left = s - nodes[idx - 1] < nodes[idx] - s
        idx = np.where(left, idx - 1, idx)
        return idx, np.abs(s - nodes[idx]) <= NODE_MATCH_TOL

    def _solve_q(self, s: NDArray[np.float64], idx: NDArray[np.intp]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """IK at validated ``s`` (K,), warm-started from the continuation points ``idx``.

        Returns ``q`` (K, n) and the task Jacobians there (K, task_dim, n).
        """
        delta = (s - self.s_grid[idx])[:, None]
        q_pred = self.q_grid[idx] + delta * self._dq_grid[idx] + 0.5 * delta ** 2 * self._ddq_grid[idx]
        pos, rot = self._targets(s)
        res = newton_ik_batch(self._kin, pos, rot, q_pred, tolerance=self.ik_tolerance,
                              max_iter=STEP_NEWTON_ITERATIONS)
        jumped = np.abs(res.q - self.q_grid[idx]).max(axis=1) > 2.0 * self.max_joint_step
        bad = np.flatnonzero(~res.ok | jumped)
        if bad.size:            # the first point in s that fails, as a loop over the points would report it
            k = bad[0]
            if not res.ok[k]:
                raise PathError(
                    f"TaskPath: inverse kinematics fails at s = {s[k]:.12g}: pose "
                    f"{self._fail_pose(s[k])} (pose error {res.residual[k]:.3g})")
            raise PathError(
                f"TaskPath: branch jump at s = {s[k]:.12g}: IK solution {res.q[k].tolist()} is far "
                f"from the continuation point {self.q_grid[idx[k]].tolist()}")
        return res.q, res.jacobian

    def _derivatives(self, s: NDArray[np.float64], orders: tuple[int, ...]) -> list[NDArray[np.float64]]:
        if len(s) == 0:
            return [np.empty((0, self.n_dof)) for _ in orders]
        if 3 in orders:
            lower = tuple(o for o in orders if o < 3)
            vals = dict(zip(lower, self._derivatives(s, lower))) if lower else {}
            vals[3] = self._dddq(s)
            return [vals[k] for k in orders]
        top = max(orders)
        idx, on_node = self._nearest_nodes(s)
        # At a continuation point q, q' and q'' are known already (same IK tolerance, same
        # eqs. (2)-(3)); the DP grid of a PtP search is made one of them (grid_points = N + 1).
        result = {0: self.q_grid[idx].copy(), 1: self._dq_grid[idx].copy(), 2: self._ddq_grid[idx].copy()}
        off = np.flatnonzero(~on_node)
        if off.size:
            so = s[off]
            q, jac = self._solve_q(so, idx[off])
            result[0][off] = q
            if top >= 1:
                # eqs. (2)-(3), with one batched solve per derivative order
                w, wp = self._twists(so, top >= 2)
                # the SVD only where the determinant bound of _singular_rows cannot decide
                singular = np.flatnonzero(self._singular_rows(jac, np.linalg.det(jac)))
                if singular.size:
                    sig = np.full(len(so), np.inf)
                    sig[singular] = np.linalg.svd(jac[singular], compute_uv=False)[:, -1]
                    k = int(np.argmin(sig))
                    raise PathError(
                        f"TaskPath: singular Jacobian at s = {so[k]:.12g}: smallest singular value "
                        f"{sig[k]:.3g} < singular_tolerance {self.singular_tolerance:.3g}, q = {q[k].tolist()}")
                dq = self._batched_solve(so, q, jac, w)
                result[1][off] = dq
                if top >= 2:
                    drift = self._kin.drifts(q, dq)
                    wp = cast("NDArray[np.float64]", wp)   # _twists gives w' for top >= 2
                    result[2][off] = self._batched_solve(so, q, jac, wp - drift)
        return [result[k] for k in orders]

    def _dddq(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Fourth-order finite differences of ``q''``: central inside, one-sided near the ends."""
        h = DDDQ_STEP
        lo = s < 2.0 * h
        hi = (s > 1.0 - 2.0 * h) & ~lo
        mid = ~(lo | hi)
        out = np.empty((len(s), self.n_dof))
        one_sided = ((0, 1, 2, 3, 4), (-25.0, 48.0, -36.0, 16.0, -3.0))
        stencils = [(mid, 1.0, ((-2, -1, 1, 2), (1.0, -8.0, 8.0, -1.0))),
                    (lo, 1.0, one_sided), (hi, -1.0, one_sided)]
        for mask, sign, (offsets, weights) in stencils:
            if not mask.any():
                continue
            sm = s[mask]
            m = len(sm)
            f = self._derivatives(np.concatenate([sm + sign * o * h for o in offsets]), (2,))[0]
            acc = sum(wt * f[i * m:(i + 1) * m] for i, wt in enumerate(weights))
            out[mask] = sign * acc / (12.0 * h)
        return out

    def __repr__(self) -> str:
        return (f"TaskPath(robot={self.robot!r}, n_points={len(self.poses)}, degree={self.degree}, "
                f"grid={len(self.s_grid)} points)")
