"""The motion figure's jerk, torque-rate and tool panels (issue 17, item 5), against the audit.

The audit (:meth:`cpptp.Trajectory.audit`) computes the worst jerk, torque rate and
tool speed on its own; each drawn curve's maximum must be that ratio for its joint
(or tool limit), so the figure shows what the audit checks, not a second estimate.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from cpptp import cp, plot  # noqa: E402
from cpptp.paths import JointPath  # noqa: E402
from cpptp.robots import load  # noqa: E402

pytest.importorskip("pinocchio")

PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = np.array([1.2, 0.2, -0.5, -1.2, 0.6, 2.4, -0.4])
PERIOD = 1e-3
#: The tool limits drawn: loose enough that the DP's motion (planned without them) is not cut short.
TOOL = cp.ToolLimits(max_speed=1.0, max_acceleration=5.0, max_angular_speed=2.0)


@pytest.fixture(scope="module")
def panda_motion():
    """The DP's motion on the Panda's straight joint line, planned without jerk limits (which it passes)."""
    plain = load("panda", max_joint_jerk=None, max_torque_rate=None)
    res = cp.solve(plain, JointPath([PANDA_START, PANDA_GOAL]))
    assert res.ok, res.message
    return res.trajectory


def _draw(trajectory, robot, **kwargs):
    panels = plot.motion_panels(robot, **kwargs)
    axes = plot.normalised_motion(trajectory, robot, axes=Figure().subplots(len(panels), 1), **kwargs)
    return dict(zip(panels, axes))


def test_panels_follow_the_limits_that_are_set():
    panda = load("panda")
    assert plot.motion_panels(panda) == ("speed", "acceleration", "torque", "jerk", "torque rate")
    assert plot.motion_panels(panda, tool_limits=TOOL) == ("speed", "acceleration", "torque", "jerk",
                                                           "torque rate", "tool")
    assert plot.motion_panels(load("panda", max_torque_rate=None)) == ("speed", "acceleration", "torque", "jerk")
    assert plot.motion_panels(load("ur5")) == ("speed", "acceleration", "torque")          # no jerk limit
    assert plot.motion_panels(load("ur5"), tool_limits=cp.ToolLimits()) == ("speed", "acceleration", "torque")
    assert plot.motion_panels(load("ur5"), tool_limits=cp.ToolLimits(max_speed=0.5))[-1] == "tool"


def test_rate_and_tool_curves_peak_at_the_audits_ratios(panda_motion):
    panda = load("panda")
    panels = _draw(panda_motion, panda, tool_limits=TOOL, period=PERIOD)
    audit = panda_motion.audit(panda, period=PERIOD, tool_limits=TOOL)
    assert not audit.ok        # the DP ignores jerk: 1.45 x the limit at 1 ms (tests/test_rate_audit.py)
    for panel, limit in (("jerk", "jerk"), ("torque rate", "torque rate")):
        lines = panels[panel].get_lines()
        assert [line.get_label() for line in lines[:panda.n_dof]] == list(panda.joint_names)
        checks = {c.joint: c.ratio for c in audit.checks if c.limit == limit}
        assert len(checks) == panda.n_dof
        for k in range(panda.n_dof):
            assert np.max(lines[k].get_ydata()) == pytest.approx(checks[k], rel=1e-6, abs=1e-9), (panel, k)
        assert panels[panel].get_ylabel() == f"|{limit}| / limit"
    tool = {line.get_label(): np.max(line.get_ydata()) for line in panels["tool"].get_lines()
            if not line.get_label().startswith("_")}
    audited = {c.limit: c.ratio for c in audit.checks if c.limit.startswith("tool")}
    assert set(tool) == set(audited) == {"tool speed", "tool acceleration", "tool angular speed"}
    for name, ratio in audited.items():
        assert tool[name] == pytest.approx(ratio, rel=1e-6), name
    # each panel marks its limit with a dashed line at 1
    for ax in panels.values():
        assert any(line.get_linestyle() == "--" and np.all(np.asarray(line.get_ydata()) == 1)
                   for line in ax.get_lines())


def test_jerk_of_a_jumping_motion_in_continuous_time_says_so(panda_motion):
    panda = load("panda")
    ax = _draw(panda_motion, panda)["jerk"]
    # the DP's acceleration jumps at its breakpoints: infinite in continuous time, so no curve holds it
    assert all(np.all(np.isfinite(line.get_ydata())) for line in ax.get_lines())
    assert any("jumps at" in text.get_text() for text in ax.texts)
    assert np.isinf(panda_motion.audit(panda).worst().ratio)



def test_cpptp_solve_plot_draws_the_tasks_tool_limits(tmp_path):
    from cli_run import TASKS, run

    out = run("solve", TASKS / "ur5_tool_speed.toml", "--out", tmp_path, "--plot", "--json")
    assert out.returncode == 0, out.stderr
    # the figure is 2.5 in (250 px at 100 dpi) per panel: speed, acceleration, torque and the tool's
    header = (tmp_path / "ur5_tool_speed_dp_initial.png").read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(header[20:24], "big") == 250 * len(plot.motion_panels(load("ur5"), cp.ToolLimits(
        max_speed=0.25))) == 1000
