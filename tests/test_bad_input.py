"""One table of bad inputs across every public entry point (issue 9, section 4).

Each row calls one entry point with one bad argument and asserts that it
raises the named :class:`cpptp.errors.CpptpValueError` subclass and that the
message names the argument and, where it is printable, the value.  Robots,
paths, a trajectory and the damaged files are built once for the module.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path as FsPath

try:
    import tomllib
except ModuleNotFoundError:      # Python 3.10
    import tomli as tomllib

import numpy as np
import pytest

import cpptp
from cpptp import batch, cp, scene, viewer
from cpptp.errors import (CpptpValueError, ModelFileError, PathError, TrajectoryFileError,
                          UnknownRobotError)
from cpptp.paths import JointPath, TaskPath, WaypointPath
from cpptp.ptp import Algorithm, JointSpaceVariables, SphereObstacle, TaskSpaceVariables, multistart, start_points
from cpptp.ptp import solve as ptp_solve
from cpptp.robots import Planar2DoF, Robot, from_urdf, load
from cpptp.robots.shipped import model_path
from cpptp.tasks import TaskFileError

ocp = pytest.importorskip("cpptp.ocp")
mpc = pytest.importorskip("cpptp.mpc")

START, GOAL = [-5.0, -4.0], [math.pi / 2, 0.0]


@dataclass
class Context:
    arm: Planar2DoF
    ur5: object
    path: JointPath
    trajectory: cpptp.Trajectory
    variables: JointSpaceVariables
    files: FsPath


def _write_damaged_files(folder: FsPath, tr: cpptp.Trajectory) -> None:
    """Good files of each format, then truncated, corrupted and mislabelled copies."""
    for suffix in ("csv", "json", "npz"):
        getattr(tr, f"to_{suffix}")(folder / f"good.{suffix}")
    csv = (folder / "good.csv").read_text().splitlines()
    (folder / "truncated.csv").write_text("\n".join(csv[:5] + [csv[5][: len(csv[5]) // 2]]))
    (folder / "header.csv").write_text("\n".join([csv[0].replace("qdd_joint1", "acc_joint1")] + csv[1:]))
    (folder / "words.csv").write_text("\n".join(csv[:3] + ["0.5,a,b,c,d,e,f,g,h"] + csv[3:]))
    (folder / "empty.csv").write_text("")
    (folder / "headonly.csv").write_text(csv[0] + "\n")
    (folder / "columns.csv").write_text("t,q0,q1\n0,0,0\n1,1,1\n")
    text = (folder / "good.json").read_text()
    (folder / "truncated.json").write_text(text[: len(text) // 2])
    doc = json.loads(text)
    (folder / "nokey.json").write_text(json.dumps({k: v for k, v in doc.items() if k != "qd"}))
    (folder / "list.json").write_text(json.dumps([1, 2, 3]))
    (folder / "ragged.json").write_text(json.dumps(dict(doc, q=[[0.0, 1.0], [2.0]])))
    (folder / "strings.json").write_text(json.dumps(dict(doc, tau=[["a", "b"]] * len(doc["t"]))))
    raw = (folder / "good.npz").read_bytes()
    (folder / "truncated.npz").write_bytes(raw[: len(raw) // 2])
    (folder / "garbage.npz").write_bytes(b"not a zip archive at all")
    np.savez(folder / "nokey.npz", t=tr.t, q=tr.q)
    (folder / "shape.npz").write_bytes(b"")
    np.savez(folder / "shape.npz", t=tr.t, q=tr.q, qd=tr.qd[:-1], qdd=tr.qdd, tau=tr.tau)
    # -- issue 17: export --
    (folder / "degrees.csv").write_text("\n".join([csv[0].replace("q_joint2[rad]", "q_joint2[deg]")] + csv[1:]))
    (folder / "mixed.csv").write_text("\n".join([csv[0].replace("qd_joint2", "qd_elbow")] + csv[1:]))
    ros = tr.resample(0.01).to_joint_trajectory()
    ros["points"][3]["effort"] = []
    (folder / "noeffort.json").write_text(json.dumps(ros))
    (folder / "period.json").write_text(json.dumps(dict(doc, period=0.5)))
    # -- issue 16: file sizes --
    (folder / "deep.json").write_text('{"t": ' + "[" * 100_000)
    for name in ("huge.json", "huge.csv"):
        with open(folder / name, "wb") as f:
            f.truncate(2 ** 40)               # 1 TiB, sparse: st_size says so, the disk holds nothing
    with zipfile.ZipFile(folder / "bomb.npz", "w", zipfile.ZIP_DEFLATED) as archive:
        for key in ("t", "q", "qd", "qdd", "tau"):
            member = io.BytesIO()
            np.save(member, getattr(tr, key))
            archive.writestr(f"{key}.npy", member.getvalue())
        archive.filelist[1].file_size = 2 ** 50      # q.npy declares a petabyte, as a zip bomb's directory does
    lying = io.BytesIO()
    np.lib.format.write_array_header_1_0(lying, {"descr": "<f8", "fortran_order": False, "shape": (10**6, 10**6)})
    with zipfile.ZipFile(folder / "lying.npz", "w") as archive:
        for key in ("t", "q", "qd", "qdd", "tau"):
            member = io.BytesIO()
            np.save(member, getattr(tr, key))
            archive.writestr(f"{key}.npy", lying.getvalue() + bytes(64) if key == "q" else member.getvalue())
    # -- issue 19: task scene --
    with open(folder / "huge.stl", "wb") as f:
        f.truncate(2 ** 40)
    (folder / "garbage.stl").write_text("not a mesh at all\n")
    (folder / "dtd.srdf").write_text('<!DOCTYPE robot [<!ENTITY a "b">]><robot name="r"/>\n')


@pytest.fixture(scope="module")
def ctx(tmp_path_factory) -> Context:
    arm = Planar2DoF()
    path = JointPath([START, GOAL])
    res = cp.solve(arm, path, options=cp.DPOptions(grid=100))
    assert res.ok, res.message
    folder = tmp_path_factory.mktemp("files")
    _write_damaged_files(folder, res.trajectory)
    variables = JointSpaceVariables([START, [-1.0, -2.0], GOAL])
    return Context(arm, load("ur5"), path, res.trajectory, variables, folder)


def _straight6() -> JointPath:
    return JointPath([np.zeros(6), np.ones(6)])


NAN, INF = float("nan"), float("inf")
ME = dict(start=[0.0, 0.0], goal=[1.0, 1.0])
#: A planar task path for the seed arm: tool positions, m, and the joint angles at the first.
POSES = [[0.6, 0.2], [0.3, 0.6], [-0.2, 0.5]]
Q_POSE = Planar2DoF().inverse_kinematics(POSES[0])
VIA = [START, [-1.0, -2.0], GOAL]

class _NoneFuture:
    def result(self):
        return None


class _NoneExecutor:
    """An executor whose futures drop their result."""

    def submit(self, fn, *args):
        return _NoneFuture()

    def __repr__(self):
        return "<NoneExecutor>"


def _files_task(c, **sections):
    """:func:`_seed_task` read as ``task.toml`` in the folder of the damaged files (``c.files``)."""
    from cpptp.tasks import parse_task

    data = tomllib.loads((FsPath(__file__).resolve().parents[1] / "examples" / "tasks" / "seed_arm.toml").read_text())
    data.update(sections)
    return parse_task(data, str(c.files / "task.toml"))


#: Obstacle tables of a task file: a good sphere, and one with ``changes``.
def _ball(**changes):
    return {"type": "sphere", "radius": 0.1, "position": [0.5, 0.0, 0.0], **changes}


def _mesh(file):
    return [{"type": "mesh", "file": file}]


def _seed_task(**sections):
    """The seed task file's mapping with ``sections`` replaced, parsed as ``task.toml``."""
    from cpptp.tasks import parse_task

    data = tomllib.loads((FsPath(__file__).resolve().parents[1] / "examples" / "tasks" / "seed_arm.toml").read_text())
    data.update(sections)
    return parse_task(data, "task.toml")


class _OtherArm:
    """A robot the viewer cannot draw: a Robot (registered), neither a URDF robot nor the planar arm."""

    name = "other"
    n_dof = 2
    joint_names = Planar2DoF().joint_names

    def __repr__(self):
        return "OtherArm()"


Robot.register(_OtherArm)


def _ur5_motion() -> cpptp.Trajectory:
    """A 6-joint motion for the UR5 rows of the viewer (no solver: the rows fail before it matters)."""
    t = np.array([0.0, 1.0])
    q = np.array([np.zeros(6), np.full(6, 0.1)])
    return cpptp.Trajectory(t, q, np.zeros((2, 6)), np.zeros((2, 6)), np.zeros((2, 6)))


def _long_motion() -> cpptp.Trajectory:
    """A 100 s planar motion: at 240 frames/s, more frames than a page holds."""
    t = np.array([0.0, 100.0])
    return cpptp.Trajectory(t, np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)))


