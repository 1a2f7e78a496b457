"""The common interface of every geometric path ``q(s)``, ``s ∈ [0, 1]``."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..validation import ErrorType, describe, numeric_array
from ..errors import CpptpValueError
from ..robots.base import joint_count_hint

#: Parameters this far outside ``[0, 1]`` are clipped onto it; further out raise.
S_TOLERANCE = 1e-12


def check_s(s: ArrayLike, name: str = "s") -> tuple[NDArray[np.float64], bool]:
    """Validate a path parameter: a scalar or a 1-D array with values in ``[0, 1]``.

    Returns the values as a float64 array of shape ``(K,)`` (clipped onto
    ``[0, 1]``) and whether the input was a scalar.
    """
    try:
        arr = numeric_array(name, s)
    except CpptpValueError:
        raise CpptpValueError(f"{name} must be a number or a 1-D array of numbers, got {describe(s)}") from None
    scalar = arr.ndim == 0
    if arr.ndim > 1:
        raise CpptpValueError(f"{name} must be a scalar or have shape (K,), got shape {arr.shape}")
    flat = arr.reshape(-1)
    bad = ~((flat >= -S_TOLERANCE) & (flat <= 1.0 + S_TOLERANCE))   # also catches NaN
    if bad.any():
        k = int(np.argmax(bad))
        where = name if scalar else f"{name}[{k}]"
        raise CpptpValueError(f"{where} = {float(flat[k])!r} is outside the path parameter range [0, 1]")
    return np.clip(flat, 0.0, 1.0), scalar


class Path(ABC):
    """A geometric path in joint space: ``q(s)`` and its ``s``-derivatives.

    Every evaluator is vectorised: a scalar ``s`` gives shape ``(n_dof,)``, an
    array of shape ``(K,)`` gives ``(K, n_dof)``.  ``s`` must lie in
    ``[0, 1]`` (values within ``1e-12`` outside are clipped), otherwise
    :class:`cpptp.errors.CpptpValueError` is raised.  Units: rad, rad per unit
    ``s``, rad per unit ``s²``, rad per unit ``s³``.

    This base class is the path protocol of cpptp: the entry points that take
    a path check ``isinstance(path, Path)`` (:func:`check_path`), so a path of
    one's own derives from it and implements :attr:`n_dof` and
    :meth:`_derivatives`.
    """

    @property
    @abstractmethod
    def n_dof(self) -> int:
        """Number of joints ``n``."""

    @abstractmethod
    def _derivatives(self, s: NDArray[np.float64], orders: tuple[int, ...]) -> list[NDArray[np.float64]]:
        """``d^k q / ds^k`` for each ``k`` in ``orders`` at validated ``s`` of shape ``(K,)``.

        Each result has shape ``(K, n_dof)``.
        """

    def _eval(self, s: ArrayLike, orders: tuple[int, ...]) -> list[NDArray[np.float64]]:
        arr, scalar = check_s(s)
        out = self._derivatives(arr, orders)
        return [o[0] for o in out] if scalar else out

    def q(self, s: ArrayLike) -> NDArray[np.float64]:
        """Joint position ``q(s)``, rad: shape ``(n,)`` or ``(K, n)``."""
        return self._eval(s, (0,))[0]

    def dq(self, s: ArrayLike) -> NDArray[np.float64]:
        """``q'(s) = dq/ds``, rad: shape ``(n,)`` or ``(K, n)``."""
        return self._eval(s, (1,))[0]

    def ddq(self, s: ArrayLike) -> NDArray[np.float64]:
        """``q''(s)``, rad: shape ``(n,)`` or ``(K, n)``."""
        return self._eval(s, (2,))[0]

    def dddq(self, s: ArrayLike) -> NDArray[np.float64]:
        """``q'''(s)``, rad: shape ``(n,)`` or ``(K, n)``."""
        return self._eval(s, (3,))[0]

    def evaluate(self, s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(q, q', q'')`` at once, each of shape ``(n,)`` or ``(K, n)``.

        This is what the projection of the dynamics (docs/theory.md section 3) calls
        on its whole ``s`` grid; it shares the work between the three.
        """
        q, dq, ddq = self._eval(s, (0, 1, 2))
        return q, dq, ddq

    @property
    def continuity_order(self) -> float:
        """Highest ``k`` with ``d^k q / ds^k`` continuous on ``[0, 1]`` (``math.inf``: smooth).

        A path built on a B-spline (an ``InterpolatingSpline`` in its ``spline``
        attribute, as :class:`JointPath` and :class:`TaskPath` are) is as smooth
        as that spline: degree ``d`` with simple interior knots is ``C^(d−1)``,
        one polynomial piece (no interior knot) is smooth.  A TaskPath's ``q(s)``
        follows its task spline through inverse kinematics, a smooth map away
        from singularities, so it has the spline's order too.  Other paths are
        taken as smooth unless their class overrides this property.  The DP
        (:func:`cpptp.cp.project`) needs at least 2.
        """
        spline: Any = getattr(self, "spline", None)
        return spline.continuity_order if hasattr(spline, "continuity_order") else math.inf

    @property
    def interior_knots(self) -> NDArray[np.float64]:
        """Parameters ``s`` in ``(0, 1)`` where the path's pieces meet, shape ``(J,)`` (empty: one piece)."""
        spline: Any = getattr(self, "spline", None)
        return spline.interior_knots if hasattr(spline, "interior_knots") else np.empty(0)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n_dof={self.n_dof})"


def check_path(name: str, value: object, n_dof: int | None = None, error: ErrorType = CpptpValueError,
               robot: object | None = None) -> Path:
    """``value`` if it is a :class:`Path`, with ``n_dof`` joints if given.

    Parameters
    ----------
    name : str
        Argument name for the message.
    value
        The argument.
    n_dof : int, optional
        The robot's number of joints, which the path must have.
    error : type
        A subclass of :class:`~cpptp.errors.CpptpValueError` to raise.
    robot : Robot, optional
        The robot whose ``n_dof`` the path must have (instead of ``n_dof``);
        a path with fewer joints then gets the hint to lock the joints that
        look like a gripper's (:func:`cpptp.robots.base.joint_count_hint`).

    Raises
    ------
    cpptp.errors.CpptpValueError
        (or ``error``) Not a Path (an array gets the hint to build a
        ``JointPath``), or a path with another number of joints.
    """
    if not isinstance(value, Path):
        hint = " (build one: cpptp.paths.JointPath(points))" if isinstance(value, (list, tuple, np.ndarray)) else ""
        raise error(f"{name} must be a cpptp Path, got {describe(value)} (a {type(value).__name__}){hint}")
    hint = ""
    if robot is not None:
        n_dof = getattr(robot, "n_dof", n_dof)
        hint = joint_count_hint(robot, value.n_dof)
    if n_dof is not None and value.n_dof != n_dof:
        raise error(f"{name} has {value.n_dof} joints, the robot has {n_dof}{hint}")
    return value
