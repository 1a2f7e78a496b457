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

#: The kernel Python calls; it writes into arrays the caller allocates.
_entry: _Jit = kernel(no_cfunc_wrapper=True, error_model="numpy", nogil=True)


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
    ``TERM_A`` of ``moving`` holds both.  One function without helpers: Numba's
    compile time (a first run's) is mostly the typing of calls, a helper's
    included (``benchmarks/RESULTS.md``, the compiled projection), and grows with
    the variables live across its loops: the rotations ``Rᵀ l`` and ``Rᵀ w`` loop over
    ``R``'s columns rather than hold its nine entries, which keeps the compile work at
    that of the kernel before plane ``c`` was split off (the terms are the same to the bit).
    """
    points, n = q.shape
    for k in range(points):
        for i in range(n):                               # forward: frames, speeds, accelerations, forces
            # joint i's frame in its parent's: placement · (R, p), R = I + sin K + (1 − cos) K²
            angle = q[k, i]
            lx, ly, lz = motion[i, 0], motion[i, 1], motion[i, 2]
            ax, ay, az = motion[i, 3], motion[i, 4], motion[i, 5]
            s, t = math.sin(angle), 1.0 - math.cos(angle)
            xx, yy, zz = ax * ax, ay * ay, az * az        # each product once: fewer statements to compile
            tx, ty, tz, sx, sy, sz = t * ax, t * ay, t * az, s * ax, s * ay, s * az
            r = xx + yy + zz
            j00, j01, j02 = 1.0 + t * (xx - r), tx * ay - sz, tx * az + sy
            j10, j11, j12 = ty * ax + sz, 1.0 + t * (yy - r), ty * az - sx
            j20, j21, j22 = tz * ax - sy, tz * ay + sx, 1.0 + t * (zz - r)
            for row in range(3):
                p0, p1, p2 = placements[i, 3 * row], placements[i, 3 * row + 1], placements[i, 3 * row + 2]
                frame[i, 3 * row] = p0 * j00 + p1 * j10 + p2 * j20
                frame[i, 3 * row + 1] = p0 * j01 + p1 * j11 + p2 * j21
                frame[i, 3 * row + 2] = p0 * j02 + p1 * j12 + p2 * j22
                frame[i, TRANSLATION + row] = (placements[i, TRANSLATION + row]
                                               + angle * (p0 * lx + p1 * ly + p2 * lz))
            px, py, pz = frame[i, 9], frame[i, 10], frame[i, 11]
            parent = parents[i]
            # c's plane (at rest, the base accelerating by −g) has no angular part: only its linear
            # acceleration goes down the tree, and its force is m a with its moment (6 % of the time)
            c = moving[TERM_C, i]
            if parent < 0:
                l0, l1, l2 = -gravity[0], -gravity[1], -gravity[2]
            else:
                m = moving[TERM_C, parent]
                l0, l1, l2 = m[0], m[1], m[2]
            for col in range(3):                         # Rᵀ l by R's columns (see Notes)
                c[col] = frame[i, col] * l0 + frame[i, 3 + col] * l1 + frame[i, 6 + col] * l2
                c[3 + col] = 0.0
            for plane in range(TERM_C):                  # a's and b's: the parent's motion in this frame (actInv)
                if parent < 0:
                    l0 = l1 = l2 = w0 = w1 = w2 = 0.0
                else:
                    m = moving[plane, parent]
                    w0, w1, w2 = m[3], m[4], m[5]
                    l0, l1, l2 = m[0] - (py * w2 - pz * w1), m[1] - (pz * w0 - px * w2), m[2] - (px * w1 - py * w0)
                d = moving[plane, i]
                for col in range(3):
                    r0, r1, r2 = frame[i, col], frame[i, 3 + col], frame[i, 6 + col]
                    d[col] = r0 * l0 + r1 * l1 + r2 * l2
                    d[3 + col] = r0 * w0 + r1 * w1 + r2 * w2
            # the joint's own motion: S q' (b's speed, a's acceleration) and S q'' (b's acceleration)
            speed, rate = dq[k, i], ddq[k, i]
            v, ab = moving[TERM_A, i], moving[TERM_B, i]
            s0, s1, s2, s3, s4, s5 = lx * speed, ly * speed, lz * speed, ax * speed, ay * speed, az * speed
            v0, v1, v2, v3, v4, v5 = v[0], v[1], v[2], v[3], v[4], v[5]
            # b's acceleration: + S q'' + v × (S q') (v the parent's speed here: S q' × S q' = 0)
            ab[0] += lx * rate + v4 * s2 - v5 * s1 + v1 * s5 - v2 * s4
            ab[1] += ly * rate + v5 * s0 - v3 * s2 + v2 * s3 - v0 * s5
            ab[2] += lz * rate + v3 * s1 - v4 * s0 + v0 * s4 - v1 * s3
            ab[3] += ax * rate + v4 * s5 - v5 * s4
            ab[4] += ay * rate + v5 * s3 - v3 * s5
            ab[5] += az * rate + v3 * s4 - v4 * s3
            v0, v1, v2, v3, v4, v5 = v0 + s0, v1 + s1, v2 + s2, v3 + s3, v4 + s4, v5 + s5
            v[0], v[1], v[2], v[3], v[4], v[5] = v0, v1, v2, v3, v4, v5
            mass, cx, cy, cz = inertias[i, MASS], inertias[i, CENTRE], inertias[i, CENTRE + 1], inertias[i, CENTRE + 2]
            # c's force I a, a linear: m a and its moment about the centre of mass
            m, f = moving[TERM_C, i], force[TERM_C, i]
            f0, f1, f2 = mass * m[0], mass * m[1], mass * m[2]
            f[0], f[1], f[2] = f0, f1, f2
            f[3], f[4], f[5] = cy * f2 - cz * f1, cz * f0 - cx * f2, cx * f1 - cy * f0
            for plane in range(TERM_C):                  # a's force (b's momentum) I v, b's I a
                m, f = moving[plane, i], force[plane, i]
                w0, w1, w2 = m[3], m[4], m[5]
                f0 = mass * (m[0] - (cy * w2 - cz * w1))
                f1 = mass * (m[1] - (cz * w0 - cx * w2))
                f2 = mass * (m[2] - (cx * w1 - cy * w0))
                f[0], f[1], f[2] = f0, f1, f2
                for row in range(3):
                    f[3 + row] = (inertias[i, INERTIA + 3 * row] * w0 + inertias[i, INERTIA + 3 * row + 1] * w1
                                  + inertias[i, INERTIA + 3 * row + 2] * w2)
                f[3] += cy * f2 - cz * f1
                f[4] += cz * f0 - cx * f2
                f[5] += cx * f1 - cy * f0
            # b's force: I a + v ×* h, h = I v
            h, fb = force[TERM_A, i], force[TERM_B, i]
            h0, h1, h2, h3, h4, h5 = h[0], h[1], h[2], h[3], h[4], h[5]
            fb[0] += v4 * h2 - v5 * h1
            fb[1] += v5 * h0 - v3 * h2
            fb[2] += v3 * h1 - v4 * h0
            fb[3] += v4 * h5 - v5 * h4 + v1 * h2 - v2 * h1
            fb[4] += v5 * h3 - v3 * h5 + v2 * h0 - v0 * h2
            fb[5] += v3 * h4 - v4 * h3 + v0 * h1 - v1 * h0
        for i in range(n - 1, -1, -1):                   # backward: forces, tips to root (act)
            parent = parents[i]
            r00, r01, r02 = frame[i, 0], frame[i, 1], frame[i, 2]
            r10, r11, r12 = frame[i, 3], frame[i, 4], frame[i, 5]
            r20, r21, r22 = frame[i, 6], frame[i, 7], frame[i, 8]
            px, py, pz = frame[i, 9], frame[i, 10], frame[i, 11]
            for plane in range(3):
                f = force[plane, i]
                f0, f1, f2, n0, n1, n2 = f[0], f[1], f[2], f[3], f[4], f[5]
                terms[plane, k, i] = (motion[i, 0] * f0 + motion[i, 1] * f1 + motion[i, 2] * f2
                                      + motion[i, 3] * n0 + motion[i, 4] * n1 + motion[i, 5] * n2)
                if parent >= 0:
                    g0, g1, g2 = (r00 * f0 + r01 * f1 + r02 * f2, r10 * f0 + r11 * f1 + r12 * f2,
                                  r20 * f0 + r21 * f1 + r22 * f2)
                    dst = force[plane, parent]
                    dst[0] += g0
                    dst[1] += g1
                    dst[2] += g2
                    dst[3] += r00 * n0 + r01 * n1 + r02 * n2 + (py * g2 - pz * g1)
                    dst[4] += r10 * n0 + r11 * n1 + r12 * n2 + (pz * g0 - px * g2)
                    dst[5] += r20 * n0 + r21 * n1 + r22 * n2 + (px * g1 - py * g0)
            terms[TERM_A, k, i] += armature[i] * dq[k, i]
            terms[TERM_B, k, i] += armature[i] * ddq[k, i]
