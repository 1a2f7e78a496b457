"""Joint-space paths: a B-spline through joint-space points (docs/theory.md section 2)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..keywords import checked_keywords
from .base import Path
from .spline import InterpolatingSpline, check_degree, check_points, chordal_parameters


@checked_keywords
class JointPath(Path):
    """A degree-``d`` B-spline ``q(s)`` through joint-space points on the chordal parameter.

    ``s_j = σ_j / σ_m`` with ``σ_j`` the cumulative Euclidean chord length of
    the points (in rad), and ``q(s_j) = points[j]`` exactly.  Knots: see
    :class:`cpptp.paths.spline.InterpolatingSpline` (not-a-knot for
    ``m >= d``).  With fewer points than the degree can carry (``m < d``, for
    example the default ``d = 4`` with 2 points) the path is the unique
    polynomial of degree ``m`` through them: for two points the straight line
    ``q(s) = P_0 + s (P_1 − P_0)``, whose arc length is proportional to ``s``.
    Derivatives are analytic (derivative splines built once).

    Parameters
    ----------
    points : array, shape (m+1, n)
        Joint positions to pass through, rad; ``m >= 1``, consecutive points distinct.
    degree : int, default 4
        Spline degree ``d >= 1`` (the seed uses 4).

    Attributes
    ----------
    points : ndarray, shape (m+1, n)
    s_points : ndarray, shape (m+1,)
        Chordal parameters of the points, ``s_0 = 0``, ``s_m = 1``.
    degree : int
    spline : InterpolatingSpline

    Examples
    --------
    >>> path = JointPath([[-5.0, -4.0], [np.pi / 2, 0.0]])   # the seed's straight joint path
    >>> q, dq, ddq = path.evaluate(np.linspace(0, 1, 1001))
    """

    def __init__(self, points: ArrayLike, degree: int = 4) -> None:
        self.degree = check_degree(degree)
        self.points = check_points("points", points)
        self.s_points = chordal_parameters(self.points, "points")
        self.spline = InterpolatingSpline(self.s_points, self.points, self.degree)

    @property
    def n_dof(self) -> int:
        return self.points.shape[1]

    def _derivatives(self, s: NDArray[np.float64], orders: tuple[int, ...]) -> list[NDArray[np.float64]]:
        return [self.spline(s, k) for k in orders]

    def __repr__(self) -> str:
        return f"JointPath(n_points={len(self.points)}, n_dof={self.n_dof}, degree={self.degree})"
