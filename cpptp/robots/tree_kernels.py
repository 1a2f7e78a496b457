"""Numba kernel of the projection's rigid-body terms over a kinematic tree (docs/theory.md section 3).

Arrays and scalars only cross this boundary (:class:`cpptp.robots.rigid_tree.RigidTree`
builds them from a ``pinocchio.Model``).  Per path point ``k`` the kernel runs the
recursive Newton–Euler algorithm (RNEA) in each joint's own frame, as Pinocchio's
``rnea`` does, three times over one forward kinematics:

- ``a = M(q) q'``: no gravity, no speed, acceleration ``q'``;
- ``b = M(q) q'' + C(q, q') q'``: no gravity, speed ``q'``, acceleration ``q''``;
- ``c = g(q)``: gravity alone (the base accelerates by ``−g``), at rest.

Armature (reflected rotor inertia) adds ``armature q'`` to ``a`` and
``armature q''`` to ``b``.  Friction is not here: the projection adds it
(:func:`cpptp.cp.projection.project_at`).

Spatial vectors are ``(linear, angular)``, as Pinocchio's ``Motion`` and
``Force``; joint ``i``'s placement in its parent's frame is
``placement_i · joint_i(q_i)`` (rotation about the joint's axis by ``q_i`` for
a revolute joint, translation along it by ``q_i`` for a prismatic one).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..jit import kernel

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from ..jit import _Jit

#: Columns of ``placements`` (n, 12) and ``frame``: the rotation row by row (0–8), then the translation (9–11), m.
ROTATION, TRANSLATION = 0, 9
#: Columns of ``inertias`` (n, 13): mass (kg), centre of mass (m, in the joint's frame), the
#: rotational inertia about the centre of mass row by row (kg m²).
MASS, CENTRE, INERTIA = 0, 1, 4
#: Planes of ``terms`` (3, K, n), and of ``moving`` and ``force`` (3, n, 6): the bodies'
#: accelerations for a, b and c (a's are b's speeds) and their forces (a's are b's momenta).
TERM_A, TERM_B, TERM_C = 0, 1, 2

#: Steps of the kernel, inlined into it (no dispatcher of their own to compile on a first run).
_step: _Jit = kernel(inline="always", no_cpython_wrapper=True, no_cfunc_wrapper=True, error_model="numpy")
#: The kernel Python calls; it writes into arrays the caller allocates.
_entry: _Jit = kernel(no_cfunc_wrapper=True, error_model="numpy", nogil=True)


@_step
def _joint_frame(placements: NDArray[np.float64], motion: NDArray[np.float64], i: int, angle: float,
                 frame: NDArray[np.float64]) -> None:
    """Joint ``i``'s frame in its parent's at ``q_i = angle``, into ``frame[i]``.

    ``placement · (R, p)`` with ``R = I + sin(q) K + (1 − cos(q)) K²``, ``K`` the cross-product
    matrix of the angular axis (zero for a prismatic joint: ``R = I``), and ``p = q`` times the
    linear axis (zero for a revolute joint).
    """
    ax, ay, az = motion[i, 3], motion[i, 4], motion[i, 5]
    s, t = math.sin(angle), 1.0 - math.cos(angle)
    r = ax * ax + ay * ay + az * az
    j00, j01, j02 = 1.0 + t * (ax * ax - r), t * ax * ay - s * az, t * ax * az + s * ay
    j10, j11, j12 = t * ay * ax + s * az, 1.0 + t * (ay * ay - r), t * ay * az - s * ax
    j20, j21, j22 = t * az * ax - s * ay, t * az * ay + s * ax, 1.0 + t * (az * az - r)
    l0, l1, l2 = motion[i, 0] * angle, motion[i, 1] * angle, motion[i, 2] * angle
    for row in range(3):
        p0, p1, p2 = placements[i, 3 * row], placements[i, 3 * row + 1], placements[i, 3 * row + 2]
        frame[i, 3 * row] = p0 * j00 + p1 * j10 + p2 * j20
        frame[i, 3 * row + 1] = p0 * j01 + p1 * j11 + p2 * j21
        frame[i, 3 * row + 2] = p0 * j02 + p1 * j12 + p2 * j22
        frame[i, TRANSLATION + row] = placements[i, TRANSLATION + row] + (p0 * l0 + p1 * l1 + p2 * l2)


@_step
def _to_child(frame: NDArray[np.float64], i: int, src: NDArray[np.float64], dst: NDArray[np.float64]) -> None:
    """The parent's motion ``src`` (6,) in joint ``i``'s frame, into ``dst`` (6,): Pinocchio's ``actInv``.

    ``w' = Rᵀ w``, ``l' = Rᵀ (l − p × w)``.
    """
    px, py, pz = frame[i, TRANSLATION], frame[i, TRANSLATION + 1], frame[i, TRANSLATION + 2]
    w0, w1, w2 = src[3], src[4], src[5]
    d0 = src[0] - (py * w2 - pz * w1)
    d1 = src[1] - (pz * w0 - px * w2)
    d2 = src[2] - (px * w1 - py * w0)
    for col in range(3):
        r0, r1, r2 = frame[i, col], frame[i, 3 + col], frame[i, 6 + col]
        dst[col] = r0 * d0 + r1 * d1 + r2 * d2
        dst[3 + col] = r0 * w0 + r1 * w1 + r2 * w2


@_step
def _add_to_parent(frame: NDArray[np.float64], i: int, src: NDArray[np.float64], dst: NDArray[np.float64]) -> None:
    """Add joint ``i``'s force ``src`` (6,), moved to its parent's frame, to ``dst`` (6,): Pinocchio's ``act``.

    ``f' = R f``, ``n' = R n + p × f'``.
    """
    px, py, pz = frame[i, TRANSLATION], frame[i, TRANSLATION + 1], frame[i, TRANSLATION + 2]
    f0 = frame[i, 0] * src[0] + frame[i, 1] * src[1] + frame[i, 2] * src[2]
    f1 = frame[i, 3] * src[0] + frame[i, 4] * src[1] + frame[i, 5] * src[2]
    f2 = frame[i, 6] * src[0] + frame[i, 7] * src[1] + frame[i, 8] * src[2]
    dst[0] += f0
    dst[1] += f1
    dst[2] += f2
    dst[3] += frame[i, 0] * src[3] + frame[i, 1] * src[4] + frame[i, 2] * src[5] + (py * f2 - pz * f1)
    dst[4] += frame[i, 3] * src[3] + frame[i, 4] * src[4] + frame[i, 5] * src[5] + (pz * f0 - px * f2)
    dst[5] += frame[i, 6] * src[3] + frame[i, 7] * src[4] + frame[i, 8] * src[5] + (px * f1 - py * f0)


@_step
def _inertia_times(inertias: NDArray[np.float64], i: int, m: NDArray[np.float64], dst: NDArray[np.float64]) -> None:
    """Body ``i``'s spatial inertia times the motion ``m`` (6,), into ``dst`` (6,).

    ``f = mass (l − c × w)``, ``n = I_c w + c × f``.
    """
    mass, cx, cy, cz = inertias[i, MASS], inertias[i, CENTRE], inertias[i, CENTRE + 1], inertias[i, CENTRE + 2]
    w0, w1, w2 = m[3], m[4], m[5]
    f0 = mass * (m[0] - (cy * w2 - cz * w1))
    f1 = mass * (m[1] - (cz * w0 - cx * w2))
    f2 = mass * (m[2] - (cx * w1 - cy * w0))
    dst[0], dst[1], dst[2] = f0, f1, f2
    dst[3] = inertias[i, INERTIA] * w0 + inertias[i, INERTIA + 1] * w1 + inertias[i, INERTIA + 2] * w2 \
        + (cy * f2 - cz * f1)
    dst[4] = inertias[i, INERTIA + 3] * w0 + inertias[i, INERTIA + 4] * w1 + inertias[i, INERTIA + 5] * w2 \
        + (cz * f0 - cx * f2)
    dst[5] = inertias[i, INERTIA + 6] * w0 + inertias[i, INERTIA + 7] * w1 + inertias[i, INERTIA + 8] * w2 \
        + (cx * f1 - cy * f0)


@_entry
def path_terms(q: NDArray[np.float64], dq: NDArray[np.float64], ddq: NDArray[np.float64],
               parents: NDArray[np.int64], placements: NDArray[np.float64], motion: NDArray[np.float64],
               inertias: NDArray[np.float64], armature: NDArray[np.float64], gravity: NDArray[np.float64],
               frame: NDArray[np.float64], moving: NDArray[np.float64], force: NDArray[np.float64],
               terms: NDArray[np.float64]) -> None:
    """``a = M q'``, ``b = M q'' + C(q, q') q'`` and ``c = g(q)`` at ``K`` path points, into ``terms``.

    Parameters
    ----------
    q, dq, ddq : ndarray, shape (K, n)
        ``q(s)``, ``q'(s)``, ``q''(s)`` at the points (rad, or m for a prismatic joint).
    parents : ndarray of int64, shape (n,)
        Each joint's parent joint (< its own index), −1 for the base.
    placements : ndarray, shape (n, 12)
        Each joint's frame in its parent's at ``q = 0`` (columns ``ROTATION``, ``TRANSLATION``).
    motion : ndarray, shape (n, 6)
        Each joint's motion subspace ``S`` in its own frame, ``(linear, angular)``: the
        unit axis in the angular part for a revolute joint, in the linear for a prismatic one.
    inertias : ndarray, shape (n, 13)
        Each joint's body (columns ``MASS``, ``CENTRE``, ``INERTIA``), in its frame.
    armature : ndarray, shape (n,)
        Reflected rotor inertia, kg m² (kg for a prismatic joint).
    gravity : ndarray, shape (3,)
        Gravity's acceleration in the base frame, m/s².
    frame : ndarray, shape (n, 12)
        Work: each joint's frame in its parent's at the point.
    moving, force : ndarray, shape (3, n, 6)
        Work: the bodies' accelerations for a, b and c and their forces (planes ``TERM_*``).
    terms : ndarray, shape (3, K, n)
        Output, planes ``TERM_A``, ``TERM_B``, ``TERM_C``, Nm (N for a prismatic joint).

    Notes
    -----
    a's RNEA (at rest, acceleration ``q'``) has the recursion of b's speeds (``q'``):
    its accelerations are b's speeds, its forces b's momenta ``I v``; so plane
    ``TERM_A`` of ``moving`` holds both.
    """
    points, n = q.shape
    for k in range(points):
        for i in range(n):                               # forward: frames, speeds, accelerations, forces
            _joint_frame(placements, motion, i, q[k, i], frame)
            parent = parents[i]
            if parent < 0:
                for plane in range(3):
                    for r in range(6):
                        moving[plane, i, r] = 0.0
                for r in range(3):                       # the base accelerates upwards: gravity's forces
                    moving[TERM_C, i, r] = -(frame[i, r] * gravity[0] + frame[i, 3 + r] * gravity[1]
                                             + frame[i, 6 + r] * gravity[2])
            else:
                for plane in range(3):
                    _to_child(frame, i, moving[plane, parent], moving[plane, i])
            # the joint's own motion: S q' (b's speed, a's acceleration) and S q'' (b's acceleration)
            speed, rate = dq[k, i], ddq[k, i]
            v, ab = moving[TERM_A, i], moving[TERM_B, i]
            s0, s1, s2 = motion[i, 0] * speed, motion[i, 1] * speed, motion[i, 2] * speed
            s3, s4, s5 = motion[i, 3] * speed, motion[i, 4] * speed, motion[i, 5] * speed
            # b's acceleration gains v × (S q') (v the parent's speed here: S q' × S q' = 0)
            ab[0] += v[4] * s2 - v[5] * s1 + v[1] * s5 - v[2] * s4
            ab[1] += v[5] * s0 - v[3] * s2 + v[2] * s3 - v[0] * s5
            ab[2] += v[3] * s1 - v[4] * s0 + v[0] * s4 - v[1] * s3
            ab[3] += v[4] * s5 - v[5] * s4
            ab[4] += v[5] * s3 - v[3] * s5
            ab[5] += v[3] * s4 - v[4] * s3
            for r in range(6):
                v[r] += motion[i, r] * speed
                ab[r] += motion[i, r] * rate
            for plane in range(3):                       # a's force (b's momentum) I v, b's I a, c's I a
                _inertia_times(inertias, i, moving[plane, i], force[plane, i])
            # b's force: I a + v ×* (I v)
            h, fb = force[TERM_A, i], force[TERM_B, i]
            fb[0] += v[4] * h[2] - v[5] * h[1]
            fb[1] += v[5] * h[0] - v[3] * h[2]
            fb[2] += v[3] * h[1] - v[4] * h[0]
            fb[3] += v[4] * h[5] - v[5] * h[4] + v[1] * h[2] - v[2] * h[1]
            fb[4] += v[5] * h[3] - v[3] * h[5] + v[2] * h[0] - v[0] * h[2]
            fb[5] += v[3] * h[4] - v[4] * h[3] + v[0] * h[1] - v[1] * h[0]
        for i in range(n - 1, -1, -1):                   # backward: forces, tips to root
            parent = parents[i]
            for plane in range(3):
                f = force[plane, i]
                terms[plane, k, i] = (motion[i, 0] * f[0] + motion[i, 1] * f[1] + motion[i, 2] * f[2]
                                      + motion[i, 3] * f[3] + motion[i, 4] * f[4] + motion[i, 5] * f[5])
                if parent >= 0:
                    _add_to_parent(frame, i, f, force[plane, parent])
            terms[TERM_A, k, i] += armature[i] * dq[k, i]
            terms[TERM_B, k, i] += armature[i] * ddq[k, i]
