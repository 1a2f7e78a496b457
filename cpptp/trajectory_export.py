"""What a :class:`~cpptp.Trajectory` writes and reads: CSV, JSON (cpptp's or ROS's), NPZ and a 3-D page.

:class:`TrajectoryFiles` holds the methods; :class:`cpptp.Trajectory`
inherits them, so that ``trajectory.to_csv(path)`` and
``Trajectory.load(path)`` stay where a user looks for them while the
record itself (its samples, resampling, metrics and audit) stays in
:mod:`cpptp.trajectory`.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, TypeVar, cast

import numpy as np
from numpy.typing import NDArray

from . import trajectory_files as files
from . import validation as check
from .errors import CpptpValueError, TrajectoryFileError
from .trajectory_formats import KEYS, UNITS, Metadata, TrajectoryFormat, joint_trajectory
from .viewer import DEFAULT_FPS, DEFAULT_LINK_RADIUS

if TYPE_CHECKING:
    from collections.abc import Sequence

    from .robots.base import Robot
    from .scene import Scene
    from .trajectory import Trajectory
    from .trajectory_files import FilePath

__all__ = ["TrajectoryFiles"]

_T = TypeVar("_T", bound="TrajectoryFiles")


class TrajectoryFiles:
    """The file methods of :class:`cpptp.Trajectory` (a base of it; it holds no data of its own)."""

    # the fields and properties of Trajectory these methods read
    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    tau: NDArray[np.float64]
    source: str
    joint_names: tuple[str, ...] | None
    robot_name: str | None

    @property
    def period(self) -> float | None:
        raise NotImplementedError

    def _facts(self) -> Metadata:
        return Metadata(self.source, self.joint_names, self.robot_name, self.period)

    def to_csv(self, path: FilePath) -> None:
        """Write the samples as CSV, exact round trip (source, names and period included).

        Line 1 is the header ``t[s],q_<joint>[rad]..,qd_<joint>[rad/s]..,qdd_<joint>[rad/s^2]..,
        tau_<joint>[Nm]..`` (``q0[rad]`` .. without joint names), then one row per
        sample with 17 digits, then comment lines ``# source = "<source>"``,
        ``# robot = "<name>"`` and ``# period = <s>`` (JSON values, the last two
        where known; pass ``comment="#"`` to pandas or NumPy readers).
        The name must end in ``.csv`` (what :meth:`load` reads as CSV).
        """
        data = np.column_stack([self.t, self.q, self.qd, self.qdd, self.tau])
        files.write_csv(path, self._facts(), data)

    def to_html(self, path: FilePath, robot: Robot, scene: Scene | None = None, *,
                urdf: FilePath | None = None, package_dirs: Sequence[str] | None = None, fps: float = DEFAULT_FPS,
                link_radius: float = DEFAULT_LINK_RADIUS, title: str | None = None) -> None:
        """Write a 3-D view of the motion: one self-contained HTML page that opens offline in a browser.

        The robot moving along the motion, ``scene``'s obstacles, the tool
        path, and play, pause and scrub controls; the arguments are those of
        :func:`cpptp.viewer.motion_page`, which makes the page.  The name must
        end in ``.html``; the file is written whole or not at all.

        Raises
        ------
        cpptp.viewer.ViewerError
            A bad argument (fps, a robot that did not make the motion, a URDF
            without meshes, ...), before anything is drawn.
        cpptp.errors.TrajectoryFileError
            The name does not end in ``.html``, or the file cannot be written.
        """
        from .file_writes import atomic_write
        from .viewer import motion_page    # the layer below: meshcat, Pinocchio and coal only from here on

        name = check.file_path("path", path, error=TrajectoryFileError)
        if not name.lower().endswith(".html"):
            raise TrajectoryFileError(f"path {name!r}: to_html writes an HTML page; name it *.html")
        page = motion_page(cast("Trajectory", self), robot, scene, urdf=urdf, package_dirs=package_dirs, fps=fps,
                           link_radius=link_radius, title=title)
        atomic_write(name, lambda f: f.write(page.encode("utf-8")))

    def to_joint_trajectory(self) -> dict[str, Any]:
        """The fields of a ROS 2 ``trajectory_msgs/msg/JointTrajectory``, as plain dicts and lists.

        ``{"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": [...], "points": [{"positions", "velocities",
        "accelerations", "effort", "time_from_start": {"sec", "nanosec"}}, ...]}``,
        one point per sample (rad, rad/s, rad/s², Nm; times to the nearest
        nanosecond).  The header is left to the user (a stamp of 0: start at
        once).  ``rosidl_runtime_py.set_message_fields(msg, fields)`` fills a
        message from it; sample a controller's period first (:meth:`resample`).

        Raises
        ------
        cpptp.errors.CpptpValueError
            A trajectory without joint names (a ROS controller matches joints
            by name): ``dataclasses.replace(tr, joint_names=robot.joint_names)``.
        """
        if self.joint_names is None:
            raise CpptpValueError("joint_names is None: a ROS JointTrajectory names its joints; set them with "
                                  "dataclasses.replace(trajectory, joint_names=robot.joint_names)")
        return joint_trajectory(self.joint_names, self.t, self.q, self.qd, self.qdd, self.tau)

    def to_json(self, path: FilePath, format: TrajectoryFormat | str = TrajectoryFormat.JSON) -> None:
        """Write the samples as JSON (lists of floats, full precision); the name must end in ``.json``.

        ``format``: ``TrajectoryFormat.JSON`` (``"json"``) writes cpptp's layout
        (``t, q, qd, qdd, tau``, ``source``, ``joint_names``, ``robot``,
        ``period``, ``units``); ``TrajectoryFormat.ROS`` (``"ros"``) the
        fields of :meth:`to_joint_trajectory`.  :meth:`load` reads both.
        """
        layout = check.member("format", format, TrajectoryFormat, by_value=True)
        if layout is TrajectoryFormat.ROS:
            files.write_json(path, self.to_joint_trajectory())
            return
        if layout is not TrajectoryFormat.JSON:
            raise CpptpValueError(f"format = {layout} is not a JSON layout: use TrajectoryFormat.JSON or "
                                  f"TrajectoryFormat.ROS (to_{layout.value} writes {layout.value.upper()})")
        files.write_json(path, {"source": self.source, "robot": self.robot_name,
                                "joint_names": None if self.joint_names is None else list(self.joint_names),
                                "period": self.period, "units": dict(UNITS), "t": self.t.tolist(),
                                "q": self.q.tolist(), "qd": self.qd.tolist(), "qdd": self.qdd.tolist(),
                                "tau": self.tau.tolist()})

    def to_npz(self, path: FilePath) -> None:
        """Write the samples as a NumPy ``.npz`` archive; the name must end in ``.npz``.

        Arrays ``t, q, qd, qdd, tau``, and ``source``, ``units`` (one per array,
        in that order), ``joint_names``, ``robot`` and ``period`` (the last three
        where known).
        """
        arrays: dict[str, Any] = {"t": self.t, "q": self.q, "qd": self.qd, "qdd": self.qdd, "tau": self.tau,
                                  "source": np.array(self.source), "units": np.array([UNITS[k] for k in KEYS])}
        if self.joint_names is not None:
            arrays["joint_names"] = np.array(self.joint_names)
        if self.robot_name is not None:
            arrays["robot"] = np.array(self.robot_name)
        if self.period is not None:
            arrays["period"] = np.array(self.period)
        files.write_npz(path, arrays)

    def write(self, path: FilePath, format: TrajectoryFormat | str) -> None:
        """Write the samples in ``format`` (a :class:`TrajectoryFormat` or its value, ``"csv"`` ...)."""
        layout = check.member("format", format, TrajectoryFormat, by_value=True)
        if layout is TrajectoryFormat.CSV:
            self.to_csv(path)
        elif layout is TrajectoryFormat.NPZ:
            self.to_npz(path)
        else:
            self.to_json(path, layout)

    @classmethod
    def load(cls: type[_T], path: FilePath) -> _T:
        """Read a trajectory written by ``to_csv``, ``to_json`` (either layout) or ``to_npz`` (by suffix).

        Joint names, robot name and source come back as written; files
        written before cpptp wrote them (header ``t,q0,...``) load without.
        A ROS JointTrajectory loads with source ``"ros"``; it must give
        positions, velocities, accelerations and effort at every point.

        Raises
        ------
        cpptp.errors.TrajectoryFileError
            The file is missing, truncated, corrupted or not in the layout
            written by cpptp; the message names the file and what is wrong.
        """
        name = check.file_path("path", path, error=TrajectoryFileError)
        read = files.reader(name)
        if not os.path.isfile(name):
            raise TrajectoryFileError(f"trajectory file {name!r} not found")
        try:
            arrays, facts = read(name)
            t, q, qd, qdd, tau = arrays
            return cls(t, q, qd, qdd, tau, source=facts.source, joint_names=facts.joint_names,  # type: ignore[call-arg]
                       robot_name=facts.robot_name)
        except TrajectoryFileError:
            raise
        except CpptpValueError as exc:
            raise TrajectoryFileError(f"trajectory file {name!r}: {exc}") from None
        except files.READ_ERRORS as exc:
            raise TrajectoryFileError(
                f"trajectory file {name!r} is truncated or corrupted: {type(exc).__name__}: {exc}") from None
