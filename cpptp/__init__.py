"""cpptp: time-optimal robot motion along paths, point-to-point by moving
intermediate points, checked against optimal control.

``import cpptp`` stays light: Pinocchio, CasADi and matplotlib are imported
only by the modules that need them.
"""

from __future__ import annotations

from .audit import Audit, LimitCheck
from .errors import CpptpError, CpptpValueError
from .result import MultiStartResult, Optimum, Result, Timing
from .status import Status
from .simulate import SimulationResult, simulate
from .trajectory import Trajectory

__version__ = "0.1.0"

__all__ = ["CpptpError", "CpptpValueError", "Trajectory", "Audit", "LimitCheck",
           "simulate", "SimulationResult", "Result", "Timing", "Status", "MultiStartResult", "Optimum", "__version__"]
