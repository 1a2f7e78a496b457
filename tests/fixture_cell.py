"""The UR5 fixture cell of issue 19 shared by the scene, PtP, OCP and task tests.

A UR5 swings its shoulder from -0.9 to 0.9 rad with the tool 0.25 m above the
base plane; a 0.4 m tall box fixture stands in the middle of that arc, and a
table lies 0.2 m under the base.  The straight joint path drives the wrist
0.15 m into the fixture (``wrist_3_link``, s about 0.54); lifting the
shoulder by 0.5 rad at the middle point clears it by about 8 cm.
"""

from __future__ import annotations

import numpy as np

from cpptp.scene import Box, Scene

#: Start and goal, rad (rest to rest).
Q_START = np.array([-0.9, -1.2, 1.6, -1.97, -1.57, 0.0])
Q_GOAL = np.array([0.9, -1.2, 1.6, -1.97, -1.57, 0.0])
#: The fixture, in the UR5's base frame, m.
FIXTURE = Box(size=(0.2, 0.3, 0.4), position=(-0.6, -0.1, 0.15), name="fixture")
TABLE = Box(size=(2.0, 2.0, 0.05), position=(0.0, 0.0, -0.2), name="table")
#: A middle point that clears the fixture: the shoulder lifted by 0.5 rad.
Q_LIFTED = 0.5 * (Q_START + Q_GOAL) + np.array([0.0, -0.5, 0.0, 0.0, 0.0, 0.0])
SAFETY_DISTANCE = 0.02


def fixture_scene() -> Scene:
    """The fixture and the table."""
    return Scene(obstacles=[FIXTURE, TABLE])
