"""Where a URDF's ``package://`` mesh names are looked for (the scene's collision meshes, the viewer's visuals).

cpptp's own robot models read no meshes; the work cell (:mod:`cpptp.scene`)
and the browser viewer (:mod:`cpptp.viewer`) do, from the same URDF, and find
them in the same folders.
"""

from __future__ import annotations

import importlib.metadata
import os

__all__ = ["default_package_dirs"]


def default_package_dirs(urdf: str) -> list[str]:
    """Where ``package://`` names are looked for: the URDF's folder and its parents, and example-robot-data."""
    folder = os.path.dirname(os.path.abspath(urdf))
    dirs = [folder]
    for _ in range(3):
        folder = os.path.dirname(folder)
        dirs.append(folder)
    try:
        share = importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share")
        if os.path.isdir(str(share)):
            dirs.append(str(share))
    except importlib.metadata.PackageNotFoundError:
        pass
    return dirs
