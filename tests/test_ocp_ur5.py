"""The OCP on the three UR5 tasks of benchmarks/_ur5_tasks.py (issue 7, item 1).

Minimum time by Legendre collocation (N = 50) on the shipped UR5, ``load("ur5")``,
with its assumed friction (Coulomb included) and assumed reflected rotor
inertia of a 101:1 gear: each task must end solved from the default (linear)
guess and from the straight-line DP trajectory, meet every limit at a 1 ms
audit, and replay; and so must the task files' tasks, on ``load("ur5")`` as it is.

Why the rotor inertia: without it (``rotor_inertia=None``) wrist 3 has 1.5e-4 kg m² of inertia, so the
60 rad/s² acceleration limit at an interval end lets the held torque change by
0.009 Nm per interval against 1.4 Nm of Coulomb friction, and IPOPT stops at
its iteration limit (docs/ocp.md, "UR5 tasks").
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")
pytest.importorskip("pinocchio")

import cpptp  # noqa: E402
from cpptp import cp, ocp  # noqa: E402
from cpptp.paths import JointPath  # noqa: E402

_spec = importlib.util.spec_from_file_location(
    "_ur5_tasks", Path(__file__).resolve().parents[1] / "benchmarks" / "_ur5_tasks.py")
tasks = sys.modules.setdefault("_ur5_tasks", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(tasks)

#: Trajectory.audit's default: limits met to 1e-6 relative (the OCP's between-node
#: tolerance is 1e-7, SolverOptions.limit_tolerance; 1 ms sampling adds the rest).
AUDIT_TOL = 1e-6
#: The status's tolerance on the between-node excess for a robot with Coulomb friction.
COULOMB_STATUS_TOL = ocp.SolverOptions().limit_status_tolerance(coulomb=True)
#: Largest |q| miss of one interval replayed from its node under its held torque
#: through the robot's exact (sign) friction, rad: the cost of the NLP's tanh smoothing.
REPLAY_GAP_TOL = 2e-3     # measured: 6.1e-4 at most (large, default guess)
#: End error of the open-loop replay of the whole motion (cpptp.simulate), rad.  Not
#: small: the per-interval gaps above grow under the arm's open-loop dynamics to
#: 0.15-0.24 rad over the 1 s tasks (up to 3.9e-3 on the short one); this bound catches a
#: replay that diverges, not the drift (docs/ocp.md, "UR5 tasks").
OPEN_LOOP_END_TOL = 0.3
#: Statuses of a converged solve whose motion holds.
CONVERGED = (cpptp.Status.OK, cpptp.Status.ACCEPTABLE)
#: How far the ZOH-torque OCP at N = 50, started from the DP motion, may be slower than
#: that DP motion on the straight joint line (measured: up to 2.9 %, the short task; docs/ocp.md).
DP_RATIO_TOL = 1.05
#: The same from the default (linear) guess, where IPOPT, a local solver, may end in a worse
#: local optimum and where which one depends on the IPOPT build: the short task ends at
#: 0.12538 s (1.023 x the DP) in docs/ocp.md's table, at 0.13140 s (1.072 x, acceptable,
#: 346 iterations) with CasADi 3.8.2's IPOPT, before and after issue 15 alike.
DEFAULT_GUESS_DP_RATIO_TOL = 1.10


def _bang_bang_lower_bound(robot, task):
    """t_e can be no shorter than the slowest joint's speed/acceleration-limited rest-to-rest time."""
    d = np.abs(task.goal - task.start)
    v, a = robot.limits.max_joint_speed, robot.limits.max_joint_acceleration
    t = np.where(d > v ** 2 / a, d / v + v / a, 2 * np.sqrt(d / a))
    return float(t.max())


@pytest.fixture(scope="module")
def robot():
    return tasks.robot()