# (id, call, error type, texts the message must contain)
CASES = [
    # -- robots --------------------------------------------------------------------------
    ("planar max_torque bool", lambda c: Planar2DoF(max_torque=True), CpptpValueError, ["max_torque", "True"]),
    ("planar speed string", lambda c: Planar2DoF(max_joint_speed="3"), CpptpValueError,
     ["max_joint_speed", "'3'"]),
    ("planar max_torque zero", lambda c: Planar2DoF(max_torque=0.0), CpptpValueError, ["max_torque[0]", "0.0"]),
    ("planar max_torque shape", lambda c: Planar2DoF(max_torque=[1.0, 2.0, 3.0]), CpptpValueError,
     ["max_torque", "(2,)"]),
    ("planar speed huge", lambda c: Planar2DoF(max_joint_speed=1e154), CpptpValueError,
     ["max_joint_speed[0]", "1e+154", "1e+100"]),
    ("planar speed negative", lambda c: Planar2DoF(max_joint_speed=[1.0, -2.0]), CpptpValueError,
     ["max_joint_speed[1]", "-2.0"]),
    # -- issue 16: URDF model --
    # (u: tests/urdf_texts.py, bound in each row so that these rows stay in one place)
    ("urdf dtd entity", lambda c, u=__import__("urdf_texts"): from_urdf(
        u.write(c.files, "entity.urdf", u.DTD_ENTITY), "b"), ModelFileError,
     ["entity.urdf", "<!DOCTYPE robot", "does not expand"]),
    ("urdf fullwidth mass", lambda c, u=__import__("urdf_texts"): from_urdf(
        u.write(c.files, "digits.urdf", u.one_joint(mass="１.0")), "t"), ModelFileError,
     ["digits.urdf", "link 'a'", "'１.0'", "must be a number"]),
    ("urdf loop of links", lambda c, u=__import__("urdf_texts"): from_urdf(
        u.write(c.files, "loop.urdf", u.LOOP), "a"), ModelFileError, ["loop.urdf", "'b', 'c'", "loop"]),
    ("urdf 3000 joints", lambda c, u=__import__("urdf_texts"): from_urdf(
        u.write(c.files, "chain3000.urdf", u.chain(3000)), "l3000"), ModelFileError,
     ["chain3000.urdf", "moving joints = 3000", "TiB of memory"]),
    ("planar acceleration nan", lambda c: Planar2DoF(max_joint_acceleration=NAN), CpptpValueError,
     ["max_joint_acceleration", "nan"]),
    ("planar viscous negative", lambda c: Planar2DoF(viscous=-1.0), CpptpValueError, ["viscous[0]", "-1.0"]),
    ("planar coulomb string", lambda c: Planar2DoF(coulomb="1"), CpptpValueError, ["coulomb", "'1'"]),
    ("planar b1 None", lambda c: Planar2DoF(b1=None), CpptpValueError, ["b1", "None"]),
    ("planar b1 bool", lambda c: Planar2DoF(b1=True), CpptpValueError, ["b1", "True"]),
    ("planar l1 zero", lambda c: Planar2DoF(l1=0.0), CpptpValueError, ["l1", "0.0"]),
    ("planar l2 inf", lambda c: Planar2DoF(l2=INF), CpptpValueError, ["l2", "inf"]),
    ("planar range reversed", lambda c: Planar2DoF(lower_position=1.0, upper_position=-1.0),
     CpptpValueError, ["lower_position[0]", "1.0", "upper_position[0]", "-1.0"]),
    ("planar range half", lambda c: Planar2DoF(lower_position=-1.0), CpptpValueError,
     ["upper_position", "None"]),
    ("planar range nan", lambda c: Planar2DoF(lower_position=[NAN, 0.0], upper_position=1.0),
     CpptpValueError, ["lower_position[0]", "nan"]),
    ("planar range numpy scalar", lambda c: Planar2DoF(lower_position=np.float64(NAN), upper_position=1.0),
     CpptpValueError, ["lower_position", "nan"]),
    ("load list", lambda c: load(["ur5"]), UnknownRobotError, ["name", "['ur5']"]),
    ("load None", lambda c: load(None), UnknownRobotError, ["name", "None"]),
    ("load unknown", lambda c: load("ur10"), UnknownRobotError, ["'ur10'", "ur5"]),
    ("load max_torque bool", lambda c: load("ur5", max_torque=True), CpptpValueError, ["max_torque", "True"]),
    ("load speed string", lambda c: load("ur5", max_joint_speed="3"), CpptpValueError,
     ["max_joint_speed", "'3'"]),
    ("load unknown override", lambda c: load("ur5", bogus=1), CpptpValueError, ["bogus"]),
    # -- issue 18: batch --
    ("batch random n 0", lambda c: batch.random_tasks(0), CpptpValueError, ["n", "0"]),
    ("batch random robot", lambda c: batch.random_tasks(2, "ur10"), CpptpValueError, ["robot", "'ur10'", "ur5"]),
    ("batch random method", lambda c: batch.random_tasks(2, methods=["bogus"]), CpptpValueError,
     ["methods", "'bogus'"]),
    ("batch random spread", lambda c: batch.random_tasks(2, spread=-1.0), CpptpValueError, ["spread", "-1"]),
    ("batch random grid", lambda c: batch.random_tasks(2, grid=1), CpptpValueError, ["grid", "1"]),
    ("batch files missing", lambda c: batch.task_files(["/nonexistent/tasks"]), CpptpValueError,
     ["paths", "/nonexistent/tasks"]),
    ("batch files grid", lambda c: batch.task_files([], final_grid=0), CpptpValueError, ["final_grid", "0"]),
    ("batch executor", lambda c: batch.run([], "pool"), CpptpValueError, ["executor", "'pool'"]),
    ("batch progress", lambda c: batch.run([], progress="yes"), CpptpValueError, ["progress", "'yes'"]),
    ("batch replay_dt", lambda c: batch.run([], replay_dt=0.0), CpptpValueError, ["replay_dt", "0"]),
    ("batch out file", lambda c: batch.run([], out=c.files / "good.csv"), CpptpValueError, ["out", "good.csv"]),
    ("batch table header", lambda c: batch.read_table(c.files / "good.csv"), batch.BatchTableError,
     ["good.csv", "header", "batch_key"]),
    ("load planar bool", lambda c: load("planar2dof", max_torque=True), CpptpValueError, ["max_torque", "True"]),
    ("from_urdf path int", lambda c: from_urdf(42, "tool0"), ModelFileError, ["path", "42"]),
    ("from_urdf missing", lambda c: from_urdf("/nonexistent/arm.urdf", "tool0"), ModelFileError,
     ["path", "arm.urdf"]),
    ("rnea q shape", lambda c: c.arm.rnea([0.0, 0.0, 0.0], [0.0, 0.0], [0.0, 0.0]), CpptpValueError,
     ["q", "(2,)"]),
    ("mass_matrix string", lambda c: c.arm.mass_matrix("ab"), CpptpValueError, ["q", "'ab'"]),
    ("jacobian nan", lambda c: c.arm.jacobian([0.0, NAN]), CpptpValueError, ["q[1]", "nan"]),
    ("forward_dynamics tau", lambda c: c.arm.forward_dynamics([0.0, 0.0], [0.0, 0.0], [1.0, "x"]),
     CpptpValueError, ["tau"]),
    ("ik position string", lambda c: c.arm.inverse_kinematics("ab"), CpptpValueError, ["position"]),
    ("ik elbow_up string", lambda c: c.arm.inverse_kinematics([0.5, 0.2], elbow_up="no"), CpptpValueError,
     ["elbow_up", "'no'"]),
    ("ik out of reach", lambda c: c.arm.inverse_kinematics([5.0, 5.0]), PathError, ["position", "5"]),
    ("ur5 rnea shape", lambda c: c.ur5.rnea(np.zeros(5), np.zeros(6), np.zeros(6)), CpptpValueError,
     ["q", "(6,)"]),
    # -- paths ---------------------------------------------------------------------------
    ("points 1-D", lambda c: JointPath([1.0, 2.0, 3.0]), CpptpValueError, ["points", "shape"]),
    ("points one row", lambda c: JointPath([[1.0, 2.0]]), CpptpValueError, ["points", "at least 2"]),
    ("points coincide", lambda c: JointPath([[0.0, 0.0], [0.0, 0.0]]), CpptpValueError,
     ["points[0] and points[1]", "coincide"]),
    ("points huge", lambda c: JointPath([[0.0, 0.0], [1e308, 1e308], [-1e308, 0.0]]), CpptpValueError,
     ["points[1, 0]", "1e+308"]),
    ("points strings", lambda c: JointPath([["a", 1.0], [1.0, 2.0]]), CpptpValueError, ["points", "'a'"]),
    ("points bools", lambda c: JointPath([[True, False], [False, True]]), CpptpValueError,
     ["points", "bools"]),
    ("points None", lambda c: JointPath(None), CpptpValueError, ["points", "None"]),
    ("degree zero", lambda c: JointPath([START, GOAL], degree=0), CpptpValueError, ["degree", "0"]),
    ("degree fraction", lambda c: JointPath([START, GOAL], degree=2.5), CpptpValueError, ["degree", "2.5"]),
    ("degree bool", lambda c: JointPath([START, GOAL], degree=True), CpptpValueError, ["degree", "True"]),
    ("degree string", lambda c: JointPath([START, GOAL], degree="4"), CpptpValueError, ["degree", "'4'"]),
    ("s above 1", lambda c: c.path.q(1.5), CpptpValueError, ["s", "1.5"]),
    ("s nan", lambda c: c.path.q(NAN), CpptpValueError, ["s", "nan"]),
    ("s string", lambda c: c.path.q("0.5"), CpptpValueError, ["s", "'0.5'"]),
    ("s matrix", lambda c: c.path.evaluate([[0.1]]), CpptpValueError, ["s", "shape"]),
    ("task path robot name", lambda c: TaskPath([[0.5, 0.2], [0.3, 0.5]], "ur5", [0.0, 0.0]),
     CpptpValueError, ["robot", "'ur5'"]),
    ("task path q_start shape", lambda c: TaskPath([[0.5, 0.2], [0.3, 0.5]], c.arm, [0.1, 0.2, 0.3]),
     CpptpValueError, ["q_start", "(2,)"]),
    ("task path length_scale", lambda c: TaskPath([[0.5, 0.2], [0.3, 0.5]], c.arm, [0.0, 1.0],
                                                  length_scale=-1.0), CpptpValueError, ["length_scale", "-1.0"]),
    ("task path grid_points", lambda c: TaskPath([[0.5, 0.2], [0.3, 0.5]], c.arm, [0.0, 1.0], grid_points=1),
     CpptpValueError, ["grid_points", "1"]),
    ("task path step string", lambda c: TaskPath([[0.5, 0.2], [0.3, 0.5]], c.arm, [0.0, 1.0],
                                                 max_joint_step="0.1"), CpptpValueError,
     ["max_joint_step", "'0.1'"]),
    ("task path through singularity",
     lambda c: TaskPath([[0.3, 0.0], [-0.17, 0.0]], c.arm, c.arm.inverse_kinematics([0.3, 0.0]),
                        singular_tolerance=1e-12), PathError, ["singular Jacobian", "s = 0.6382978"]),
    # -- cp ------------------------------------------------------------------------------
    ("solve path list", lambda c: cp.solve(c.arm, [[0, 0], [1, 1]]), CpptpValueError, ["path", "[[0, 0], [1, 1]]"]),
    ("solve robot name", lambda c: cp.solve("ur5", c.path), CpptpValueError, ["robot", "'ur5'"]),
    ("solve joints differ", lambda c: cp.solve(c.arm, _straight6()), CpptpValueError, ["path", "6", "2"]),
    ("grid one", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(grid=1)), CpptpValueError, ["grid", "1"]),
    ("grid huge", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(grid=10**10)), CpptpValueError, ["grid", "10000000000", "B"]),
    ("grid fraction", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(grid=2.5)), CpptpValueError, ["grid", "2.5"]),
    # issue 16: the levels were not guarded at the default grid (MemoryError); they are named, not the grid
    ("DPOptions replace unknown", lambda c: cp.DPOptions().replace(bogus=1), CpptpValueError,
     ["bogus", "energy_weight", "grid", "levels"]),
    ("levels huge", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(levels=10**9, energy_weight=1.0)),
     CpptpValueError, ["levels = 1000000000", "value-function entries", "1001 grid points", "B of memory"]),
    ("levels huge on a grid array", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(
        grid=np.linspace(0.0, 1.0, 101), levels=10**10, energy_weight=1.0)), CpptpValueError,
     ["levels = 10000000000", "101 grid points"]),
    ("task final_grid huge", lambda c: _seed_task(dp={"grid": 300, "final_grid": 10**12}), TaskFileError,
     ["task.toml: dp.final_grid = 1000000000000", "grid points"]),
    ("grid bool", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(grid=True)), CpptpValueError, ["grid", "True"]),
    ("grid string", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(grid="100")), CpptpValueError, ["grid", "'100'"]),
    ("grid not increasing", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(grid=[0.0, 0.5, 0.4, 1.0])), CpptpValueError,
     ["grid[1]", "0.5"]),
    ("energy_weight negative", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(energy_weight=-1.0)), CpptpValueError,
     ["energy_weight", "-1.0"]),
    ("energy_weight bool", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(energy_weight=True)), CpptpValueError,
     ["energy_weight", "True"]),
    ("levels one", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(energy_weight=0.1, levels=1)), CpptpValueError,
     ["levels", "1"]),
    ("levels string", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(levels="40")), CpptpValueError, ["levels", "'40'"]),
    ("start_speed nan", lambda c: cp.solve(c.arm, c.path, start_speed=NAN), CpptpValueError,
     ["start_speed", "nan"]),
    ("end_speed negative", lambda c: cp.solve(c.arm, c.path, end_speed=-1.0), CpptpValueError,
     ["end_speed", "-1.0"]),
    ("end_speed numpy", lambda c: cp.solve(c.arm, c.path, end_speed=np.float64(-2.0)), CpptpValueError,
     ["end_speed = -2.0"]),
    ("tolerance zero", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(relative_tolerance=0.0)), CpptpValueError, ["tolerance", "0.0"]),
    ("tolerance string", lambda c: cp.solve(c.arm, c.path, options=cp.DPOptions(relative_tolerance="1e-8")), CpptpValueError,
     ["tolerance", "'1e-8'"]),
    ("dynamics wrong type", lambda c: cp.solve(c.arm, c.path, dynamics="x"), CpptpValueError, ["dynamics"]),
    ("project grid zero", lambda c: cp.project(c.arm, c.path, grid=0), CpptpValueError, ["grid", "0"]),
    # -- ptp -----------------------------------------------------------------------------
    ("optimise variables None", lambda c: ptp_solve(c.arm, None), CpptpValueError, ["variables", "None"]),
    ("optimise robot name", lambda c: ptp_solve("ur5", c.variables), CpptpValueError, ["robot", "'ur5'"]),
    ("max_evaluations None", lambda c: ptp_solve(c.arm, c.variables, max_evaluations=None), CpptpValueError,
     ["max_evaluations", "None"]),
    ("max_evaluations zero", lambda c: ptp_solve(c.arm, c.variables, max_evaluations=0), CpptpValueError,
     ["max_evaluations", "0"]),
    ("max_evaluations fraction", lambda c: ptp_solve(c.arm, c.variables, max_evaluations=2.5), CpptpValueError,
     ["max_evaluations", "2.5"]),
    ("safety_distance string", lambda c: ptp_solve(c.arm, c.variables, safety_distance="0.1"), CpptpValueError,
     ["safety_distance", "'0.1'"]),
    ("safety_distance negative", lambda c: ptp_solve(c.arm, c.variables, safety_distance=-1.0),
     CpptpValueError, ["safety_distance", "-1.0"]),
    ("initial_step zero", lambda c: ptp_solve(c.arm, c.variables, initial_step=0), CpptpValueError,
     ["initial_step", "0"]),
    ("initial_step nan", lambda c: ptp_solve(c.arm, c.variables, initial_step=NAN), CpptpValueError,
     ["initial_step", "nan"]),
    ("initial_step negative", lambda c: ptp_solve(c.arm, c.variables, initial_step=-0.1), CpptpValueError,
     ["initial_step", "-0.1"]),
    ("relative_tolerance", lambda c: ptp_solve(c.arm, c.variables, relative_tolerance=2.0), CpptpValueError,
     ["relative_tolerance", "2.0"]),
    ("algorithm string", lambda c: ptp_solve(c.arm, c.variables, algorithm="bobyqa"), CpptpValueError,
     ["algorithm", "'bobyqa'"]),
    ("penalty_factor", lambda c: ptp_solve(c.arm, c.variables, penalty_factor=1.0), CpptpValueError,
     ["penalty_factor", "1.0"]),
    ("clearance_samples", lambda c: ptp_solve(c.arm, c.variables, clearance_samples=1), CpptpValueError,
     ["clearance_samples", "1"]),
    ("obstacles tuple", lambda c: ptp_solve(c.arm, c.variables, obstacles=[(0.0, 0.0)]), CpptpValueError,
     ["obstacles[0]", "(0.0, 0.0)"]),
    ("variables two points", lambda c: JointSpaceVariables([START, GOAL]), CpptpValueError,
     ["points", "at least 3"]),
    ("variables lower positive", lambda c: JointSpaceVariables([START, [-1.0, -2.0], GOAL], lower=0.1),
     CpptpValueError, ["lower", "0.1"]),
    ("variables upper string", lambda c: JointSpaceVariables([START, [-1.0, -2.0], GOAL], upper="1"),
     CpptpValueError, ["upper", "'1'"]),
    ("obstacle radius", lambda c: SphereObstacle(center=[0.0, 0.0], radius=-1.0), CpptpValueError,
     ["radius", "-1.0"]),
    ("obstacle center", lambda c: SphereObstacle(center=[1.0, 2.0, 3.0, 4.0], radius=1.0), CpptpValueError,
     ["center", "4"]),
    ("variables lower wrong length", lambda c: JointSpaceVariables(VIA, lower=[-1.0, -1.0, -1.0]),
     CpptpValueError, ["lower", "shape (3,)", "(2,)", "(1, 2)"]),
    ("variables lower 3-D", lambda c: JointSpaceVariables(VIA, lower=-np.ones((1, 1, 2))), CpptpValueError,
     ["lower", "(1, 1, 2)"]),
    ("variables upper negative names the point", lambda c: JointSpaceVariables(VIA, upper=[0.5, -0.1]),
     CpptpValueError, ["upper[0, 1]", "points row 1, joint 1", "-0.1"]),
    ("task variables normal scalar", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE, normal=0.2),
     CpptpValueError, ["normal", "0.2", "pair (lower, upper)"]),
    ("task variables normal three", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE, normal=(-0.1, 0.0, 0.1)),
     CpptpValueError, ["normal", "(-0.1, 0.0, 0.1)", "pair"]),
    ("task variables normal None", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE, normal=None),
     CpptpValueError, ["normal", "None", "pair"]),
    ("task variables normal reversed", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE, normal=(0.2, -0.2)),
     CpptpValueError, ["normal[0]", "lower bound, poses row 1", "0.2"]),
    ("task variables normal per pose", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE, normal=([-1, -1], 1)),
     CpptpValueError, ["normal[0]", "one per intermediate pose (shape (1,))", "(2,)"]),
    ("task variables binormal planar", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE, binormal=(-0.5, 0.5)),
     CpptpValueError, ["binormal", "(-0.5, 0.5)", "planar"]),
    ("task variables angles planar", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE, angles=(-0.5, 0.5)),
     CpptpValueError, ["angles", "(-0.5, 0.5)", "planar"]),
    ("task variables q_start string", lambda c: TaskSpaceVariables(POSES, c.arm, "ab"), CpptpValueError,
     ["q_start", "'ab'"]),
    ("task variables path_options int", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE, path_options=3),
     CpptpValueError, ["path_options", "3", "dict"]),
    ("task variables angle_indices twice", lambda c: TaskSpaceVariables(np.zeros((3, 6)), c.ur5, np.zeros(6),
                                                                        angles=(-0.1, 0.1), angle_indices=(1, 1)),
     CpptpValueError, ["angle_indices", "(1, 1)"]),
    ("task variables angle_indices out", lambda c: TaskSpaceVariables(np.zeros((3, 6)), c.ur5, np.zeros(6),
                                                                      angles=(-0.1, 0.1), angle_indices=(0, 3)),
     CpptpValueError, ["angle_indices[1]", "3"]),
    ("task variables robot name", lambda c: TaskSpaceVariables(POSES, "planar2dof", Q_POSE), CpptpValueError,
     ["robot", "'planar2dof'"]),
    ("final_grid one", lambda c: ptp_solve(c.arm, c.variables, final_grid=1), CpptpValueError,
     ["final_grid = 1", ">= 2"]),
    ("final_grid huge", lambda c: ptp_solve(c.arm, c.variables, final_grid=10**11), CpptpValueError,
     ["final_grid = 100000000000", "B of memory"]),
    ("start theta shape", lambda c: ptp_solve(c.arm, c.variables, start=[0.0]), CpptpValueError,
     ["start", "(2,)", "(1,)"]),
    ("start theta outside", lambda c: ptp_solve(c.arm, c.variables, start=[3.0, 0.0]), CpptpValueError,
     ["start[0]", "3.0", "-0.5, 0.5"]),
    ("obstacles string", lambda c: ptp_solve(c.arm, c.variables, obstacles="ab"), CpptpValueError,
     ["obstacles", "'ab'", "SphereObstacle"]),
    ("obstacles number", lambda c: ptp_solve(c.arm, c.variables, obstacles=3), CpptpValueError,
     ["obstacles", "3", "SphereObstacle"]),
    ("multistart final_grid one", lambda c: multistart(c.arm, c.variables, final_grid=1), CpptpValueError,
     ["final_grid = 1"]),
    ("multistart obstacles dict", lambda c: multistart(c.arm, c.variables, obstacles={"center": 1}),
     CpptpValueError, ["obstacles", "{'center': 1}"]),
    ("multistart executor", lambda c: multistart(c.arm, c.variables, executor=3), CpptpValueError,
     ["executor", "3"]),
    # issue 16: a future whose result() gives None raised AttributeError far from the executor
    ("multistart future returns None", lambda c: multistart(c.arm, c.variables, starts=1, max_evaluations=5,
                                                            executor=_NoneExecutor()), CpptpValueError,
     ["executor = <NoneExecutor>", "result of run 0 is None", "StartRun"]),
    ("variables for another robot", lambda c: ptp_solve(c.ur5, c.variables), CpptpValueError,
     ["variables", "2 joints", "'ur5'", "6"]),
    ("multistart starts huge", lambda c: multistart(c.arm, c.variables, starts=10**12), CpptpValueError,
     ["starts = 1000000000000", "TiB"]),
    ("start_points negative", lambda c: start_points(c.variables, -1, 0), CpptpValueError, ["starts", "-1"]),
    ("start_points seed string", lambda c: start_points(c.variables, 2, "0"), CpptpValueError, ["seed", "'0'"]),
    # -- ocp -----------------------------------------------------------------------------
    ("minimum time pair ragged", lambda c: ocp.MinimumTime(([0.0, 0.0], [0.0]), GOAL), CpptpValueError,
     ["start", "q has 2 entries and qd 1", "(2, n)"]),
    ("minimum time pair nan", lambda c: ocp.MinimumTime(([0.0, 0.0], [0.0, NAN]), GOAL), CpptpValueError,
     ["start[1][1]", "qd of joint 1", "nan"]),
    ("minimum time start 3 rows", lambda c: ocp.MinimumTime(np.zeros((3, 2)), GOAL), CpptpValueError,
     ["start", "(3, 2)", "(2, n)", "(2n,)"]),
    ("ocp pair for another robot", lambda c: ocp.solve(c.arm, ocp.MinimumTime(np.zeros((2, 3)), GOAL),
                                                       ocp.MultipleShooting(N=10)), CpptpValueError,
     ["start", "got shape (2, 3)", "(2, 2)", "(4,)", "2 joints"]),
    # -- issue 16: sizes and IPOPT options --
    ("task path grid_points huge", lambda c: TaskPath([[0.5, 0.2], [0.3, 0.5]], c.arm, [0.3, 1.2], grid_points=10**9),
     CpptpValueError, ["grid_points = 1000000000", "continuation points", "TiB of memory", "is available"]),
    ("ocp shooting N huge", lambda c: ocp.solve(c.arm, ocp.MinimumTime(START, GOAL), ocp.MultipleShooting(10**7)),
     CpptpValueError, ["N = 10000000", "intervals of shooting-rk4 on 2 joints", "TiB of memory", "is available"]),
    ("ocp collocation N huge", lambda c: ocp.solve(c.arm, ocp.MinimumTime(START, GOAL), ocp.Collocation(N=10**8)),
     CpptpValueError, ["N = 100000000", "intervals of collocation", "of memory"]),
    ("nmpc intervals huge", lambda c: mpc.NMPC(c.arm, intervals=10**7, target=GOAL), mpc.MPCValueError,
     ["intervals = 10000000", "shooting intervals on 2 joints", "TiB of memory"]),
    ("closed loop duration huge", lambda c: mpc.simulate_closed_loop(mpc.FeedForward(c.trajectory, c.arm), c.arm,
                                                                     START, duration=1e9), mpc.MPCValueError,
     ["duration = 1000000000.0", "5e+10 steps of 0.02 s", "TiB of memory"]),
    ("ipopt option unknown", lambda c: ocp.SolverOptions(ipopt={"bogus_option": 1}), CpptpValueError,
     ["SolverOptions.ipopt['bogus_option'] = 1", "IPOPT has no option 'bogus_option'"]),
    ("ipopt option tol string", lambda c: ocp.SolverOptions(ipopt={"tol": "abc"}), CpptpValueError,
     ["SolverOptions.ipopt['tol'] = 'abc'", "a real number with 0 < tol"]),
    ("ipopt mu_strategy sideways", lambda c: ocp.SolverOptions(ipopt={"mu_strategy": "sideways"}), CpptpValueError,
     ["'mu_strategy'] = 'sideways'", "one of ['monotone', 'adaptive']"]),
    ("nmpc ipopt option", lambda c: mpc.Ipopt(ipopt={"max_iter": -1}), mpc.MPCValueError,
     ["Ipopt.ipopt['max_iter'] = -1", "an integer with 0 <= max_iter"]),
    ("quadratic about_goal string", lambda c: ocp.Quadratic(**ME, about_goal="no"), CpptpValueError,
     ["about_goal", "'no'"]),
    ("compromise hard_goal int", lambda c: ocp.Compromise(**ME, hard_goal=1), CpptpValueError,
     ["hard_goal", "1"]),
    ("energy R string", lambda c: ocp.MinimumEnergy(**ME, R="x"), CpptpValueError, ["R", "'x'"]),
    ("compromise G nan", lambda c: ocp.Compromise(**ME, G=[1.0, NAN, 1.0, 1.0]), CpptpValueError,
     ["G[1]", "nan"]),
    ("time energy time_weight zero", lambda c: ocp.TimeEnergy(**ME, time_weight=0.0), CpptpValueError,
     ["time_weight", "0.0"]),
    ("minimum time durations", lambda c: ocp.MinimumTime(**ME, min_duration=2.0, max_duration=1.0),
     CpptpValueError, ["min_duration = 2.0", "max_duration = 1.0"]),
    # a goal outside the joint range is not bad input but an infeasible task: a status for
    # cp, ptp and ocp alike (tests/test_boundary_status.py, docs/errors.md)
    ("shooting N zero", lambda c: ocp.MultipleShooting(N=0), CpptpValueError, ["N", "0"]),
    ("shooting integrator", lambda c: ocp.MultipleShooting(N=10, integrator="rk5"), CpptpValueError,
     ["integrator", "'rk5'"]),
    ("collocation N bool", lambda c: ocp.Collocation(N=True), CpptpValueError, ["N", "True"]),
    ("energy duration negative", lambda c: ocp.MinimumEnergy(**ME, duration=-1.0), CpptpValueError,
     ["duration", "-1.0"]),
    ("energy duration bool", lambda c: ocp.MinimumEnergy(**ME, duration=True), CpptpValueError,
     ["duration", "True"]),
    ("minimum time goal nan", lambda c: ocp.MinimumTime(start=[0.0, 0.0], goal=[NAN, 0.0]), CpptpValueError,
     ["goal[0]", "nan"]),
    ("ocp problem string", lambda c: ocp.solve(c.arm, "energy", ocp.MultipleShooting(N=10)), CpptpValueError,
     ["problem", "'energy'"]),
    ("ocp method string", lambda c: ocp.solve(c.arm, ocp.MinimumEnergy(**ME), "rk4"), CpptpValueError,
     ["method", "'rk4'"]),
    ("ocp robot name", lambda c: ocp.solve("ur5", ocp.MinimumEnergy(**ME), ocp.MultipleShooting(N=10)),
     CpptpValueError, ["robot", "'ur5'"]),
    ("ocp start shape", lambda c: ocp.solve(c.arm, ocp.MinimumEnergy(start=[0.0, 0.0, 0.0], goal=[1.0, 1.0]),
                                            ocp.MultipleShooting(N=10)), CpptpValueError, ["start", "(3,)"]),
    ("solver tolerance zero", lambda c: ocp.SolverOptions(tolerance=0.0), CpptpValueError,
     ["tolerance", "0.0"]),
    ("solver max_iter", lambda c: ocp.SolverOptions(max_iter=-1), CpptpValueError, ["max_iter", "-1"]),
    ("solver hessian", lambda c: ocp.SolverOptions(hessian="bogus"), CpptpValueError, ["hessian", "'bogus'"]),
    ("solver tolerance string", lambda c: ocp.SolverOptions(tolerance="1e-8"), CpptpValueError,
     ["tolerance", "'1e-8'"]),
    # -- trajectory ----------------------------------------------------------------------
    ("trajectory t not increasing", lambda c: cpptp.Trajectory([0.0, 0.0, 1.0], *[np.zeros((3, 2))] * 4),
     CpptpValueError, ["t[0]", "t[1]", "increase"]),
    ("trajectory q shape", lambda c: cpptp.Trajectory([0.0, 1.0], np.zeros((3, 2)), *[np.zeros((2, 2))] * 3),
     CpptpValueError, ["q", "shape"]),
    ("trajectory tau strings", lambda c: cpptp.Trajectory([0.0, 1.0], *[np.zeros((2, 1))] * 3, [["a"], ["b"]]),
     CpptpValueError, ["tau", "'a'"]),
    ("load suffix", lambda c: cpptp.Trajectory.load(c.files / "x.txt"), TrajectoryFileError, ["x.txt", ".txt"]),
    ("load missing", lambda c: cpptp.Trajectory.load(c.files / "missing.csv"), TrajectoryFileError,
     ["missing.csv", "not found"]),
    ("load path int", lambda c: cpptp.Trajectory.load(42), TrajectoryFileError, ["path", "42"]),
    ("load csv truncated", lambda c: cpptp.Trajectory.load(c.files / "truncated.csv"), TrajectoryFileError,
     ["truncated.csv", "line 6"]),
    ("load csv header", lambda c: cpptp.Trajectory.load(c.files / "header.csv"), TrajectoryFileError,
     ["header.csv", "'acc_joint1[rad/s^2]'", "qdd_<joint name>"]),
    ("load csv words", lambda c: cpptp.Trajectory.load(c.files / "words.csv"), TrajectoryFileError,
     ["words.csv", "line 4"]),
    ("load csv empty", lambda c: cpptp.Trajectory.load(c.files / "empty.csv"), TrajectoryFileError,
     ["empty.csv", "header"]),
    ("load csv header only", lambda c: cpptp.Trajectory.load(c.files / "headonly.csv"), TrajectoryFileError,
     ["headonly.csv", "samples"]),
    ("load csv columns", lambda c: cpptp.Trajectory.load(c.files / "columns.csv"), TrajectoryFileError,
     ["columns.csv", "3 columns"]),
    ("load json truncated", lambda c: cpptp.Trajectory.load(c.files / "truncated.json"), TrajectoryFileError,
     ["truncated.json", "JSON"]),
    ("load json key", lambda c: cpptp.Trajectory.load(c.files / "nokey.json"), TrajectoryFileError,
     ["nokey.json", "'qd'"]),
    ("load json list", lambda c: cpptp.Trajectory.load(c.files / "list.json"), TrajectoryFileError,
     ["list.json", "list"]),
    ("load json ragged", lambda c: cpptp.Trajectory.load(c.files / "ragged.json"), TrajectoryFileError,
     ["ragged.json", "q"]),
    ("load json strings", lambda c: cpptp.Trajectory.load(c.files / "strings.json"), TrajectoryFileError,
     ["strings.json", "tau", "'a'"]),
    ("load npz truncated", lambda c: cpptp.Trajectory.load(c.files / "truncated.npz"), TrajectoryFileError,
     ["truncated.npz"]),
    ("load npz garbage", lambda c: cpptp.Trajectory.load(c.files / "garbage.npz"), TrajectoryFileError,
     ["garbage.npz"]),
    ("load npz key", lambda c: cpptp.Trajectory.load(c.files / "nokey.npz"), TrajectoryFileError,
     ["nokey.npz", "'qd'"]),
    ("load npz shape", lambda c: cpptp.Trajectory.load(c.files / "shape.npz"), TrajectoryFileError,
     ["shape.npz", "qd", "shape"]),
    # -- issue 17: export --
    ("load csv unit", lambda c: cpptp.Trajectory.load(c.files / "degrees.csv"), TrajectoryFileError,
     ["degrees.csv", "'q_joint2[deg]'", "unit 'deg'", "'rad'"]),
    ("load csv names differ", lambda c: cpptp.Trajectory.load(c.files / "mixed.csv"), TrajectoryFileError,
     ["mixed.csv", "'joint2'", "'elbow'", "same joints"]),
    ("load ros no effort", lambda c: cpptp.Trajectory.load(c.files / "noeffort.json"), TrajectoryFileError,
     ["noeffort.json", "JointTrajectory", "points[3].effort has 0 values, expected 2"]),
    ("load json period", lambda c: cpptp.Trajectory.load(c.files / "period.json"), TrajectoryFileError,
     ["period.json", "period = 0.5 s", "not every 0.5 s"]),
    ("trajectory joint_names count", lambda c: cpptp.Trajectory(c.trajectory.t, c.trajectory.q, c.trajectory.qd,
                                                                c.trajectory.qdd, c.trajectory.tau,
                                                                joint_names=("a",)),
     CpptpValueError, ["joint_names", "1 names ['a']", "2 joints"]),
    ("trajectory joint_names twice", lambda c: cpptp.Trajectory(c.trajectory.t, c.trajectory.q, c.trajectory.qd,
                                                                c.trajectory.qdd, c.trajectory.tau,
                                                                joint_names=("a", "a")),
     CpptpValueError, ["joint_names", "['a']", "more than once"]),
    ("trajectory robot_name", lambda c: cpptp.Trajectory(c.trajectory.t, c.trajectory.q, c.trajectory.qd,
                                                         c.trajectory.qdd, c.trajectory.tau, robot_name=5),
     CpptpValueError, ["robot_name", "5"]),
    ("to_csv joint name comma", lambda c: dataclasses.replace(c.trajectory, joint_names=("a,b", "c")).to_csv(
        c.files / "comma.csv"), CpptpValueError, ["joint_names[0]", "'a,b'", "CSV"]),
    ("to_json format", lambda c: c.trajectory.to_json(c.files / "x.json", format="xml"), CpptpValueError,
     ["format", "'xml'", "TrajectoryFormat.ROS ('ros')"]),
    ("to_json format csv", lambda c: c.trajectory.to_json(c.files / "x.json", format=cpptp.TrajectoryFormat.CSV),
     CpptpValueError, ["format", "TrajectoryFormat.CSV", "not a JSON layout"]),
    ("to_joint_trajectory no names", lambda c: dataclasses.replace(c.trajectory, joint_names=None)
     .to_joint_trajectory(), CpptpValueError, ["joint_names is None", "JointTrajectory"]),
    ("resample robot joints", lambda c: c.trajectory.resample(1e-2, robot=c.ur5), CpptpValueError,
     ["robot has 6 joints", "trajectory has 2"]),
    # -- issue 16: file sizes --
    ("load json deep", lambda c: cpptp.Trajectory.load(c.files / "deep.json"), TrajectoryFileError,
     ["deep.json", "nested deeper"]),
    ("load json huge", lambda c: cpptp.Trajectory.load(c.files / "huge.json"), TrajectoryFileError,
     ["huge.json", "size = 1099511627776", "available"]),
    ("load csv huge", lambda c: cpptp.Trajectory.load(c.files / "huge.csv"), TrajectoryFileError,
     ["huge.csv", "size = 1099511627776", "available"]),
    ("load npz bomb", lambda c: cpptp.Trajectory.load(c.files / "bomb.npz"), TrajectoryFileError,
     ["bomb.npz", "declared unpacked size", "available"]),
    ("load npz header lies", lambda c: cpptp.Trajectory.load(c.files / "lying.npz"), TrajectoryFileError,
     ["lying.npz", "'q.npy'", "(1000000, 1000000)", "holds"]),
    ("save missing folder", lambda c: c.trajectory.to_csv(c.files / "nofolder" / "x.csv"), TrajectoryFileError,
     ["path", "nofolder"]),
    ("save path int", lambda c: c.trajectory.to_json(7), TrajectoryFileError, ["path", "7"]),
    ("save onto a folder", lambda c: c.trajectory.to_npz(c.files), TrajectoryFileError, ["path", "folder"]),
    ("audit dt string", lambda c: c.trajectory.audit(c.arm, dt="1e-3"), CpptpValueError, ["dt", "'1e-3'"]),
    ("audit dt tiny", lambda c: c.trajectory.audit(c.arm, dt=1e-10), CpptpValueError, ["dt", "1e-10", "GiB"]),
    ("audit tolerance negative", lambda c: c.trajectory.audit(c.arm, tolerance=-1), CpptpValueError,
     ["tolerance", "-1"]),
    ("audit torque_tolerance nan", lambda c: c.trajectory.audit(c.arm, torque_tolerance=NAN), CpptpValueError,
     ["torque_tolerance", "nan"]),
    ("audit robot name", lambda c: c.trajectory.audit("planar2dof"), CpptpValueError, ["robot", "'planar2dof'"]),
    ("audit joints differ", lambda c: c.trajectory.audit(c.ur5), CpptpValueError, ["6", "2", "joints"]),
    ("resample period zero", lambda c: c.trajectory.resample(0.0), CpptpValueError, ["period", "0.0"]),
    ("energy dt negative", lambda c: c.trajectory.energy(dt=-1.0), CpptpValueError, ["dt", "-1.0"]),
    ("control_energy R", lambda c: c.trajectory.control_energy(R="x"), CpptpValueError, ["R", "'x'"]),
    # -- simulate ------------------------------------------------------------------------
    ("simulate dt string", lambda c: cpptp.simulate(c.arm, c.trajectory, dt="1e-3"), CpptpValueError,
     ["dt", "'1e-3'"]),
    ("simulate dt tiny", lambda c: cpptp.simulate(c.arm, c.trajectory, dt=1e-10), CpptpValueError,
     ["dt", "1e-10", "GiB"]),
    ("simulate dt inf", lambda c: cpptp.simulate(c.arm, c.trajectory, dt=INF), CpptpValueError, ["dt", "inf"]),
    ("simulate dt zero", lambda c: cpptp.simulate(c.arm, c.trajectory, dt=0.0), CpptpValueError, ["dt", "0.0"]),
    ("simulate dt coarse held", lambda c: cpptp.simulate(c.arm, c.trajectory, dt=10.0, torque_hold=True),
     CpptpValueError, ["dt", "10.0", "time scale"]),
    ("simulate hold string", lambda c: cpptp.simulate(c.arm, c.trajectory, torque_hold="yes"), CpptpValueError,
     ["torque_hold", "'yes'"]),
    # -- issue 17: jerk and torque rate --
    ("audit period zero", lambda c: c.trajectory.audit(c.arm, period=0.0), CpptpValueError, ["period", "0.0"]),
    ("audit period string", lambda c: c.trajectory.audit(c.arm, period="1ms"), CpptpValueError,
     ["period", "'1ms'"]),
    ("audit period inf", lambda c: c.trajectory.audit(c.arm, period=INF), CpptpValueError, ["period", "inf"]),
    ("Planar2DoF max_joint_jerk negative", lambda c: Planar2DoF(max_joint_jerk=-1.0), CpptpValueError,
     ["max_joint_jerk", "-1.0", "> 0"]),
    ("Planar2DoF max_torque_rate nan", lambda c: Planar2DoF(max_torque_rate=[1e3, NAN]), CpptpValueError,
     ["max_torque_rate[1]", "nan"]),
    ("load max_joint_jerk shape", lambda c: load("panda", max_joint_jerk=[1.0, 2.0]), CpptpValueError,
     ["max_joint_jerk", "shape (2,)", "(7,)"]),
    ("load max_torque_rate zero", lambda c: load("panda", max_torque_rate=0.0), CpptpValueError,
     ["max_torque_rate[0]", "panda_joint1", "0.0", "> 0"]),
    ("DPOptions period negative", lambda c: cp.DPOptions(period=-1e-3), CpptpValueError, ["period", "-0.001"]),
    ("DPOptions jerk_steps few", lambda c: cp.DPOptions(jerk_steps=5), CpptpValueError, ["jerk_steps", "5", "10"]),
    ("DPOptions jerk_steps float", lambda c: cp.DPOptions(jerk_steps=100.5), CpptpValueError,
     ["jerk_steps", "100.5"]),
    ("DPOptions jerk_steps energy", lambda c: cp.DPOptions(jerk_steps=100, energy_weight=1.0), CpptpValueError,
     ["jerk_steps", "energy_weight", "1.0"]),
    ("load max_joint_jerk huge", lambda c: load("ur5", max_joint_jerk=1e300), CpptpValueError,
     ["max_joint_jerk[0]", "1e+300", "<= 1e+100"]),
    ("simulate trajectory string", lambda c: cpptp.simulate(c.arm, "traj.csv"), CpptpValueError,
     ["trajectory", "'traj.csv'"]),
    ("simulate robot name", lambda c: cpptp.simulate("planar2dof", c.trajectory), CpptpValueError,
     ["robot", "'planar2dof'"]),
    # -- issue 19: scene --------------------------------------------------------------------
    ("box size negative", lambda c: scene.Box(size=(0.1, -0.2, 0.1), position=(0, 0, 0)), scene.SceneError,
     ["size", "-0.2", "> 0"]),
    ("box position shape", lambda c: scene.Box(size=(1, 1, 1), position=(0, 0)), scene.SceneError,
     ["position", "(3,)", "(2,)"]),
    ("box name empty", lambda c: scene.Box(size=(1, 1, 1), position=(0, 0, 0), name=""), scene.SceneError,
     ["name", "''"]),
    ("sphere radius zero", lambda c: scene.Sphere(radius=0, position=(0, 0, 0)), scene.SceneError,
     ["radius", "0", "> 0"]),
    ("cylinder length nan", lambda c: scene.Cylinder(radius=0.1, length=float("nan"), position=(0, 0, 0)),
     scene.SceneError, ["length", "nan"]),
    ("capsule rpy string", lambda c: scene.Capsule(radius=0.1, length=0.2, position=(0, 0, 0), rpy="x"),
     scene.SceneError, ["rpy", "'x'"]),
    ("mesh file missing", lambda c: scene.Mesh(file="missing.stl"), scene.SceneError,
     ["file", "'missing.stl'", "not found"]),
    ("mesh file not a mesh", lambda c: scene.Mesh(file=c.files / "good.csv"), scene.SceneError,
     ["file", "good.csv", "cannot read"]),
    ("mesh scale zero", lambda c: scene.Mesh(file=c.files / "good.csv", scale=(1, 0, 1)), scene.SceneError,
     ["scale", "0.0", "> 0"]),
    ("scene obstacle number", lambda c: scene.Scene([1.0]), scene.SceneError, ["obstacles[0]", "1.0", "Box"]),
    ("scene obstacles string", lambda c: scene.Scene("box"), scene.SceneError, ["obstacles", "'box'"]),
    ("scene names twice", lambda c: scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 0), name="a"),
                                                 scene.Sphere(radius=0.2, position=(1, 0, 0), name="a")]),
     scene.SceneError, ["obstacles[1]", "'a'", "twice"]),
    ("scene srdf missing", lambda c: scene.Scene([], srdf="none.srdf"), scene.SceneError,
     ["srdf", "'none.srdf'", "not found"]),
    ("scene link radius negative", lambda c: scene.Scene([], link_radius=-0.1), scene.SceneError,
     ["link_radius", "-0.1"]),
    ("scene self collision string", lambda c: scene.Scene([], self_collision="yes"), scene.SceneError,
     ["self_collision", "'yes'"]),
    ("scene convex hulls string", lambda c: scene.Scene([], convex_hulls="no"), scene.SceneError,
     ["convex_hulls", "'no'"]),
    ("scene urdf without collision", lambda c: scene.Scene([], urdf=str(model_path("ur5"))).cell(c.ur5),
     scene.SceneError, ["urdf", "ur5.urdf", "no <collision>"]),
    ("scene nothing to check", lambda c: scene.Scene([], self_collision=False).cell(c.ur5), scene.SceneError,
     ["nothing to check"]),
    ("clearance planar robot", lambda c: scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))]).clearance(
        c.arm, c.path), scene.SceneError, ["robot", "'planar2dof'", "Pinocchio"]),
    ("clearance path joints", lambda c: scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))]).clearance(
        c.ur5, c.path), CpptpValueError, ["path", "2 joints", "6"]),
    ("clearance s decreasing", lambda c: scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))]).clearance(
        c.ur5, JointPath([np.zeros(6), np.ones(6)]), s=[0, 0.5, 0.4, 1]), CpptpValueError,
     ["s", "increasing", "0.4"]),
    ("clearance tolerance zero", lambda c: scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))]).clearance(
        c.ur5, JointPath([np.zeros(6), np.ones(6)]), tolerance=0), CpptpValueError, ["tolerance", "0"]),
    ("check path safety negative", lambda c: scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))]
                                                         ).check_path(c.ur5, JointPath([np.zeros(6), np.ones(6)]),
                                                                      safety_distance=-0.1),
     CpptpValueError, ["safety_distance", "-0.1"]),
    ("audit clearance trajectory string", lambda c: scene.audit_clearance(
        "traj.csv", c.ur5, scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))])), scene.SceneError,
     ["trajectory", "'traj.csv'"]),
    ("audit clearance joints differ", lambda c: scene.audit_clearance(
        c.trajectory, c.ur5, scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))])), scene.SceneError,
     ["trajectory", "2 joints", "6"]),
    ("simulate joints differ", lambda c: cpptp.simulate(c.ur5, c.trajectory), CpptpValueError,
     ["6", "2", "joints"]),
    # -- issue 16: unknown keywords (every public name: tests/test_keywords.py) ------------
    ("planar unknown keyword", lambda c: Planar2DoF(foo=1), CpptpValueError,
     ["Planar2DoF", "foo = 1", "it takes b1, b2"]),
    ("cp solve unknown keyword", lambda c: cp.solve(c.arm, c.path, bogus=1), CpptpValueError,
     ["solve", "bogus = 1", "start_speed"]),
    # -- issue 17: tool limits --
    ("tool limits speed negative", lambda c: cp.ToolLimits(max_speed=-0.25), CpptpValueError,
     ["max_speed", "-0.25", "m/s"]),
    ("tool limits acceleration nan", lambda c: cp.ToolLimits(max_acceleration=NAN), CpptpValueError,
     ["max_acceleration", "nan"]),
    ("tool limits angular speed string", lambda c: cp.ToolLimits(max_angular_speed="1"), CpptpValueError,
     ["max_angular_speed", "'1'"]),
    ("tool limits frame number", lambda c: cp.ToolLimits(frame=7, max_speed=1.0), CpptpValueError, ["frame", "7"]),
    ("tool limits unknown keyword", lambda c: cp.ToolLimits(max_sped=1.0), CpptpValueError,
     ["max_sped", "max_speed"]),
    ("cp solve tool_limits dict", lambda c: cp.solve(c.arm, c.path, tool_limits={"max_speed": 1.0}),
     CpptpValueError, ["tool_limits", "max_speed", "ToolLimits"]),
    ("cp solve tool frame missing", lambda c: cp.solve(c.ur5, _straight6(), tool_limits=cp.ToolLimits(
        frame="flange", max_speed=1.0)), CpptpValueError, ["tool_limits.frame", "'flange'", "tool0"]),
    ("cp solve tool frame planar", lambda c: cp.solve(c.arm, c.path, tool_limits=cp.ToolLimits(
        frame="hand", max_speed=1.0)), CpptpValueError, ["tool_limits.frame", "'hand'", "frame=None"]),
    ("ptp solve tool_limits number", lambda c: ptp_solve(c.arm, c.variables, tool_limits=0.25), CpptpValueError,
     ["tool_limits", "0.25"]),
    ("audit tool_limits number", lambda c: c.trajectory.audit(c.arm, tool_limits=0.25), CpptpValueError,
     ["tool_limits", "0.25"]),
    ("task limits.tool negative", lambda c: _seed_task(limits={"tool": {"max_speed": -1.0}}), TaskFileError,
     ["task.toml", "limits.tool.max_speed", "-1.0"]),
    ("task limits.tool with ocp", lambda c: _seed_task(limits={"tool": {"max_speed": 1.0}}), TaskFileError,
     ["task.toml", "methods.run", "'ocp'", "limits.tool"]),
    ("from_urdf unknown keyword", lambda c: from_urdf("robot.urdf", "tool0", frction=None), CpptpValueError,
     ["from_urdf", "frction = None", "did you mean 'friction'"]),
    ("load planar unknown keyword", lambda c: load("planar2dof", foo=1), CpptpValueError, ["foo = 1", "b1"]),
    ("load ur5 near miss", lambda c: load("ur5", rotor_inertias=0.0), CpptpValueError,
     ["load('ur5')", "rotor_inertias = 0.0", "rotor_inertia"]),
    ("ocp collocation unknown keyword", lambda c: ocp.Collocation(N=10, degre=3), CpptpValueError,
     ["Collocation", "degre = 3", "degree"]),
    ("ptp solve unknown keyword", lambda c: ptp_solve(c.arm, c.variables, max_evals=10), CpptpValueError,
     ["max_evals = 10", "did you mean 'max_evaluations'"]),
    ("multistart unknown keyword", lambda c: multistart(c.arm, c.variables, jobs=2), CpptpValueError,
     ["multistart", "jobs = 2"]),
    # -- issue 19: task files' [[obstacles]] and [scene] (cpptp/tasks/scene_tables.py) ---------
    ("task obstacle size negative", lambda c: _seed_task(obstacles=[{"type": "box", "size": [0.1, -0.2, 0.1],
                                                                     "position": [0, 0, 0]}]), TaskFileError,
     ["task.toml", "obstacles[0].size", "-0.2", "> 0"]),
    ("task obstacle third bad", lambda c: _seed_task(obstacles=[_ball(), _ball(name="b"), {
        "type": "box", "size": [0.1, 0.1], "position": [0, 0, 0]}]), TaskFileError,
     ["obstacles[2].size", "[0.1, 0.1]", "3 numbers"]),
    ("task obstacle type unknown", lambda c: _seed_task(obstacles=[_ball(type="cone")]), TaskFileError,
     ["obstacles[0].type", "'cone'", "'box'"]),
    ("task obstacle type missing", lambda c: _seed_task(obstacles=[{"radius": 0.1, "position": [0, 0, 0]}]),
     TaskFileError, ["obstacles[0].type is required", "'sphere'"]),
    ("task obstacle unknown key", lambda c: _seed_task(obstacles=[_ball(size=[1, 1, 1])]), TaskFileError,
     ["'obstacles[0].size'", "'sphere'", "'radius'"]),
    ("task obstacle position missing", lambda c: _seed_task(obstacles=[{"type": "box", "size": [1, 1, 1]}]),
     TaskFileError, ["obstacles[0].position is required", "'box'"]),
    ("task obstacle position nan", lambda c: _seed_task(obstacles=[_ball(position=[0, NAN, 0])]), TaskFileError,
     ["obstacles[0].position", "nan", "3 numbers"]),
    ("task obstacle radius string", lambda c: _seed_task(obstacles=[_ball(radius="0.1")]), TaskFileError,
     ["obstacles[0].radius", "'0.1'", "> 0"]),
    ("task obstacle length zero", lambda c: _seed_task(obstacles=[{"type": "capsule", "radius": 0.1, "length": 0,
                                                                   "position": [0, 0, 0]}]), TaskFileError,
     ["obstacles[0].length", "0", "> 0"]),
    ("task obstacle rpy bool", lambda c: _seed_task(obstacles=[{"type": "cylinder", "radius": 0.1, "length": 1,
                                                                "position": [0, 0, 0], "rpy": [True, 0, 0]}]),
     TaskFileError, ["obstacles[0].rpy", "True"]),
    ("task obstacle name number", lambda c: _seed_task(obstacles=[_ball(name=7)]), TaskFileError,
     ["obstacles[0].name", "7", "string"]),
    ("task obstacle not a table", lambda c: _seed_task(obstacles=[3]), TaskFileError, ["obstacles[0]", "3", "table"]),
    ("task obstacles names twice", lambda c: _seed_task(obstacles=[_ball(name="a"), _ball(name="a")]),
     TaskFileError, ["task.toml", "obstacles[1]", "'a'", "twice"]),
    ("task obstacles a table", lambda c: _seed_task(obstacles={"type": "box"}), TaskFileError,
     ["obstacles", "'box'", "array of tables"]),
    ("task obstacles too many", lambda c: _seed_task(obstacles=[_ball()] * 1001), TaskFileError,
     ["task.toml", "1001", "at most 1000"]),
    ("task mesh scale zero", lambda c: _seed_task(obstacles=[{"type": "mesh", "file": "m.stl", "scale": [1, 0, 1]}]),
     TaskFileError, ["obstacles[0].scale", "[1, 0, 1]", "> 0"]),
    ("task mesh absolute", lambda c: _files_task(c, obstacles=_mesh(str(c.files / "garbage.stl"))), TaskFileError,
     ["obstacles[0].file", "garbage.stl", "relative to the task file's folder"]),
    ("task mesh escapes", lambda c: _files_task(c, obstacles=_mesh("../outside.stl")), TaskFileError,
     ["obstacles[0].file", "'../outside.stl'", "leaves the task file's folder"]),
    ("task mesh suffix", lambda c: _files_task(c, obstacles=_mesh("good.csv")), TaskFileError,
     ["obstacles[0].file", "'good.csv'", ".stl or .obj or .dae"]),
    ("task mesh missing", lambda c: _files_task(c, obstacles=_mesh("none.stl")), TaskFileError,
     ["obstacles[0].file", "'none.stl'", "not a file"]),
    ("task mesh huge", lambda c: _files_task(c, obstacles=_mesh("huge.stl")), TaskFileError,
     ["obstacles[0].file", "'huge.stl'", "1099511627776 bytes", "at most 67108864"]),
    ("task mesh not a mesh", lambda c: _files_task(c, obstacles=_mesh("garbage.stl")), TaskFileError,
     ["obstacles[0]", "garbage.stl", "cannot read"]),
    ("task scene a number", lambda c: _seed_task(scene=3), TaskFileError, ["scene = 3", "table"]),
    ("task scene unknown key", lambda c: _seed_task(scene={"margin": 0.1}, obstacles=[_ball()]), TaskFileError,
     ["'scene.margin'", "'safety_distance'"]),
    ("task scene safety negative", lambda c: _seed_task(scene={"safety_distance": -0.1}, obstacles=[_ball()]),
     TaskFileError, ["scene.safety_distance", "-0.1", ">= 0"]),
    ("task scene self_collision string", lambda c: _seed_task(scene={"self_collision": "yes"}), TaskFileError,
     ["scene.self_collision", "'yes'", "true or false"]),
    ("task scene srdf without self collision", lambda c: _files_task(c, scene={"srdf": "dtd.srdf"},
                                                                     obstacles=[_ball()]), TaskFileError,
     ["scene.srdf", "'dtd.srdf'", "self_collision = true"]),
    ("task scene srdf dtd", lambda c: _files_task(c, scene={"srdf": "dtd.srdf", "self_collision": True}),
     TaskFileError, ["scene.srdf", "'dtd.srdf'", "DTD"]),
    ("task scene srdf suffix", lambda c: _files_task(c, scene={"srdf": "good.json", "self_collision": True}),
     TaskFileError, ["scene.srdf", "'good.json'", ".srdf"]),
    ("task scene nothing to check", lambda c: _seed_task(scene={"safety_distance": 0.02}), TaskFileError,
     ["task.toml", "[scene]", "nothing to check"]),
    ("task scene planar robot", lambda c: __import__("cpptp.tasks").tasks.build_scene(
        _seed_task(obstacles=[_ball()]), c.arm), TaskFileError, ["task.toml", "[[obstacles]]", "'planar2dof'"]),
    # -- issue 19: ptp in a scene --
    ("ptp solve scene string", lambda c: ptp_solve(c.arm, c.variables, scene="cell.toml"), CpptpValueError,
     ["scene", "'cell.toml'", "a cpptp.scene.Scene"]),
    ("multistart scene list", lambda c: multistart(c.arm, c.variables, scene=[scene.Sphere(
        radius=0.1, position=(0, 0, 1))]), CpptpValueError, ["scene", "Sphere", "a cpptp.scene.Scene"]),
    ("ptp solve scene planar robot", lambda c: ptp_solve(c.arm, c.variables, scene=scene.Scene(
        [scene.Sphere(radius=0.1, position=(0, 0, 1))])), scene.SceneError, ["robot", "'planar2dof'", "Pinocchio"]),
    ("ptp solve scene safety negative", lambda c: ptp_solve(c.ur5, JointSpaceVariables(
        [np.zeros(6), np.full(6, 0.5), np.ones(6)]), scene=scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 2))]),
        safety_distance=-0.1), CpptpValueError, ["safety_distance", "-0.1", "m"]),
    # -- issue 20, waypoint paths (WaypointPath) --
    ("waypoints one row", lambda c: WaypointPath([[0.0, 1.0]], max_deviation=0.1), CpptpValueError,
     ["waypoints", "at least 2"]),
    ("waypoints repeated", lambda c: WaypointPath([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]], max_deviation=0.1),
     CpptpValueError, ["waypoints[1] and waypoints[2] coincide"]),
    ("waypoints nan", lambda c: WaypointPath([[0.0, 0.0], [NAN, 1.0]], max_deviation=0.1), CpptpValueError,
     ["waypoints", "nan"]),
    ("waypoint max_deviation negative", lambda c: WaypointPath([START, GOAL], max_deviation=-0.01),
     CpptpValueError, ["max_deviation", "-0.01", ">= 0"]),
    ("waypoint max_deviation string", lambda c: WaypointPath([START, GOAL], max_deviation="0.1"),
     CpptpValueError, ["max_deviation", "'0.1'"]),
    ("waypoint pinned out of range", lambda c: WaypointPath([START, GOAL], max_deviation=0.1, pinned=[2]),
     PathError, ["pinned[0] = 2", "2 waypoints"]),
    ("waypoint pinned unknown name", lambda c: WaypointPath([START, GOAL], max_deviation=0.1, pinned=["via"],
                                                            names=["start", "goal"]),
     PathError, ["pinned[0] = 'via'", "'start', 'goal'"]),
    ("waypoint pinned float", lambda c: WaypointPath([START, GOAL], max_deviation=0.1, pinned=[0.5]),
     PathError, ["pinned[0]", "0.5"]),
    ("waypoint names count", lambda c: WaypointPath([START, GOAL], max_deviation=0.1, names=["a"]),
     PathError, ["names", "1", "2"]),
    ("waypoint path on the ur5", lambda c: cp.solve(c.ur5, WaypointPath([START, GOAL], max_deviation=0.1)),
     CpptpValueError, ["path has 2 joints"]),
    ("solve_sections sections apart", lambda c: cp.solve_sections(c.arm, [JointPath([START, GOAL]), JointPath(
        [START, GOAL])]), CpptpValueError, ["path[1] starts", "rad from where path[0] ends"]),
    ("solve_sections number", lambda c: cp.solve_sections(c.arm, 3.0), CpptpValueError, ["path", "float"]),
    ("solve_sections empty", lambda c: cp.solve_sections(c.arm, []), CpptpValueError, ["path", "non-empty"]),
    ("waypoint grid one interval", lambda c: WaypointPath([START, GOAL], max_deviation=0.1).grid(1), PathError,
     ["intervals", "1", ">= 2"]),
    ("waypoint grid per_blend negative", lambda c: WaypointPath([START, GOAL], max_deviation=0.1).grid(
        100, per_blend=-1), PathError, ["per_blend", "-1"]),
    ("solve_sections options dict", lambda c: cp.solve_sections(c.arm, c.path, {"grid": 10}), CpptpValueError,
     ["options", "DPOptions"]),
    # -- issue 19, item 6: the 3-D viewer (cpptp.viewer, Trajectory.to_html) -----------------
    ("to_html joints differ", lambda c: c.trajectory.to_html(c.files / "v.html", c.ur5), viewer.ViewerError,
     ["trajectory has 2 joints", "'ur5' 6"]),
    ("to_html joint names differ", lambda c: dataclasses.replace(c.trajectory, joint_names=("a", "b")).to_html(
        c.files / "v.html", c.arm), viewer.ViewerError, ["names its joints ['a', 'b']", "'planar2dof'"]),
    ("to_html robot name", lambda c: c.trajectory.to_html(c.files / "v.html", "ur5"), viewer.ViewerError,
     ["robot", "'ur5'", "load('ur5')"]),
    ("to_html robot of another kind", lambda c: c.trajectory.to_html(c.files / "v.html", _OtherArm()),
     viewer.ViewerError, ["robot = ", "OtherArm", "Planar2DoF"]),
    ("to_html fps zero", lambda c: c.trajectory.to_html(c.files / "v.html", c.arm, fps=0), viewer.ViewerError,
     ["fps = 0", "frames/s"]),
    ("to_html fps too high", lambda c: c.trajectory.to_html(c.files / "v.html", c.arm, fps=1000),
     viewer.ViewerError, ["fps = 1000", "240"]),
    ("to_html fps string", lambda c: c.trajectory.to_html(c.files / "v.html", c.arm, fps="30"),
     viewer.ViewerError, ["fps", "'30'"]),
    ("to_html too many frames", lambda c: _long_motion().to_html(c.files / "v.html", c.arm, fps=240),
     viewer.ViewerError, ["fps = 240", "24001 frames", "20000"]),
    ("to_html link radius negative", lambda c: c.trajectory.to_html(c.files / "v.html", c.arm, link_radius=-0.1),
     viewer.ViewerError, ["link_radius", "-0.1"]),
    ("to_html suffix", lambda c: c.trajectory.to_html(c.files / "v.png", c.arm), TrajectoryFileError,
     ["v.png", "*.html"]),
    ("to_html scene string", lambda c: c.trajectory.to_html(c.files / "v.html", c.arm, scene="cell.toml"),
     viewer.ViewerError, ["scene = 'cell.toml'", "Scene"]),
    ("to_html urdf for the planar arm", lambda c: c.trajectory.to_html(c.files / "v.html", c.arm,
                                                                        urdf="arm.urdf"),
     viewer.ViewerError, ["urdf = 'arm.urdf'", "planar arm"]),
    ("to_html urdf missing", lambda c: _ur5_motion().to_html(c.files / "v.html", c.ur5, urdf="nowhere.urdf"),
     viewer.ViewerError, ["urdf = 'nowhere.urdf'", "not found"]),
    ("to_html urdf of another robot", lambda c: _ur5_motion().to_html(c.files / "v.html", c.ur5,
                                                                       urdf=str(model_path("panda"))),
     viewer.ViewerError, ["panda", "has no joint 'shoulder_pan_joint'"]),
    ("tool paths page empty", lambda c: viewer.tool_paths_page({}, c.arm), viewer.ViewerError,
     ["trajectories = {}", "non-empty"]),
    ("tool paths page joints differ", lambda c: viewer.tool_paths_page({"dp": c.trajectory}, c.ur5),
     viewer.ViewerError, ["trajectories['dp'] has 2 joints", "6"]),
    ("motion page of a file name", lambda c: viewer.motion_page("motion.csv", c.arm), viewer.ViewerError,
     ["trajectory = 'motion.csv'", "Trajectory"]),
    ("motion page title number", lambda c: viewer.motion_page(c.trajectory, c.arm, title=3), viewer.ViewerError,
     ["title = 3", "str"]),
    # -- issue 20: redundancy resolution of task paths (redundancy slice) --
    ("task path redundancy on a six-joint arm", lambda c: _panda_line(robot=c.ur5, redundancy=_red().NullSpace()),
     CpptpValueError, ["redundancy = NullSpace(", "n_dof 6 = task_dim 6"]),
    ("task path redundancy string", lambda c: _panda_line(redundancy="null"), CpptpValueError,
     ["redundancy", "'null'", "NullSpace()"]),
    ("held joint unknown name", lambda c: _panda_line(redundancy=_red().HeldJoint("elbow", 0.0)), CpptpValueError,
     ["HeldJoint.joint = 'elbow'", "'panda_joint1'"]),
    ("held joint values length", lambda c: _panda_line(redundancy=_red().HeldJoint("panda_joint3", [0.0, 0.1, 0.2])),
     CpptpValueError, ["HeldJoint.values", "(3,)", "(2,)"]),
    ("held joint values nan", lambda c: _panda_line(redundancy=_red().HeldJoint("panda_joint3", NAN)),
     CpptpValueError, ["HeldJoint.values", "nan"]),
    ("null space objective string", lambda c: _red().NullSpace("limits"), CpptpValueError, ["objective", "'limits'"]),
    ("reference posture shape", lambda c: _panda_line(redundancy=_red().NullSpace(_red().ReferencePosture([0.0] * 6))),
     CpptpValueError, ["ReferencePosture.posture", "shape"]),
    ("task variables held joint on a six-joint arm", lambda c: _panda_variables(robot=c.ur5, held="shoulder"),
     CpptpValueError, ["held = 'shoulder'", "one redundant joint", "n_dof 6"]),
    ("task variables held joint unknown", lambda c: _panda_variables(held="elbow"), CpptpValueError,
     ["held = 'elbow'", "ArmAngle", "'panda_joint7'"]),
    ("task variables held joint and redundancy", lambda c: _panda_variables(
        held="panda_joint3", path_options={"redundancy": _red().NullSpace()}), CpptpValueError,
     ["held = 'panda_joint3'", "path_options['redundancy']"]),
    ("task variables held bounds positive lower", lambda c: _panda_variables(
        held="panda_joint3", held_bounds=(0.1, 0.5)), CpptpValueError, ["held_bounds[0]", "0.1", "<= 0"]),
    ("arm angle unknown elbow", lambda c: _panda_line(redundancy=_arm()(0.0, elbow="elbow")), CpptpValueError,
     ["ArmAngle.elbow = 'elbow'", "'panda_joint4'"]),
    ("arm angle zero reference", lambda c: _panda_line(redundancy=_arm()(0.0, reference=(0.0, 0.0, 0.0))),
     CpptpValueError, ["ArmAngle.reference", "nonzero"]),
    ("arm angle values length", lambda c: _panda_line(redundancy=_arm()([0.0, 0.1, 0.2])), CpptpValueError,
     ["ArmAngle.values", "(3,)", "(2,)"]),
    # -- issue 20: [path] via, pinned and space = "waypoints" (cpptp/tasks/path_table.py) ---------
    ("task path points and via", lambda c: _seed_task(path={"points": 4, "via": [[0.0, 0.0]]}), TaskFileError,
     ["task.toml", "path.points = 4", "path.via", "give one"]),
    ("task path pinned without via", lambda c: _seed_task(path={"pinned": [0]}), TaskFileError,
     ["path.pinned = [0]", "needs path.via"]),
    ("task path pinned out of range", lambda c: _seed_task(path={"via": [[0.0, 0.0]], "pinned": [1]}),
     TaskFileError, ["path.pinned[0] = 1", "not a row of path.via", "0 to 0"]),
    ("task path pinned twice", lambda c: _seed_task(path={"via": [[0.0, 0.0], [1.0, 0.0]], "pinned": [1, 1]}),
     TaskFileError, ["path.pinned[1] = 1", "twice"]),
    ("task path pinned string", lambda c: _seed_task(path={"via": [[0.0, 0.0]], "pinned": "all"}), TaskFileError,
     ["path.pinned = 'all'", "list of integers"]),
    ("task path pinned every via", lambda c: __import__("cpptp.tasks").tasks.path_variables(
        _seed_task(path={"via": [[0.0, 0.0]], "pinned": [0]}), c.arm), TaskFileError,
     ["task.toml", "pinned = [1]", "nothing to move"]),
    ("task waypoints without max_deviation", lambda c: _seed_task(path={"space": "waypoints", "via": [[0.0, 0.0]]}),
     TaskFileError, ["task.toml", "path.max_deviation is required"]),
    ("task waypoints max_deviation negative", lambda c: _seed_task(
        path={"space": "waypoints", "max_deviation": -0.1}), TaskFileError, ["path.max_deviation = -0.1", ">= 0"]),
    ("task waypoints with bounds", lambda c: _seed_task(path={"space": "waypoints", "max_deviation": 0.1,
                                                              "lower": -1.0}), TaskFileError,
     ["path.lower = -1.0", "does not apply to path.space = 'waypoints'"]),
    ("task waypoints with points", lambda c: _seed_task(path={"space": "waypoints", "max_deviation": 0.1,
                                                              "points": 4}), TaskFileError,
     ["path.points = 4", "does not apply to path.space = 'waypoints'"]),
    ("task waypoints ptp row", lambda c: _seed_task(path={"space": "waypoints", "max_deviation": 0.1},
                                                    methods={"run": ["dp_initial", "ptp"]}), TaskFileError,
     ["methods.run", "['ptp']", "'waypoints'", "['dp_initial', 'ocp']"]),
    ("task waypoints repeated waypoint", lambda c: __import__("cpptp.tasks").tasks.initial_path(_seed_task(
        path={"space": "waypoints", "max_deviation": 0.1, "via": [[-5.0, -4.0]]}, methods={"run": ["dp_initial"]}),
        c.arm), TaskFileError,
     ["task.toml", "[path]", "waypoints"]),
    ("joint variables pinned end row", lambda c: JointSpaceVariables([START, [-1.0, -2.0], [0.0, -1.0], GOAL],
                                                                     pinned=[3]), CpptpValueError,
     ["pinned[0] = 3", "1 to 2"]),
    ("joint variables pinned float", lambda c: JointSpaceVariables([START, [-1.0, -2.0], [0.0, -1.0], GOAL],
                                                                   pinned=[1.0]), CpptpValueError,
     ["pinned[0] = 1.0", "intermediate row"]),
    ("task variables pinned every pose", lambda c: TaskSpaceVariables(POSES, c.arm, Q_POSE,
                                                                      pinned=list(range(1, len(POSES) - 1))),
     CpptpValueError,
     ["pinned = [1]", "every intermediate pose", "nothing to move"]),
    ("joint variables pinned bounds shape", lambda c: JointSpaceVariables(
        [START, [-1.0, -2.0], [0.0, -1.0], GOAL], lower=-np.ones((2, 2)), pinned=[1]), CpptpValueError,
     ["lower", "shape (1, 2)", "row 2 of points", "got shape (2, 2)"]),
    # -- issue 19, item 5: the OCP around obstacles (scene=, safety_distance=) --
    ("ocp scene planar robot", lambda c: ocp.solve(c.arm, ocp.MinimumTime(START, GOAL), ocp.Collocation(N=10),
                                                   scene=scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))])),
     scene.SceneError, ["robot", "'planar2dof'", "Pinocchio"]),
    ("ocp safety distance negative", lambda c: ocp.solve(
        c.ur5, ocp.MinimumTime(np.zeros(6), np.full(6, 0.1)), ocp.Collocation(N=10),
        scene=scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))]), safety_distance=-0.01),
     CpptpValueError, ["safety_distance", "-0.01"]),
    ("ocp prepare safety distance nan", lambda c: ocp.prepare(
        c.ur5, ocp.MinimumTime(np.zeros(6), np.full(6, 0.1)), ocp.Collocation(N=10),
        scene=scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))]), safety_distance=NAN),
     CpptpValueError, ["safety_distance", "nan"]),
    ("ocp safety distance without scene", lambda c: ocp.solve(c.arm, ocp.MinimumTime(START, GOAL),
                                                              ocp.Collocation(N=10), safety_distance=0.02),
     CpptpValueError, ["safety_distance", "0.02", "scene"]),
    ("ocp scene a list", lambda c: ocp.solve(c.ur5, ocp.MinimumTime(np.zeros(6), np.full(6, 0.1)),
                                             ocp.Collocation(N=10),
                                             scene=[scene.Sphere(radius=0.1, position=(0, 0, 1))]),
     scene.SceneError, ["scene", "Sphere", "cpptp.scene.Scene"]),
    ("ocp multistart scene planar robot", lambda c: ocp.multistart(
        c.arm, ocp.MinimumTime(START, GOAL), ocp.Collocation(N=10), starts=1,
        scene=scene.Scene([scene.Sphere(radius=0.1, position=(0, 0, 1))])),
     scene.SceneError, ["robot", "'planar2dof'", "Pinocchio"]),
    # -- issue 18 leftovers: a batch without the replay, the Parquet copy --
    ("batch replay_dt text", lambda c: batch.run([], replay_dt="fast"), CpptpValueError, ["replay_dt", "'fast'"]),
    ("batch replay_dt nan", lambda c: batch.run([], replay_dt=NAN), CpptpValueError, ["replay_dt", "nan"]),
    # -- figpanels: the motion figure's jerk, torque-rate and tool panels (issue 17, item 5) --
    ("motion_panels tool_limits a dict", lambda c: _plot().motion_panels(c.ur5, tool_limits={"max_speed": 1.0}),
     CpptpValueError, ["tool_limits", "cpptp.cp.ToolLimits"]),
    ("normalised_motion tool_limits a number", lambda c: _plot().normalised_motion(c.trajectory, c.arm,
                                                                                   tool_limits=0.5),
     CpptpValueError, ["tool_limits", "0.5", "cpptp.cp.ToolLimits"]),
    ("normalised_motion period zero", lambda c: _plot().normalised_motion(c.trajectory, c.arm, period=0.0),
     CpptpValueError, ["period", "0"]),
    # ocpjerk: the OCP with the torque as a state (SolverOptions.torque_state, period)
    ("solver torque_state not a bool", lambda c: ocp.SolverOptions(torque_state=1), CpptpValueError,
     ["SolverOptions.torque_state", "1", "True or False"]),
    ("solver period zero", lambda c: ocp.SolverOptions(period=0.0), CpptpValueError,
     ["SolverOptions.period", "0"]),
    ("solver period None", lambda c: ocp.SolverOptions(period=None), CpptpValueError,
     ["SolverOptions.period", "None"]),
    ("sampler torque_rates shape", lambda c: ocp.HeldControlSampler(c.arm, [0.0, 1.0], np.zeros((2, 4)),
                                                                   np.zeros((1, 2)), torque_rates=np.zeros(2)),
     CpptpValueError, ["torque_rates", "(1, 2)", "(2,)"]),
    # -- review: the moving average's sampler (cpptp.cp.FilteredProfileSampler) --
    ("filtered sampler window zero", lambda c: cp.FilteredProfileSampler(
        c.arm, c.trajectory.sampler.path, c.trajectory.sampler, 0.0), CpptpValueError, ["window", "0"]),
    ("filtered sampler window nan", lambda c: cp.FilteredProfileSampler(
        c.arm, c.trajectory.sampler.path, c.trajectory.sampler, NAN), CpptpValueError, ["window", "nan"]),
    ("filtered sampler profile a trajectory", lambda c: cp.FilteredProfileSampler(
        c.arm, c.trajectory.sampler.path, c.trajectory, 0.01), CpptpValueError,
     ["profile", "cpptp.cp.ProfileSampler"]),
    # -- issue 18, review: a kinematic tree built by hand (cpptp.robots.rigid_tree.RigidTree) --
    ("rigid tree parent after its joint", lambda c: _tree(parents=[-1, 1]), CpptpValueError,
     ["parents[1]", "1", "before joint 1"]),
    ("rigid tree parent out of range", lambda c: _tree(parents=[-1, -2]), CpptpValueError, ["parents[1]", "-2"]),
    ("rigid tree parents not integers", lambda c: _tree(parents=[-1, 0.5]), CpptpValueError,
     ["parents", "integers", "0.5"]),
    ("rigid tree placements shape", lambda c: _tree(placements=np.zeros((2, 5))), CpptpValueError,
     ["placements", "(2, 12)", "(2, 5)"]),
    ("rigid tree inertias nan", lambda c: _tree(inertias=np.full((2, 13), NAN)), CpptpValueError,
     ["inertias", "finite", "nan"]),
]


