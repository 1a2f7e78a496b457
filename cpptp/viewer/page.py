"""One self-contained HTML page: meshcat's viewer (three.js inside), the scene's commands, a caption.

The page holds meshcat's ``main.min.js`` inline and every drawing command
(meshcat's own msgpack encoding, base64 in a JSON array in a
``<script type="application/json" id="cpptp-commands">`` element), so that
it opens from disk with no network: no ``src`` or ``href`` points anywhere.
meshcat's control panel ("Open Controls", then Animations: play, pause,
reset and the time slider) plays and scrubs the motion.

The address may name a time: ``page.html#t=0.35`` opens the page paused at
0.35 s (what the browser test uses to look at two times of one motion).
"""

from __future__ import annotations

import base64
import html
import json
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .shapes import Part, meshcat_modules

__all__ = ["Page", "COMMANDS_ID"]

#: The id of the element that holds the commands (a JSON array of base64 strings).
COMMANDS_ID = "cpptp-commands"

_SCRIPT = """
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {
  var blobs = JSON.parse(document.getElementById("%(commands)s").textContent);
  for (var i = 0; i < blobs.length; i++) {
    var text = atob(blobs[i]), bytes = new Uint8Array(text.length);
    for (var k = 0; k < text.length; k++) bytes[k] = text.charCodeAt(k);
    viewer.handle_command_bytearray(bytes);
  }
  // "#t=0.35" (or "?t=0.35"): open paused at that time, s
  var found = /(?:^|[#?&])t=([0-9.eE+-]+)/.exec(location.hash + "&" + location.search.replace(/^\\?/, "&"));
  if (found && viewer.animator.actions.length > 0) {
    var t = parseFloat(found[1]);
    viewer.animator.play();
    viewer.animator.seek(t);
    viewer.animator.pause();
    viewer.animator.display_progress(t);
  }
})();
"""

_STYLE = """
body { margin: 0; font-family: sans-serif; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#cpptp-caption { position: absolute; left: 8px; top: 8px; padding: 6px 10px; background: rgba(255,255,255,0.85);
  border-radius: 4px; font-size: 13px; line-height: 1.4; max-width: 45vw; }
#cpptp-caption .swatch { display: inline-block; width: 12px; height: 12px; margin-right: 6px;
  vertical-align: middle; }
"""


def _rgb(color: int) -> str:
    return f"#{color:06x}"


