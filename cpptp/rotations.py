"""Cardan angles ``R = Rx(α) Ry(β) Rz(γ)`` and their rate matrix.

The world-frame angular velocity of a frame with Cardan angles ``(α, β, γ)``
is ``ω = E(α, β) (α̇, β̇, γ̇)`` with ``E = [e_x, Rx(α) e_y, Rx(α) Ry(β) e_z]``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Angles or their rates, rad or rad/s: a sequence of numbers or an array (indexed entry by entry).
_Vector = Sequence[float] | NDArray[np.float64]


def rot_x(a: float) -> NDArray[np.float64]:
    """Rotation by ``a`` rad about x, shape ``(3, 3)``."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> NDArray[np.float64]:
    """Rotation by ``a`` rad about y, shape ``(3, 3)``."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> NDArray[np.float64]:
    """Rotation by ``a`` rad about z, shape ``(3, 3)``."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_z_to(direction: ArrayLike) -> NDArray[np.float64]:
    """A rotation matrix, shape ``(3, 3)``, that takes the z axis to ``direction`` (3,); identity for a zero vector.

    Which of the rotations about ``direction`` is left open: the one whose x
    axis is perpendicular to both ``direction`` and the world's x axis (y for
    a direction near x).  Placing an axially symmetric shape (a cylinder, a
    capsule) along a segment needs no more.
    """
    vector = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(vector))
    if norm == 0.0:
        return np.eye(3)
    z = vector / norm
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack((x, np.cross(z, x), z))


def matrix_from_cardan(angles: _Vector) -> NDArray[np.float64]:
    """Rotation matrix ``Rx(α) Ry(β) Rz(γ)`` for ``angles = (α, β, γ)`` in rad."""
    a, b, g = (float(v) for v in angles)
    return rot_x(a) @ rot_y(b) @ rot_z(g)


#: ``cos β`` at or below this is gimbal lock: ``α`` and ``γ`` are then only defined
#: together (round-off in ``hypot`` of a locked matrix is ~1e-16).
GIMBAL_LOCK_TOL = 1e-12


def cardan_from_matrix(rot: ArrayLike) -> NDArray[np.float64]:
    """Cardan angles ``(α, β, γ)`` of a rotation matrix, ``β ∈ [−π/2, π/2]``, rad."""
    r = np.asarray(rot, dtype=float)
    cos_beta = np.hypot(r[1, 2], r[2, 2])
    beta = np.arctan2(r[0, 2], cos_beta)
    # At β = ±π/2 (gimbal lock) only α ± γ is defined: take α = 0 there.
    alpha = np.arctan2(-r[1, 2], r[2, 2]) if cos_beta > GIMBAL_LOCK_TOL else 0.0
    # γ from what α and β leave over, so the angles reproduce R also near the lock.
    rest = rot_y(beta).T @ rot_x(alpha).T @ r
    gamma = np.arctan2(rest[1, 0], rest[0, 0])
    return np.array([alpha, beta, gamma])


def cardan_rate_matrix(angles: _Vector) -> NDArray[np.float64]:
    """``E(α, β)`` with ``ω = E (α̇, β̇, γ̇)`` in world axes, shape ``(3, 3)``."""
    a, b = float(angles[0]), float(angles[1])
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    return np.array([[1.0, 0.0, sb], [0.0, ca, -sa * cb], [0.0, sa, ca * cb]])


def cardan_rate_matrix_derivative(angles: _Vector, rates: _Vector) -> NDArray[np.float64]:
    """Time (or s) derivative of ``E`` along angle rates ``(α̇, β̇, γ̇)``, shape ``(3, 3)``."""
    a, b = float(angles[0]), float(angles[1])
    da, db = float(rates[0]), float(rates[1])
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    return np.array([
        [0.0, 0.0, cb * db],
        [0.0, -sa * da, -ca * cb * da + sa * sb * db],
        [0.0, ca * da, -sa * cb * da - ca * sb * db],
    ])


# -- vectorised forms and the rotation logarithm (used by TaskPath and the IK) --

