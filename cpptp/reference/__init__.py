"""Independent references for the DP of :mod:`cpptp.cp` (test extra).

- :func:`toppra_solve` (:mod:`cpptp.reference.toppra`): toppra's time-optimal
  parameterization on the same grid, with its constraints built from the robot.
- :func:`convex_solve` (:mod:`cpptp.reference.convex`): the DP's own
  discretised time–energy problem solved exactly as a convex programme
  (cvxpy and Clarabel).

Both answer in the result protocol of :mod:`cpptp.result`, with a
:class:`cpptp.Status` and the solver's own code as ``solver_status``.
``import cpptp.reference`` does not import toppra or cvxpy: each solve does.
"""

from __future__ import annotations

from .convex import ConvexResult, convex_solve, limit_violation, profile_cost
from .toppra import Scheme, ToppraResult, toppra_constraints, toppra_solve

__all__ = ["toppra_solve", "ToppraResult", "Scheme", "toppra_constraints",
           "convex_solve", "ConvexResult", "profile_cost", "limit_violation"]
