"""IK continuation along a task path: ``q(s)`` on the branch of ``q_start``.

:class:`IKContinuation` is the part of :class:`cpptp.paths.TaskPath` that
walks ``s`` from 0 to 1 with an adaptive step, predicting each next ``q``
from the last one's ``q'`` and ``q''`` (second-order Taylor) and correcting
it by Newton.  A step is accepted only where the correction is small against
the predicted move and ``det J`` keeps its sign (near a singularity the other
branch is close in joint space); otherwise it is halved, down to
:data:`MIN_STEP`, where the failure is reported as unreachable, singular, or
a branch jump.

How the grid is walked is the path's :class:`ContinuationScheme`:
:class:`StepByStep` here, one step after the other, or
:class:`~cpptp.paths.batched_continuation.Batched`, which takes most of the
steps at once, with the same tests.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import NDArray

from ..errors import PathError
from ..keywords import checked_keywords
from .ik import IKResult, Kinematics, newton_ik

if TYPE_CHECKING:
    from ..robots.base import ToolKinematics
    from .spline import InterpolatingSpline

#: Smallest continuation step in ``s`` before the IK continuation gives up.
MIN_STEP = 1e-10
#: Most continuation points (a memory guard).
MAX_POINTS = 1_000_000
#: A trial step this close to the next grid point lands on it (no sliver step).
GRID_SNAP = 1e-15
#: Largest Newton correction accepted, as a fraction of the predicted joint move,
#: plus an absolute slack, rad (the IK tolerance's round-off where the move is ~0).
CORRECTION_RATIO = 0.25
CORRECTION_ATOL = 1e-9
#: Newton iterations of one continuation step (from a second-order prediction).
STEP_NEWTON_ITERATIONS = 20

#: A task path's target and twists at one ``s``: position ``(3|2,)``, rotation ``(3, 3)`` (None
#: for a planar robot), ``w`` and ``w'`` ``(task_dim,)`` (:meth:`cpptp.paths.TaskPath._path_data`).
PathPoint = tuple[NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.float64]]
#: The same at ``K`` values of ``s``, each array with ``K`` rows (:meth:`cpptp.paths.TaskPath._path_arrays`).
#: The coarse pass's trial point moved onto a finer grid: ``s_try -> (s, path data there)``.
Snap = Callable[[float], tuple[float, PathPoint]]
PathArrays = tuple[NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64], NDArray[np.float64]]


@dataclass
class ContinuationNodes:
    """The accepted continuation points: ``s``, ``q``, ``q'``, ``q''`` and ``det J`` at each."""

    s: list[float] = field(default_factory=list)
    q: list[NDArray[np.float64]] = field(default_factory=list)
    dq: list[NDArray[np.float64]] = field(default_factory=list)
    ddq: list[NDArray[np.float64]] = field(default_factory=list)
    det: list[float] = field(default_factory=list)


@dataclass(frozen=True)
class _Step:
    """One accepted step: where it lands, the IK solution there, its path data and ``det J``."""

    s: float
    ik: IKResult
    data: PathPoint
    det: float
    h: float   # the step length to try next (before doubling)


class ContinuationScheme(ABC):
    """How a :class:`~cpptp.paths.TaskPath` follows its IK branch over the continuation grid.

    A scheme is given to ``TaskPath(..., continuation=...)``.  Two ship:
    :class:`StepByStep` (the default), one Newton solve per step, each
    predicted from the last accepted point; and
    :class:`~cpptp.paths.batched_continuation.Batched`, which solves most
    steps onto the grid points at once and accepts each by the same tests,
    giving the same nodes to within 1e-12 rad (1.4e-13 measured) in about
    half the time on a UR5 path of 301 points (the PtP search builds its
    paths so).
    """

    @abstractmethod
    def follow(self, path: IKContinuation, grid: NDArray[np.float64], arrays: PathArrays, on_grid: list[PathPoint],
               nodes: ContinuationNodes) -> None:
        """Append to ``nodes`` the continuation from ``grid[0]`` (its only node yet) to ``grid[-1]``.

        Parameters
        ----------
        path : IKContinuation
            The path being built; its :meth:`IKContinuation._reach` takes the
            steps one by one.
        grid : ndarray, shape (G,)
            The uniform continuation grid on ``[0, 1]``.
        arrays : tuple of ndarray
            The path's targets and twists on ``grid`` (``TaskPath._path_arrays``):
            positions ``(G, 3|2)``, rotations ``(G, 3, 3)`` or None, ``w`` and ``w'``
            ``(G, task_dim)``.
        on_grid : list of tuple
            The same, one ``(position, rotation, w, w')`` per grid point.
        nodes : ContinuationNodes
            The accepted nodes, the one at ``s = 0`` first.
        """


