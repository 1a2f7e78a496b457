"""The NumPy version of the dense check between grid points (``IntervalCheck._check_dense`` before
it became the kernel ``cpptp.cp.interval_kernels.check_dense``), the reference the kernel is
checked against bit for bit (tests/test_between_grid_cusp.py)."""

import numpy as np

from cpptp.cp.intervals import CHECK_RTOL, CHECK_SAFETY, DENSE_SUBINTERVALS, TIGHTEN_SAFETY


def check_dense(check, x, u):
    """``check._check_dense(x, u)`` as NumPy computed it: raises ``check``'s margins, returns (failed, worst)."""
    index, sub = check._dense
    points = 2 * DENSE_SUBINTERVALS + 1
    theta = np.linspace(0.0, 1.0, points)
    xs = x[index, None] + theta[None, :] * (x[index + 1] - x[index])[:, None]          # (K, P)
    A, B, C, D, _, _ = sub.constraint_rows()
    shape = (index.size, points, -1)
    values = (A.reshape(shape) * u[index, None, None] + B.reshape(shape) * xs[..., None]
              + C.reshape(shape) + D.reshape(shape) * np.sqrt(np.maximum(xs, 0.0))[..., None])
    top, bottom = _parabola_extremes(values)                                          # (K, R)
    speed, max_speed = sub.speed_rows()
    speed_top, _ = _parabola_extremes(xs[..., None] * speed.reshape(shape) ** 2)
    failed = 0
    for excess, scale, margin in ((top - check.hi, check._scale, check.margin_hi),
                                  (check.lo - bottom, check._scale, check.margin_lo),
                                  (speed_top - max_speed ** 2, max_speed ** 2, check.margin_speed)):
        bad = excess > CHECK_RTOL * scale
        failed += int(bad.sum())
        raise_by = np.where(bad, TIGHTEN_SAFETY * excess, 0.0)
        for end in (index, index + 1):
            np.maximum.at(margin, end, margin[end] + raise_by)
    worst = max(float((np.maximum(top, -bottom) / check._scale).max()),
                float(np.sqrt(np.maximum(speed_top, 0.0) / max_speed ** 2).max()))
    return failed, worst


def _parabola_extremes(values):
    """Largest and smallest value, over ``θ``, of the parabolas through consecutive triples of
    ``values`` (K, 2M+1, R) (points ``2j, 2j+1, 2j+2``), their bulges inflated by ``CHECK_SAFETY``."""
    v0, vm, v1 = values[:, 0:-2:2], values[:, 1:-1:2], values[:, 2::2]

    def highest(a, m, b):
        curv = 4.0 * CHECK_SAFETY * (m - 0.5 * (a + b))
        slope = (b - a) + curv
        with np.errstate(divide="ignore", invalid="ignore"):
            inside = (curv > 0.0) & (slope > 0.0) & (slope < 2.0 * curv)
            peak = np.where(inside, a + slope * slope / np.where(inside, 4.0 * curv, 1.0), -np.inf)
        return np.maximum(np.maximum(a, b), peak)

    return highest(v0, vm, v1).max(axis=1), -highest(-v0, -vm, -v1).max(axis=1)
