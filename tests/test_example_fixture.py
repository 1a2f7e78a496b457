"""examples/06_ur5_pick_over_fixture.py end to end: the straight path collides, every motion handed out is clear."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from fixture_cell import SAFETY_DISTANCE, fixture_scene

from cpptp import Status
from cpptp.robots import load

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "06_ur5_pick_over_fixture.py"


@pytest.mark.slow
def test_the_fixture_example_goes_around_the_fixture(tmp_path):
    spec = importlib.util.spec_from_file_location("example_fixture", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    done = example.main(["example", str(tmp_path)])
    ur5, scene = load("ur5"), fixture_scene()
    rows = {row.method.value: row for row in done["table"].rows}
    assert rows["dp_initial"].status is Status.CONSTRAINT_VIOLATED
    assert "'wrist_3_link' and 'fixture'" in rows["dp_initial"].message

    def dense_clearance(motion):
        times = np.linspace(0.0, motion.duration, int(np.ceil(motion.duration / 1e-3)) + 1)
        return min(min(scene.distances(ur5, q).values()) for q in motion.sampler.sample(times)[0])

    assert dense_clearance(done["straight"].trajectory) < -0.1      # what the DP row refused: not vacuous
    assert {"ptp", "ptp_multistart", "ocp_hybrid"} <= set(done["motions"])     # the OCP avoids it too
    for name, motion in done["motions"].items():
        assert motion.audit(ur5).ok, name
        assert dense_clearance(motion) >= SAFETY_DISTANCE, name
    written = {p.name for p in tmp_path.iterdir()}
    assert {"fixture_comparison.csv", "fixture_clearance.png", "fixture_tool_paths.html",
            "fixture_straight.html"} <= written
    assert {f"fixture_{name}.html" for name in done["motions"]} <= written
