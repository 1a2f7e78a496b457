"""examples/07_planner_waypoints.py: OMPL plans around the fixture, cpptp times the waypoints (issue 20).

The example runs once (module fixture) on a temporary folder; each test then
checks one of its promises without taking the example's word for it: the
files it wrote are read back and audited again, the clearance is sampled
with coal every millisecond, and the planner's polyline is sampled densely
with the distance's speed bound between the samples.  Skipped, saying why,
where OMPL's bindings (PyPI ``ompl``, the ``planning`` extra) are missing.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from fixture_cell import Q_GOAL, Q_START, SAFETY_DISTANCE, fixture_scene

from cpptp import Trajectory
from cpptp.robots import load

pytest.importorskip("ompl", reason="the planner example needs OMPL's Python bindings: pip install 'cpptp[planning]'")

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "07_planner_waypoints.py"
MOTIONS = ("blended", "stops", "spline")



@pytest.fixture(scope="module")
def ur5():
    return load("ur5")


@pytest.fixture(scope="module")
def cell(ur5):
    return fixture_scene().cell(ur5)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("planner_waypoints_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module          # its dataclasses look their module up by name
    try:
        spec.loader.exec_module(module)
        out = tmp_path_factory.mktemp("planner")
        return out, module.main(["07_planner_waypoints.py", str(out)])
    finally:
        del sys.modules[spec.name]


def dense_distances(cell, q):
    """The smallest signed distance of any link to any obstacle at each configuration, m, coal's queries."""
    return cell.distances(q).min(axis=1)


def test_waypoints_go_from_the_start_to_the_goal(run):
    out, result = run
    written = np.loadtxt(out / "waypoints.csv", delimiter=",")
    np.testing.assert_array_equal(written, result.waypoints)
    assert len(written) >= 3                       # the straight path collides: at least one corner
    np.testing.assert_allclose(written[0], Q_START, rtol=0, atol=1e-15)
    np.testing.assert_allclose(written[-1], Q_GOAL, rtol=0, atol=1e-15)


def test_the_planners_polyline_is_clear(run, cell):
    """Every segment sampled every 1 mrad; between samples the distance falls by at most L h / 2."""
    out, result = run
    waypoints = np.loadtxt(out / "waypoints.csv", delimiter=",")
    lipschitz = float(np.linalg.norm(cell.pair_bounds, axis=1).max())      # m per rad, Euclidean
    worst = np.inf
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        length = float(np.linalg.norm(b - a))
        steps = max(1, int(np.ceil(length / 1e-3)))
        q = a + np.linspace(0.0, 1.0, steps + 1)[:, None] * (b - a)
        worst = min(worst, float(dense_distances(cell, q).min()) - 0.5 * lipschitz * length / steps)
    assert worst >= SAFETY_DISTANCE
    assert result.polyline_clearance.ok
    # the example's proved bound is a lower bound: never above what coal samples
    assert result.polyline_clearance.distance <= worst + 0.5 * lipschitz * 1e-3 + 1e-9


@pytest.mark.parametrize("name", ["blended", "stops"])
def test_the_written_motion_passes_its_audit_and_keeps_the_safety_distance(run, ur5, cell, name):
    out, result = run
    loaded = Trajectory.load(out / f"motion_{name}.csv")
    # the file alone: every limit and the torques against rnea at its own samples (interpolating the
    # samples at 1 ms would mix rows: the torque between two rows is not that of the mixed state)
    audit = loaded.audit(ur5, dt=None)
    assert audit.ok, audit
    assert result.motions[name].audit.ok           # the example's own audit, with the scene
    np.testing.assert_allclose(loaded.q[-1], Q_GOAL, rtol=0, atol=1e-9)
    # coal at every millisecond of the motion as solved and at every sample of the file
    tr = result.motions[name].result.trajectory
    times = np.arange(0.0, tr.duration, 1e-3)
    assert dense_distances(cell, tr.sampler.sample(times)[0]).min() >= SAFETY_DISTANCE
    assert dense_distances(cell, loaded.q).min() >= SAFETY_DISTANCE


def test_the_blended_path_stays_in_its_tube_and_is_faster_than_stopping(run, ur5):
    out, result = run
    blended = Trajectory.load(out / "motion_blended.csv")
    stops = Trajectory.load(out / "motion_stops.csv")
    assert blended.duration <= stops.duration
    # and not faster than physics allows: each joint alone, rest to rest at its speed and acceleration limits
    d = np.abs(Q_GOAL - Q_START)
    v, a = ur5.limits.max_joint_speed, ur5.limits.max_joint_acceleration
    fastest = np.max(np.where(d >= v * v / a, d / v + v / a, 2.0 * np.sqrt(d / a)))
    assert blended.duration >= fastest - 1e-9
    # the blended motion never leaves the tube around the planner's segments
    waypoints = result.waypoints
    a, b = waypoints[:-1], waypoints[1:]
    q = blended.q
    t = np.clip(np.einsum("kmn,mn->km", q[:, None] - a[None], b - a) / np.sum((b - a) ** 2, axis=1), 0.0, 1.0)
    distance = np.linalg.norm(q[:, None] - (a[None] + t[..., None] * (b - a)[None]), axis=2).min(axis=1)
    assert distance.max() <= result.max_deviation + 1e-9


@pytest.mark.parametrize("name", MOTIONS)
def test_reported_clearance_is_a_lower_bound_of_the_sampled_one(run, cell, name):
    """The table's clearance, for the spline too (which may leave the tube): never above coal's samples."""
    out, result = run
    motion = result.motions[name]
    tr = motion.result.trajectory
    sampled = dense_distances(cell, tr.sampler.sample(np.arange(0.0, tr.duration, 1e-3))[0]).min()
    assert motion.audit.clearance.distance <= sampled + 1e-9
    if sampled < SAFETY_DISTANCE:                  # too close somewhere (the spline may be): the audit says so
        assert not motion.audit.ok and not motion.audit.clearance.ok
    assert (out / f"motion_{name}.csv").is_file() and (out / f"motion_{name}.html").stat().st_size > 10_000
