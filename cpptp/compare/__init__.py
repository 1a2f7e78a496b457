"""Point-to-point against optimal control, measured the same way (seed 002, Table II).

:func:`compare` runs a :class:`cpptp.tasks.Task` through the methods it names
(:class:`cpptp.tasks.ComparisonMethod`: straight-path DP, PtP single and
multi-start, OCP minimum time from its default guess and from the PtP
motion, and the time–energy variants) and returns a :class:`Comparison`, one
:class:`ComparisonRow` per method.  A row holds the method's result and its
figures in the result protocol's names (``status``, ``duration``, ``cost``,
``timing``, ...), and for a DP or PtP row the :class:`PathRecord` that
rebuilds its path.  Every other figure of a row is measured on the method's
:class:`cpptp.Trajectory` by the same code (:mod:`cpptp.compare.measure`):
energy (docs/theory.md eq. 8) and control energy at 1 ms, the limit audit at
1 ms, and the open-loop replay of its torques through the robot
(:func:`cpptp.simulate`).  A method that fails is a row with its status and
message, never an exception.

The package: :mod:`~cpptp.compare.runner` (:func:`compare`),
:mod:`~cpptp.compare.measure` (what is measured on a motion),
:mod:`~cpptp.compare.table` (the rows and their Markdown, CSV and JSON) and
:mod:`~cpptp.compare.path_record` (the path of a row).
"""

from __future__ import annotations

from .measure import AUDIT_DT, REPLAY_DT, REPLAY_DT_FLOOR, Measurements, measure, replay
from .path_record import PathRecord
from .runner import compare
from .table import COLUMNS, Comparison, ComparisonRow

__all__ = ["compare", "Comparison", "ComparisonRow", "COLUMNS", "PathRecord", "Measurements", "measure", "replay",
           "AUDIT_DT", "REPLAY_DT", "REPLAY_DT_FLOOR"]
