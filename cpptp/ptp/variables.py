"""Decision variables of the point-to-point search: how intermediate points move.

docs/theory.md section 6 / seed 002 section 3.  The start and end points stay; the
intermediate points move.  In joint space each intermediate point moves in
every joint; in task space each intermediate position moves only along the
normal ``n`` and binormal ``b`` of the initial path there (two numbers per
point) and each intermediate orientation only in two Cardan angles
(:mod:`cpptp.ptp.task_variables`).

Every parameterisation maps a vector ``theta`` (shape ``(size,)``, within
``[lower, upper]``, ``theta = 0`` the initial path) to a :class:`Path`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..keywords import checked_keywords
from ..validation import describe, finite_array
from ..errors import CpptpValueError
from ..paths import JointPath, Path


#: Round-off allowed outside the bounds of ``theta``: NLopt may return a point a few ulps out.
BOUND_ATOL = 1e-12


def _bounds(name: str, value: ArrayLike, shape: tuple[int, ...], sign: int, accepted: str,
            label: Callable[[tuple[int, ...]], str]) -> NDArray[np.float64]:
    """A bound broadcast onto ``shape``; ``sign`` −1 for a lower bound (must be <= 0).

    ``accepted`` names the shapes that broadcast (for the message), ``label(idx)``
    says which point (and joint) the entry at ``idx`` belongs to.
    """
    arr = finite_array(name, value)
    try:
        out = np.broadcast_to(arr, shape).astype(float)
    except ValueError:
        raise CpptpValueError(f"{name} must be {accepted}, got shape {arr.shape}") from None
    bad = out * sign < 0
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        want = "<= 0" if sign < 0 else ">= 0"
        raise CpptpValueError(f"{name}{list(idx)} ({label(idx)}) = {float(out[idx])!r} must be {want} "
                              f"so that the initial path (theta = 0) is admissible")
    return out


def _pair(name: str, value: object, unit: str) -> tuple[Any, Any]:
    """``value`` as its two bounds ``(lower, upper)``; anything but a pair raises, naming ``name``."""
    if isinstance(value, (tuple, list)) or (isinstance(value, np.ndarray) and value.ndim >= 1):
        if len(value) == 2:
            return value[0], value[1]
    raise CpptpValueError(f"{name} = {describe(value)} must be a pair (lower, upper) of displacement "
                          f"bounds, {unit}, e.g. (-0.2, 0.2)")


class PathVariables(ABC):
    """Maps a decision vector to a path through moved intermediate points."""

    #: Lower and upper bounds of ``theta``, shape ``(size,)``.
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]

    @property
    def size(self) -> int:
        """Length of ``theta``."""
        return self.lower.size

    @property
    def initial(self) -> NDArray[np.float64]:
        """``theta`` of the initial path (all zeros)."""
        return np.zeros(self.size)

    def check(self, theta: ArrayLike, name: str = "theta") -> NDArray[np.float64]:
        """``theta`` as a float array of shape ``(size,)`` within the bounds; ``name`` for messages."""
        theta = finite_array(name, theta, (self.size,))
        out = (theta < self.lower - BOUND_ATOL) | (theta > self.upper + BOUND_ATOL)
        if out.any():
            k = int(np.argmax(out))
            whose = "" if name == "theta" else f" (those of theta[{k}]: variables.lower, variables.upper)"
            raise CpptpValueError(f"{name}[{k}] = {float(theta[k])!r} is outside its bounds "
                                  f"[{float(self.lower[k])!r}, {float(self.upper[k])!r}]{whose}")
        return theta

    @abstractmethod
    def points(self, theta: ArrayLike) -> NDArray[np.float64]:
        """The interpolation points for ``theta``, shape ``(m+1, dim)``."""

    @abstractmethod
    def path(self, theta: ArrayLike) -> Path:
        """The path through :meth:`points` (may raise :class:`cpptp.errors.PathError`)."""

    def path_for_grid(self, theta: ArrayLike, grid: object) -> Path:
        """:meth:`path`, built to be evaluated on the DP grid ``grid`` (int ``N`` or array)."""
        return self.path(theta)


@checked_keywords
class JointSpaceVariables(PathVariables):
    """Intermediate joint-space points move in every joint (but the pinned ones).

    Parameters
    ----------
    points : array, shape (m+1, n)
        Initial interpolation points, rad; rows ``1 … m−1`` are free unless pinned.
    lower, upper : float or array broadcastable to (f, n)
        Bounds of the displacement of each free point, rad (``lower <= 0 <= upper``):
        a number, one per joint ``(n,)`` or one per free point and joint ``(f, n)``,
        ``f`` the number of free rows (``m − 1`` less the pinned ones).
    degree : int
        Spline degree of the path.
    pinned : sequence of int
        Rows of ``points`` (``1 … m−1``) the path passes as given: the search
        does not move them (via points a path must go through).
    """

    def __init__(self, points: ArrayLike, lower: ArrayLike = -0.5, upper: ArrayLike = 0.5, degree: int = 4,
                 pinned: Sequence[int] = ()) -> None:
        self.base = finite_array("points", points, (None, None))
        if self.base.shape[0] < 3:
            raise CpptpValueError(f"points needs at least 3 rows (one intermediate point), got "
                                  f"{self.base.shape[0]}")
        self.degree = degree
        JointPath(self.base, degree)  # validates the initial path now, not at the first evaluation
        self.pinned = _pinned_rows(pinned, self.base.shape[0])
        #: The rows of ``points`` that ``theta`` moves, in order.
        self.free_rows = np.array([i for i in range(1, self.base.shape[0] - 1) if i not in self.pinned], dtype=int)
        if self.free_rows.size == 0:
            raise CpptpValueError(f"pinned = {list(self.pinned)} pins every intermediate point (rows 1 to "
                                  f"{self.base.shape[0] - 2}): the search would have nothing to move")
        shape = (self.free_rows.size, self.base.shape[1])
        rows = f"row {self.free_rows[0]}" if shape[0] == 1 else f"rows {self.free_rows.tolist()}"
        accepted = (f"a number, one per joint (shape ({shape[1]},)) or one per free point and joint "
                    f"(shape {shape}: {rows} of points)")

        def label(idx: tuple[int, ...]) -> str:
            return f"points row {self.free_rows[idx[0]]}, joint {idx[1]}"

        self.lower = _bounds("lower", lower, shape, -1, accepted, label).ravel()
        self.upper = _bounds("upper", upper, shape, +1, accepted, label).ravel()

    def points(self, theta: ArrayLike) -> NDArray[np.float64]:
        theta = self.check(theta)
        pts = self.base.copy()
        pts[self.free_rows] += theta.reshape(self.free_rows.size, pts.shape[1])
        return pts

    def path(self, theta: ArrayLike) -> JointPath:
        return JointPath(self.points(theta), self.degree)


def _pinned_rows(pinned: object, n_rows: int) -> tuple[int, ...]:
    """``pinned`` as sorted row indices, each an intermediate row ``1 … n_rows − 2`` once."""
    if isinstance(pinned, (str, bytes)) or not isinstance(pinned, Iterable):
        raise CpptpValueError(f"pinned = {describe(pinned)} must be a sequence of row indices of points")
    rows = []
    for k, row in enumerate(pinned):
        if isinstance(row, bool) or not isinstance(row, (int, np.integer)) or not 1 <= row <= n_rows - 2:
            raise CpptpValueError(f"pinned[{k}] = {describe(row)} must be the index of an intermediate row of "
                                  f"points, an integer 1 to {n_rows - 2} (rows 0 and {n_rows - 1} are the ends)")
        if int(row) in rows:
            raise CpptpValueError(f"pinned[{k}] = {int(row)} is given twice")
        rows.append(int(row))
    return tuple(sorted(rows))