@pytest.mark.slow
@pytest.mark.parametrize("name", [t.name for t in tasks.TASKS])
def test_ur5_task_solves_from_the_default_and_the_dp_guess(robot, name):
    task = tasks.task(name)
    dp = cp.solve(robot, JointPath([task.start, task.goal]), options=cp.DPOptions(grid=1000))
    assert dp.ok, dp.message
    prepared = ocp.prepare(robot, ocp.MinimumTime(task.start, task.goal), ocp.Collocation(50))
    for guess in (None, dp):
        res = prepared.solve(guess)
        label = f"{name}, guess {res.guess}: {res.summary()}"
        # IPOPT's acceptable level counts (Status.ok): `short` from the DP guess has ended its
        # tightening restart solved (0.12502 s) or acceptable (0.12503 s) with replays that
        # differ in round-off only
        assert res.converged, (label, res.message)
        # the status is what an audit finer than the default one finds between the nodes; where
        # it still says LIMITS_EXCEEDED, the fine audit must agree
        fine = res.trajectory.audit(robot, dt=1e-4)
        if guess is None or res.ok:
            assert res.status in CONVERGED, (label, res.message)
            assert fine.worst_ratio <= 1 + COULOMB_STATUS_TOL, (label, str(fine))
        else:
            assert res.status is cpptp.Status.LIMITS_EXCEEDED and not fine.ok, (label, str(fine))
        ratio_tol = DEFAULT_GUESS_DP_RATIO_TOL if guess is None else DP_RATIO_TOL
        assert _bang_bang_lower_bound(robot, task) <= res.duration < ratio_tol * dp.duration, label
        audit = res.trajectory.audit(robot, dt=1e-3)
        assert audit.worst_ratio <= 1 + AUDIT_TOL, (label, str(audit))
        # the excess the solver reports between nodes is the one a fine audit finds
        assert res.limit_excess == pytest.approx(fine.worst_ratio, rel=2e-3)
        assert res.replay_gap < REPLAY_GAP_TOL, (label, res.replay_gap)
        sim = cpptp.simulate(robot, res.trajectory, dt=1e-4)
        assert np.abs(sim.q[-1] - task.goal).max() < OPEN_LOOP_END_TOL, label


TASK_FILES = Path(__file__).resolve().parents[1] / "examples" / "tasks"


@pytest.mark.slow
@pytest.mark.parametrize("stem", ["ur5_short", "ur5_large", "ur5_near_singularity"])
def test_task_file_solves_on_the_shipped_ur5_from_the_default_guess(stem):
    """Issue 16: ``ocp.solve(load("ur5"), MinimumTime(...), Collocation(N=50))``, the API's call on
    the API's robot, solves each UR5 task file from the default guess (the near-singularity task
    stopped at IPOPT's iteration limit on the UR5 without rotor inertia)."""
    from cpptp.robots import load
    from cpptp.tasks import load_task, path_variables, start_q

    robot = load("ur5")
    task = load_task(TASK_FILES / f"{stem}.toml")
    # the ends the command's OCP rows use: the start, and where the task's straight path ends
    variables = path_variables(task, robot)
    q_start = start_q(task, robot)
    q_end = np.asarray(variables.path(variables.initial).q(1.0))
    same = tasks.task(stem.removeprefix("ur5_"))
    np.testing.assert_allclose(q_start, same.start, atol=1e-12)
    np.testing.assert_allclose(q_end, same.goal, atol=1e-6)
    res = ocp.solve(robot, ocp.MinimumTime(start=q_start, goal=q_end), ocp.Collocation(N=50))
    label = f"{stem}: {res.summary()}"
    assert res.status in CONVERGED, (label, res.message)
    # cpptp's audit of the motion, not IPOPT's numbers
    audit = res.trajectory.audit(robot, dt=1e-3)
    assert audit.worst_ratio <= 1 + AUDIT_TOL, (label, str(audit))
    # the audited motion (replayed between the nodes through the exact friction) goes where asked
    np.testing.assert_allclose(res.trajectory.q[0], q_start, atol=1e-12)
    assert np.abs(res.trajectory.q[-1] - q_end).max() < REPLAY_GAP_TOL, label
    dp = cp.solve(robot, JointPath([q_start, q_end]), options=cp.DPOptions(grid=1000))
    assert dp.ok, dp.message
    bound = _bang_bang_lower_bound(robot, tasks.UR5Task(stem, q_start, q_end, ""))
    assert bound <= res.duration < DEFAULT_GUESS_DP_RATIO_TOL * dp.duration, (label, dp.duration)
