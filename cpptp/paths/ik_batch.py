"""Newton IK for many targets at once: :func:`newton_ik_batch` (the IK of :mod:`cpptp.paths.ik`).

Each point takes the steps :func:`cpptp.paths.ik.newton_ik` would take for it
alone, with one loop over the iterations for all points still iterating, the
kinematics point by point (:meth:`Kinematics.errors_jacobians`) and the
linear solves stacked.  Used where a :class:`cpptp.paths.TaskPath` solves IK
at many ``s`` (evaluation between continuation points, the batched
continuation).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .ik import IK_TOL, LINE_SEARCH_HALVINGS, Kinematics, _solve


def solve_batch(jac: NDArray[np.float64], rhs: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`_solve` for ``K`` systems: ``jac`` (K, m, n), ``rhs`` (K, m) -> (K, n).

    One LAPACK call over the stack where every matrix is square and regular
    (the same ``gesv`` as one by one, so the same numbers), else point by point.
    """
    if jac.shape[1] == jac.shape[2]:
        try:
            return cast("NDArray[np.float64]", np.linalg.solve(jac, rhs[..., None])[..., 0])
        except np.linalg.LinAlgError:
            pass
    out = np.empty((len(jac), jac.shape[2]))
    for k in range(len(jac)):
        out[k] = _solve(jac[k], rhs[k])
    return out


@dataclass(frozen=True)
class IKBatchResult:
    """Outcome of :func:`newton_ik_batch`: the fields of :class:`IKResult`, one row per point.

    Attributes
    ----------
    q : ndarray, shape (K, n_dof)
    ok : ndarray of bool, shape (K,)
    residual : ndarray, shape (K,)
    iterations : ndarray of int, shape (K,)
    jacobian : ndarray, shape (K, task_dim, n_dof)
    """

    q: NDArray[np.float64]
    ok: NDArray[np.bool_]
    residual: NDArray[np.float64]
    iterations: NDArray[np.int_]
    jacobian: NDArray[np.float64]


def newton_ik_batch(kin: Kinematics, positions: NDArray[np.float64], rotations: NDArray[np.float64] | None,
                    q_guess: ArrayLike, *, tolerance: float = IK_TOL, max_iter: int = 50, max_step: float = 0.5
                    ) -> IKBatchResult:
    """:func:`newton_ik` for ``K`` targets at once: each point takes the steps it would take alone.

    One loop over the Newton iterations (and the halvings of the line search)
    for all points still iterating, with the kinematics evaluated point by
    point (:meth:`Kinematics.errors_jacobians`) and the linear solves
    stacked; every point gets the numbers :func:`newton_ik` gives it.

    Parameters
    ----------
    kin : Kinematics
    positions : ndarray, shape (K, 3) or (K, 2)
        Target positions, m.
    rotations : ndarray, shape (K, 3, 3), or None (planar)
    q_guess : ndarray, shape (K, n)
        Starting joint angles, rad (trusted: finite, right size).
    tolerance, max_iter, max_step
        As in :func:`newton_ik`.
    """
    q = np.array(q_guess, dtype=float)
    err, jac = kin.errors_jacobians(q, positions, rotations)
    res = np.abs(err).max(axis=1)
    iterations = np.zeros(len(q), dtype=int)
    active = np.flatnonzero(res > tolerance)
    while active.size and max_iter > 0:
        iterations[active] += 1
        step = solve_batch(jac[active], err[active])
        big = np.abs(step).max(axis=1)
        finite = np.isfinite(big)
        active, step, big = active[finite], step[finite], big[finite]
        long = big > max_step
        step[long] *= (max_step / big[long])[:, None]
        pending = np.arange(active.size)        # rows of ``active`` whose line search goes on
        for _ in range(LINE_SEARCH_HALVINGS):
            rows = active[pending]
            q_new = q[rows] + step[pending]
            sub_rot = None if rotations is None else rotations[rows]
            err_new, jac_new = kin.errors_jacobians(q_new, positions[rows], sub_rot)
            res_new = np.abs(err_new).max(axis=1)
            better = res_new < res[rows]
            done = rows[better]
            q[done], err[done], res[done], jac[done] = q_new[better], err_new[better], res_new[better], jac_new[better]
            pending = pending[~better]
            if not pending.size:
                break
            step[pending] *= 0.5
        # a point without descent is stuck (singular, or at round-off level) and stops, as alone
        stuck = np.zeros(active.size, dtype=bool)
        stuck[pending] = True
        active = active[~stuck]
        active = active[(res[active] > tolerance) & (iterations[active] < max_iter)]
    return IKBatchResult(q=q, ok=res <= tolerance, residual=res, iterations=iterations, jacobian=jac)
