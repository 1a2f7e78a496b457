"""The task record, :class:`Task`, and the names its fields take their values from.

:mod:`cpptp.tasks.reader` reads a :class:`Task` from a TOML file;
:mod:`cpptp.tasks.build` makes the robot, the path variables and the OCP
pieces a task names.  A :class:`Task` is plain data: it builds nothing.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import CpptpValueError
from ..keywords import checked_keywords

if TYPE_CHECKING:
    from ..scene import Scene


class TaskFileError(CpptpValueError):
    """A task file (or mapping) has an unknown key, a wrong type or a bad value."""


class PathSpace(enum.Enum):
    """Where the initial path's points live (``path.space``): joint angles, tool poses through IK, or a waypoint list."""

    JOINT = "joint"
    TASK = "task"
    #: A planner's waypoint list timed as given (:class:`cpptp.paths.WaypointPath`).
    WAYPOINTS = "waypoints"


class ComparisonMethod(enum.Enum):
    """The methods :func:`cpptp.compare.compare` runs on a task, one table row each (``methods.run``)."""

    DP_INITIAL = "dp_initial"              # DP on the initial path (straight, or through path.via)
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


#: The methods a task file without ``methods.run`` names.
DEFAULT_METHODS: tuple[ComparisonMethod, ...] = (
    ComparisonMethod.DP_INITIAL, ComparisonMethod.PTP, ComparisonMethod.PTP_MULTISTART, ComparisonMethod.OCP,
    ComparisonMethod.OCP_HYBRID)


class MPCSolver(enum.Enum):
    """The NMPC solver modes a task file names (``mpc.solver``)."""

    IPOPT = "ipopt"
    SQP = "sqp"
    REAL_TIME_ITERATION = "rti"


#: Defaults of the ``[mpc]`` section: seed 001's horizon, intervals and period.
MPC_DEFAULTS: dict[str, Any] = {"horizon": 1.0, "intervals": 50, "period": 0.02, "duration": 5.0, "noise_std": 0.0,
                "seed": 0, "solver": MPCSolver.REAL_TIME_ITERATION, "plant": {}, "speed_margin": 0.0}


@checked_keywords
@dataclass(frozen=True, eq=False)
class Task:
    """A point-to-point task as its file gives it (:mod:`cpptp.tasks` describes the file format).

    The functions of :mod:`cpptp.tasks.build` make what it names
    (:func:`~cpptp.tasks.build.build_robot`,
    :func:`~cpptp.tasks.build.path_variables`, ...).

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
        Keyword arguments of ``load`` / ``from_urdf`` (``friction = "none"``: no
        friction, ``rotor_inertia = "none"``: no rotor inertia).
    start, goal : dict
        ``{"q": ...}`` or ``{"pose": ..., "q_guess": ...}`` as in the file (lists).
    space : PathSpace
    points : int
        Points of the straight initial path, ends included (if ``via`` is not given).
    via : ndarray or None
        Explicit intermediate points (joint vectors or poses), shape (m−1, dim);
        with ``space`` WAYPOINTS the waypoints between start and goal.
    pinned : tuple of int
        Rows of ``via`` (0-based) that the path passes as given: the PtP
        search does not move them; a waypoint path stops there.
    max_deviation : float or None
        With ``space`` WAYPOINTS: the tube around the polyline the corner
        blends keep in, rad (0: stop at every waypoint).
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
    methods : tuple of ComparisonMethod
    energy_weight : float or None
        ``k_E`` of the time–energy rows.
    mpc : dict
        The closed-loop settings of ``cpptp mpc``: ``horizon``, ``period``,
        ``duration`` (s), ``intervals``, ``noise_std`` (rad, rad/s), ``seed``,
        ``solver`` (:class:`MPCSolver`), ``speed_margin`` (share of the speed
        limits the controller keeps free, see :class:`cpptp.mpc.NMPC`) and ``plant`` (keyword arguments of the
        plant's ``load``, e.g. ``{b1 = 180, b2 = 45}``: model error).
    tool_limits : dict
        ``[limits.tool]`` as given: ``frame`` (str), ``max_speed`` (m/s),
        ``max_acceleration`` (m/s²), ``max_angular_speed`` (rad/s); empty: no
        tool limit (:func:`cpptp.tasks.build.tool_limits` makes the
        :class:`cpptp.cp.ToolLimits`).
    scene : cpptp.scene.Scene or None
        The work cell of ``[[obstacles]]`` and ``[scene]`` (None: no obstacle
        and no self-collision check; :mod:`cpptp.tasks.scene_tables`).  Its
        mesh and SRDF files are resolved from the task file's folder.
    safety_distance : float
        ``scene.safety_distance``, m: how far every link keeps from every
        obstacle (0 without a scene).
    """

    name: str
    description: str
    source: str
    robot_name: str | None
    urdf: FsPath | None
    tool_frame: str | None
    robot_options: dict[str, Any]
    start: dict[str, list[float]]
    goal: dict[str, list[float]]
    space: PathSpace
    points: int
    via: NDArray[np.float64] | None
    bounds: dict[str, Any]
    path_options: dict[str, Any]
    grid: int
    final_grid: int
    levels: int | None
    max_evaluations: int
    relative_tolerance: float
    starts: int
    seed: int
    transcription: Transcription
    ocp_intervals: int
    ocp_settings: dict[str, Any] = field(default_factory=dict)
    ocp_options: dict[str, Any] = field(default_factory=dict)
    methods: tuple[ComparisonMethod, ...] = DEFAULT_METHODS
    energy_weight: float | None = None
    mpc: dict[str, Any] = field(default_factory=lambda: dict(MPC_DEFAULTS))
    tool_limits: dict[str, Any] = field(default_factory=dict)
    scene: Scene | None = None
    safety_distance: float = 0.0
    pinned: tuple[int, ...] = ()
    max_deviation: float | None = None
