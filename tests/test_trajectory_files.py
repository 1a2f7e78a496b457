"""Trajectory exports: file modes, the source in every format, suffixes, resample's period."""

import os

import numpy as np
import pytest

from cpptp import Trajectory
from cpptp.errors import CpptpValueError, TrajectoryFileError
from cpptp.robots import Planar2DoF


@pytest.fixture
def tr():
    arm = Planar2DoF()
    t = np.linspace(0.0, 1.0, 11)
    q = np.stack([np.sin(t), t ** 2], axis=1)
    qd = np.stack([np.cos(t), 2 * t], axis=1)
    qdd = np.stack([-np.sin(t), 2 + 0 * t], axis=1)
    return Trajectory(t, q, qd, qdd, arm.rnea_batch(q, qd, qdd), source='dp, "refined"\nx')


@pytest.fixture
def umask():
    old = os.umask(0o022)
    yield lambda mask: os.umask(mask)
    os.umask(old)


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
@pytest.mark.parametrize("kind", ["csv", "json", "npz"])
def test_written_files_get_the_mode_of_the_umask(tr, tmp_path, umask, mask, mode, kind):
    umask(mask)
    path = tmp_path / f"x.{kind}"
    getattr(tr, f"to_{kind}")(path)
    assert os.stat(path).st_mode & 0o777 == mode


def test_overwriting_keeps_the_existing_mode(tr, tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("old")
    os.chmod(path, 0o640)
    tr.to_csv(path)
    assert os.stat(path).st_mode & 0o777 == 0o640


@pytest.mark.parametrize("kind", ["csv", "json", "npz"])
def test_every_format_round_trips_samples_and_source(tr, tmp_path, kind):
    path = tmp_path / f"x.{kind}"
    getattr(tr, f"to_{kind}")(path)
    back = Trajectory.load(path)
    assert back.source == tr.source
    for name in ("t", "q", "qd", "qdd", "tau"):
        assert np.array_equal(getattr(back, name), getattr(tr, name))


def test_csv_keeps_the_header_first_and_reads_old_files(tr, tmp_path):
    path = tmp_path / "x.csv"
    tr.to_csv(path)
    lines = path.read_text().splitlines()
    assert lines[0] == "t[s],q0[rad],q1[rad],qd0[rad/s],qd1[rad/s],qdd0[rad/s^2],qdd1[rad/s^2],tau0[Nm],tau1[Nm]"
    assert lines[12].startswith("# source = ") and lines[13] == "# period = 0.1" and len(lines) == 1 + 11 + 2
    np.testing.assert_array_equal(np.loadtxt(path, delimiter=",", skiprows=1, comments="#")[:, 0], tr.t)
    old = ["t,q0,q1,qd0,qd1,qdd0,qdd1,tau0,tau1"] + lines[1:12]       # written before units and the facts
    (tmp_path / "old.csv").write_text("\n".join(old) + "\n")
    assert Trajectory.load(tmp_path / "old.csv").source == "file"
    (tmp_path / "bad.csv").write_text("\n".join(old + ["# source = 3"]) + "\n")
    with pytest.raises(TrajectoryFileError, match="bad.csv.*source must be a JSON string"):
        Trajectory.load(tmp_path / "bad.csv")


@pytest.mark.parametrize("kind, name", [("csv", "x.txt"), ("npz", "x.csv"), ("json", "x.npz"), ("csv", "x")])
def test_a_suffix_load_would_misread_is_refused(tr, tmp_path, kind, name):
    with pytest.raises(TrajectoryFileError) as exc:
        getattr(tr, f"to_{kind}")(tmp_path / name)
    suffix = os.path.splitext(name)[1]
    for text in (name, repr(suffix), f"to_{kind}", f"*.{kind}"):
        assert text in str(exc.value)
    assert list(tmp_path.iterdir()) == []


def test_upper_case_suffix_is_the_same_format(tr, tmp_path):
    tr.to_npz(tmp_path / "X.NPZ")
    assert Trajectory.load(tmp_path / "X.NPZ").source == tr.source


def test_resample_refuses_a_period_longer_than_the_motion(tr):
    with pytest.raises(CpptpValueError, match=r"period = 10\.0 s is longer than the 1 s motion"):
        tr.resample(10.0)
    with pytest.raises(CpptpValueError, match="dt = 1.5 s"):
        tr.audit(Planar2DoF(), dt=1.5)
    assert tr.resample(1.0).t.tolist() == [0.0, 1.0]     # the whole motion is one period
