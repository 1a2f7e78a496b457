"""Point-to-point motions by moving intermediate points of a CP path (seed 002, section 3).

:func:`solve` runs one NLopt search (:mod:`cpptp.ptp.nlopt_search`) over a
:class:`PtPProblem` (:mod:`cpptp.ptp.problem`); :func:`multistart` runs one per
start and returns a :class:`cpptp.MultiStartResult`.  Every result carries a
:class:`cpptp.Status` and NLopt's own code as ``solver_status``.
"""

from __future__ import annotations

from .multistart import MultiStartTiming, StartRun, multistart, start_points
from .nlopt_search import Algorithm
from .problem import Evaluation, PtPProblem, SphereObstacle
from .result import FINAL_GRID, SEARCH_GRID, PtPResult
from .solve import solve
from .task_variables import TaskSpaceVariables, path_frames
from .variables import JointSpaceVariables, PathVariables

__all__ = ["solve", "multistart", "MultiStartTiming", "StartRun", "start_points", "PtPProblem", "Evaluation",
           "PtPResult", "Algorithm", "SphereObstacle", "PathVariables", "JointSpaceVariables", "TaskSpaceVariables",
           "path_frames", "FINAL_GRID", "SEARCH_GRID"]
