"""Hypothesis properties of ``JointPath`` and ``cp.solve`` (issue 9).

Whatever the strategies draw (points, degrees, limits, grids, boundary speeds,
energy weights, including NaN, infinities, subnormals, huge values, bools and
strings), an entry point either raises a :class:`cpptp.errors.CpptpValueError`
subclass whose message names one of the arguments, or returns: a path whose
evaluations are finite and interpolate the points, a solve result with a
:class:`cpptp.Status`, which when OK passes its own audit at the grid
points and has a finite, positive duration.

NumPy warnings (overflow, invalid values) count as failures here.  The quick
suite draws 60 examples per property (derandomized, so CI is reproducible);
the slow one 1000.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import cpptp
from cpptp import cp
from cpptp.errors import CpptpValueError
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF

pytestmark = pytest.mark.filterwarnings("error")

QUICK = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
SLOW = settings(QUICK, max_examples=1000)

#: Any float at all, then floats a robot could have, then things that are not floats.
nasty_floats = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
sane_floats = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)
not_numbers = st.one_of(st.booleans(), st.text(max_size=3), st.none(), st.just([1.0, "a"]))


def _walk(draw, rows: int, cols: int, low: float = -6.0, high: float = 6.0) -> list[list[float]]:
    """Points whose consecutive chords are at least 0.01: a start and signed steps."""
    step = st.tuples(st.floats(0.01, 3.0), st.sampled_from([-1.0, 1.0])).map(lambda p: p[0] * p[1])
    first = draw(st.lists(st.floats(low, high), min_size=cols, max_size=cols))
    points = [first]
    for _ in range(rows - 1):
        points.append([a + draw(step) for a in points[-1]])
    return points


@st.composite
def point_arrays(draw):
    """Mostly ordinary points; in some examples nasty values, in some coinciding neighbours."""
    rows = draw(st.integers(1, 7))
    cols = draw(st.integers(1, 4))
    if draw(st.integers(0, 2)):
        values = _walk(draw, rows, cols)
    else:
        element = st.one_of(sane_floats, nasty_floats,
                            st.sampled_from([0.0, 1e-300, 5e-324, 1e9, -1e9, 1e10, 1e308]))
        values = draw(st.lists(st.lists(element, min_size=cols, max_size=cols), min_size=rows,
                               max_size=rows))
    if rows > 1 and draw(st.integers(0, 5)) == 0:
        values[1] = list(values[0])     # coinciding neighbours
    return values


degrees = st.one_of(st.just(4), st.integers(1, 5), st.integers(1, 5), st.integers(-1, 7),
                    st.floats(0, 6), not_numbers)


def _assert_named(exc: CpptpValueError, names) -> None:
    text = str(exc)
    assert any(name in text for name in names), f"no argument named in {text!r}"
    assert "np.float64" not in text and "[()]" not in text, text


def _check_joint_path(points, degree) -> None:
    try:
        path = JointPath(points, degree=degree)
    except CpptpValueError as exc:
        event("JointPath refused")
        _assert_named(exc, ("points", "degree"))
        return
    event("JointPath built")
    s = np.linspace(0.0, 1.0, 41)
    q, dq, ddq = path.evaluate(s)
    for arr in (q, dq, ddq, path.dddq(s)):
        assert arr.shape == (s.size, path.n_dof)
        assert np.all(np.isfinite(arr))
    pts = np.asarray(points, dtype=float)
    scale = max(1.0, float(np.abs(pts).max()))
    np.testing.assert_allclose(path.q(path.s_points), pts, rtol=0, atol=1e-6 * scale)


@QUICK
@given(point_arrays(), degrees)
def test_joint_path_builds_or_raises_a_named_error(points, degree):
    _check_joint_path(points, degree)


@pytest.mark.slow
@SLOW
@given(point_arrays(), degrees)
def test_joint_path_builds_or_raises_a_named_error_many(points, degree):
    _check_joint_path(points, degree)


@st.composite
def cp_problems(draw):
    """Ordinary problems, or ones where one argument is drawn from anything at all."""
    limit = st.floats(min_value=1e-2, max_value=1e4)
    ordinary = dict(
        max_torque=st.one_of(limit, st.lists(limit, min_size=2, max_size=2)),
        max_joint_speed=st.floats(min_value=1e-2, max_value=50.0),
        max_joint_acceleration=st.one_of(st.none(), limit),
        viscous=st.one_of(st.just(0.0), st.floats(0.0, 100.0)),
        coulomb=st.one_of(st.just(0.0), st.floats(0.0, 100.0)),
        grid=st.integers(20, 150),
        start_speed=st.one_of(st.just(0.0), st.floats(0.0, 2.0)),
        end_speed=st.one_of(st.just(0.0), st.floats(0.0, 2.0)),
        energy_weight=st.one_of(st.just(0.0), st.floats(0.0, 2.0)),
        levels=st.one_of(st.none(), st.integers(2, 30)),
    )
    anything = st.one_of(nasty_floats, not_numbers, st.integers(-3, 3), st.just(10**12),
                         st.lists(nasty_floats, min_size=1, max_size=3))
    bad = draw(st.one_of(st.none(), st.sampled_from(sorted(ordinary))))
    values = {key: draw(anything if key == bad else strategy) for key, strategy in ordinary.items()}
    robot_kwargs = {k: values.pop(k) for k in ("max_torque", "max_joint_speed", "max_joint_acceleration",
                                                "viscous", "coulomb")}
    if values["levels"] is None and bad != "levels":
        del values["levels"]
    points = _walk(draw, draw(st.integers(2, 4)), 2)
    return robot_kwargs, points, values


def _check_solve(robot_kwargs, points, solve_kwargs) -> None:
    try:
        robot = Planar2DoF(**robot_kwargs)
    except CpptpValueError as exc:
        event("robot refused")
        _assert_named(exc, robot_kwargs)
        return
    try:
        path = JointPath(points)
    except CpptpValueError as exc:
        event("path refused")
        _assert_named(exc, ("points",))
        return
    dp = {k: v for k, v in solve_kwargs.items() if k in ("grid", "energy_weight", "levels")}
    speeds = {k: v for k, v in solve_kwargs.items() if k not in dp}
    try:
        res = cp.solve(robot, path, cp.DPOptions(**dp), **speeds)
    except CpptpValueError as exc:
        event("solve refused")
        _assert_named(exc, tuple(solve_kwargs))
        return
    event(f"solve returned {res.status.name}")
    assert isinstance(res.status, cpptp.Status)
    assert isinstance(res.message, str) and res.message
    if not res.ok:
        assert res.trajectory is None
        assert res.fail_s is not None and 0.0 <= res.fail_s <= 1.0, res.message
        assert "s = " in res.message, res.message
        return
    assert math.isfinite(res.duration) and res.duration > 0.0, res.message
    assert math.isfinite(res.cost) and res.cost >= res.duration * (1 - 1e-12)
    assert np.all(res.x >= 0.0)
    audit = res.trajectory.audit(robot, dt=None)
    assert audit.ok, str(audit)


@QUICK
@given(cp_problems())
def test_cp_solve_returns_a_status_or_raises_a_named_error(problem):
    _check_solve(*problem)


@pytest.mark.slow
@SLOW
@given(cp_problems())
def test_cp_solve_returns_a_status_or_raises_a_named_error_many(problem):
    _check_solve(*problem)