class Page:
    """The commands of one page, added one by one, then :meth:`html`.

    Paths are meshcat's (``"/cell/robot/link"``); a transform is 4×4 in the
    parent path's frame, m.
    """

    def __init__(self) -> None:
        self._mc = meshcat_modules()
        self._commands: list[Any] = []
        self._clips: dict[Any, Any] = {}
        self._fps = 30.0

    def _path(self, path: str) -> Any:
        return self._mc.path.Path(tuple(part for part in path.split("/") if part))

    def set_transform(self, path: str, matrix: NDArray[np.float64]) -> None:
        """Place ``path`` (and what lies under it) by ``matrix`` (4, 4) in its parent's frame."""
        self._commands.append(self._mc.commands.SetTransform(np.asarray(matrix, dtype=float), self._path(path)))

    def add_parts(self, path: str, parts: Sequence[Part], color: int, opacity: float = 1.0) -> None:
        """The parts of one body under ``path`` (each at ``path/<i>``, placed in the body's frame)."""
        mc = self._mc.geometry
        for index, part in enumerate(parts):
            material = mc.MeshLambertMaterial(color=color, opacity=opacity)
            self._commands.append(self._mc.commands.SetObject(part.geometry, material,
                                                              self._path(f"{path}/{index}")))
            if not np.array_equal(part.placement, np.eye(4)):
                self.set_transform(f"{path}/{index}", part.placement)

    def add_line(self, path: str, points: NDArray[np.float64], color: int) -> None:
        """A polyline through ``points`` (N, 3), m."""
        mc = self._mc.geometry
        line = mc.Line(mc.PointsGeometry(np.asarray(points, dtype=np.float32).T),
                       mc.LineBasicMaterial(color=color, linewidth=2.0))
        self._commands.append(self._mc.commands.SetObject(line, path=self._path(path)))

    def animate(self, path: str, frames: NDArray[np.float64], fps: float,
                matrices: NDArray[np.float64] | None = None, positions: NDArray[np.float64] | None = None) -> None:
        """Move ``path`` through ``matrices`` (F, 4, 4) or ``positions`` (F, 3) at ``frames`` (F,), in frames.

        ``frames`` are times times ``fps`` (three.js's keyframes count in
        frames); every track of a page has the same ``fps``.
        """
        from scipy.spatial.transform import Rotation

        animation = self._mc.animation
        keys = [float(f) for f in frames]
        if matrices is not None:
            positions = matrices[:, :3, 3]
            quaternions = Rotation.from_matrix(matrices[:, :3, :3]).as_quat()   # x, y, z, w: three.js's order
        assert positions is not None
        tracks = {"position": animation.AnimationTrack("position", "vector3", keys,
                                                       np.asarray(positions, dtype=float).tolist())}
        if matrices is not None:
            tracks["quaternion"] = animation.AnimationTrack("quaternion", "quaternion", keys,
                                                            quaternions.tolist())
        self._fps = float(fps)
        self._clips[self._path(path)] = animation.AnimationClip(tracks=tracks, fps=float(fps))

    def look_from(self, position: NDArray[np.float64]) -> None:
        """Put the camera at ``position`` (3,), m in the page's frame (z up), looking at the origin."""
        x, y, z = (float(v) for v in position)
        # the camera lives in meshcat's y-up frame: (x, y, z) there is (x, -z, y) here
        self._commands.append(self._mc.commands.SetProperty("position", [x, z, -y],
                                                            self._path("/Cameras/default/rotated/<object>")))

    def _blobs(self) -> list[str]:
        import umsgpack

        commands = list(self._commands)
        if self._clips:
            animation = self._mc.animation.Animation(clips=self._clips, default_framerate=self._fps)
            commands.append(self._mc.commands.SetAnimation(animation, play=False, repetitions=1))
        # single precision: 0.1 µm over a metre of reach, and half the bytes of every frame
        return [base64.b64encode(umsgpack.packb(command.lower(), force_float_precision="single")).decode("ascii")
                for command in commands]

    def html(self, title: str, caption: Sequence[str], legend: Sequence[tuple[str, int]] = ()) -> str:
        """The page: ``title``, the ``caption`` lines and a ``legend`` of (name, 0xRRGGBB) over the viewer."""
        with open(os.path.join(self._mc.assets, "dist", "main.min.js"), encoding="utf-8") as f:
            # "</script" inside the bundle would end the element early
            bundle = f.read().replace("</script", "<\\/script")
        lines = [f"<b>{html.escape(title)}</b>"] + [html.escape(line) for line in caption]
        lines += [f'<span class="swatch" style="background:{_rgb(color)}"></span>{html.escape(name)}'
                  for name, color in legend]
        commands = json.dumps(self._blobs()).replace("</", "<\\/")
        return "\n".join([
            "<!DOCTYPE html>",
            '<html lang="en">',
            '<head><meta charset="utf-8">',
            f"<title>{html.escape(title)}</title>",
            f"<style>{_STYLE}</style>",
            "</head>",
            "<body>",
            '<div id="meshcat-pane"></div>',
            f'<div id="cpptp-caption">{"<br>".join(lines)}</div>',
            f'<script type="application/json" id="{COMMANDS_ID}">{commands}</script>',
            f"<script>{bundle}</script>",
            f"<script>{_SCRIPT % {'commands': COMMANDS_ID}}</script>",
            "</body>",
            "</html>",
            "",
        ])
