"""A motion in 3-D in the browser: one self-contained HTML page, made with meshcat (three.js inside).

- :func:`motion_page`: the robot moving along a motion, a scene's
  obstacles, the tool path, and play, pause and scrub controls
  (:meth:`cpptp.Trajectory.to_html` writes it).
- :func:`tool_paths_page`: several motions' tool paths side by side (what
  ``cpptp compare --plot`` writes beside one page per method).

The page holds meshcat's viewer and every mesh, so it opens from disk with
no network.  The viewer sits below the motion's layer: it takes a
trajectory and a scene as they are handed to it (``sampler``, ``obstacles``)
and imports neither.  meshcat, Pinocchio and coal are imported when a page
is made.
"""

from __future__ import annotations

from .bodies import DEFAULT_LINK_RADIUS
from .checks import DEFAULT_FPS, MAX_FPS, ViewerError
from .pages import motion_page, tool_paths_page

__all__ = ["motion_page", "tool_paths_page", "ViewerError", "DEFAULT_FPS", "MAX_FPS", "DEFAULT_LINK_RADIUS"]
