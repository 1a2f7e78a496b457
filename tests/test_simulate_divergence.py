"""A replay that diverges is a result with a status, not an exception."""

import numpy as np
import pytest

import cpptp
from cpptp import Status
from cpptp.cp import DPOptions, solve
from cpptp.paths import JointPath
from cpptp.robots import Planar2DoF, load
from cpptp.simulate import RK4_REAL_STABILITY, stable_step

Q0 = [0.0, -1.5, 1.5, -1.5, -1.5, 0.0]
Q1 = [-0.28, -1.13, 1.84, 0.86, -1.57, -1.29]


@pytest.fixture(scope="module")
def ur5():
    return load("ur5", rotor_inertia=None)   # no rotor inertia: wrist 3 at 1.5e-4 kg m², viscous 0.5 Nm s


@pytest.fixture(scope="module")
def ur5_motion(ur5):
    res = solve(ur5, JointPath([Q0, Q1]), DPOptions(grid=100))
    assert res.ok
    return res.trajectory


def test_stiff_replay_is_diverged_with_a_step_that_works(ur5, ur5_motion):
    sim = cpptp.simulate(ur5, ur5_motion, dt=2e-3)
    assert sim.status is Status.DIVERGED and not sim.ok and not sim.status.ok
    # the arrays stop at the last finite state, before the end of the motion
    assert np.all(np.isfinite(sim.q)) and np.all(np.isfinite(sim.qd))
    assert sim.t.shape[0] == sim.q.shape[0] == sim.qd.shape[0] and sim.t[-1] < ur5_motion.duration
    assert sim.final_position_error == sim.final_speed_error == sim.max_position_error == np.inf
    for text in ("diverged in step", "t = ", "joint 5", "replay with dt <="):
        assert text in sim.message, sim.message
    # the suggested step is below RK4's stability bound for the wrist's viscous mode, and works
    step, joint, rate = stable_step(ur5, ur5_motion.q)
    assert joint == 5 and sim.suggested_dt == pytest.approx(step) and step * rate < RK4_REAL_STABILITY
    again = cpptp.simulate(ur5, ur5_motion, dt=sim.suggested_dt)
    assert again.ok and again.final_position_error < 1e-6


def test_stable_step_matches_where_rk4_starts_to_diverge(ur5, ur5_motion):
    """Steps just below the bound replay, steps just above blow up."""
    step, _, rate = stable_step(ur5, ur5_motion.q)
    bound = RK4_REAL_STABILITY / rate
    assert cpptp.simulate(ur5, ur5_motion, dt=0.9 * bound).ok
    assert not cpptp.simulate(ur5, ur5_motion, dt=1.3 * bound).ok


def test_a_finite_replay_is_ok():
    arm = Planar2DoF()
    res = solve(arm, JointPath([[-5.0, -4.0], [np.pi / 2, 0.0]]), DPOptions(grid=100))
    sim = cpptp.simulate(arm, res.trajectory, dt=1e-3)
    assert sim.ok and sim.status is Status.OK and sim.message == ""
    assert np.isnan(sim.suggested_dt) and sim.final_position_error < 1e-6
    assert stable_step(arm, res.trajectory.q) == (np.inf, -1, 0.0)     # no viscous friction
