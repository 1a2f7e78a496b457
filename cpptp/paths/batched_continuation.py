"""The batched IK continuation of a task path: the :class:`Batched` scheme.

:class:`BatchedSteps` follows every ``coarse_stride``-th grid point step by
step, then solves the steps onto all grid points at once and hands them to
:meth:`Batched.follow` one by one, each accepted by the tests of a
step-by-step step against the node before it (see docs/paths.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .. import validation as check
from ..errors import CpptpValueError, PathError
from ..keywords import checked_keywords
from .continuation import (CORRECTION_ATOL, CORRECTION_RATIO, STEP_NEWTON_ITERATIONS, ContinuationNodes,
                           ContinuationScheme, PathArrays, PathPoint)
from .ik_batch import newton_ik_batch

if TYPE_CHECKING:
    from .continuation import IKContinuation

#: Default ``Batched.coarse_stride``.  The batched continuation first follows every
#: coarse_stride-th grid point step by step (refined where the joints move fast); the steps
#: onto the grid points between them start Newton from a prediction off the quintic Hermite
#: interpolant through those nodes (error ~(coarse_stride Δs)^6).  8 on the UR5 PtP paths of
#: N = 300: 56 steps one by one per path, against 82 for 4 and 301 for none
#: (``max_joint_step`` keeps it above ~40).
COARSE_STRIDE = 8
#: Largest difference, rad, between the prediction a batched step started Newton from and the
#: one :meth:`IKContinuation._advance` makes from the node before it.  Newton's result moves
#: by ~1e-5 of a change of its start (it ends one quadratic step from a prediction ~1e-5
#: off): on the UR5 paths of tests/test_continuation_batch.py the nodes are those of the
#: step-by-step continuation to 1.4e-13 rad.
PREDICTION_MATCH_TOL = 1e-6
#: A trial point of the coarse pass this close (in s) to a grid point is moved onto it.
SNAP_TOL = 1e-12
#: Fewest grid points for which the batched continuation is tried, in coarse strides.
MIN_BATCH_STRIDES = 4


@checked_keywords
@dataclass(frozen=True)
class Batched(ContinuationScheme):
    """Most continuation steps solved at once, each accepted by the tests of a step-by-step step.

    Every ``coarse_stride``-th grid point is followed step by step first (as
    :class:`~cpptp.paths.continuation.StepByStep` does); the Taylor
    predictions onto all grid points then come from the quintic Hermite
    interpolant through those nodes, and their Newton solves run as one batch
    (:class:`BatchedSteps`).  Each batched step must have started Newton
    within :data:`PREDICTION_MATCH_TOL` of the prediction a step-by-step step
    makes from the node before it, and pass that step's tests; from the
    first grid point where that fails the continuation goes on step by step,
    and returns to the batch where a full grid step is next.  A grid of fewer
    than ``4 coarse_stride`` points is followed step by step throughout.

    Parameters
    ----------
    coarse_stride : int, default 8
        Grid steps between the nodes of the coarse pass, a power of 2 (a
        halved coarse step then lands on a grid point, whose path data are
        known already).
    """

    coarse_stride: int = COARSE_STRIDE

    def __post_init__(self) -> None:
        stride = check.integer("coarse_stride", self.coarse_stride, lower=2)
        if stride & (stride - 1):
            raise CpptpValueError(f"coarse_stride = {stride} must be a power of 2")
        object.__setattr__(self, "coarse_stride", stride)

    def follow(self, path: IKContinuation, grid: NDArray[np.float64], arrays: PathArrays, on_grid: list[PathPoint],
               nodes: ContinuationNodes) -> None:
        batch = None
        if len(grid) >= MIN_BATCH_STRIDES * self.coarse_stride:
            batch = BatchedSteps.build(path, grid, arrays, on_grid, nodes, self.coarse_stride)
        h = grid[1]
        j = 1
        while j < len(grid):
            # a batch takes only full grid steps, which is what _advance tries from a grid point
            # whose last step was at least half the next one
            if batch is not None and nodes.s[-1] == grid[j - 1] and 2.0 * h >= grid[j] - grid[j - 1]:
                taken = batch.accept(path, nodes, j)
                if taken:
                    j += taken
                    h = grid[j - 1] - grid[j - 2]
                    continue
            h = path._reach(nodes, grid[j], on_grid[j], h)
            j += 1


def quintic_hermite(s_nodes: NDArray[np.float64], q: NDArray[np.float64], dq: NDArray[np.float64],
                    ddq: NDArray[np.float64], s: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The quintic Hermite interpolant of ``q, q', q''`` given at ``s_nodes`` (M,), and its first two
    derivatives, at ``s`` (K,): three arrays of shape (K, n).  At a node it returns that node's values."""
    i = np.clip(np.searchsorted(s_nodes, s, side="right") - 1, 0, len(s_nodes) - 2)
    h = (s_nodes[i + 1] - s_nodes[i])[:, None]
    t = (s - s_nodes[i])[:, None] / h
    t2 = t * t
    t3, t4, t5 = t2 * t, t2 * t2, t2 * t2 * t
    q0, q1, v0, v1, a0, a1 = q[i], q[i + 1], dq[i], dq[i + 1], ddq[i], ddq[i + 1]
    value = ((1.0 - 10.0 * t3 + 15.0 * t4 - 6.0 * t5) * q0 + (10.0 * t3 - 15.0 * t4 + 6.0 * t5) * q1
             + h * ((t - 6.0 * t3 + 8.0 * t4 - 3.0 * t5) * v0 + (-4.0 * t3 + 7.0 * t4 - 3.0 * t5) * v1)
             + h * h * ((0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5) * a0 + (0.5 * t3 - t4 + 0.5 * t5) * a1))
    b = 30.0 * t2 - 60.0 * t3 + 30.0 * t4
    first = (b * (q1 - q0) / h + (1.0 - 18.0 * t2 + 32.0 * t3 - 15.0 * t4) * v0
             + (-12.0 * t2 + 28.0 * t3 - 15.0 * t4) * v1
             + h * ((t - 4.5 * t2 + 6.0 * t3 - 2.5 * t4) * a0 + (1.5 * t2 - 4.0 * t3 + 2.5 * t4) * a1))
    c = 60.0 * t - 180.0 * t2 + 120.0 * t3
    second = (c * (q1 - q0) / (h * h) + ((-36.0 * t + 96.0 * t2 - 60.0 * t3) * v0
                                         + (-24.0 * t + 84.0 * t2 - 60.0 * t3) * v1) / h
              + (1.0 - 9.0 * t + 18.0 * t2 - 10.0 * t3) * a0 + (3.0 * t - 12.0 * t2 + 10.0 * t3) * a1)
    return value, first, second


