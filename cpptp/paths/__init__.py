"""Geometric paths ``q(s)``, ``s ∈ [0, 1]``, in joint space or task space (docs/theory.md section 2).

- :class:`Path`: the interface (``q``, ``dq``, ``ddq``, ``dddq``, ``evaluate``).
- :class:`JointPath`: a B-spline through joint-space points, chordal parameter.
- :class:`WaypointPath`: straight segments between waypoints, corners blended in a tube.
- :class:`TaskPath`: a B-spline through tool poses, joint path by IK continuation
  (a :class:`ContinuationScheme`: :class:`StepByStep`, or mostly :class:`Batched`).
- :func:`inverse_kinematics`: Newton IK on the pose error.
- :class:`Redundancy` (:class:`NullSpace`, :class:`HeldJoint`, :class:`ArmAngle`): ``q(s)`` on an arm with one joint more than
  task dimensions.
"""

from __future__ import annotations

from .arm_angle import ArmAngle
from .base import Path
from .batched_continuation import Batched
from .continuation import ContinuationScheme, StepByStep
from .ik import IKResult, inverse_kinematics, newton_ik
from .joint import JointPath
from .redundancy import HeldJoint, JointLimitDistance, NullSpace, Redundancy, ReferencePosture
from .spline import InterpolatingSpline, chordal_parameters
from .task import TaskPath
from .waypoints import WaypointPath

__all__ = ["Path", "JointPath", "TaskPath", "WaypointPath", "ContinuationScheme", "StepByStep", "Batched",
           "InterpolatingSpline", "chordal_parameters",
           "inverse_kinematics", "newton_ik", "IKResult"]
__all__ += ["Redundancy", "NullSpace", "HeldJoint", "ArmAngle", "JointLimitDistance", "ReferencePosture"]
