"""Trajectory files refused on what they declare, before their contents are read (issue 16, item 5).

A JSON file nested 100 000 deep, a CSV or JSON file larger than memory
allows, an NPZ archive whose members declare more than memory allows or
arrays no trajectory has: each is a ``TrajectoryFileError`` naming the file.
That nothing is read is checked by making the readers' read functions raise
(``open`` in ``cpptp.trajectory_files``, NumPy's ``read_array``), not by timing.
"""

import io
import math
import zipfile

import numpy as np
import pytest
from numpy.lib import format as npy_format

from cpptp import Trajectory, memory
from cpptp import trajectory_files as files
from cpptp.errors import TrajectoryFileError

from cli_run import run

KEYS = ("t", "q", "qd", "qdd", "tau")


class DataRead(AssertionError):
    """Raised where a test forbids reading a file's contents."""


@pytest.fixture
def no_array_data(monkeypatch):
    """NumPy's reading of an .npy member's data raises :class:`DataRead` (its header may be read)."""
    def read_array(*args, **kwargs):
        raise DataRead("the array data was read")

    monkeypatch.setattr(npy_format, "read_array", read_array)


@pytest.fixture
def no_open(monkeypatch):
    """``open`` inside cpptp.trajectory_files raises :class:`DataRead`."""
    def forbidden(*args, **kwargs):
        raise DataRead(f"opened {args[0]!r}")

    monkeypatch.setattr(files, "open", forbidden, raising=False)


def write_npz(path, shapes, declared=None, dtype="<f8", data=None):
    """An NPZ archive whose members are .npy headers of ``shapes``, each followed by ``data``
    (default: the zeros its shape needs).

    ``declared`` (key -> bytes): the unpacked size the archive's directory states for the
    member, as a zip bomb's does, where it differs from what the member holds; ``"header"``
    for the size the header's shape implies.
    """
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for key, shape in shapes.items():
            header = io.BytesIO()
            npy_format.write_array_header_1_0(header, {"descr": dtype, "fortran_order": False, "shape": shape})
            body = bytes(math.prod(shape) * np.dtype(dtype).itemsize) if data is None else data
            archive.writestr(f"{key}.npy", header.getvalue() + body)
            size = (declared or {}).get(key)
            if size == "header":
                size = len(header.getvalue()) + math.prod(shape) * np.dtype(dtype).itemsize
            if size is not None:
                archive.filelist[-1].file_size = size    # written into the central directory on close
    return path


def write_zeros_bomb(path, q_shape, samples, others=None):
    """An honest bomb: q of ``q_shape`` zeros (qd, qdd, tau of ``others``, default ``(samples, 2)``),
    deflated in chunks as written (kilobytes on disk)."""
    chunk = bytes(1 << 20)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for key in KEYS:
            shape = (samples,) if key == "t" else (q_shape if key == "q" else (others or (samples, 2)))
            with archive.open(f"{key}.npy", "w", force_zip64=True) as f:
                npy_format.write_array_header_1_0(f, {"descr": "<f8", "fortran_order": False, "shape": shape})
                left = math.prod(shape) * 8
                while left:
                    f.write(chunk[:min(left, len(chunk))])
                    left -= min(left, len(chunk))
    return path


@pytest.fixture
def good_npz(tmp_path):
    t = np.linspace(0.0, 1.0, 5)
    tr = Trajectory(t, *[np.stack([t, t], axis=1)] * 4, source="test")
    tr.to_npz(tmp_path / "good.npz")
    return tmp_path / "good.npz"


@pytest.mark.parametrize("text", ['{"t": ' + "[" * 100_000, "[" * 100_000 + "]" * 100_000])
def test_json_nested_100000_deep_is_a_named_error(tmp_path, text):
    path = tmp_path / "deep.json"
    path.write_text(text)
    with pytest.raises(TrajectoryFileError, match=r"deep\.json.*nested deeper.*a trajectory nests 3"):
        Trajectory.load(path)


def test_cpptp_audit_of_a_deep_json_exits_2_naming_the_file(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000)
    out = run("audit", path, "--robot", "planar2dof")
    assert out.returncode == 2, out.stderr
    assert "deep.json" in out.stderr and "nested" in out.stderr and "Traceback" not in out.stderr


@pytest.mark.parametrize("suffix", ["json", "csv"])
def test_text_file_larger_than_memory_is_refused_on_its_size_unopened(tmp_path, no_open, suffix):
    path = tmp_path / f"huge.{suffix}"
    with open(path, "wb") as f:
        f.truncate(2 ** 40)          # 1 TiB, sparse: st_size says so, the disk holds nothing
    with pytest.raises(TrajectoryFileError) as exc:
        Trajectory.load(path)
    message = str(exc.value)
    for text in (f"huge.{suffix}", "refused before reading it", "size = 1099511627776",
                 f"bytes of {suffix.upper()}", "available"):
        assert text in message, message


def test_npz_declaring_a_petabyte_is_refused_before_any_member_is_opened(tmp_path, no_array_data, monkeypatch):
    path = write_npz(tmp_path / "bomb.npz", {"t": (5,), "q": (5, 2), "qd": (5, 2), "qdd": (5, 2), "tau": (5, 2)},
                     declared={"q": 2 ** 50}, data=b"")
    opened = []
    real_open = zipfile.ZipFile.open
    monkeypatch.setattr(zipfile.ZipFile, "open", lambda self, *a, **k: opened.append(a) or real_open(self, *a, **k))
    with pytest.raises(TrajectoryFileError) as exc:
        Trajectory.load(path)
    message = str(exc.value)
    for text in ("bomb.npz", "refused before unpacking it", "declared unpacked size", "available"):
        assert text in message, message
    assert opened == []