@dataclass
class BatchedSteps:
    """The continuation's steps onto every grid point, solved at once (see :meth:`Batched.follow`).

    Row ``k`` is the step onto grid point ``k + 1``: ``prediction`` is the
    second-order Taylor prediction :meth:`IKContinuation._advance` makes from
    grid point ``k``, here from the quintic Hermite interpolant through a
    coarser continuation (its value and derivatives at grid point ``k``),
    and ``q`` the Newton solution from it, with ``q'``, ``q''`` and ``det J``
    there.  ``usable`` marks the rows whose Newton solve converged with a
    regular Jacobian; the others are left to :meth:`IKContinuation._advance`.
    """

    s: NDArray[np.float64]
    prediction: NDArray[np.float64]
    q: NDArray[np.float64]
    dq: NDArray[np.float64]
    ddq: NDArray[np.float64]
    det: NDArray[np.float64]
    usable: NDArray[np.bool_]

    @classmethod
    def build(cls, path: IKContinuation, grid: NDArray[np.float64], arrays: PathArrays, on_grid: list[PathPoint],
              start: ContinuationNodes, coarse_stride: int = COARSE_STRIDE) -> BatchedSteps | None:
        """Follow every ``coarse_stride``-th grid point step by step, then take all steps at once from the
        interpolant through those; None where the coarse continuation fails (the step-by-step
        continuation then meets the failure and reports it)."""
        coarse = ContinuationNodes(list(start.s), list(start.q), list(start.dq), list(start.ddq), list(start.det))
        index = np.unique(np.r_[np.arange(0, len(grid), coarse_stride), len(grid) - 1])
        h = grid[index[1]]
        last = len(grid) - 1

        def snap(s: float) -> tuple[float, PathPoint]:
            """A halved coarse step lands on a grid point (coarse_stride is a power of 2), up to
            round-off: take that point and its data (the coarse nodes only make guesses)."""
            m = int(round(s * last))
            if abs(grid[m] - s) <= SNAP_TOL:
                return grid[m], on_grid[m]
            return s, path._path_data(np.array([s]))[0]

        try:
            for j in index[1:].tolist():
                h = path._reach(coarse, grid[j], on_grid[j], h, snap)
        except PathError:
            return None
        q, dq, ddq = quintic_hermite(np.array(coarse.s), np.array(coarse.q), np.array(coarse.dq),
                                     np.array(coarse.ddq), grid[:-1])
        dh = np.diff(grid)[:, None]
        prediction = q + dh * dq + 0.5 * dh * dh * ddq
        pos_all, rot_all, w_all, wp_all = arrays
        pos, rot, w, wp = pos_all[1:], None if rot_all is None else rot_all[1:], w_all[1:], wp_all[1:]
        ik = newton_ik_batch(path._kin, pos, rot, prediction, tolerance=path.ik_tolerance,
                             max_iter=STEP_NEWTON_ITERATIONS)
        det = np.linalg.det(ik.jacobian)
        usable = ik.ok & np.isfinite(det) & ~path._singular_rows(ik.jacobian, det)
        dq, ddq = np.full_like(ik.q, np.nan), np.full_like(ik.q, np.nan)
        rows = np.flatnonzero(usable)
        rates = path._joint_rates_batch(ik.q[rows], w[rows], wp[rows], ik.jacobian[rows]) if rows.size else None
        if rates is None:
            usable[:] = False
        else:
            dq[rows], ddq[rows] = rates
            usable &= np.isfinite(ddq).all(axis=1)
        return cls(s=grid[1:], prediction=prediction, q=ik.q, dq=dq, ddq=ddq, det=det, usable=usable)

    def accept(self, path: IKContinuation, nodes: ContinuationNodes, j: int) -> int:
        """Append the steps onto grid points ``j, j+1, …`` up to the first that :meth:`_advance` could
        take otherwise or would refuse; returns how many were appended.

        Each step is tested against the node before it: its Taylor prediction
        from that node must be the one the batch started Newton from (within
        :data:`PREDICTION_MATCH_TOL`; Newton then ends on the same point, to
        round-off), and it must pass :meth:`_advance`'s tests.
        """
        rows = slice(j - 1, len(self.s))
        # the node before each step: the last accepted node, then the steps of this batch
        before = slice(j - 1, len(self.s) - 1)
        q_prev, dq_prev, ddq_prev = (np.concatenate([[last], a[before]])
                                     for last, a in ((nodes.q[-1], self.q), (nodes.dq[-1], self.dq),
                                                     (nodes.ddq[-1], self.ddq)))
        det_prev = np.concatenate([[nodes.det[-1]], self.det[before]])
        s_prev = np.concatenate([[nodes.s[-1]], self.s[before]])
        q = self.q[rows]
        dh = (self.s[rows] - s_prev)[:, None]
        # the prediction and the tests of _advance, in its order of operations
        q_pred = q_prev + dh * dq_prev + 0.5 * dh * dh * ddq_prev
        jump = np.abs(q - q_prev).max(axis=1)
        correction = np.abs(q - q_pred).max(axis=1)
        predicted = np.abs(q_pred - q_prev).max(axis=1)
        good = (self.usable[rows] & (np.abs(q_pred - self.prediction[rows]).max(axis=1) <= PREDICTION_MATCH_TOL)
                & (jump <= path.max_joint_step) & (correction <= CORRECTION_RATIO * predicted + CORRECTION_ATOL)
                & (self.det[rows] * det_prev > 0.0))
        taken = int(np.argmin(good)) if not good.all() else len(good)
        for k in range(j - 1, j - 1 + taken):
            nodes.s.append(self.s[k])
            nodes.q.append(self.q[k])
            nodes.dq.append(self.dq[k])
            nodes.ddq.append(self.ddq[k])
            nodes.det.append(self.det[k])
        return taken
