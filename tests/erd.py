"""example-robot-data's UR5 (its URDF with visual and collision meshes), for the scene, viewer and OCP tests."""

from __future__ import annotations

import importlib.metadata
import os

import pytest


def erd_ur5() -> tuple[str, str]:
    """``(share, urdf)``: example-robot-data's share folder and its UR5 URDF; the test skips without them."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    share = str(dist.locate_file("cmeel.prefix/share"))
    urdf = os.path.join(share, "example-robot-data/robots/ur_description/urdf/ur5_robot.urdf")
    if not os.path.isfile(urdf):
        pytest.skip(f"example-robot-data has no UR5 at {urdf}")
    return share, urdf
