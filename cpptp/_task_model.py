"""What a point-to-point task is, and the robot, path variables and OCP pieces it builds.

:mod:`cpptp.tasks` reads tasks from TOML files and re-exports everything here.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path as FsPath

import numpy as np

from .errors import CpptpValueError


class TaskFileError(CpptpValueError):
    """A task file (or mapping) has an unknown key, a wrong type or a bad value."""


class PathSpace(enum.Enum):
    """Where the initial path's points live: joint angles, or tool poses through IK (``path.space``)."""

    JOINT = "joint"
    TASK = "task"


class Method(enum.Enum):
    """The methods a comparison runs, one table row each."""

    DP_STRAIGHT = "dp_straight"            # DP on the initial (straight) path
    PTP = "ptp"                            # PtP from the initial path
    PTP_MULTISTART = "ptp_multistart"      # PtP from the initial path and random starts
    OCP = "ocp"                            # OCP minimum time from its default guess
    OCP_HYBRID = "ocp_hybrid"              # OCP minimum time from the best PtP motion
    PTP_TIME_ENERGY = "ptp_time_energy"    # PtP on eq. 6 with k_E = energy_weight
    OCP_TIME_ENERGY = "ocp_time_energy"    # OCP TimeEnergy(time_weight=1, energy_weight) from that PtP motion


class Transcription(enum.Enum):
    """The OCP transcriptions a task file names (``ocp.transcription``)."""

    COLLOCATION = "collocation"
    HERMITE_SIMPSON = "hermite_simpson"
    MULTIPLE_SHOOTING = "multiple_shooting"


DEFAULT_METHODS = (Method.DP_STRAIGHT, Method.PTP, Method.PTP_MULTISTART, Method.OCP, Method.OCP_HYBRID)

class MPCSolver(enum.Enum):
    """The NMPC solver modes a task file names (``mpc.solver``)."""

    IPOPT = "ipopt"
    SQP = "sqp"
    REAL_TIME_ITERATION = "rti"


#: Defaults of the ``[mpc]`` section: seed 001's horizon, intervals and period.
MPC_DEFAULTS = {"horizon": 1.0, "intervals": 50, "period": 0.02, "duration": 5.0, "noise_std": 0.0,
                "seed": 0, "solver": MPCSolver.REAL_TIME_ITERATION, "plant": {}, "speed_margin": 0.0}


