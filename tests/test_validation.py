"""The shared validators of cpptp/validation.py, one by one."""

from __future__ import annotations

import enum

import numpy as np
import pytest

from cpptp import memory
from cpptp import validation as check
from cpptp.errors import CpptpValueError, TrajectoryFileError


class Colour(enum.Enum):
    RED = "red"
    BLUE = "blue"


def test_describe_prints_numpy_values_plainly():
    assert check.describe(np.float64(-1.5)) == "-1.5"
    assert check.describe(np.array(2.0)) == "2.0"
    assert check.describe(np.arange(3.0)) == "[0.0, 1.0, 2.0]"
    assert check.describe(np.zeros((20, 2))) == "'<array of shape (20, 2)>'"
    assert len(check.describe("x" * 500)) <= check.MAX_SHOWN_CHARS


@pytest.mark.parametrize("value", [True, np.bool_(False), "1.0", None, [1.0], 1 + 2j, 10**400])
def test_real_refuses_what_is_not_a_real_number(value):
    with pytest.raises(CpptpValueError, match=r"^speed = .* (must be a|is beyond)"):
        check.real("speed", value)


def test_real_bounds_and_types():
    assert check.real("x", np.float32(0.5), lower=0.0, upper=1.0) == 0.5
    assert check.real("x", np.array(3)) == 3.0 and isinstance(check.real("x", 3), float)
    assert check.positive("x", None, allow_none=True) is None
    with pytest.raises(CpptpValueError, match=r"x = 0.0 s must be a finite number > 0.0 s"):
        check.positive("x", 0.0, unit="s")
    with pytest.raises(CpptpValueError, match=r"x = 1.0 must be a finite number in \[0.0, 1.0\)"):
        check.real("x", 1.0, lower=0.0, upper=1.0, upper_open=True)
    with pytest.raises(CpptpValueError, match=r"x = inf must be a finite number >= 0.0"):
        check.nonnegative("x", float("inf"))
    with pytest.raises(TrajectoryFileError):
        check.real("x", "a", error=TrajectoryFileError)


def test_integer():
    assert check.integer("n", np.int64(4), lower=1) == 4
    assert check.integer("n", 3.0, integral_float=True) == 3
    for bad, text in ((True, "not a bool"), (2.5, "must be an integer"), ("3", "'3'"), (0, ">= 1")):
        with pytest.raises(CpptpValueError, match=text):
            check.integer("n", bad, lower=1, integral_float=True)


def test_boolean_and_member():
    assert check.boolean("flag", np.bool_(True)) is True
    with pytest.raises(CpptpValueError, match="flag = 1 must be True or False"):
        check.boolean("flag", 1)
    assert check.member("colour", Colour.RED, Colour) is Colour.RED
    assert check.member("colour", "blue", Colour, by_value=True) is Colour.BLUE
    with pytest.raises(CpptpValueError, match=r"colour = 'blue' must be one of Colour.RED, Colour.BLUE$"):
        check.member("colour", "blue", Colour)


@pytest.mark.parametrize("value, text", [
    ([1.0, "a"], "'a'"), ([True, False], "bools"), ([[1.0], [1.0, 2.0]], "ragged"),
    ([1.0, float("nan")], r"v\[1\] = nan"), (np.float64("inf"), r"^v = inf is not finite"),
    ([1j, 2.0], "complex"), ([10**400, 1.0], "float64 range"), ([[1.0, True]], "contains True"),
    ((0.5, "2"), "strings"),
])
def test_finite_array(value, text):
    with pytest.raises(CpptpValueError, match=text):
        check.finite_array("v", value)


def test_per_joint_and_state_name_the_joint():
    np.testing.assert_array_equal(check.per_joint("max_torque", 2, 3), [2.0, 2.0, 2.0])
    with pytest.raises(CpptpValueError, match=r"max_torque\[1\] \(joint 1 'elbow'\) = -1.0 must be > 0 \(from"):
        check.per_joint("max_torque", [1.0, -1.0], 2, joint_names=["shoulder", "elbow"], source=" (from x)")
    with pytest.raises(CpptpValueError, match="max_torque = True must be a real number or one per joint"):
        check.per_joint("max_torque", True, 2)
    assert check.per_joint("lower", [-1.0, 0.0], 2, sign="any")[0] == -1.0
    q = np.zeros(2)
    assert check.state("q", q, 2) is q            # the inner-loop case: no copy
    with pytest.raises(CpptpValueError, match=r"q\[1\] \(joint 1 wrist\) = nan is not finite"):
        check.state("q", [0.0, float("nan")], 2, joint_names=["shoulder", "wrist"])
    with pytest.raises(CpptpValueError, match=r"q must be a numeric vector of shape \(2,\), got 'ab'"):
        check.state("q", "ab", 2)


def test_file_path(tmp_path):
    assert check.file_path("path", tmp_path / "x.csv").endswith("x.csv")
    for bad in (3, b"x.csv", None, ""):
        with pytest.raises(CpptpValueError, match="path"):
            check.file_path("path", bad)
    with pytest.raises(CpptpValueError, match="not found"):
        check.file_path("path", tmp_path / "none.csv", must_exist=True)


def test_memory_guard_names_size_and_memory(monkeypatch):
    monkeypatch.setattr(memory, "memory_limit", lambda: memory.MemoryLimit(2 * 1024 ** 3, "a test's limit"))
    memory.memory_guard("grid", 1000, 1e3, 1e3, "grid points")          # 1 MB: fine
    with pytest.raises(CpptpValueError, match=r"grid = 100000000 needs 1e\+08 grid points, about 9.31 GiB "
                                              r"of memory; 2 GiB is available \(limited by a test's limit"):
        memory.memory_guard("grid", 10**8, 1e8, 100, "grid points")
    monkeypatch.setattr(memory, "memory_limit", lambda: None)       # unknown: no refusal
    memory.memory_guard("grid", 10**8, 1e8, 100, "grid points")


def test_available_memory_is_plausible():
    avail = memory.available_memory()
    assert avail is None or 1e7 < avail < 1e15


def test_weight_matrix():
    np.testing.assert_array_equal(check.weight_matrix("R", 2.0, 2), 2.0 * np.eye(2))
    np.testing.assert_array_equal(check.weight_matrix("R", [1.0, 3.0], 2), np.diag([1.0, 3.0]))
    for value, definite, text in (([[1.0, 2.0], [0.0, 1.0]], False, r"R\[0, 1\] = 2.0 but R\[1, 0\] = 0.0"),
                                  ([1.0, -1.0], False, "positive semidefinite"),
                                  ([1.0, 0.0], True, "positive definite"), (np.eye(3), False, r"\(2, 2\)")):
        with pytest.raises(CpptpValueError, match=text):
            check.weight_matrix("R", value, 2, definite=definite)