def matrices_from_cardan(angles: ArrayLike) -> NDArray[np.float64]:
    """``Rx(α) Ry(β) Rz(γ)`` for ``angles`` of shape ``(K, 3)``, shape ``(K, 3, 3)``."""
    ang = np.asarray(angles, dtype=float)
    ca, cb, cg = np.cos(ang[:, 0]), np.cos(ang[:, 1]), np.cos(ang[:, 2])
    sa, sb, sg = np.sin(ang[:, 0]), np.sin(ang[:, 1]), np.sin(ang[:, 2])
    out = np.empty((ang.shape[0], 3, 3))
    out[:, 0, 0] = cb * cg
    out[:, 0, 1] = -cb * sg
    out[:, 0, 2] = sb
    out[:, 1, 0] = ca * sg + sa * sb * cg
    out[:, 1, 1] = ca * cg - sa * sb * sg
    out[:, 1, 2] = -sa * cb
    out[:, 2, 0] = sa * sg - ca * sb * cg
    out[:, 2, 1] = sa * cg + ca * sb * sg
    out[:, 2, 2] = ca * cb
    return out


def cardan_rate_matrices(angles: ArrayLike) -> NDArray[np.float64]:
    """``E(α, β)`` for ``angles`` of shape ``(K, 3)``, shape ``(K, 3, 3)``."""
    ang = np.asarray(angles, dtype=float)
    ca, sa, cb, sb = np.cos(ang[:, 0]), np.sin(ang[:, 0]), np.cos(ang[:, 1]), np.sin(ang[:, 1])
    out = np.zeros((ang.shape[0], 3, 3))
    out[:, 0, 0] = 1.0
    out[:, 0, 2] = sb
    out[:, 1, 1] = ca
    out[:, 1, 2] = -sa * cb
    out[:, 2, 1] = sa
    out[:, 2, 2] = ca * cb
    return out


def cardan_rate_matrix_derivatives(angles: ArrayLike, rates: ArrayLike) -> NDArray[np.float64]:
    """Derivative of ``E`` along ``rates``, both of shape ``(K, 3)``, shape ``(K, 3, 3)``."""
    ang = np.asarray(angles, dtype=float)
    rt = np.asarray(rates, dtype=float)
    ca, sa, cb, sb = np.cos(ang[:, 0]), np.sin(ang[:, 0]), np.cos(ang[:, 1]), np.sin(ang[:, 1])
    da, db = rt[:, 0], rt[:, 1]
    out = np.zeros((ang.shape[0], 3, 3))
    out[:, 0, 2] = cb * db
    out[:, 1, 1] = -sa * da
    out[:, 1, 2] = -ca * cb * da + sa * sb * db
    out[:, 2, 1] = ca * da
    out[:, 2, 2] = -sa * cb * da - ca * sb * db
    return out


def rotation_log(rot: ArrayLike) -> NDArray[np.float64]:
    """Rotation vector ``θ u`` (rad) with ``rot = exp([θ u]×)``, ``θ ∈ [0, π]``, shape ``(3,)``."""
    r = np.asarray(rot, dtype=float)
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    cos_t = min(1.0, max(-1.0, 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)))
    sin_t = 0.5 * float(np.sqrt(vee @ vee))
    theta = float(np.arctan2(sin_t, cos_t))
    if theta < 1e-4:
        # θ / (2 sin θ) = ½ (1 + θ²/6 + …)
        return 0.5 * (1.0 + theta * theta / 6.0) * vee
    if theta < np.pi - 1e-4:
        return (0.5 * theta / sin_t) * vee
    # Near π the antisymmetric part vanishes: take the axis from the symmetric part.
    sym = 0.5 * (r + r.T) - cos_t * np.eye(3)      # = (1 − cos θ) u uᵀ
    k = int(np.argmax(np.diag(sym)))
    axis = sym[:, k] / np.sqrt(sym[k, k])
    axis /= np.linalg.norm(axis)
    if axis @ vee < 0.0:
        axis = -axis
    return theta * axis
