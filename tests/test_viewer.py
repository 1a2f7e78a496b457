"""The 3-D viewer (issue 19, item 6): one self-contained HTML page per motion, checked in its commands and in a browser.

The page's drawing commands are decoded here (the JSON array of base64
msgpack blobs the page embeds) and compared with Pinocchio's own kinematics,
the URDF's XML and coal's reading of the mesh files, not with the viewer's
numbers.  The browser test loads the page in headless Chromium at two times
of the motion and compares the screenshots.
"""

from __future__ import annotations

import base64
import json
import math
import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from erd import erd_ur5

pin = pytest.importorskip("pinocchio")
umsgpack = pytest.importorskip("umsgpack")

from cpptp import Trajectory                                        # noqa: E402
from cpptp.errors import TrajectoryFileError                        # noqa: E402
from cpptp.robots import Planar2DoF, from_urdf, load                # noqa: E402
from cpptp.scene import Box, Capsule, Cylinder, Mesh, Scene, Sphere  # noqa: E402
from cpptp.viewer import ViewerError, motion_page, tool_paths_page  # noqa: E402

from fixture_cell import FIXTURE, Q_GOAL, Q_LIFTED, Q_START, TABLE, fixture_scene  # noqa: E402

FPS = 30.0


def _motion(q0, q1, duration=0.95, samples=101, joint_names=None):
    """A rest-to-rest motion from ``q0`` to ``q1`` on a cosine profile (no solver: the viewer draws any motion)."""
    t = np.linspace(0.0, duration, samples)
    s = 0.5 - 0.5 * np.cos(np.pi * t / duration)
    q = np.asarray(q0, float) + s[:, None] * (np.asarray(q1, float) - np.asarray(q0, float))
    zero = np.zeros_like(q)
    return Trajectory(t, q, zero, zero, zero, source="hand", joint_names=joint_names)


def _commands(page: str) -> list[dict]:
    """The drawing commands the page holds, decoded as the page's script decodes them."""
    found = re.search(r'<script type="application/json" id="cpptp-commands">(.*?)</script>', page, re.S)
    assert found is not None
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in json.loads(found.group(1))]


def _objects(commands) -> dict[str, dict]:
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def _transforms(commands) -> dict[str, np.ndarray]:
    return {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in commands if c["type"] == "set_transform"}


def _clips(commands) -> dict[str, dict]:
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    return {a["path"]: a["clip"] for a in animation["animations"]}


def _track(clip, name):
    (track,) = [t for t in clip["tracks"] if t["name"] == "." + name]
    return np.array([k["time"] for k in track["keys"]]), np.array([k["value"] for k in track["keys"]])


def _expected_frames(duration, fps=FPS):
    """k / fps up to the end, and the end: the frames a page must hold, s."""
    times = list(np.arange(0.0, duration, 1.0 / fps))
    if duration - times[-1] > 1e-9:
        times.append(duration)
    return np.array(times)


def _q_at(trajectory, times):
    return np.column_stack([np.interp(times, trajectory.t, trajectory.q[:, k]) for k in range(trajectory.n_dof)])


# -- the page itself ---------------------------------------------------------------------------


def test_the_page_is_one_file_that_loads_nothing_from_the_network(tmp_path):
    ur5 = load("ur5")
    out = tmp_path / "motion.html"
    _motion(Q_START, Q_GOAL).to_html(out, ur5, fixture_scene())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.html"]
    page = out.read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and "MeshCat.Viewer" in page
    # no element that loads anything: no src/href at all, no <link>, no CSS url() that leaves the page
    assert re.search(r"<(script|img|iframe|link)[^>]*\s(src|href)\s*=", page, re.I) is None
    assert re.search(r"""url\(\s*['"]?(https?:)?//""", page, re.I) is None
    # every address in the page is an XML namespace (three.js names XHTML elements by it), none is fetched
    addresses = set(re.findall(r"https?://[^\s\"'<>)]+", page))
    assert addresses <= {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}, addresses


