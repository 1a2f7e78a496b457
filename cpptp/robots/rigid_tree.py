"""A Pinocchio model's kinematic tree as arrays, and the projection's rigid-body terms over many points.

:class:`RigidTree` holds what the recursive Newton–Euler algorithm needs of a
fixed-base ``pinocchio.Model`` with one-dof revolute and prismatic joints
(any axis; :func:`cpptp.robots.pinocchio_robot.check_supported_joints` refuses
the rest, and locked joints are already reduced away by the model cpptp
builds): each joint's parent, placement and motion subspace, each body's
inertia (links fixed to a joint merged into its body, as Pinocchio does), the
armature and gravity.  :meth:`RigidTree.path_terms` evaluates
``a = M q'``, ``b = M q'' + C(q, q') q'`` and ``c = g`` at all the points of a
path in one compiled call (:mod:`cpptp.robots.tree_kernels`), where
Pinocchio's Python binding costs a call per point and quantity.  Pinocchio
stays the reference it is tested against (``tests/test_compiled_projection.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..validation import finite_array

__all__ = ["RigidTree"]


@checked_keywords
@dataclass(frozen=True, eq=False)
class RigidTree:
    """A fixed-base kinematic tree of ``n`` one-dof joints, as arrays (layout of :mod:`cpptp.robots.tree_kernels`).

    Attributes
    ----------
    parents : ndarray of int64, shape (n,)
        Each joint's parent joint, < its own index; −1 for the base.
    placements : ndarray, shape (n, 12)
        Each joint's frame in its parent's at ``q = 0``: rotation row by row, then translation (m).
    motion : ndarray, shape (n, 6)
        Each joint's motion subspace ``S`` (linear, angular) in its frame: the unit axis.
    inertias : ndarray, shape (n, 13)
        Each body's mass (kg), centre of mass (m) and rotational inertia about it (kg m², row by row).
    armature : ndarray, shape (n,)
        Reflected rotor inertia, kg m².
    gravity : ndarray, shape (3,)
        Gravity's acceleration in the base frame, m/s².

    The arrays are kept as C-ordered, writeable int64 and float copies where
    they are not: the compiled kernel has one signature, so an array of another
    layout would compile it again (a second on a first run).
    """

    parents: NDArray[np.int64]
    placements: NDArray[np.float64]
    motion: NDArray[np.float64]
    inertias: NDArray[np.float64]
    armature: NDArray[np.float64]
    gravity: NDArray[np.float64]

    def __post_init__(self) -> None:
        # the kernel reads these without bounds checks: shapes, finite values and a parent before
        # each joint are checked here, once
        parents = finite_array("parents", self.parents, (None,))
        n = parents.size
        if n == 0 or np.any(parents != np.round(parents)):
            raise CpptpValueError(f"parents must hold integers, one per joint (n >= 1), got {parents!r}")
        for i, parent in enumerate(parents.astype(np.int64)):
            if not -1 <= parent < i:
                raise CpptpValueError(f"parents[{i}] = {int(parent)} must be −1 (the base) or a joint before "
                                      f"joint {i} (0 … {i - 1})")
        object.__setattr__(self, "parents", np.require(parents, np.int64, ("C", "W")))
        for name, shape in (("placements", (n, 12)), ("motion", (n, 6)), ("inertias", (n, 13)), ("armature", (n,)),
                            ("gravity", (3,))):
            value = finite_array(name, getattr(self, name), shape)
            object.__setattr__(self, name, np.require(value, np.float64, ("C", "W")))

    @property
    def n_dof(self) -> int:
        """Number of joints ``n``."""
        return int(self.parents.size)

    @classmethod
    def from_model(cls, model: Any) -> RigidTree:
        """The tree of a ``pinocchio.Model`` that passed ``check_supported_joints`` (one-dof joints, ``nq = nv``).

        Joint ``j`` of the model (1 … n) is entry ``j − 1``, as its ``idx_v`` says.
        """
        import pinocchio as pin  # the model is Pinocchio's, so is its module

        n = model.njoints - 1
        data = model.createData()
        pin.forwardKinematics(model, data, np.zeros(model.nq))   # the joints' data hold S (constant here)
        parents = np.empty(n, dtype=np.int64)
        placements, motion = np.empty((n, 12)), np.empty((n, 6))
        inertias = np.empty((n, 13))
        for j in range(1, model.njoints):
            i = j - 1
            parents[i] = int(model.parents[j]) - 1
            if model.joints[j].idx_v != i or model.joints[j].nv != 1 or parents[i] >= i:
                # Pinocchio numbers one-dof joints depth first; the kernel relies on it
                raise CpptpValueError(
                    f"joint {j - 1} {model.names[j]!r} of model {model.name!r}: velocity index "
                    f"{model.joints[j].idx_v} and parent {parents[i]}, expected index {i} and a parent before it")
            place = model.jointPlacements[j]
            placements[i, :9] = np.asarray(place.rotation).ravel()
            placements[i, 9:] = np.asarray(place.translation)
            motion[i] = np.asarray(data.joints[j].S).ravel()
            body = model.inertias[j]
            inertias[i, 0] = body.mass
            inertias[i, 1:4] = np.asarray(body.lever)
            inertias[i, 4:] = np.asarray(body.inertia).ravel()
        return cls(parents=parents, placements=placements, motion=motion, inertias=inertias,
                   armature=np.array(model.armature, dtype=float), gravity=np.array(model.gravity.linear, dtype=float))

    def path_terms(self, q: NDArray[np.float64], dq: NDArray[np.float64],
                   ddq: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``a = M q'``, ``b = M q'' + C(q, q') q'``, ``c = g(q)`` at ``K`` points (rigid body, armature included).

        Parameters
        ----------
        q, dq, ddq : ndarray, shape (K, n)
            ``q(s)``, ``q'(s)``, ``q''(s)`` (not checked: the projection builds them).

        Returns
        -------
        a, b, c : ndarray, shape (K, n)
            Nm (N for a prismatic joint).
        """
        from .tree_kernels import path_terms   # Numba: imported (and compiled) on a first projection

        # C-ordered, writeable floats: one compiled signature (a read-only array would be another)
        q, dq, ddq = (np.require(x, np.float64, ("C", "W")) for x in (q, dq, ddq))
        n = self.n_dof
        terms = np.empty((3, q.shape[0], n))
        path_terms(q, dq, ddq, self.parents, self.placements, self.motion, self.inertias, self.armature,
                   self.gravity, np.empty((n, 12)), np.empty((3, n, 6)), np.empty((3, n, 6)), terms)
        return terms[0], terms[1], terms[2]
