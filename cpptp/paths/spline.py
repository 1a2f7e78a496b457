"""Interpolating B-splines on a chordal parameter (docs/theory.md section 2).

:class:`InterpolatingSpline` is the one spline both path kinds use: a B-spline
``z(s) = Σ_i c_i N_{i,d}(s)`` of degree ``d`` through points ``P_j`` at
parameters ``s_j``, with the derivative splines ``z', z'', z'''`` built once so
that every evaluation is one vectorised SciPy call per derivative.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline, make_interp_spline

from ..keywords import checked_keywords
from ..validation import describe, finite_array, integer
from ..errors import CpptpValueError

#: A chord shorter than this fraction of the whole polyline counts as zero.
ZERO_CHORD_RTOL = 1e-12
#: Largest miss of a point by the fitted spline, relative to max(1, largest |coordinate|):
#: very uneven chords make the collocation system ill-conditioned, and a path that
#: does not pass through its points is refused rather than returned.
INTERPOLATION_RTOL = 1e-8
#: Largest magnitude of a point coordinate (rad or m): ``np.spacing(1e9)`` is 1.2e-7.
MAX_COORDINATE = 1e9


def check_degree(degree: object) -> int:
    """Return ``degree`` as an ``int >= 1`` or raise :class:`CpptpValueError`."""
    return integer("degree", degree, lower=1, integral_float=True)


def check_points(name: str, points: object, dim: int | None = None) -> NDArray[np.float64]:
    """Validate interpolation points: shape ``(m+1, dim)`` with ``m >= 1``, finite, not huge.

    Coordinates beyond :data:`MAX_COORDINATE` in magnitude are refused: there
    the spacing of float64 values exceeds 1e-7 (rad or m), so the path and its
    chords cannot be resolved (and their differences can overflow).
    """
    arr = finite_array(name, points, (None, dim))
    if arr.shape[0] < 2:
        raise CpptpValueError(
            f"{name} needs at least 2 points, got {arr.shape[0]} (shape {arr.shape})")
    if arr.shape[1] < 1:
        raise CpptpValueError(f"{name} must have at least one column, got shape {arr.shape}")
    huge = np.abs(arr) > MAX_COORDINATE
    if huge.any():
        j, k = (int(i) for i in np.argwhere(huge)[0])
        raise CpptpValueError(f"{name}[{j}, {k}] = {describe(arr[j, k])} is beyond "
                              f"±{MAX_COORDINATE:g} (float64 spacing there exceeds 1e-7)")
    return arr


@checked_keywords
def chordal_parameters(points: NDArray[np.float64], name: str = "points", weights: NDArray[np.float64] | None = None
                       ) -> NDArray[np.float64]:
    """Chordal parameters ``s_j = σ_j / σ_m`` with ``σ_j = Σ_{i<=j} |P_i − P_{i−1}|``.

    Parameters
    ----------
    points : array, shape (m+1, dim)
        Interpolation points (already validated).
    name : str
        Argument name used in error messages.
    weights : array (dim,), optional
        Per-column factors applied before the Euclidean norm (a length scale
        for angle columns, 0 to leave a column out).

    Returns
    -------
    ndarray, shape (m+1,)
        ``s_0 = 0 < s_1 < … < s_m = 1``.

    Raises
    ------
    CpptpValueError
        If two consecutive points coincide (zero chord), naming both indices.
    """
    diff = np.diff(points, axis=0)
    if weights is not None:
        diff = diff * weights
    chords = np.sqrt(np.sum(diff * diff, axis=1))
    total = float(chords.sum())
    for j, c in enumerate(chords):
        if not c > ZERO_CHORD_RTOL * total:
            raise CpptpValueError(
                f"{name}[{j}] and {name}[{j + 1}] coincide (chord length {float(c)!r}; "
                f"{name}[{j}] = {points[j].tolist()}): consecutive points must differ")
    sigma = np.concatenate([[0.0], np.cumsum(chords)])
    s = sigma / sigma[-1]
    s[-1] = 1.0
    return s


@checked_keywords
class InterpolatingSpline:
    """A degree-``d`` B-spline through ``points[j]`` at ``s[j]``, for ``s ∈ [0, 1]``.

    Knots (``m + 1`` points, degree ``d``):

    - ``m >= d``: SciPy's ``make_interp_spline`` with its default
      *not-a-knot* knots: ``d + 1``-fold end knots and interior knots at the
      data sites (odd ``d``) or at the midpoints between them (even ``d``),
      dropping ``⌊d/2⌋`` at each end.  These knots satisfy the
      Schoenberg–Whitney condition for any increasing ``s``, so the collocation
      system ``A c = P`` (``A_ji = N_{i,d}(s_j)``) is non-singular; the
      midpoints for even ``d`` keep it well conditioned (de Boor), and no end
      derivatives have to be invented.  With ``m = d`` this is one Bézier piece.
    - ``m < d`` (fewer points than a degree-``d`` not-a-knot interpolant
      needs): the unique polynomial of degree ``m`` through the points (for two
      points the straight line), represented exactly as one Bézier piece of
      degree ``d`` (degree elevation by collocation at ``d + 1`` Chebyshev
      points), so that ``degree`` and the derivative orders stay as asked.

    Parameters
    ----------
    s : array, shape (m+1,)
        Strictly increasing parameters with ``s[0] = 0`` and ``s[-1] = 1``.
    points : array, shape (m+1, dim)
    degree : int >= 1
    name : str
        Argument name of the points in error messages.

    Raises
    ------
    CpptpValueError
        If the spline misses a point by more than ``INTERPOLATION_RTOL``
        (relative to the largest coordinate): points too unevenly spaced
        for the collocation system of this degree.
    """

    def __init__(self, s: ArrayLike, points: ArrayLike, degree: int, name: str = "points") -> None:
        s = np.asarray(s, dtype=float)
        points = np.asarray(points, dtype=float)
        m = len(s) - 1
        d = int(degree)
        if m >= d:
            spl = make_interp_spline(s, points, k=d, axis=0)
        else:
            poly = make_interp_spline(s, points, k=m, axis=0)
            # Chebyshev–Lobatto points on [0, 1]: well-conditioned Bernstein collocation.
            x = 0.5 - 0.5 * np.cos(np.pi * np.arange(d + 1) / d)
            knots = np.concatenate([np.zeros(d + 1), np.ones(d + 1)])
            spl = make_interp_spline(x, poly(x), k=d, t=knots, axis=0)
        self.degree = d
        self.dim = points.shape[1]
        self._splines = [spl] + [spl.derivative(nu) for nu in range(1, min(d, 3) + 1)]
        miss = np.abs(spl(s) - points)
        scale = max(1.0, float(np.abs(points).max()))
        if not np.all(miss <= INTERPOLATION_RTOL * scale):
            j, k = (int(i) for i in np.unravel_index(np.argmax(np.where(np.isfinite(miss), miss, np.inf)),
                                                      miss.shape))
            raise CpptpValueError(
                f"{name}[{j}, {k}] = {describe(points[j, k])} is missed by {miss[j, k]:.3g} by the "
                f"degree-{d} spline: its chords, from {np.diff(s).min():.3g} to {np.diff(s).max():.3g} of "
                f"the path, are too uneven; use more evenly spaced points or a lower degree")

    @property
    def interior_knots(self) -> NDArray[np.float64]:
        """Distinct knots strictly inside ``(0, 1)``, shape ``(J,)``: where the pieces meet."""
        t = self._splines[0].t
        return np.unique(t[(t > 0.0) & (t < 1.0)])

    @property
    def continuity_order(self) -> float:
        """Highest ``k`` with ``z^(k)`` continuous: ``d − (largest interior knot multiplicity)``.

        ``math.inf`` for a single polynomial piece (no interior knot).
        """
        t = self._splines[0].t
        inner = t[(t > 0.0) & (t < 1.0)]
        if inner.size == 0:
            return math.inf
        _, multiplicity = np.unique(inner, return_counts=True)
        return self.degree - int(multiplicity.max())

    @property
    def bspline(self) -> BSpline:
        """The underlying :class:`scipy.interpolate.BSpline` (derivative order 0)."""
        return self._splines[0]

    def __call__(self, s: NDArray[np.float64], nu: int = 0) -> NDArray[np.float64]:
        """``d^nu z / ds^nu`` at ``s`` (array ``(K,)`` → ``(K, dim)``), ``nu`` in 0..3.

        ``s`` is assumed already validated and inside ``[0, 1]``.
        """
        if nu <= self.degree:
            return self._splines[nu](s)
        return np.zeros(np.shape(s) + (self.dim,))