@dataclass(frozen=True, eq=False)
class Task:
    """A point-to-point task (:mod:`cpptp.tasks` describes the file format).

    Attributes
    ----------
    name, description : str
    source : str
        File it came from (or ``"<mapping>"``).
    robot_name : str or None
        A name for :func:`cpptp.robots.load`; or ``urdf`` a file path.
    urdf : pathlib.Path or None
    tool_frame : str or None
    robot_options : dict
        Keyword arguments of ``load`` / ``from_urdf`` (``friction = "none"``: no friction).
    start, goal : dict
        ``{"q": ...}`` or ``{"pose": ..., "q_guess": ...}`` as in the file (lists).
    space : PathSpace
    points : int
        Points of the straight initial path, ends included (if ``via`` is not given).
    via : ndarray or None
        Explicit intermediate points (joint vectors or poses), shape (m−1, dim).
    bounds : dict
        ``lower``/``upper`` (joint, rad) or ``normal``/``binormal``/``angles`` (task, m and rad).
    path_options : dict
        Extra keyword arguments of ``TaskPath``.
    grid, final_grid : int
    levels : int or None
    max_evaluations, starts, seed : int
    relative_tolerance : float
    transcription : Transcription
    ocp_intervals : int
    ocp_settings : dict
        ``degree``, ``scheme``, ``integrator``, ``effort`` where given.
    ocp_options : dict
        Keyword arguments of ``cpptp.ocp.SolverOptions``.
    methods : tuple of Method
    energy_weight : float or None
        ``k_E`` of the time–energy rows.
    mpc : dict
        The closed-loop settings of ``cpptp mpc``: ``horizon``, ``period``,
        ``duration`` (s), ``intervals``, ``noise_std`` (rad, rad/s), ``seed``,
        ``solver`` (:class:`MPCSolver`), ``speed_margin`` (share of the speed
        limits the controller keeps free, see :class:`cpptp.mpc.NMPC`) and ``plant`` (keyword arguments of the
        plant's ``load``, e.g. ``{b1 = 180, b2 = 45}``: model error).
    """

    name: str
    description: str
    source: str
    robot_name: str | None
    urdf: FsPath | None
    tool_frame: str | None
    robot_options: dict
    start: dict
    goal: dict
    space: PathSpace
    points: int
    via: np.ndarray | None
    bounds: dict
    path_options: dict
    grid: int
    final_grid: int
    levels: int | None
    max_evaluations: int
    relative_tolerance: float
    starts: int
    seed: int
    transcription: Transcription
    ocp_intervals: int
    ocp_settings: dict = field(default_factory=dict)
    ocp_options: dict = field(default_factory=dict)
    methods: tuple = DEFAULT_METHODS
    energy_weight: float | None = None
    mpc: dict = field(default_factory=lambda: dict(MPC_DEFAULTS))

    # -- building the pieces -------------------------------------------------------
    def build_robot(self):
        """The robot, from ``robot.name`` or ``robot.urdf`` with ``robot.options``."""
        from .robots import from_urdf, load

        opts = dict(self.robot_options)
        if opts.get("friction") == "none":
            opts["friction"] = None
        try:
            if self.urdf is not None:
                return from_urdf(self.urdf, self.tool_frame, **opts)
            if self.tool_frame is not None:
                opts["tool_frame"] = self.tool_frame
            return load(self.robot_name, **opts)
        except CpptpValueError as exc:
            raise TaskFileError(f"{self.source}: [robot] {exc}") from exc

    def build_plant(self):
        """The robot the closed loop of ``cpptp mpc`` runs on: the task's robot with the
        ``[mpc.plant]`` overrides (model error), or the task's robot itself without them."""
        import dataclasses

        if not self.mpc.get("plant"):
            return self.build_robot()
        options = dict(self.robot_options, **self.mpc["plant"])
        try:
            return dataclasses.replace(self, robot_options=options).build_robot()
        except TaskFileError as exc:
            raise TaskFileError(f"{exc} (with mpc.plant = {self.mpc['plant']!r})") from exc

    def _config(self, robot, which: str) -> np.ndarray:
        """Joint angles of the ``start`` or ``goal`` (``which``), rad: as given, or by IK from the pose."""
        from .paths import inverse_kinematics

        spec = self.start if which == "start" else self.goal
        try:
            if "q" in spec:
                return robot.check_state(f"{which}.q", spec["q"])
            return inverse_kinematics(robot, spec["pose"], spec["q_guess"])
        except CpptpValueError as exc:
            raise TaskFileError(f"{self.source}: {which}: {exc}") from exc

    def start_q(self, robot) -> np.ndarray:
        """Joint angles at the start, rad (by IK from ``q_guess`` if given as a pose)."""
        return self._config(robot, "start")

    def goal_q(self, robot) -> np.ndarray:
        """Joint angles at the goal, rad.  For a task-space path the motion ends where the
        IK continuation of the path ends, which may be another IK solution of the same pose:
        :func:`cpptp.compare.compare` gives the OCP the path's end instead."""
        return self._config(robot, "goal")

    def _pose(self, robot, which: str) -> np.ndarray:
        """Tool pose of the ``start`` or ``goal`` (``which``): as given, or by forward kinematics."""
        spec = self.start if which == "start" else self.goal
        if "pose" in spec:
            return np.array(spec["pose"], dtype=float)
        return robot.pose(self._config(robot, which))

    def variables(self, robot):
        """The :class:`cpptp.ptp.PathVariables` of the initial path."""
        from .ptp import JointSpaceVariables, TaskSpaceVariables

        try:
            if self.space is PathSpace.JOINT:
                a, b = self.start_q(robot), self.goal_q(robot)
                pts = _line(a, b, self.points, self.via)
                # bounds the file leaves out take JointSpaceVariables' own defaults
                bounds = {k: v for k, v in self.bounds.items() if k in ("lower", "upper")}
                return JointSpaceVariables(pts, **bounds)
            a, b = self._pose(robot, "start"), self._pose(robot, "goal")
            poses = _line(a, b, self.points, self.via)
            kwargs = {k: tuple(v) for k, v in self.bounds.items() if k in ("normal", "binormal", "angles")}
            return TaskSpaceVariables(poses, robot, self.start_q(robot), path_options=self.path_options, **kwargs)
        except TaskFileError:
            raise
        except CpptpValueError as exc:
            raise TaskFileError(f"{self.source}: [path] {exc}") from exc

    def ocp_method(self):
        """The ``cpptp.ocp`` transcription object."""
        from . import ocp

        s = self.ocp_settings
        try:
            if self.transcription is Transcription.COLLOCATION:
                kw = {k: s[k] for k in ("degree", "scheme") if k in s}
                return ocp.Collocation(self.ocp_intervals, **kw)
            if self.transcription is Transcription.HERMITE_SIMPSON:
                return ocp.HermiteSimpson(self.ocp_intervals)
            kw = {"integrator": s["integrator"]} if "integrator" in s else {}
            return ocp.MultipleShooting(self.ocp_intervals, **kw)
        except CpptpValueError as exc:
            raise TaskFileError(f"{self.source}: [ocp] {exc}") from exc

    def ocp_solver_options(self):
        """The ``cpptp.ocp.SolverOptions`` of ``ocp.options``."""
        from . import ocp

        try:
            return ocp.SolverOptions(**self.ocp_options)
        except (CpptpValueError, TypeError) as exc:
            raise TaskFileError(f"{self.source}: ocp.options = {self.ocp_options!r}: {exc}") from exc


def _line(a, b, points, via):
    """The initial path's points from ``a`` to ``b``: through ``via``, or ``points`` evenly on the line."""
    if via is not None:
        return np.vstack([a, via, b])
    return np.array([a + (b - a) * f for f in np.linspace(0.0, 1.0, points)])
