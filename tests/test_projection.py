"""The projection of docs/theory.md section 3 against the robot's own inverse dynamics."""

import math
import subprocess
import sys

import numpy as np
import pytest

from cpptp.cp import make_grid, project
from cpptp.paths import JointPath, TaskPath
from cpptp.robots import Planar2DoF, load


def _smooth_timing(s, seed=0):
    """A random smooth, strictly increasing s(t) read as ṡ(s) and s̈(s): returns x = ṡ², u = s̈.

    ``ṡ(s) = c0 + Σ_j a_j sin²(ω_j s + φ_j)`` with seeded random ``c0 > 0``, ``a_j >= 0``,
    ``ω_j`` and ``φ_j``; ``s̈ = ṡ dṡ/ds``.
    """
    rng = np.random.default_rng(seed)
    c0 = rng.uniform(0.1, 1.0)
    a, w, phi = rng.uniform(0.0, 0.5, 3), rng.uniform(1.0, 8.0, 3), rng.uniform(0.0, np.pi, 3)
    arg = w[:, None] * np.asarray(s)[None, :] + phi[:, None]
    sd = c0 + (a[:, None] * np.sin(arg) ** 2).sum(axis=0)
    dsd_ds = (a[:, None] * 2.0 * np.sin(arg) * np.cos(arg) * w[:, None]).sum(axis=0)
    return sd ** 2, sd * dsd_ds


CASES = {
    "planar": lambda: (Planar2DoF(viscous=[7.0, 3.0], coulomb=[5.0, 2.0]),
                       JointPath([[-5.0, -4.0], [-1.0, -2.5], [math.pi / 2, 0.0]])),
    "ur5": lambda: (load("ur5"),
                    JointPath(np.random.default_rng(3).uniform(-2, 2, size=(5, 6)))),
}


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("case", sorted(CASES))
def test_projection_equals_rnea(case, seed):
    robot, path = CASES[case]()
    pd = project(robot, path, grid=200)
    x, u = _smooth_timing(pd.s, seed)
    tau = pd.torque(np.arange(pd.n_grid), x, u)
    sd = np.sqrt(x)
    for i in range(pd.n_grid):
        q, dq, ddq = path.q(pd.s[i]), path.dq(pd.s[i]), path.ddq(pd.s[i])
        expect = robot.rnea(q, dq * sd[i], dq * u[i] + ddq * x[i])
        np.testing.assert_allclose(tau[i], expect, rtol=1e-9, atol=1e-9 * robot.limits.max_torque.max())


def test_projection_of_a_task_path():
    robot = load("ur5")
    q_start = np.array([0.3, -1.2, 1.4, -1.0, 1.2, 0.4])
    p0 = robot.pose(q_start)
    poses = np.array([p0, p0 + [0.1, 0.05, -0.05, 0.1, 0.0, 0.1], p0 + [0.2, 0.1, 0.0, 0.0, 0.1, 0.2]])
    path = TaskPath(poses, robot, q_start)
    pd = project(robot, path, grid=50)
    x, u = _smooth_timing(pd.s)
    tau = pd.torque(np.arange(pd.n_grid), x, u)
    for i in (0, 17, 50):
        q, dq, ddq = path.evaluate(np.array([pd.s[i]]))
        expect = robot.rnea(q[0], dq[0] * math.sqrt(x[i]), dq[0] * u[i] + ddq[0] * x[i])
        np.testing.assert_allclose(tau[i], expect, rtol=1e-9, atol=1e-7)


def test_arrays_are_plain_and_limits_copied():
    robot, path = CASES["planar"]()
    pd = project(robot, path, grid=np.linspace(0, 1, 11))
    for name in ("s", "q", "dq", "ddq", "a", "b", "c", "viscous", "coulomb"):
        arr = getattr(pd, name)
        assert isinstance(arr, np.ndarray) and arr.dtype == np.float64
        assert arr.shape[0] == 11
    assert pd.max_torque is not robot.limits.max_torque
    # a = M q' exactly
    for i in range(11):
        np.testing.assert_allclose(pd.a[i], robot.mass_matrix(pd.q[i]) @ pd.dq[i], rtol=1e-12)


