"""HeldControlSampler's vectorised replay against its scalar reference, and the batched forward dynamics."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from cpptp.runge_kutta import rk4_step
from cpptp.ocp.sampler import HeldControlSampler
from cpptp.robots import Planar2DoF
from cpptp.robots.base import Robot

#: Agreement of the vectorised replay with the scalar one: the same RK4 steps, the
#: dynamics evaluated by other formulas (closed-form inverse, ABA against CRBA + solve).
RTOL, ATOL = 1e-11, 1e-11


def _ur5():
    pytest.importorskip("pinocchio")
    spec = importlib.util.spec_from_file_location(
        "_ur5_tasks", Path(__file__).resolve().parents[1] / "benchmarks" / "_ur5_tasks.py")
    tasks = sys.modules.setdefault("_ur5_tasks", importlib.util.module_from_spec(spec))
    spec.loader.exec_module(tasks)
    return tasks.robot()


ROBOTS = {"planar": lambda: Planar2DoF(viscous=2.0, coulomb=[30.0, 10.0]), "ur5": _ur5}


def _motion(robot, rng, intervals=7, period=0.013):
    """Nodes that do not follow the held torques (gaps at every node), speeds through zero."""
    n = robot.n_dof
    t = period * np.arange(intervals + 1)
    x = np.hstack([rng.uniform(-1.0, 1.0, (intervals + 1, n)), rng.uniform(-0.3, 0.3, (intervals + 1, n))])
    u = 0.3 * robot.limits.max_torque * rng.uniform(-1.0, 1.0, (intervals, n))
    return t, x, u


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_vectorised_replay_equals_the_scalar_one(name):
    robot = ROBOTS[name]()
    rng = np.random.default_rng(3)
    t, x, u = _motion(robot, rng)
    sampler = HeldControlSampler(robot, t, x, u, max_step=1.5e-3)
    # unsorted, repeated, on the nodes, one ulp before them, outside [0, t_e] (clipped)
    times = np.concatenate([rng.uniform(-0.01, t[-1] + 0.01, 40), t, np.nextafter(t, -np.inf), t[2:4]])
    rng.shuffle(times)
    new, old = sampler.sample(times), sampler.sample_one_by_one(times)
    for a, b, label in zip(new, old, ("q", "qd", "qdd", "tau")):
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=ATOL, err_msg=label)
    # at a node: the node state exactly (the start of the next interval)
    q, qd, _, tau = sampler.sample(t[:-1])
    np.testing.assert_array_equal(np.hstack([q, qd]), x[:-1])
    np.testing.assert_array_equal(tau, u)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_interval_ends_equal_the_scalar_replay(name):
    robot = ROBOTS[name]()
    t, x, u = _motion(robot, np.random.default_rng(4))
    sampler = HeldControlSampler(robot, t, x, u, max_step=1.5e-3)
    n = robot.n_dof

    def f(z, w):
        return np.concatenate([z[n:], robot.forward_dynamics(z[:n], z[n:], w)])

    expected = []
    for i in range(u.shape[0]):
        z, m = x[i].copy(), 9                      # 13 ms in steps of at most 1.5 ms
        for _ in range(m):
            z = rk4_step(f, z, (t[i + 1] - t[i]) / m, u[i])
        expected.append(z)
    np.testing.assert_allclose(sampler.interval_ends(), np.array(expected), rtol=RTOL, atol=ATOL)
    assert sampler.sample(np.empty(0))[0].shape == (0, n)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_forward_dynamics_batch_equals_forward_dynamics(name):
    robot = ROBOTS[name]()
    rng = np.random.default_rng(5)
    n = robot.n_dof
    q, v = rng.uniform(-2, 2, (9, n)), rng.uniform(-1, 1, (9, n))
    v[0] = 0.0                                     # at rest: Coulomb friction sign(0) = 0
    tau = robot.limits.max_torque * rng.uniform(-1, 1, (9, n))
    expected = np.array([robot.forward_dynamics(*row) for row in zip(q, v, tau)])
    np.testing.assert_allclose(robot.forward_dynamics_batch(q, v, tau), expected, rtol=1e-10, atol=1e-9)
    # the base class's version, from rnea_batch alone, for robots without their own
    np.testing.assert_allclose(Robot.forward_dynamics_batch(robot, q, v, tau), expected, rtol=1e-10, atol=1e-9)


class _Disturbed(Planar2DoF):
    """A plant whose extra torque on joint 0 is given through forward_dynamics alone."""

    def forward_dynamics(self, q, v, tau):
        return super().forward_dynamics(q, v, np.asarray(tau) + np.array([50.0, 0.0]))


def test_a_subclass_overriding_only_forward_dynamics_is_replayed_through_it():
    """The batch of a base class is not the subclass's dynamics: the replay goes row by row then."""
    x = np.array([0.1, 0.2, 0.0, 0.0])
    u = np.array([[10.0, 5.0], [-4.0, 2.0]])
    t_nodes, x_nodes = np.array([0.0, 0.02, 0.04]), np.vstack([x, x, x])
    times = np.linspace(0.0, 0.04, 9)
    disturbed = HeldControlSampler(_Disturbed(), t_nodes, x_nodes, u, max_step=1e-3)
    for got, want in zip(disturbed.sample(times), disturbed.sample_one_by_one(times)):
        np.testing.assert_array_equal(got, want)
    plain = HeldControlSampler(Planar2DoF(), t_nodes, x_nodes, u, max_step=1e-3)
    # the disturbance is in the replay: 50 Nm for 15 ms moves the joint speeds visibly
    assert np.abs(disturbed.sample([0.015])[1] - plain.sample([0.015])[1]).max() > 1e-3
