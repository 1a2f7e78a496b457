"""The audit where a joint with Coulomb friction reverses between two of its samples."""

import numpy as np

from cpptp import Trajectory
from cpptp.audit import REVERSAL_SUBSAMPLES, reversal_subsamples
from cpptp.ocp.sampler import HeldControlSampler
from cpptp.robots import Planar2DoF

#: The seed arm with Coulomb friction, joint 0 moving slowly forward and pushed back: it
#: reverses at about 4.75 ms, and joint 1's acceleration (coupled through M) peaks there.
COULOMB = [30.0, 10.0]
START = np.array([0.3, 0.5, 0.02, 0.4])
TORQUE = np.array([[-60.0, 40.0]])
DURATION = 0.03


def _motion(robot):
    sampler = HeldControlSampler(robot, np.array([0.0, DURATION]), np.vstack([START, START]), TORQUE,
                                 max_step=1e-4)
    t = np.linspace(0.0, DURATION, 7)
    return Trajectory(t, *sampler.sample(t), source="test", sampler=sampler), sampler


def test_a_peak_at_a_reversal_between_two_samples_is_found():
    free, sampler = _motion(Planar2DoF(coulomb=COULOMB))
    _, qd, _, _ = sampler.sample(np.linspace(0.0, DURATION, 3001))
    assert np.count_nonzero(qd[:-1, 0] * qd[1:, 0] < 0.0) == 1          # one reversal, of joint 0
    assert not np.any(qd[:-1, 1] * qd[1:, 1] < 0.0)
    peak = np.abs(sampler.sample(np.linspace(0.0045, 0.005, 501))[2][:, 1]).max()   # every µs
    on_the_grid = np.abs(free.resample(1e-3).qdd[:, 1]).max()
    assert peak > on_the_grid * (1.0 + 1e-4)                          # the 1 ms samples miss the peak
    # a limit between the two: passed only within a millisecond of the reversal
    limit = 0.5 * (peak + on_the_grid)
    robot = Planar2DoF(coulomb=COULOMB, max_joint_acceleration=[1e3, limit])
    motion, _ = _motion(robot)
    audit = motion.audit(robot, dt=1e-3)
    assert not audit.ok
    worst = max(audit.checks, key=lambda c: c.ratio)
    assert worst.limit == "acceleration" and worst.joint == 1
    # the gap's subsamples are 10 µs apart: the peak is found to within what 10 µs can move it
    assert worst.ratio > (on_the_grid + 0.9 * (peak - on_the_grid)) / limit


def test_gaps_without_a_reversal_of_a_joint_with_coulomb_friction_are_not_subdivided():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    qd = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [-1.0, -2.0]])
    # joint 0 reverses in the first gap, joint 1 (no Coulomb friction) in the second
    times = reversal_subsamples(t, qd, [5.0, 0.0])
    assert times.size == REVERSAL_SUBSAMPLES and np.all((times > 0.0) & (times < 1.0))
    assert reversal_subsamples(t, qd, [0.0, 0.0]).size == 0