def _plot():
    import matplotlib

    matplotlib.use("Agg")
    import cpptp.plot

    return cpptp.plot


def _red():
    import cpptp.paths.redundancy

    return cpptp.paths.redundancy


_PANDA_Q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])


def _panda_line(robot=None, **kwargs):
    """A 10 cm tool line on the Panda (or on ``robot``, from its pose at its own first joints)."""
    robot = load("panda") if robot is None else robot
    q = _PANDA_Q[:robot.n_dof]
    return TaskPath(robot.pose(q) + np.array([np.zeros(6), [0.1, 0, 0, 0, 0, 0]]), robot, q, **kwargs)


def test_table_is_large_and_ids_unique():
    ids = [case[0] for case in CASES]
    assert len(ids) >= 80
    assert len(set(ids)) == len(ids)


@pytest.mark.parametrize("call, error, texts", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_raises_a_named_error(ctx, call, error, texts):
    with warnings.catch_warnings():
        warnings.simplefilter("error")     # a warning instead of the error would be a silent pass
        with pytest.raises(error) as exc:
            call(ctx)
    message = str(exc.value)
    for text in texts:
        assert text in message, f"{text!r} not in {message!r}"
    assert "np.float64" not in message and "[()]" not in message, message


def test_good_files_still_load(ctx):
    for suffix in ("csv", "json", "npz"):
        back = cpptp.Trajectory.load(ctx.files / f"good.{suffix}")
        np.testing.assert_array_equal(back.tau, ctx.trajectory.tau)


# -- forms that are accepted rather than refused ------------------------------------------


def test_one_obstacle_or_none_is_accepted_as_obstacles(ctx):
    from cpptp.ptp import PtPProblem

    ob = SphereObstacle(center=[0.3, 0.5], radius=0.05)
    one = PtPProblem(ctx.arm, ctx.variables, cp.DPOptions(grid=50), obstacles=ob)
    listed = PtPProblem(ctx.arm, ctx.variables, cp.DPOptions(grid=50), obstacles=[ob])
    assert one.obstacles == (ob,) == listed.obstacles
    assert one.initial.clearance == listed.initial.clearance < math.inf
    assert PtPProblem(ctx.arm, ctx.variables, cp.DPOptions(grid=50), obstacles=None).obstacles == ()


def test_boundary_state_as_a_pair_is_the_flat_state(ctx):
    qd0 = [0.5, -0.25]
    pair = ocp.MinimumTime((START, qd0), GOAL)
    flat = ocp.MinimumTime(START + qd0, GOAL)
    np.testing.assert_array_equal(pair.start, flat.start)
    np.testing.assert_array_equal(pair.terms(ctx.arm).x0, [*START, *qd0])
    np.testing.assert_array_equal(ocp.MinimumTime(np.array([START, qd0]), GOAL).start, flat.start)


def test_final_solve_time_is_the_re_solve_wall_time(ctx):
    res = ptp_solve(ctx.arm, ctx.variables, cp.DPOptions(grid=50), max_evaluations=3, final_grid=100)
    assert res.final_solve_time > 0.0


def _panda_variables(robot=None, **kwargs):
    """TaskSpaceVariables on a 10 cm Panda tool line through three poses (or on ``robot``)."""
    robot = load("panda") if robot is None else robot
    q = _PANDA_Q[:robot.n_dof]
    poses = robot.pose(q) + np.outer([0.0, 0.5, 1.0], [0.1, 0, 0, 0, 0, 0])
    return TaskSpaceVariables(poses, robot, q, **kwargs)


def _arm():
    from cpptp.paths import ArmAngle

    return ArmAngle


def _tree(**changes):
    """A 2-joint RigidTree (a chain, unit z axes) with ``changes`` to its arrays."""
    from cpptp.robots.rigid_tree import RigidTree

    placement = np.r_[np.eye(3).ravel(), 0.0, 0.0, 0.1]
    fields = dict(parents=[-1, 0], placements=np.array([placement, placement]),
                  motion=np.array([[0, 0, 0, 0, 0, 1.0]] * 2), inertias=np.array([[1.0] + [0.0] * 12] * 2),
                  armature=np.zeros(2), gravity=np.array([0.0, 0.0, -9.81]))
    return RigidTree(**{**fields, **changes})
