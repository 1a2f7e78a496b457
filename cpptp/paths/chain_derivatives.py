"""Closed-form derivatives of the tool Jacobian of a serial chain of revolute and prismatic joints.

Used by :class:`cpptp.paths.NullSpace`, whose extra equation holds the unit
null vector ``n̂`` of ``J``: its gradient needs ``∂J/∂q`` and the second
derivative of a path ``q'ᵀ ∇²r q'`` needs ``J̈`` along ``q'``.  Column ``i``
of the world-aligned tool Jacobian is ``[ω_i × (p − o_i); ω_i]``; moving
joint ``k ≤ i`` turns it about ``ω_k``, moving ``k > i`` moves the tool point
by ``J^v_k``, and everything below follows from these two facts.  A
prismatic joint's column ``[z_i; 0]`` fits the same formulas (``ω_i = 0``:
it turns nothing and its direction does not depend on the joints after it;
tested against finite differences).  Arrays of ``K`` points at once.
"""

from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import NDArray

__all__ = ["jacobian_rates", "second_rate_times", "null_gradient_matrix", "unit_null_vectors", "pinv_times"]


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross products along axis 1 of two stacks ``(K, 3, n)`` (``np.cross`` costs 10 times more here)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def _before(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``Σ_{k<i} x_k`` along the last axis (exclusive running sum)."""
    return np.cumsum(x, axis=-1) - x


def _after(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``Σ_{k>i} x_k`` along the last axis."""
    return x.sum(axis=-1, keepdims=True) - np.cumsum(x, axis=-1)


def jacobian_rates(jac: NDArray[np.float64], v: NDArray[np.float64]
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``J̇_v = Σ_k v_k ∂J/∂q_k`` of a serial chain, with the sums it is built of.

    Column ``i`` of the world-aligned tool Jacobian is ``[ω_i × (p − o_i); ω_i]``.
    Moving joint ``k ≤ i`` turns it about ``ω_k``; moving ``k > i`` moves the
    tool point by ``J^v_k``.  So ``J̇_v[:, i] = [Ω_i × J^v_i + ω_i × P_i; Ω_i × ω_i]``
    with ``Ω_i = Σ_{k≤i} v_k ω_k`` and ``P_i = Σ_{k>i} v_k J^v_k``.

    Parameters
    ----------
    jac : ndarray, shape (K, 6, n)
    v : ndarray, shape (K, n)

    Returns
    -------
    lin_rate, ang_rate : ndarray, shape (K, 3, n)
        The linear and angular rows of ``J̇_v``.
    omega, shift : ndarray, shape (K, 3, n)
        ``Ω_i`` and ``P_i``.
    """
    lin, ang = jac[:, :3, :], jac[:, 3:, :]
    vv = v[:, None, :]
    omega = np.cumsum(ang * vv, axis=2)
    shift = _after(lin * vv)
    return _cross(omega, lin) + _cross(ang, shift), _cross(omega, ang), omega, shift


def second_rate_times(jac: NDArray[np.float64], v: NDArray[np.float64], u: NDArray[np.float64],
                      rates: tuple[NDArray[np.float64], ...] | None = None) -> NDArray[np.float64]:
    """``J̈_v u = Σ_kl v_k v_l ∂²J/∂q_k∂q_l u`` of a serial chain, shape (K, 6).

    The derivative along ``v`` of each factor of :func:`jacobian_rates`
    (``ω̇_i``, ``J̇^v_i`` its own rows; ``Ω̇_i = Σ_{k≤i} v_k ω̇_k``, ``Ṗ_i = Σ_{k>i} v_k J̇^v_k``).
    ``rates``: what :func:`jacobian_rates` returns for ``jac, v``, if known already.
    """
    lin, ang = jac[:, :3, :], jac[:, 3:, :]
    lin_rate, ang_rate, omega, shift = jacobian_rates(jac, v) if rates is None else rates
    vv = v[:, None, :]
    omega_rate = np.cumsum(ang_rate * vv, axis=2)
    shift_rate = _after(lin_rate * vv)
    lin2 = (_cross(omega_rate, lin) + _cross(omega, lin_rate) + _cross(ang_rate, shift) + _cross(ang, shift_rate))
    ang2 = _cross(omega_rate, ang) + _cross(omega, ang_rate)
    uu = u[:, None, :]
    return np.concatenate([(lin2 * uu).sum(axis=2), (ang2 * uu).sum(axis=2)], axis=1)


def null_gradient_matrix(jac: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """``∂(J u)/∂q`` at fixed ``u`` of a serial chain: column ``k`` is ``(∂J/∂q_k) u``, (K, 6, n).

    ``(∂J_i/∂q_k) = [ω_k × J^v_i; ω_k × ω_i]`` for ``i ≥ k`` and ``[ω_i × J^v_k; 0]`` for ``i < k``.
    """
    lin, ang = jac[:, :3, :], jac[:, 3:, :]
    uu = u[:, None, :]
    lin_from = _after(lin * uu) + lin * uu                                 # Σ_{i≥k} u_i J^v_i
    ang_from = _after(ang * uu) + ang * uu                                 # Σ_{i≥k} u_i ω_i
    ang_before = _before(ang * uu)                                          # Σ_{i<k} u_i ω_i
    return np.concatenate([_cross(ang, lin_from) + _cross(ang_before, lin), _cross(ang, ang_from)], axis=1)


def unit_null_vectors(jac: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The unit null vectors ``n̂`` of task Jacobians ``(K, m, m+1)``, and ``|n|``.

    ``n_i = (−1)^i det(J without column i)`` (the cofactors of a last row, so
    ``det [J; uᵀ] = u · n`` for every ``u``): a polynomial in ``J``, hence
    smooth with a fixed sign, and ``n̂ = n / |n|``.  Shapes ``(K, m+1)`` and ``(K,)``.
    """
    cols = jac.shape[2]
    keep = np.array([[j for j in range(cols) if j != i] for i in range(cols)])   # (m+1, m): columns of minor i
    minors = jac[:, :, keep].transpose(0, 2, 1, 3)
    cof = np.linalg.det(minors) * (-1.0) ** np.arange(cols)
    size = np.linalg.norm(cof, axis=1)
    return cof / size[:, None], size


def pinv_times(jac: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """``J⁺ x = Jᵀ (J Jᵀ)⁻¹ x`` for full-row-rank ``jac`` (K, m, n), ``x`` (K, m)."""
    gram = jac @ jac.transpose(0, 2, 1)
    return cast("NDArray[np.float64]", np.einsum("kji,kj->ki", jac, np.linalg.solve(gram, x[..., None])[..., 0]))
