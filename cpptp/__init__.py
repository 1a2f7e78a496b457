"""cpptp: fast, physically exact robot motion.

cpptp does four jobs, one subpackage each, on the same robots and paths:

1. **Along a path** (:mod:`cpptp.cp`): ``cp.solve(robot, path, cp.DPOptions())``
   gives the time-optimal (or time–energy) motion along a fixed path, by a
   dynamic programme on ``(s, ṡ²)`` under torque (with friction), speed and
   acceleration limits, held between the grid points too.  Returns a
   ``CPResult``.
2. **Point to point** (:mod:`cpptp.ptp`): ``ptp.solve(robot, variables)``
   moves a path's intermediate points (NLopt) to shorten the motion between
   two configurations.  Returns a ``PtPResult``; ``ptp.multistart`` restarts
   the search from several starts and returns a :class:`MultiStartResult`.
3. **Optimal control** (:mod:`cpptp.ocp`): ``ocp.solve(robot, problem,
   method)`` solves minimum time, energy or quadratic problems by direct
   transcription (CasADi + IPOPT).  Returns an ``OCPResult``.
4. **Closed loop** (:mod:`cpptp.mpc`): ``mpc.simulate_closed_loop(controller,
   plant, x0, duration)`` runs an NMPC against a plant with model error and
   measurement noise.  Returns a ``ClosedLoopResult``.

The robots are in :mod:`cpptp.robots` (``Planar2DoF()``, ``load("ur5")``,
``from_urdf(file)``), the paths in :mod:`cpptp.paths` (``JointPath``,
``TaskPath``).  Every result has ``status`` (a :class:`Status`), ``ok``,
``message``, ``duration`` (s), ``cost``, ``timing`` (a :class:`Timing`) and
``trajectory`` (a :class:`Trajectory`, which :meth:`Trajectory.audit` checks
against every limit at a fine time step and :func:`simulate` replays through
the forward dynamics).  :mod:`cpptp.compare` runs the jobs side by side on a
task file (:mod:`cpptp.tasks`), as the ``cpptp`` command does.

A first motion::

    import math
    from cpptp.cp import DPOptions, solve
    from cpptp.paths import JointPath
    from cpptp.robots import Planar2DoF

    arm = Planar2DoF()
    res = solve(arm, JointPath([[-5.0, -4.0], [math.pi / 2, 0.0]]), DPOptions(grid=1000))
    print(res.status, f"{res.duration:.5f} s")       # Status.OK 2.23586 s
    print(res.trajectory.audit(arm, dt=1e-3).ok)      # True

``import cpptp`` stays light: the subpackages load on first use
(``cpptp.cp`` loads Numba; ``cpptp.ocp`` CasADi; Pinocchio and matplotlib
load only where a URDF robot or a figure needs them).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .audit import Audit, LimitCheck
from .errors import CpptpError, CpptpValueError
from .result import MultiStartResult, Optimum, Result, Timing
from .simulate import SimulationResult, simulate
from .status import Status
from .trajectory import Trajectory
from .trajectory_formats import TrajectoryFormat

if TYPE_CHECKING:
    from . import compare, cp, mpc, ocp, paths, plot, ptp, reference, robots, tasks

__version__ = "0.1.0"

#: The subpackages ``cpptp.<name>`` reaches without an import of its own (loaded on first use).
_SUBPACKAGES = ("robots", "paths", "cp", "ptp", "ocp", "mpc", "reference", "tasks", "compare", "plot")

__all__ = ["CpptpError", "CpptpValueError", "Trajectory", "TrajectoryFormat", "Audit", "LimitCheck", "simulate", "SimulationResult",
           "Result", "Timing", "Status", "MultiStartResult", "Optimum", "__version__", *_SUBPACKAGES]


def __getattr__(name: str) -> Any:
    """``cpptp.cp`` and the other subpackages, imported when first named (``import cpptp`` stays light)."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'cpptp' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_SUBPACKAGES))
