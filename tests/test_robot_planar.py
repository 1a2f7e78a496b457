import math

import numpy as np
import pytest

import cpptp
from cpptp.robots import Planar2DoF

from robot_properties import (check_kinematics_derivatives, check_mass_matrix_spd,
                              check_rnea_terms, check_skew_symmetry, rk4_energy_drift)


@pytest.fixture
def rng():
    return np.random.default_rng(1)


def test_seed_values_and_limits():
    r = Planar2DoF()
    assert r.n_dof == 2
    assert (r.b1, r.b2, r.b3, r.b4, r.b5, r.g1, r.g2) == (200, 50, 23.5, 25, 122.5, 784.8, 245.3)
    np.testing.assert_array_equal(r.limits.max_torque, [1000, 1000])
    np.testing.assert_allclose(r.limits.max_joint_speed, [1.5 * math.pi] * 2)
    assert r.limits.max_joint_acceleration is None


def test_coriolis_matches_math_md_form(rng):
    r = Planar2DoF()
    for _ in range(5):
        q, v = rng.normal(size=2), rng.normal(size=2)
        c1 = -25.0
        expect = c1 * math.sin(q[1]) * np.array([[v[1], v[0] + v[1]], [-v[0], 0.0]])
        np.testing.assert_allclose(r.coriolis_matrix(q, v), expect, atol=1e-12)


@pytest.mark.parametrize("kwargs", [{}, {"b1": 180, "b2": 45}, {"viscous": [5.0, 2.0], "coulomb": [3.0, 1.0]}])
def test_dynamics_properties(rng, kwargs):
    r = Planar2DoF(**kwargs)
    check_mass_matrix_spd(r, rng)
    check_skew_symmetry(r, rng)
    check_rnea_terms(r, rng)


def test_friction_in_rnea():
    r = Planar2DoF(viscous=[5.0, 2.0], coulomb=[3.0, 1.0])
    q, v, a = np.array([0.1, 0.2]), np.array([1.0, -2.0]), np.zeros(2)
    diff = r.rnea(q, v, a) - Planar2DoF().rnea(q, v, a)
    np.testing.assert_allclose(diff, [5.0 + 3.0, -4.0 - 1.0])


def test_energy_conservation():
    r = Planar2DoF()
    drift = rk4_energy_drift(r, np.array([-0.5, 1.0]), np.array([2.0, -1.0]), duration=2.0, dt=1e-3)
    assert drift < 1e-6


def test_kinematics(rng):
    r = Planar2DoF()
    check_kinematics_derivatives(r, rng)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 2)
        p = r.pose(q)
        q_back = r.inverse_kinematics(p, elbow_up=math.sin(q[1]) <= 0)
        np.testing.assert_allclose(r.pose(q_back), p, atol=1e-12)
        np.testing.assert_allclose(np.angle(np.exp(1j * (q_back - q))), 0.0, atol=1e-9)


def test_ik_out_of_reach():
    with pytest.raises(cpptp.errors.PathError, match="out of reach"):
        Planar2DoF().inverse_kinematics([2.0, 0.0])


@pytest.mark.parametrize("kwargs, match", [
    ({"max_torque": 0.0}, r"max_torque\[0\].*0\.0"),
    ({"max_joint_speed": [1.0, -2.0]}, r"max_joint_speed\[1\].*-2\.0"),
    ({"viscous": [1.0, -1.0]}, r"viscous\[1\]"),
    ({"b1": float("nan")}, "b1"),
    ({"l1": 0.0}, "l1"),
    ({"b1": 10.0}, "positive definite"),
    ({"max_torque": [1.0, 2.0, 3.0]}, "max_torque"),
])
def test_bad_parameters(kwargs, match):
    with pytest.raises(cpptp.CpptpValueError, match=match):
        Planar2DoF(**kwargs)


def test_rnea_batch_matches_rnea(rng):
    r = Planar2DoF(b1=180, b2=45, viscous=[3.0, 1.0], coulomb=[2.0, 0.5])
    q, v, a = rng.normal(size=(3, 7, 2))
    expect = np.array([r.rnea(qi, vi, ai) for qi, vi, ai in zip(q, v, a)])
    np.testing.assert_allclose(r.rnea_batch(q, v, a), expect, rtol=1e-13, atol=1e-10)



def test_forward_dynamics_of_one_row_matches_the_scalar_and_the_stack(rng):
    # A replay's RK4 stage asks for one row, which the closed form answers with floats.
    arm = Planar2DoF(viscous=[3.0, 2.0], coulomb=[1.0, 0.5])
    q, v, tau = rng.normal(size=(3, 20, 2)) * [1.0, 3.0]
    stack = arm.forward_dynamics_batch(q, v, tau)
    for k in range(20):
        one = arm.forward_dynamics_batch(q[k:k + 1], v[k:k + 1], tau[k:k + 1])
        assert one.shape == (1, 2)
        np.testing.assert_allclose(one[0], stack[k], rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(one[0], arm.forward_dynamics(q[k], v[k], tau[k]), rtol=1e-13, atol=1e-12)
        # and it is the dynamics: rnea of the answer gives the torque back
        np.testing.assert_allclose(arm.rnea(q[k], v[k], one[0]), tau[k], rtol=1e-12, atol=1e-10)


def test_forward_dynamics_of_one_row_keeps_a_subclass_bias():
    # A subclass that adds to rnea_batch (a payload) gets the same answer for one row as for a stack.
    class Heavy(Planar2DoF):
        def rnea_batch(self, q, v, a):
            return super().rnea_batch(q, v, a) + 100.0

    arm = Heavy()
    q, v, tau = np.array([[0.3, 0.5]]), np.array([[1.0, -2.0]]), np.array([[200.0, 50.0]])
    stack = arm.forward_dynamics_batch(np.vstack([q, q]), np.vstack([v, v]), np.vstack([tau, tau]))
    np.testing.assert_allclose(arm.forward_dynamics_batch(q, v, tau)[0], stack[0], rtol=1e-13)
    # and a state gone to infinity gives non-finite accelerations (a replay's divergence, which
    # simulate detects under np.errstate), not math's ValueError
    with np.errstate(all="ignore"):
        assert not np.isfinite(Planar2DoF().forward_dynamics_batch(np.array([[np.inf, 0.0]]), v, tau)).all()

@pytest.mark.parametrize("call, match", [
    (lambda r: r.rnea([0.1, 0.2, 9.0], [0, 0], [0, 0]), r"q must have shape \(2,\)"),
    (lambda r: r.mass_matrix([0.1]), r"shape \(2,\)"),
    (lambda r: r.jacobian([0.1, float("nan")]), r"q\[1\]"),
    (lambda r: r.gravity("ab"), "numeric"),
])
def test_bad_states(call, match):
    with pytest.raises(cpptp.CpptpValueError, match=match):
        call(Planar2DoF())


def test_bad_parameter_types_and_overrides():
    from cpptp.robots import load

    with pytest.raises(cpptp.CpptpValueError, match="b1"):
        Planar2DoF(b1="x")
    with pytest.raises(cpptp.CpptpValueError, match="bogus"):
        load("ur5", bogus=1)
    with pytest.raises(cpptp.CpptpValueError, match="planar2dof"):
        load("planar2dof", friction={"viscous": 1.0})
