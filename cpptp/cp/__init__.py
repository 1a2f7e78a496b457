"""Continuous-path (CP) time optimisation: projection, DP kernels, profiles."""

from __future__ import annotations

from .filtered_sampler import FilteredProfileSampler
from .intervals import LimitEnforcement
from .options import DPOptions
from .projection import PathDynamics, make_grid, project
from .profile import ProfileSampler
from .result import CPResult, CPStatistics
from .solve import solve
from .sections import SectionsResult, solve_sections
from .tool_limits import ToolLimits

__all__ = ["PathDynamics", "project", "make_grid", "solve", "CPResult",
           "CPStatistics", "ProfileSampler", "FilteredProfileSampler", "LimitEnforcement", "DPOptions", "ToolLimits",
           "solve_sections", "SectionsResult"]