def test_speed_bound():
    robot, path = CASES["planar"]()
    pd = project(robot, path, grid=20)
    bound = pd.speed_bound()
    qd_at_bound = np.abs(pd.dq) * np.sqrt(bound)[:, None]
    np.testing.assert_allclose(qd_at_bound.max(axis=1) / robot.limits.max_joint_speed.max(), 1.0, rtol=1e-12)


@pytest.mark.parametrize("grid, match", [(0, "grid"), (2.5, "grid"), ([0, 1], "at least 3"),
                                         ([0, 0.5, 0.5, 1], r"grid\[1\]"), ([0, 0.5, float("inf")], "grid")])
def test_bad_grid(grid, match):
    from cpptp import CpptpValueError

    with pytest.raises(CpptpValueError, match=match):
        make_grid(grid)


def test_path_robot_mismatch():
    from cpptp import CpptpValueError

    with pytest.raises(CpptpValueError, match="joints"):
        project(Planar2DoF(), JointPath(np.zeros((2, 6)) + [[0], [1]]), grid=10)


def test_import_is_light():
    code = ("import sys, cpptp, cpptp.cp, cpptp.paths, cpptp.robots; "
            "bad = [m for m in ('matplotlib', 'casadi', 'pinocchio', 'toppra') if m in sys.modules]; "
            "print(','.join(bad))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def _bits(arr):
    return np.ascontiguousarray(arr, dtype=np.float64).view(np.int64)


@pytest.mark.parametrize("case", ["planar, friction, acceleration limits", "ur5, friction, tool limits"])
def test_interval_rows_are_the_constraint_rows_with_the_coulomb_part_apart(case):
    """IntervalCheck's rows, stacked in one pass, against constraint_rows' C less the Coulomb part, to the bit."""
    from cpptp.cp import ToolLimits
    from cpptp.cp.tool_limits import with_tool_limits

    if case.startswith("planar"):
        robot = Planar2DoF(viscous=[7.0, 3.0], coulomb=[5.0, 2.0], max_joint_acceleration=[30.0, 40.0])
        path = CASES["planar"]()[1]
        pd = project(robot, path, grid=60)
    else:
        robot, path = CASES["ur5"]()
        pd = with_tool_limits(project(robot, path, grid=60), robot,
                              ToolLimits(max_speed=0.5, max_acceleration=2.0, max_angular_speed=2.0))
        assert pd.extra is not None
    A, B, C, D, lo, hi = pd.constraint_rows()
    coulomb = np.zeros_like(C)
    coulomb[:, :pd.n_dof] = pd.coulomb
    assert np.any(coulomb != 0.0) and pd.n_rows == A.shape[1] > pd.n_dof
    rows = pd.interval_rows()
    assert rows.shape == (5,) + A.shape and rows.flags.c_contiguous
    for plane, expect in enumerate((A, B, C - coulomb, D, coulomb)):
        assert np.array_equal(_bits(rows[plane]), _bits(expect)), plane
    bounds = pd.row_bounds()
    assert np.array_equal(bounds[0], lo) and np.array_equal(bounds[1], hi)


@pytest.mark.parametrize("case", ["planar, friction, acceleration limits", "ur5, friction, tool limits", "ur5"])
def test_dp_rows_are_the_stacked_constraint_rows(case):
    """The DP's rows filled in place (cp.solve's) against kernels.stack_rows of constraint_rows, to the bit."""
    from cpptp.cp import ToolLimits
    from cpptp.cp.kernels import stack_rows
    from cpptp.cp.tool_limits import with_tool_limits

    if case.startswith("planar"):
        robot = Planar2DoF(viscous=[7.0, 3.0], coulomb=[5.0, 2.0], max_joint_acceleration=[30.0, 40.0])
        pd = project(robot, CASES["planar"]()[1], grid=60)
    else:
        robot, path = CASES["ur5"]()
        pd = project(robot, path, grid=60)
        if "tool" in case:
            pd = with_tool_limits(pd, robot, ToolLimits(max_speed=0.5, max_acceleration=2.0, max_angular_speed=2.0))
            assert pd.extra is not None
    A, B, C, D, lo, hi = pd.constraint_rows()
    want, _ = stack_rows(A, B, C, D, lo, hi)
    rows = pd.dp_rows()
    assert rows.shape == want.shape == (4, pd.n_grid, pd.n_rows) and rows.flags.c_contiguous
    assert np.array_equal(_bits(rows), _bits(want))


def test_row_all_against_numpy():
    from cpptp.cp.projection import row_all

    rng = np.random.default_rng(5)
    values = rng.uniform(size=(400, 12)) > 0.02
    values[:3] = True
    for shape in ((400, 12), (400, 1), (7, 5, 3), (12,), (4, 0)):
        v = values.ravel()[:int(np.prod(shape))].reshape(shape)
        got = row_all(v)
        assert got.dtype == np.bool_ and np.array_equal(got, np.all(v, axis=-1)), shape
    assert not np.shares_memory(row_all(values[:, :1]), values)


def test_motion_sign_row_max_and_row_min_against_numpy():
    from cpptp.cp.projection import STILL_RTOL, motion_sign, row_max, row_min

    rng = np.random.default_rng(4)
    dq = rng.normal(size=(300, 6)) * 10.0 ** rng.integers(-14, 2, size=(300, 6))
    dq[0, 0], dq[1, :], dq[2, 1], dq[3, 2], dq[4, :3] = -0.0, 0.0, np.nan, -np.inf, 1e-300
    size = np.abs(dq)
    with np.errstate(invalid="ignore"):
        assert np.array_equal(_bits(row_max(size)), _bits(size.max(axis=-1)))
        assert np.array_equal(_bits(row_max(size[5])), _bits(size[5].max(axis=-1)))
        assert np.array_equal(_bits(row_min(dq)), _bits(dq.min(axis=-1)))
        with pytest.raises(ValueError):
            row_min(np.zeros((3, 0)))
        # a joint below STILL_RTOL of the row's largest |q'| stands still: +0.0, not sign(q') nor -0.0
        expect = np.where(size > STILL_RTOL * size.max(axis=-1, keepdims=True), np.sign(dq), 0.0)
        assert np.array_equal(_bits(motion_sign(dq)), _bits(expect))


@pytest.mark.parametrize("case", ["planar, friction, acceleration limits", "ur5"])
def test_the_grid_and_its_midpoints_in_one_pass_are_the_separate_projections(case):
    """project_at_pair (cp.solve's grid and midpoints) against two project_at calls, every array to the bit."""
    from cpptp.cp.projection import project_at, project_at_pair

    if case.startswith("planar"):
        robot = Planar2DoF(viscous=[7.0, 3.0], coulomb=[5.0, 2.0], max_joint_acceleration=[30.0, 40.0])
        path = CASES["planar"]()[1]
    else:
        robot, path = CASES["ur5"]()
    s = make_grid(np.concatenate([[0.0], np.sort(np.random.default_rng(2).uniform(0, 1, 80)), [1.0]]))
    t = 0.5 * (s[:-1] + s[1:])
    pair = project_at_pair(robot, path, s, t)
    for one, alone in zip(pair, (project_at(robot, path, s), project_at(robot, path, t))):
        for name in ("s", "q", "dq", "ddq", "a", "b", "c", "viscous", "coulomb", "max_torque", "max_joint_speed",
                     "max_joint_acceleration"):
            have, want = getattr(one, name), getattr(alone, name)
            if want is None:
                assert have is None, name
                continue
            assert have.shape == want.shape and np.array_equal(_bits(have), _bits(want)), name
    grid, middle = pair
    assert not np.shares_memory(grid.max_torque, middle.max_torque)
    assert not np.shares_memory(grid.a, middle.a)


def test_solve_with_its_own_projection_is_solve_with_a_given_one():
    """cp.solve projects the grid and its midpoints in one pass; with dynamics= given it projects the
    midpoints apart: the same motion to the bit (UR5 with friction, limits held throughout)."""
    from cpptp.cp import DPOptions, solve

    robot, path = CASES["ur5"]()
    own = solve(robot, path, DPOptions(grid=150))
    given = solve(robot, path, DPOptions(grid=150), dynamics=project(robot, path, 150))
    assert own.status is given.status and own.ok, own.message
    assert own.stats.rounds == given.stats.rounds > 1
    for name in ("s", "x", "u", "t", "mvc", "controllable"):
        assert np.array_equal(_bits(getattr(own, name)), _bits(getattr(given, name))), name
    assert own.duration == given.duration