@checked_keywords
@dataclass(frozen=True)
class StepByStep(ContinuationScheme):
    """Each grid point reached from the node before it, one step after the other (:meth:`IKContinuation._reach`,
    which halves a step until it is accepted, refining the grid where the joints move fast)."""

    def follow(self, path: IKContinuation, grid: NDArray[np.float64], arrays: PathArrays, on_grid: list[PathPoint],
               nodes: ContinuationNodes) -> None:
        h = grid[1]
        for j in range(1, len(grid)):
            h = path._reach(nodes, grid[j], on_grid[j], h)


class IKContinuation:
    """IK continuation for a task path (mixed into :class:`~cpptp.paths.TaskPath`).

    Expects of the path: ``robot``, ``q_start``, ``ik_tolerance``, ``singular_tolerance``,
    ``max_joint_step``, ``start_tolerance``, ``spline``, ``_kin``,
    ``_path_data(s)`` and ``_joint_rates(s, q, w, wp, jac)``.  Sets
    ``s_grid``, ``q_grid``, ``_dq_grid`` and ``_ddq_grid``.
    """

    # what the path provides (see above), and what _continue sets
    robot: ToolKinematics
    q_start: NDArray[np.float64]
    ik_tolerance: float
    singular_tolerance: float
    max_joint_step: float
    start_tolerance: float
    spline: InterpolatingSpline
    _kin: Kinematics
    s_grid: NDArray[np.float64]
    q_grid: NDArray[np.float64]
    _dq_grid: NDArray[np.float64]
    _ddq_grid: NDArray[np.float64]

    if TYPE_CHECKING:
        def _path_arrays(self, s: NDArray[np.float64]) -> PathArrays: ...

        def _path_rows(self, arrays: PathArrays) -> list[PathPoint]: ...

        def _path_data(self, s: NDArray[np.float64]) -> list[PathPoint]: ...

        def _joint_rates(self, s: float, q: NDArray[np.float64], w: NDArray[np.float64], wp: NDArray[np.float64],
                         jac: NDArray[np.float64] | None = None
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...

        def _joint_rates_batch(self, q: NDArray[np.float64], w: NDArray[np.float64], wp: NDArray[np.float64],
                               jac: NDArray[np.float64]
                               ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None: ...

    def _sigma_min(self, jac: NDArray[np.float64]) -> float:
        return float(np.linalg.svd(jac, compute_uv=False)[-1])

    def _is_singular(self, jac: NDArray[np.float64], det: float) -> bool:
        """``σ_min(jac) < singular_tolerance``, with the SVD only where a cheap bound cannot decide.

        ``|det| = Π σ_i <= σ_min σ_max^(n−1)`` and ``σ_max <= |J|_F``, so
        ``|det| / |J|_F^(n−1) >= singular_tolerance`` proves ``σ_min >= singular_tolerance``.
        """
        n = jac.shape[0]
        if abs(det) >= self.singular_tolerance * float(np.sqrt(np.einsum("ij,ij->", jac, jac))) ** (n - 1):
            return False
        return self._sigma_min(jac) < self.singular_tolerance

    def _fail_pose(self, s: float) -> list[float]:
        return self.spline(np.array([s]), 0)[0].tolist()

    def _newton(self, target: PathPoint, q_guess: NDArray[np.float64], max_iter: int = STEP_NEWTON_ITERATIONS
                ) -> IKResult:
        position, rotation = target[0], target[1]
        return newton_ik(self.robot, position, rotation, q_guess, tolerance=self.ik_tolerance, max_iter=max_iter,
                         kin=self._kin)

    def _continue(self, grid_points: int, scheme: ContinuationScheme) -> None:
        """Follow the branch of ``q_start`` over a uniform grid of ``grid_points``, refined where needed.

        The node at ``s = 0`` is the IK solution from ``q_start``; ``scheme``
        finds the others (:meth:`ContinuationScheme.follow`).
        """
        grid = np.linspace(0.0, 1.0, grid_points)
        # spline targets and twists for the whole uniform grid in one batched evaluation
        arrays = self._path_arrays(grid)
        on_grid = self._path_rows(arrays)
        start = self._start_solution(on_grid[0])
        nodes = ContinuationNodes()
        jac = cast("NDArray[np.float64]", start.jacobian)   # newton_ik always returns it
        self._accept(nodes, 0.0, start.q, jac, on_grid[0], np.linalg.det(jac))
        scheme.follow(self, grid, arrays, on_grid, nodes)
        self.s_grid = np.array(nodes.s)
        self.q_grid = np.array(nodes.q)
        self._dq_grid = np.array(nodes.dq)
        self._ddq_grid = np.array(nodes.ddq)

    def _reach(self, nodes: ContinuationNodes, s_next: float, data_next: PathPoint, h: float,
               snap: Snap | None = None) -> float:
        """Steps of :meth:`_advance` until the last node is ``s_next``; returns the step length to try next."""
        while nodes.s[-1] < s_next:
            step = self._advance(nodes, s_next, data_next, h, snap)
            h = step.h
            if len(nodes.s) >= MAX_POINTS:
                raise PathError(
                    f"TaskPath: inverse kinematics continuation needs more than {MAX_POINTS} points "
                    f"by s = {step.s:.12g} (max_joint_step {self.max_joint_step} rad against joint "
                    f"speeds |dq/ds| up to {float(np.abs(nodes.dq[-1]).max()):.3g} rad): a larger "
                    "max_joint_step, or a path that moves the joints less")
            self._accept(nodes, step.s, step.ik.q, cast("NDArray[np.float64]", step.ik.jacobian), step.data, step.det)
        return h

    def _singular_rows(self, jac: NDArray[np.float64], det: NDArray[np.float64]) -> NDArray[np.bool_]:
        """:meth:`_is_singular` for a stack ``jac`` (K, n, n) with determinants ``det`` (K,)."""
        n = jac.shape[1]
        bound = self.singular_tolerance * np.sqrt(np.einsum("kij,kij->k", jac, jac)) ** (n - 1)
        singular = np.zeros(len(jac), dtype=bool)
        unsure = np.flatnonzero(~(np.abs(det) >= bound))
        if unsure.size:
            singular[unsure] = np.linalg.svd(jac[unsure], compute_uv=False)[:, -1] < self.singular_tolerance
        return singular

    def _start_solution(self, data: PathPoint) -> IKResult:
        """The IK solution at ``s = 0`` from ``q_start``, which must be near it."""
        res = newton_ik(self.robot, data[0], data[1], self.q_start, tolerance=self.ik_tolerance, kin=self._kin)
        if not res.ok:
            raise PathError(
                f"TaskPath: inverse kinematics fails at s = 0: pose {self._fail_pose(0.0)} not reached "
                f"from q_start {self.q_start.tolist()} (pose error {res.residual:.3g}; unreachable "
                f"pose or q_start too far)")
        offset = float(np.max(np.abs(res.q - self.q_start)))
        if offset > self.start_tolerance:
            raise PathError(
                f"TaskPath: the IK solution at s = 0 is {offset:.3g} rad from q_start (start_tolerance "
                f"{self.start_tolerance:g} rad): q = {res.q.tolist()}, q_start = {self.q_start.tolist()}; "
                f"give a q_start near the first pose on the branch wanted")
        return res

    def _accept(self, nodes: ContinuationNodes, s: float, q: NDArray[np.float64], jac: NDArray[np.float64],
                data: PathPoint, det: float) -> None:
        """Append a solved point with its ``q'``, ``q''``; a singular Jacobian there raises."""
        if self._is_singular(jac, det):
            sig = self._sigma_min(jac)
            raise PathError(
                f"TaskPath: singular Jacobian at s = {s:.12g}: smallest singular value "
                f"{sig:.3g} < singular_tolerance {self.singular_tolerance:.3g} at pose {self._fail_pose(s)}, "
                f"q = {q.tolist()}")
        dq, ddq = self._joint_rates(s, q, data[2], data[3], jac)
        nodes.s.append(s)
        nodes.q.append(q)
        nodes.dq.append(dq)
        nodes.ddq.append(ddq)
        nodes.det.append(det)

    def _advance(self, nodes: ContinuationNodes, s_next: float, data_next: PathPoint, h: float,
                 snap: Snap | None = None) -> _Step:
        """One step from the last node towards ``s_next``: the doubled step, halved until accepted.

        ``snap`` (the coarse pass of the batched continuation only): ``s_try -> (s, data)``, a
        trial point moved onto a finer grid whose path data are known already.
        """
        s_cur, q_cur, det_cur = nodes.s[-1], nodes.q[-1], nodes.det[-1]
        h = min(2.0 * h, s_next - s_cur)
        while True:
            s_try = s_next if s_cur + h >= s_next - GRID_SNAP else s_cur + h
            if s_try == s_next:
                data = data_next
            elif snap is not None:
                s_try, data = snap(s_try)
            else:
                data = self._path_data(np.array([s_try]))[0]
            dh = s_try - s_cur
            q_pred = q_cur + dh * nodes.dq[-1] + 0.5 * dh * dh * nodes.ddq[-1]
            res = self._newton(data, q_pred)
            jump = float(np.max(np.abs(res.q - q_cur)))
            crossed = False
            if res.ok and jump <= self.max_joint_step:
                correction = float(np.max(np.abs(res.q - q_pred)))
                predicted = float(np.max(np.abs(q_pred - q_cur)))
                det_new = np.linalg.det(cast("NDArray[np.float64]", res.jacobian))   # newton_ik always sets it
                if correction <= CORRECTION_RATIO * predicted + CORRECTION_ATOL and det_new * det_cur > 0.0:
                    return _Step(s_try, res, data, det_new, h)
                crossed = det_new * det_cur <= 0.0
            h = 0.5 * dh
            if h < MIN_STEP:
                raise self._step_failure(res, s_cur, s_try, q_cur, dh, jump, crossed)

    def _step_failure(self, res: IKResult, s_cur: float, s_try: float, q_cur: NDArray[np.float64], dh: float,
                      jump: float, crossed: bool) -> PathError:
        """Why no step from ``s_cur`` could be accepted: unreachable, a singularity, or a branch jump."""
        sig = self._sigma_min(self._kin.pose_jacobian(q_cur)[2])
        if not res.ok:
            return PathError(
                f"TaskPath: inverse kinematics fails at s = {s_try:.12g}: pose "
                f"{self._fail_pose(s_try)} is unreachable on the branch of q_start "
                f"(pose error {res.residual:.3g}; path followed up to s = {s_cur:.12g}, "
                f"smallest singular value there {sig:.3g})")
        if crossed:
            return PathError(
                f"TaskPath: singular Jacobian between s = {s_cur:.12g} and {s_try:.12g}: "
                f"det J changes sign there (the path passes through a singularity), pose "
                f"{self._fail_pose(s_try)}; smallest singular value {sig:.3g} at s = "
                f"{s_cur:.12g} (singular_tolerance {self.singular_tolerance:.3g})")
        return PathError(
            f"TaskPath: branch jump at s = {s_try:.12g}: the IK solution moves "
            f"{jump:.3g} rad over Δs = {dh:.3g} (max_joint_step {self.max_joint_step}) "
            f"or crosses det J = 0 (a singularity between s = {s_cur:.12g} and "
            f"{s_try:.12g}), pose {self._fail_pose(s_try)}; smallest singular value "
            f"{sig:.3g}")
