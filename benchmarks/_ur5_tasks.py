"""The three UR5 rest-to-rest tasks of the OCP-versus-PtP comparison (issue 7), in one place.

Used by ``tests/test_ocp_ur5.py`` and ``benchmarks/bench_ocp.py --ur5``; the
TOML task files under ``examples/tasks/`` may take their configurations from
here.  Joint configurations are in rad, at rest.

The robot is the shipped UR5, ``load("ur5")``: its assumed friction and the
assumed reflected rotor inertia of a 101:1 gear
(``cpptp.robots.shipped.UR5_ASSUMED_DRIVE``).  Without the rotor inertia
(``load("ur5", rotor_inertia=None)``) wrist 3 has 1.5e-4 kg m² of link
inertia: under a torque held over an interval, its acceleration at an
interval end is ``Δu / 1.5e-4`` rad/s², so the 60 rad/s² limit lets the held
torque change by 0.009 Nm from one interval to the next, against 1.4 Nm of
Coulomb friction to overcome from rest; the OCP from the linear guess then
stops at IPOPT's iteration limit (docs/ocp.md, "UR5 tasks").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

def robot(**overrides):
    """The UR5 of the tasks: ``load("ur5", **overrides)``, the shipped model with
    its assumed friction, acceleration limits and rotor inertia."""
    from cpptp.robots import load

    return load("ur5", **overrides)


@dataclass(frozen=True)
class UR5Task:
    """A rest-to-rest motion from ``start`` to ``goal`` (joint positions, rad, shape (6,))."""

    name: str
    start: np.ndarray
    goal: np.ndarray
    description: str


#: Start and goal of examples/03_ptp_intermediate_points.py: a straight tool
#: line whose middle passes near the wrist singularity (q5 -> 0).
QA = np.array([-0.6, -1.3, 1.6, -1.8, 0.3, 0.0])
QB = np.array([0.6, -1.3, 1.6, -1.8, -0.3, 0.0])
#: Where the task-space path from QA to the pose of QB ends: the inverse
#: kinematics continued along the path stays on QA's branch, so this is
#: another solution for the same tool pose as QB (pose difference 8e-13),
#: not QB.  Taken from the optimised PtP path of example 03
#: (``res.path.q([1.0])``); the straight tool line ends there too.
Q_END = np.array([0.6, -0.831189682636195, 0.917358643315316, -4.727761614271142, 0.3, 3.141592653591843])

NEAR_SINGULARITY = UR5Task(
    "near_singularity", QA, Q_END,
    "example 03's task in joint space: QA to the configuration where its tool path ends")
LARGE = UR5Task(
    "large",
    np.array([-1.2, -2.0, 2.0, -2.2, -1.4, -1.5]),
    np.array([1.3, -0.9, 0.7, -0.7, 1.2, 1.6]),
    "every joint moves 1.1 to 3.1 rad")
SHORT = UR5Task(
    "short",
    np.array([0.0, -1.5, 1.5, -1.5, -1.5, 0.0]),
    np.array([0.15, -1.4, 1.35, -1.4, -1.35, 0.2]),
    "every joint moves 0.1 to 0.2 rad")

TASKS = (NEAR_SINGULARITY, LARGE, SHORT)


def task(name: str) -> UR5Task:
    """The task called ``name`` (one of :data:`TASKS`)."""
    for t in TASKS:
        if t.name == name:
            return t
    raise KeyError(f"no UR5 task {name!r}; tasks: {', '.join(t.name for t in TASKS)}")
