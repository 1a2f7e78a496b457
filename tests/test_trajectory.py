"""Trajectory metrics and the audit, on motions whose answers are known in closed form."""

import numpy as np
import pytest

import cpptp
from cpptp import Trajectory
from cpptp.robots import Planar2DoF


def _constant_acceleration(robot, acc, duration=1.0, k=101):
    t = np.linspace(0.0, duration, k)
    acc = np.asarray(acc, dtype=float)
    q0 = np.array([0.2, -0.4])
    q = q0 + 0.5 * t[:, None] ** 2 * acc
    qd = t[:, None] * acc
    qdd = np.broadcast_to(acc, q.shape).copy()
    tau = robot.rnea_batch(q, qd, qdd)
    return Trajectory(t, q, qd, qdd, tau)


def test_audit_finds_the_violated_limit_and_its_time():
    robot = Planar2DoF(max_joint_speed=[2.0, 10.0])
    tr = _constant_acceleration(robot, [3.0, 0.1])           # joint 0 reaches 3 rad/s at t = 1
    audit = tr.audit(robot, dt=None)
    assert not audit.ok
    worst = audit.worst("speed")
    assert worst.joint == 0
    assert worst.ratio == pytest.approx(1.5)
    assert worst.time == pytest.approx(1.0)
    assert audit.worst("speed").value == pytest.approx(3.0)
    assert audit.torque_mismatch < 1e-12


def test_audit_recomputes_torques_instead_of_trusting_them():
    robot = Planar2DoF()
    tr = _constant_acceleration(robot, [1.0, 1.0])
    lying = Trajectory(tr.t, tr.q, tr.qd, tr.qdd, 0.0 * tr.tau)   # claims zero torque
    audit = lying.audit(robot, dt=None)
    assert audit.torque_mismatch > 0.2
    assert audit.worst("torque").ratio == pytest.approx(tr.audit(robot, dt=None).worst("torque").ratio)


def test_position_and_acceleration_limits():
    robot = Planar2DoF(max_joint_acceleration=[2.0, 2.0], lower_position=[-1.0, -1.0],
                       upper_position=[1.0, 1.0])
    tr = _constant_acceleration(robot, [2.5, 0.5], duration=1.0)   # q0 = 0.2 + 1.25 at t = 1
    audit = tr.audit(robot, dt=None)
    assert audit.worst("acceleration").joint == 0
    assert audit.worst("acceleration").ratio == pytest.approx(1.25)
    assert audit.worst("position").ratio == pytest.approx(1.45)


def test_energy_and_control_energy_closed_form():
    robot = Planar2DoF(b1=200, g1=0.0, g2=0.0)
    t = np.linspace(0, 2, 201)
    q = np.column_stack([0.5 * t, 0 * t])
    qd = np.column_stack([0.5 + 0 * t, 0 * t])
    tau = np.column_stack([4.0 + 0 * t, 1.0 + 0 * t])      # constant torques (not consistent: fine)
    tr = Trajectory(t, q, qd, np.zeros_like(q), tau)
    assert tr.energy(dt=None) == pytest.approx(4.0 * 0.5 * 2.0)
    assert tr.control_energy(dt=None) == pytest.approx((16 + 1) * 2.0)
    assert tr.control_energy(R=[2.0, 0.0], dt=None) == pytest.approx(32 * 2.0)


def test_resample_starts_at_zero_and_refuses_a_zero_period():
    robot = Planar2DoF()
    tr = _constant_acceleration(robot, [1.0, 1.0], duration=0.95)
    fine = tr.resample(0.1)      # the end rounded up to 1.0 s: tests/test_export.py
    assert fine.t[0] == 0.0 and fine.t[-1] == 1.0
    assert np.all(np.diff(fine.t) > 0) and np.diff(fine.t).max() <= 0.1 + 1e-12
    with pytest.raises(cpptp.CpptpValueError, match="period"):
        tr.resample(0.0)


@pytest.mark.parametrize("bad, match", [
    (dict(t=[0.0, 0.0, 1.0]), "increase"),
    (dict(t=[1.0, 1.5, 2.0]), "start at 0"),
    (dict(q=np.full((3, 2), np.nan)), "not finite"),
    (dict(tau=np.zeros((3, 3))), "tau"),
])
def test_bad_trajectories(bad, match):
    args = dict(t=[0.0, 0.5, 1.0], q=np.zeros((3, 2)), qd=np.zeros((3, 2)), qdd=np.zeros((3, 2)),
                tau=np.zeros((3, 2)))
    args.update(bad)
    with pytest.raises(cpptp.CpptpValueError, match=match):
        Trajectory(**args)


def test_unknown_file_type(tmp_path):
    with pytest.raises(cpptp.CpptpValueError, match="unknown trajectory file type"):
        Trajectory.load(tmp_path / "x.txt")


def test_failed_write_leaves_nothing(tmp_path):
    tr = _constant_acceleration(Planar2DoF(), [1.0, 1.0])
    target = tmp_path / "t.npz"

    class Boom(Exception):
        pass

    from cpptp.trajectory_files import atomic_write

    def writer(f):
        f.write(b"half")
        raise Boom

    with pytest.raises(Boom):
        atomic_write(target, writer)
    assert list(tmp_path.iterdir()) == []
