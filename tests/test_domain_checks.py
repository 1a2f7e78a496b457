"""The checks that know cpptp's own types, beside those types: robots.base and paths.base."""

import numpy as np
import pytest

from cpptp.errors import CpptpValueError, PathError
from cpptp.paths import JointPath
from cpptp.paths.base import check_path
from cpptp.robots import Planar2DoF
from cpptp.robots.base import check_boundary_state, check_robot


def test_check_robot_returns_the_robot_and_names_what_it_got():
    arm = Planar2DoF()
    assert check_robot("robot", arm) is arm
    with pytest.raises(CpptpValueError, match=r"robot must be a cpptp Robot, got 'ur5' \(a str\) "
                                              r"\(load it first: cpptp.robots.load\('ur5'\)\)"):
        check_robot("robot", "ur5")
    with pytest.raises(PathError, match=r"plant must be a cpptp Robot, got 3 \(a int\)$"):
        check_robot("plant", 3, error=PathError)


def test_check_path_returns_the_path_and_checks_its_joints():
    path = JointPath([[0.0, 0.0], [1.0, 0.5]])
    assert check_path("path", path) is path
    assert check_path("path", path, 2) is path
    with pytest.raises(CpptpValueError, match=r"path has 2 joints, the robot has 6"):
        check_path("path", path, 6)
    with pytest.raises(CpptpValueError, match=r"path must be a cpptp Path, got \[\[0.0, 1.0\]\] \(a list\) "
                                              r"\(build one: cpptp.paths.JointPath\(points\)\)"):
        check_path("path", [[0.0, 1.0]])


def test_check_boundary_state_puts_a_joint_vector_at_rest():
    np.testing.assert_array_equal(check_boundary_state("start", [1.0, 2.0], 2), [1.0, 2.0, 0.0, 0.0])
    given = np.arange(4.0)
    state = check_boundary_state("start", given, 2)
    np.testing.assert_array_equal(state, given)
    assert state is not given
    with pytest.raises(CpptpValueError, match=r"start must have shape \(2,\) \(q at rest\) or \(4,\)"):
        check_boundary_state("start", [1.0, 2.0, 3.0], 2)
    with pytest.raises(CpptpValueError, match=r"goal\[1\] = nan is not finite"):
        check_boundary_state("goal", [1.0, float("nan")], 2)