def test_npz_whose_headers_declare_arrays_beyond_memory_is_refused_unread(tmp_path, no_array_data,
                                                                           monkeypatch):
    # 2**27 int8 values per array: 0.67 GB unpacked as the directory states (under the 4 GiB
    # memory_guard allows of 8 GiB), 16 GB as the float64 arrays a trajectory holds (over it).
    monkeypatch.setattr(memory, "memory_limit", lambda: memory.MemoryLimit(8 * 2 ** 30, "a test's limit"))
    shapes = {"t": (2 ** 27,), **{k: (2 ** 27, 1) for k in KEYS[1:]}}
    path = write_npz(tmp_path / "wide.npz", shapes, declared=dict.fromkeys(KEYS, "header"), dtype="|i1", data=b"")
    with pytest.raises(TrajectoryFileError) as exc:
        Trajectory.load(path)
    message = str(exc.value)
    for text in ("wide.npz", "refused before unpacking it", "declared arrays", "(134217728, 1)", "8 GiB"):
        assert text in message, message


def test_npz_of_kilobytes_unpacking_to_a_mismatched_q_is_refused_unread(tmp_path, no_array_data):
    # The bomb, scaled down: q of zeros far larger than the other arrays (80 MB in a few kB).
    path = write_zeros_bomb(tmp_path / "zeros.npz", (10_000, 1000), 10_000)
    assert path.stat().st_size < 200_000
    with pytest.raises(TrajectoryFileError, match=r"zeros\.npz.*array 'qd' has shape \(10000, 2\); "
                                                  r"expected \(10000, 1000\)"):
        Trajectory.load(path)


def test_npz_of_zeros_whose_times_stand_still_is_refused_after_reading_t_alone(tmp_path, monkeypatch):
    # Shapes a trajectory can have (20 000 samples of 100 joints: 64 MB in a few kB), t all zeros.
    path = write_zeros_bomb(tmp_path / "still.npz", (20_000, 100), 20_000, others=(20_000, 100))
    read, real_read_array = [], npy_format.read_array
    monkeypatch.setattr(npy_format, "read_array", lambda f, **kw: read.append(f.name) or real_read_array(f, **kw))
    with pytest.raises(TrajectoryFileError, match=r"still\.npz.*t must increase: t\[0\] = 0\.0, t\[1\] = 0\.0 "
                                                  r"\(the other arrays were not unpacked\)"):
        Trajectory.load(path)
    assert read == ["t.npy"]


@pytest.mark.parametrize("shapes, dtype, texts", [
    ({"t": (5, 1), "q": (5, 2), "qd": (5, 2), "qdd": (5, 2), "tau": (5, 2)}, "<f8", ["'t'", "(5, 1)", "(K,)"]),
    ({"t": (5,), "q": (4, 2), "qd": (4, 2), "qdd": (4, 2), "tau": (4, 2)}, "<f8", ["'q'", "(4, 2)", "(5, n)"]),
    ({"t": (5,), "q": (5, 2), "qd": (5, 2), "qdd": (5, 2), "tau": (5,)}, "<f8", ["'tau'", "(5,)", "(5, 2)"]),
    ({"t": (5,), "q": (5, 2), "qd": (5, 2), "qdd": (5, 2), "tau": (5, 2)}, "<c16", ["'t'", "complex128", "real"]),
])
def test_npz_arrays_no_trajectory_has_are_refused_from_their_headers(tmp_path, no_array_data, shapes, dtype,
                                                                      texts):
    path = write_npz(tmp_path / "odd.npz", shapes, dtype=dtype)
    with pytest.raises(TrajectoryFileError) as exc:
        Trajectory.load(path)
    for text in ["odd.npz", *texts]:
        assert text in str(exc.value), str(exc.value)


def test_npz_header_declaring_more_than_its_member_holds_is_refused_unread(tmp_path, good_npz, no_array_data):
    with pytest.raises(DataRead):       # the guard of these tests: a file whose data is read trips it
        Trajectory.load(good_npz)
    path = write_npz(tmp_path / "lying.npz", {"t": (5,), "q": (10 ** 6, 10 ** 6), "qd": (5, 2), "qdd": (5, 2),
                                              "tau": (5, 2)}, data=b"\0" * 64)
    with pytest.raises(TrajectoryFileError, match=r"lying\.npz.*member 'q\.npy' declares shape "
                                                  r"\(1000000, 1000000\) of float64 \(7\.28 TiB\) but holds"):
        Trajectory.load(path)


def test_npz_member_that_is_not_an_array_and_a_numeric_source_are_named(tmp_path, good_npz):
    with zipfile.ZipFile(tmp_path / "text.npz", "w") as archive, zipfile.ZipFile(good_npz) as good:
        for info in good.infolist():
            archive.writestr(info, good.read(info) if info.filename != "source.npy" else b"not an npy header")
    with pytest.raises(TrajectoryFileError, match=r"text\.npz.*member 'source\.npy' is not a NumPy array"):
        Trajectory.load(tmp_path / "text.npz")
    arrays = dict(np.load(good_npz))
    np.savez(tmp_path / "number.npz", **dict(arrays, source=np.array(3.0)))
    with pytest.raises(TrajectoryFileError, match=r"number\.npz.*'source' has shape \(\) and dtype float64"):
        Trajectory.load(tmp_path / "number.npz")
