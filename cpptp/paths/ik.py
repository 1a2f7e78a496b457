"""Numerical inverse kinematics by Newton's method on the task-space pose error.

Works for any :class:`cpptp.robots.Robot` with ``task_dim`` 6 (pose
``(x, y, z, α, β, γ)``, ``R = Rx(α) Ry(β) Rz(γ)``) or 2 (planar hand position
``(x, y)``).  The pose error is ``e = [p* − p(q); log(R* R(q)ᵀ)]`` (position in
m, world-frame rotation vector in rad; only ``p* − p(q)`` for ``task_dim`` 2),
and each Newton step solves ``J(q) δq = e`` with the world-aligned tool
Jacobian restricted to the task rows.  Convergence is quadratic away from
singularities.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import CpptpValueError, PathError
from ..keywords import checked_keywords
from ..rotations import matrix_from_cardan, rotation_log

if TYPE_CHECKING:
    from ..robots.base import ToolKinematics
    from ..robots.pinocchio_robot import PinocchioRobot

#: Default pose tolerance, max-norm of the pose error (m and rad).
IK_TOL = 1e-12


def task_rows(robot: ToolKinematics) -> slice:
    """Rows of the 6×n Jacobian (and of the drift) that make the task space."""
    dim = robot.task_dim
    if dim == 6:
        return slice(0, 6)
    if dim == 2:
        return slice(0, 2)
    raise CpptpValueError(f"robot {robot!r} has task_dim {dim!r}; cpptp paths support 2 or 6")


def split_pose(robot: ToolKinematics, pose: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """A pose vector as a target ``(position, rotation matrix or None)``."""
    pose = np.asarray(pose, dtype=float)
    if robot.task_dim == 6:
        return pose[:3].copy(), matrix_from_cardan(pose[3:6])
    return pose[:2].copy(), None


def pose_error(robot: ToolKinematics, q: ArrayLike, position: NDArray[np.float64],
               rotation: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """``[p* − p(q); log(R* R(q)ᵀ)]``, shape ``(task_dim,)`` (m; rad)."""
    p, rot = robot.forward_kinematics(q)
    if rotation is None:
        return np.asarray(position, dtype=float) - p[:2]
    err = np.empty(6)
    err[:3] = position - p
    err[3:] = rotation_log(rotation @ rot.T)
    return err


class Kinematics:
    """Tool pose and task Jacobian of a robot at ``q``, with one call per point.

    The IK continuation of a :class:`TaskPath` evaluates pose and Jacobian
    some thousand times per path, at joint vectors it produced itself.  The
    generic version calls ``robot.forward_kinematics`` and
    ``robot.jacobian`` (each validates ``q``); :class:`PinocchioKinematics`
    gets both from one Pinocchio pass without re-validating, about 8 times
    faster on the UR5.  Both return the same numbers.
    """

    def __init__(self, robot: ToolKinematics) -> None:
        self.robot = robot
        self.rows = task_rows(robot)
        self.planar = robot.task_dim == 2

    def pose_jacobian(self, q: NDArray[np.float64]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(position (3,), rotation (3, 3), task Jacobian (task_dim, n))`` at ``q``."""
        p, rot = self.robot.forward_kinematics(q)
        return p, rot, self.robot.jacobian(q)[self.rows]

    def drift(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """Task rows of ``J̇ v`` (classical tool acceleration at zero joint acceleration)."""
        return self.robot.drift(q, v)[self.rows]

    def error(self, p: NDArray[np.float64], rot: NDArray[np.float64], position: NDArray[np.float64],
              rotation: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """Pose error ``[p* − p; log(R* Rᵀ)]`` from a computed pose."""
        if self.planar:
            return position - p[:2]
        err = np.empty(6)
        err[:3] = position - p
        err[3:] = rotation_log(rotation @ rot.T)
        return err

    def errors_jacobians(self, q: NDArray[np.float64], positions: NDArray[np.float64],
                         rotations: NDArray[np.float64] | None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pose errors and task Jacobians at ``K`` joint vectors at once.

        Parameters
        ----------
        q : ndarray, shape (K, n)
            Joint angles, rad (trusted: finite, right size).
        positions : ndarray, shape (K, 3) or (K, 2)
            Target positions, m.
        rotations : ndarray, shape (K, 3, 3), or None for a planar robot
            Target rotations.

        Returns
        -------
        errors : ndarray, shape (K, task_dim)
            The same numbers as :meth:`error` after :meth:`pose_jacobian`, point by point.
        jacobians : ndarray, shape (K, task_dim, n)
        """
        count = len(q)
        errors = np.empty((count, positions.shape[1] if self.planar else 6))
        jacobians = np.empty((count, errors.shape[1], q.shape[1]))
        for k in range(count):
            p, rot, jacobians[k] = self.pose_jacobian(q[k])
            errors[k] = self.error(p, rot, positions[k], None if rotations is None else rotations[k])
        return errors, jacobians

    def drifts(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`drift` at ``K`` points: ``q``, ``v`` and the result of shape ``(K, ·)``."""
        return np.array([self.drift(qk, vk) for qk, vk in zip(q, v)]).reshape(len(q), -1)


class PinocchioKinematics(Kinematics):
    """:class:`Kinematics` of a :class:`cpptp.robots.pinocchio_robot.PinocchioRobot` straight from Pinocchio."""

    def __init__(self, robot: PinocchioRobot) -> None:
        super().__init__(robot)
        import pinocchio as pin

        self._pin = pin
        self._model, self._data, self._frame = robot.model, robot.data, robot.tool_frame_id
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self._zero = np.zeros(robot.model.nv)

    def pose_jacobian(self, q: NDArray[np.float64]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        # computeFrameJacobian runs the forward kinematics and updates data.oMf[frame]
        jac = self._pin.computeFrameJacobian(self._model, self._data, q, self._frame, self._lwa)
        placement = self._data.oMf[self._frame]
        return placement.translation.copy(), placement.rotation.copy(), jac[self.rows]

    def drift(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        pin = self._pin
        pin.forwardKinematics(self._model, self._data, q, v, self._zero)
        acc = pin.getFrameClassicalAcceleration(self._model, self._data, self._frame, self._lwa)
        return acc.vector[self.rows].copy()

    def error(self, p: NDArray[np.float64], rot: NDArray[np.float64], position: NDArray[np.float64],
              rotation: NDArray[np.float64] | None) -> NDArray[np.float64]:
        err = np.empty(6)
        err[:3] = position - p
        err[3:] = self._pin.log3(rotation @ rot.T)
        return err

    def errors_jacobians(self, q: NDArray[np.float64], positions: NDArray[np.float64],
                         rotations: NDArray[np.float64] | None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        # the loop of the generic version with the Pinocchio calls inlined (same arithmetic):
        # per point this is what remains of the Python overhead of a Newton step
        if self.planar:
            return super().errors_jacobians(q, positions, rotations)
        pin, model, data, frame, lwa = self._pin, self._model, self._data, self._frame, self._lwa
        count = len(q)
        jacobians = np.empty((count, 6, q.shape[1]))
        placements = np.empty((count, 4, 4))
        frames = data.oMf
        for k in range(count):
            jacobians[k] = pin.computeFrameJacobian(model, data, q[k], frame, lwa)
            placements[k] = frames[frame].homogeneous      # one copy, not one per part
        errors = np.empty((count, 6))
        errors[:, :3] = positions - placements[:, :3, 3]
        # the stacked product is the same gemm per point as rotation @ rot.T, on contiguous copies
        mismatch = rotations @ np.ascontiguousarray(placements[:, :3, :3]).transpose(0, 2, 1)
        log3 = pin.log3
        for k in range(count):
            errors[k, 3:] = log3(mismatch[k])
        return errors, jacobians

    def drifts(self, q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.planar:
            return super().drifts(q, v)
        pin, model, data, frame, lwa = self._pin, self._model, self._data, self._frame, self._lwa
        out = np.empty((len(q), 6))
        for k in range(len(q)):
            pin.forwardKinematics(model, data, q[k], v[k], self._zero)
            out[k] = pin.getFrameClassicalAcceleration(model, data, frame, lwa).vector
        return out


def kinematics(robot: ToolKinematics) -> Kinematics:
    """The fastest :class:`Kinematics` for ``robot``."""
    from ..robots.pinocchio_robot import PinocchioRobot

    if isinstance(robot, PinocchioRobot):
        return PinocchioKinematics(robot)
    return Kinematics(robot)


@checked_keywords
@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`newton_ik`.

    Attributes
    ----------
    q : ndarray, shape (n_dof,)
        Last iterate, rad.
    ok : bool
        Newton converged: ``residual <= tolerance`` (the success flag every
        cpptp result calls ``ok``).
    residual : float
        Max-norm of the pose error at ``q`` (m and rad).
    iterations : int
        Newton steps taken.
    jacobian : ndarray, shape (task_dim, n_dof)
        Task Jacobian at ``q`` (computed anyway by the last step; callers reuse it).
    """

    q: NDArray[np.float64]
    ok: bool
    residual: float
    iterations: int
    jacobian: NDArray[np.float64] | None = None


def _solve(jac: NDArray[np.float64], rhs: NDArray[np.float64]) -> NDArray[np.float64]:
    if jac.shape[0] == jac.shape[1]:
        try:
            return cast("NDArray[np.float64]", np.linalg.solve(jac, rhs))
        except np.linalg.LinAlgError:
            pass
    return cast("NDArray[np.float64]", np.linalg.lstsq(jac, rhs, rcond=None)[0])


#: Step halvings of Newton's line search before it declares no descent.
LINE_SEARCH_HALVINGS = 20


@checked_keywords
def newton_ik(robot: ToolKinematics, position: NDArray[np.float64], rotation: NDArray[np.float64] | None,
              q_guess: ArrayLike, *, tolerance: float = IK_TOL, max_iter: int = 50, max_step: float = 0.5,
              kin: Kinematics | None = None) -> IKResult:
    """Newton's method from ``q_guess`` towards the target ``(position, rotation)``.

    Stops once the pose error's max-norm is at most ``tolerance`` (m and rad)
    or after ``max_iter`` steps.  Each step is
    limited to ``max_step`` rad (max-norm) and halved (up to 20 times) until
    the error decreases, so a far guess does not fly off.  Never raises on
    failure: see ``IKResult.ok``.  ``kin`` (from :func:`kinematics`) saves
    building one per call; ``q_guess`` is then trusted to be a finite vector
    of the right size.
    """
    kin = kinematics(robot) if kin is None else kin
    q = np.array(q_guess, dtype=float)
    p, rot, jac = kin.pose_jacobian(q)
    err = kin.error(p, rot, position, rotation)
    res = float(np.abs(err).max())
    it = 0
    while res > tolerance and it < max_iter:
        it += 1
        step = _solve(jac, err)
        big = float(np.abs(step).max())
        if not np.isfinite(big):
            break
        if big > max_step:
            step *= max_step / big
        for _ in range(LINE_SEARCH_HALVINGS):
            q_new = q + step
            p, rot, jac_new = kin.pose_jacobian(q_new)
            err_new = kin.error(p, rot, position, rotation)
            res_new = float(np.abs(err_new).max())
            if res_new < res:
                break
            step *= 0.5
        else:
            # no descent: stuck (singular, or at round-off level); jac stays that of q
            break
        q, err, res, jac = q_new, err_new, res_new, jac_new
    return IKResult(q=q, ok=res <= tolerance, residual=res, iterations=it, jacobian=jac)


@checked_keywords
def inverse_kinematics(robot: ToolKinematics, pose: ArrayLike, q_guess: ArrayLike, *, tolerance: float = IK_TOL,
                       max_iter: int = 50) -> NDArray[np.float64]:
    """Joint angles reaching ``pose`` by Newton's method from ``q_guess``, rad.

    Parameters
    ----------
    robot : Robot
        ``task_dim`` 6 or 2.
    pose : array, shape (task_dim,)
        ``(x, y, z, α, β, γ)`` (m, rad) or planar ``(x, y)`` (m).
    q_guess : array, shape (n_dof,)
        Start of the iteration; the solution found is the one on ``q_guess``'s
        branch when the guess is near.
    tolerance : float, default 1e-12
        Largest pose error accepted, max-norm, m and rad.
    max_iter : int, default 50
        Newton steps allowed.

    Raises
    ------
    PathError
        If Newton's method does not reach ``tolerance``.
    """
    from ..validation import finite_array

    pose = finite_array("pose", pose, (robot.task_dim,))
    q_guess = robot.check_state("q_guess", q_guess)
    position, rotation = split_pose(robot, pose)
    res = newton_ik(robot, position, rotation, q_guess, tolerance=tolerance, max_iter=max_iter)
    if not res.ok:
        raise PathError(
            f"inverse kinematics for pose {pose.tolist()} from q_guess {q_guess.tolist()} did not "
            f"converge: pose error {res.residual:.3g} after {res.iterations} Newton steps "
            f"(unreachable pose or a singular configuration)")
    return res.q