def test_the_page_holds_the_links_the_obstacles_and_every_frame():
    ur5 = load("ur5")
    trajectory = _motion(Q_START, Q_GOAL)
    commands = _commands(motion_page(trajectory, ur5, fixture_scene(), fps=FPS))
    objects, transforms, clips = _objects(commands), _transforms(commands), _clips(commands)
    model = ur5.model
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.name != "tool0"]
    for link in links:
        assert any(path.startswith(f"/cell/robot/{link}_") for path in objects), link
    # the obstacles: boxes of the scene's sizes where the scene puts them
    for box in (FIXTURE, TABLE):
        geometry = objects[f"/cell/obstacles/{box.name}/0"]["geometries"][0]
        assert geometry["type"] == "BoxGeometry"
        np.testing.assert_allclose([geometry["width"], geometry["height"], geometry["depth"]], box.size)
        np.testing.assert_allclose(transforms[f"/cell/obstacles/{box.name}"][:3, 3], box.position)
    # every frame k / fps and the end; each joint's sphere where Pinocchio puts the joint at that time
    times = _expected_frames(trajectory.duration)
    q = _q_at(trajectory, times)
    data = model.createData()
    for joint in range(1, model.njoints):
        link = model.frames[[f.parentJoint == joint and f.type == pin.FrameType.BODY
                             for f in model.frames].index(True)].name
        frames, positions = _track(clips[f"/cell/robot/{link}_joint"], "position")
        _, quaternions = _track(clips[f"/cell/robot/{link}_joint"], "quaternion")
        np.testing.assert_allclose(frames, times * FPS, atol=1e-9)
        for k in (0, len(times) // 2, len(times) - 1):
            pin.forwardKinematics(model, data, q[k])
            np.testing.assert_allclose(positions[k], data.oMi[joint].translation, atol=2e-6)
            x, y, z, w = quaternions[k]
            np.testing.assert_allclose(pin.Quaternion(w, x, y, z).toRotationMatrix(), data.oMi[joint].rotation,
                                       atol=1e-6)
    # the tool path: through the tool frame's positions, from the start to the goal
    (line,) = [o for p, o in objects.items() if p == "/cell/tool_path"]
    assert line["object"]["type"] == "Line"
    points = np.frombuffer(line["geometries"][0]["data"]["attributes"]["position"]["array"].data,
                           dtype=np.float32).reshape(-1, 3)
    for config, point in ((Q_START, points[0]), (Q_GOAL, points[-1])):
        pin.framesForwardKinematics(model, data, config)
        np.testing.assert_allclose(point, data.oMf[model.getFrameId("tool0")].translation, atol=1e-6)


def test_the_planar_arm_is_two_cylinders_upright_from_its_kinematics():
    arm = Planar2DoF()
    trajectory = _motion([0.0, 0.0], [1.5, 1.0])
    commands = _commands(motion_page(trajectory, arm, fps=FPS))
    objects, transforms, clips = _objects(commands), _transforms(commands), _clips(commands)
    assert objects["/cell/robot/link1/0"]["geometries"][0]["type"] == "CylinderGeometry"
    assert objects["/cell/robot/link2/0"]["geometries"][0]["height"] == pytest.approx(arm.l2)
    # the arm's y axis (against gravity) is the page's z axis
    np.testing.assert_allclose(transforms["/cell"][:3, :3] @ [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], atol=1e-12)
    times = _expected_frames(trajectory.duration)
    q = _q_at(trajectory, times)
    elbow = np.column_stack([arm.l1 * np.cos(q[:, 0]), arm.l1 * np.sin(q[:, 0]), np.zeros(len(times))])
    _, positions = _track(clips["/cell/robot/elbow"], "position")
    np.testing.assert_allclose(positions, elbow, atol=2e-6)
    hand = np.array([list(arm.hand_position(config)) + [0.0] for config in q])
    _, middles = _track(clips["/cell/robot/link2"], "position")
    np.testing.assert_allclose(middles, 0.5 * (elbow + hand), atol=2e-6)


def test_every_kind_of_obstacle_is_drawn_as_its_shape(tmp_path):
    tetrahedron = tmp_path / "tetrahedron.obj"
    tetrahedron.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    cell = Scene([Box(size=(0.1, 0.2, 0.3), position=(0.5, 0.0, 0.1)),
                  Sphere(radius=0.07, position=(0.0, 0.5, 0.2)),
                  Cylinder(radius=0.05, length=0.4, position=(-0.5, 0.0, 0.2), rpy=(0.3, 0.0, 0.0)),
                  Capsule(radius=0.04, length=0.3, position=(0.0, -0.5, 0.2)),
                  Mesh(tetrahedron, position=(0.4, 0.4, 0.0), scale=(0.1, 0.1, 0.1))])
    commands = _commands(motion_page(_motion(Q_START, Q_GOAL), load("ur5"), cell))
    objects, transforms = _objects(commands), _transforms(commands)

    def kinds(name):
        return sorted(o["geometries"][0]["type"] for p, o in objects.items() if p.startswith(f"/cell/obstacles/{name}/"))

    assert kinds("box0") == ["BoxGeometry"]
    assert kinds("sphere1") == ["SphereGeometry"]
    assert kinds("cylinder2") == ["CylinderGeometry"]
    assert kinds("capsule3") == ["CylinderGeometry", "SphereGeometry", "SphereGeometry"]
    assert kinds("mesh4") == ["BufferGeometry"]
    cylinder = objects["/cell/obstacles/cylinder2/0"]["geometries"][0]
    assert (cylinder["height"], cylinder["radiusTop"]) == pytest.approx((0.4, 0.05))
    # the cylinder's axis: its own z turned by roll 0.3 about x (three.js draws it along y, the part turns it)
    axis = transforms["/cell/obstacles/cylinder2"][:3, :3] @ transforms["/cell/obstacles/cylinder2/0"][:3, :3] @ [0, 1, 0]
    np.testing.assert_allclose(axis, [0.0, -math.sin(0.3), math.cos(0.3)], atol=1e-12)
    mesh = objects["/cell/obstacles/mesh4/0"]["geometries"][0]["data"]
    vertices = np.frombuffer(mesh["attributes"]["position"]["array"].data, dtype=np.float32)
    assert vertices.size == 12 and vertices.max() == pytest.approx(0.1)     # the file's 4 vertices, scaled
    assert len(mesh["index"]["array"].data) == 4 * 3 * 4                    # 4 triangles of uint32 indices


def test_a_urdf_robot_is_drawn_with_its_visual_meshes():
    share, urdf = erd_ur5()
    robot = from_urdf(urdf, "tool0")
    commands = _commands(motion_page(_motion(Q_START, Q_LIFTED), robot, urdf=urdf))
    objects = _objects(commands)
    import coal

    visuals = [(link.get("name"), v.find("geometry/mesh").get("filename"))
               for link in ET.parse(urdf).getroot().iter("link") for v in link.findall("visual")]
    assert len(visuals) == len([p for p in objects if p.startswith("/cell/robot/")]) > 0
    for index, (link, filename) in enumerate(visuals):
        geometry = objects[f"/cell/robot/{link}_0/0"]["geometries"][0]["data"]
        file = os.path.join(share, filename.replace("package://", ""))
        triangles = coal.MeshLoader().load(file, np.ones(3)).num_tris
        assert len(geometry["index"]["array"].data) == 12 * triangles, (link, file)


def test_the_tool_paths_page_has_one_path_and_one_marker_per_motion():
    ur5 = load("ur5")
    fast, slow = _motion(Q_START, Q_GOAL, duration=0.5), _motion(Q_START, Q_GOAL, duration=1.2)
    page = tool_paths_page({"dp": fast, "ocp": slow}, ur5, fixture_scene(), fps=FPS)
    commands = _commands(page)
    objects, clips = _objects(commands), _clips(commands)
    assert {"/cell/tool_paths/0", "/cell/tool_paths/1"} <= set(objects)
    assert "dp: 0.5 s" in page and "ocp: 1.2 s" in page
    for index, motion in enumerate((fast, slow)):
        frames, _ = _track(clips[f"/cell/markers/{index}"], "position")
        np.testing.assert_allclose(frames, _expected_frames(motion.duration) * FPS, atol=1e-9)
    # the robot stands still: no clip moves it
    assert not [path for path in clips if path.startswith("/cell/robot/")]


def test_to_html_writes_the_page_and_refuses_another_suffix(tmp_path):
    arm = Planar2DoF()
    trajectory = _motion([0.0, 0.0], [1.0, 0.5])
    with pytest.raises(TrajectoryFileError, match=r"\*\.html"):
        trajectory.to_html(tmp_path / "motion.png", arm)
    assert list(tmp_path.iterdir()) == []
    trajectory.to_html(tmp_path / "motion.html", arm, title="seed arm")
    assert "<title>seed arm</title>" in (tmp_path / "motion.html").read_text(encoding="utf-8")


def test_a_urdf_of_another_robot_is_refused():
    _, urdf = erd_ur5()
    # cpptp's shipped UR5 and example-robot-data's name the same joints but place them otherwise
    with pytest.raises(ViewerError, match="shoulder_pan_joint"):
        motion_page(_motion(Q_START, Q_GOAL), load("ur5"), urdf=urdf)


# -- in a browser ------------------------------------------------------------------------------


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    pytest.skip("no Chromium on PATH (chromium, chromium-browser, google-chrome): .ci/run installs Debian's "
                "chromium; without it the page is checked by its commands only")


def _screenshot(browser: str, page, time: float, out, profile) -> np.ndarray:
    """The page at ``time`` s (``#t=``), as Chromium's headless screenshot draws it: (H, W, 3) in [0, 1]."""
    from matplotlib.image import imread

    command = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
               "--disable-quic", "--no-first-run", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--hide-scrollbars", f"--user-data-dir={profile}",
               "--window-size=640,480", "--virtual-time-budget=5000", f"--screenshot={out}",
               f"{page.as_uri()}#t={time}"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0 and out.is_file(), done.stderr[-2000:]
    return imread(str(out))[:, :, :3]


@pytest.mark.slow
def test_the_page_draws_the_robot_moving_in_a_real_browser(tmp_path):
    browser = _chromium()
    trajectory = _motion(Q_START, Q_GOAL, duration=1.0)
    page = tmp_path / "motion.html"
    trajectory.to_html(page, load("ur5"), fixture_scene())
    start = _screenshot(browser, page, 0.0, tmp_path / "start.png", tmp_path / "profile0")
    again = _screenshot(browser, page, 0.0, tmp_path / "again.png", tmp_path / "profile1")
    middle = _screenshot(browser, page, 0.6, tmp_path / "middle.png", tmp_path / "profile2")
    # not blank: many colours (the sky gradient, the table, the links' shading), not one
    colours = np.unique((start * 255).round().astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 200 and start.std() > 0.05
    # the same time draws the same picture; another time moves the robot
    changed = np.abs(middle - start).max(axis=2) > 0.1
    assert (np.abs(again - start).max(axis=2) > 0.1).mean() < 1e-3
    assert changed.mean() > 5e-3, changed.mean()


def test_a_urdf_without_visual_elements_is_drawn_as_cylinders():
    from cpptp.robots.shipped import model_path

    page = motion_page(_motion(Q_START, Q_GOAL), load("ur5"), urdf=str(model_path("ur5")))
    assert "ur5.urdf has no &lt;visual&gt; elements" in page
    assert "/cell/robot/forearm_link_segment0/0" in _objects(_commands(page))


# -- the command -------------------------------------------------------------------------------


def test_show_writes_a_page_a_figure_or_both(tmp_path):
    from cli_run import run

    motion = tmp_path / "motion.csv"
    _motion([0.0, 0.0], [1.0, 0.5], joint_names=Planar2DoF().joint_names).to_csv(motion)
    page, figure = tmp_path / "motion.html", tmp_path / "motion.png"
    done = run("show", motion, "--robot", "planar2dof", "--html", page, "--output", figure, "--fps", "20",
               "--json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == {"figure": str(figure), "page": str(page)}
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    (clip, *_) = _clips(_commands(page.read_text(encoding="utf-8"))).values()
    assert clip["fps"] == 20.0
    neither = run("show", motion, "--robot", "planar2dof")
    assert neither.returncode == 2 and "--output" in neither.stderr and "--html" in neither.stderr
    for flags, needle in ((("--html", tmp_path / "motion.htm"), "--html"),
                          (("--fps", "20", "--output", figure), "--fps needs --html"),
                          (("--html", page, "--fps", "500"), "fps = 500")):
        refused = run("show", motion, "--robot", "planar2dof", *flags)
        assert refused.returncode == 2 and needle in refused.stderr, refused.stderr


@pytest.mark.slow
def test_compare_plot_writes_a_page_per_method_and_one_of_every_tool_path(tmp_path):
    from cli_run import SEED_TASK, run

    text = SEED_TASK.read_text()
    for old, new in (("grid = 300", "grid = 60"), ("final_grid = 1000", "final_grid = 200"),
                     ("max_evaluations = 150", "max_evaluations = 20"),
                     ('run = ["dp_initial", "ptp", "ptp_multistart", "ocp", "ocp_hybrid"]',
                      'run = ["dp_initial", "ptp"]')):
        assert old in text
        text = text.replace(old, new)
    task = tmp_path / "quick.toml"
    task.write_text(text)
    out = tmp_path / "out"
    done = run("compare", task, "--out", out, "--plot", "--json")
    assert done.returncode == 0, done.stderr
    manifest = json.loads((out / "summary.json").read_text())["files"]
    pages = sorted(name for name in manifest if name.endswith(".html"))
    assert pages == ["seed_arm_dp_initial.html", "seed_arm_ptp.html", "seed_arm_tool_paths.html"]
    for name in pages:
        assert manifest[name]["bytes"] == (out / name).stat().st_size < 3_000_000
    objects = _objects(_commands((out / "seed_arm_tool_paths.html").read_text(encoding="utf-8")))
    assert {"/cell/tool_paths/0", "/cell/tool_paths/1"} <= set(objects) and "/cell/tool_paths/2" not in objects
