"""Trajectory.audit sees positions and speeds that jump between samples."""

import math

import numpy as np
import pytest

import cpptp
from cpptp import Trajectory
from cpptp.sample_jumps import ACCELERATION_SAFETY, jump_checks
from cpptp.cp import DPOptions, solve
from cpptp.ocp import HeldControlSampler
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF

CORNER = [[-1.0, -1.0], [0.0, 0.0], [1.0, -1.0]]


class _ClaimsSmooth(JointPath):
    """A polyline that says it is smooth: gets past the DP's check, not past the audit."""

    continuity_order = math.inf


@pytest.fixture(scope="module")
def arm():
    return Planar2DoF()


@pytest.mark.parametrize("grid", [11, 100])     # corner inside a DP interval, and on a grid point
def test_audit_sees_the_speed_jump_at_a_polyline_corner(arm, grid):
    res = solve(arm, _ClaimsSmooth(CORNER, degree=1), DPOptions(grid=grid))
    assert res.ok
    for dt in (1e-3, 2e-4):
        audit = res.trajectory.audit(arm, dt=dt)
        assert audit.worst_ratio <= 1 + 1e-6       # every limit holds at the samples ...
        assert not audit.continuous and not audit.ok   # ... but the motion cannot be executed
        jump = audit.worst_jump()
        assert jump.quantity == "speed" and jump.joint == 1
        # joint 1 reverses at the corner: from +v to -v, v = 1.1 to 1.2 rad/s
        assert 1.9 < jump.jump < 2.5 and jump.residual < 0
        assert "not continuous: speed of joint 1" in str(audit)
    # and the replay through the dynamics misses by far
    assert cpptp.simulate(arm, res.trajectory, dt=1e-3).max_position_error > 0.1


@pytest.mark.parametrize("points, degree", [([[-5.0, -4.0], [math.pi / 2, 0.0]], 4),
                                            ([[-2.0, -1.0], [-1.0, 0.5], [0.0, -0.5], [1.0, 1.0],
                                              [1.5, 0.0], [2.0, 1.0]], 3)])
def test_dp_motions_are_continuous(arm, points, degree):
    """q̈ jumps at every grid point of a DP motion (s̈ is piecewise constant): that is allowed."""
    res = solve(arm, JointPath(points, degree=degree), DPOptions(grid=200))
    for dt in (1e-3, None):
        audit = res.trajectory.audit(arm, dt=dt)
        assert audit.ok and audit.continuous
        assert max(j.jump for j in audit.jumps) < 1e-12
        assert len(audit.jumps) == 2 * arm.n_dof


def _held(arm, gap):
    """Held torques replayed from nodes; node 3's position is moved by ``gap`` (rad, joint 0)."""
    t_nodes = np.linspace(0.0, 1.0, 11)
    u = np.tile([2.0, -1.0], (10, 1)) * np.where(np.arange(10) < 5, 1.0, -1.0)[:, None]
    nodes = [np.zeros(4)]
    for i in range(10):                      # nodes where the held torques really take the arm ...
        one = HeldControlSampler(arm, t_nodes[i:i + 2], np.array([nodes[-1]] * 2), u[i:i + 1], max_step=1e-2)
        nodes.append(one.interval_ends()[0])
    x_nodes = np.array(nodes)
    x_nodes[3, 0] += gap                     # ... except one, as an inaccurate transcription leaves it
    sampler = HeldControlSampler(arm, t_nodes, x_nodes, u, max_step=1e-2)
    t = np.linspace(0.0, 1.0, 101)
    return Trajectory(t, *sampler.sample(t), source="ocp", sampler=sampler)


def test_audit_measures_a_node_gap_exactly(arm):
    for gap in (0.05, 2e-3):
        audit = _held(arm, gap).audit(arm, dt=1e-2)
        jump = audit.worst_jump("position")
        assert jump.joint == 0 and jump.jump == pytest.approx(gap, rel=1e-6, abs=1e-12)
        assert jump.time == pytest.approx(0.3) and jump.step < 1e-15
        assert not audit.continuous and not audit.ok
    smooth = _held(arm, 0.0).audit(arm, dt=1e-2)
    assert smooth.continuous and max(j.jump for j in smooth.jumps) < 1e-9
    # a tolerance above the gap accepts it
    assert _held(arm, 2e-3).audit(arm, dt=1e-2, position_jump_tolerance=5e-3).continuous


def test_stored_samples_of_a_file_are_checked(arm, tmp_path):
    """Without an exact sampler the check runs on the stored samples: a step in q shows there."""
    t = np.linspace(0.0, 1.0, 201)
    q = np.stack([np.sin(t), 0.5 * t ** 2], axis=1)
    qd = np.stack([np.cos(t), t], axis=1)
    qdd = np.stack([-np.sin(t), np.ones_like(t)], axis=1)
    tau = arm.rnea_batch(q, qd, qdd)
    smooth = Trajectory(t, q, qd, qdd, tau)
    assert smooth.audit(arm, dt=1e-3).continuous
    stepped = q.copy()
    stepped[100:, 1] += 0.01
    tr = Trajectory(t, stepped, qd, qdd, arm.rnea_batch(stepped, qd, qdd))
    tr.to_npz(tmp_path / "stepped.npz")
    audit = Trajectory.load(tmp_path / "stepped.npz").audit(arm, dt=1e-3)
    jump = audit.worst_jump()
    assert not audit.ok and jump.quantity == "position" and jump.joint == 1
    assert jump.jump == pytest.approx(0.01, rel=0.01) and jump.time == pytest.approx(t[99])


def test_the_bounds_hold_for_bang_bang_acceleration():
    """q̈ switching between ±A inside a sample interval: the residuals stay under the bounds."""
    a = 3.0
    switch = 0.537                                  # inside the interval [0.5, 0.6]
    t = np.linspace(0.0, 1.0, 11)
    left = t <= switch
    v_s = a * switch
    q = np.where(left, 0.5 * a * t ** 2, 0.5 * a * switch ** 2 + v_s * (t - switch) - 0.5 * a * (t - switch) ** 2)
    qd = np.where(left, a * t, v_s - a * (t - switch))
    qdd = np.where(left, a, -a)
    checks = jump_checks(t, q[:, None], qd[:, None], qdd[:, None], 0.0, 0.0)
    assert all(c.jump == 0.0 for c in checks)
    # the speed residual there is a real fraction of its bound: the bound is not vacuous
    speed = next(c for c in checks if c.quantity == "speed")
    assert speed.time == pytest.approx(0.5) and abs(speed.residual) > 0.05 * speed.bound
    assert speed.bound == pytest.approx(2 * ACCELERATION_SAFETY * a * 0.1)


@pytest.mark.slow
def test_coarse_euler_ocp_motion_is_not_continuous(arm):
    from cpptp import ocp

    res = ocp.solve(arm, ocp.MinimumTime([-5.0, -4.0], [math.pi / 2, 0.0]),
                    ocp.MultipleShooting(10, ocp.Integrator.EULER), options=ocp.SolverOptions(print_level=0))
    audit = res.trajectory.audit(arm, dt=1e-3)
    jump = audit.worst_jump("position")
    assert not audit.ok and not audit.continuous
    assert jump.jump > 0.1      # measured 0.24 rad at the first node
