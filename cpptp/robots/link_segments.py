"""The segments that sketch a robot's links: from each joint's origin to its children's and to its fixed frames.

Both the capsules the work cell checks a robot without collision geometry
with (:func:`cpptp.scene.links.capsule_geometry`) and the cylinders the 3-D
viewer draws a robot without meshes with are laid along these segments.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["LinkSegments", "link_segments"]

#: Shorter than this, m, a segment has no extent (a frame at the joint's origin).
MIN_LENGTH = 1e-9


@dataclass(frozen=True)
class LinkSegments:
    """The segments of the link a joint carries.

    Attributes
    ----------
    joint : int
        The joint's index in the Pinocchio model (0: the universe, the base).
    frame : int
        The link's body frame (0 where the joint carries none).
    name : str
        The link's name (the joint's where it carries no body frame).
    ends : list of ndarray, shape (3,)
        The far end of each segment in the joint's frame, m (the near end is its origin); none shorter
        than :data:`MIN_LENGTH`, in the model's order (a child joint's origin before the fixed frames).
    """

    joint: int
    frame: int
    name: str
    ends: list[NDArray[np.float64]]


def link_segments(model: Any) -> list[LinkSegments]:
    """One :class:`LinkSegments` per joint of the Pinocchio ``model`` (the universe included), in joint order."""
    import pinocchio

    links = []
    for joint in range(model.njoints):
        ends = [np.array(model.jointPlacements[child].translation) for child in range(1, model.njoints)
                if model.parents[child] == joint]
        body = None
        for frame in model.frames:
            if frame.parentJoint != joint or frame.type == pinocchio.FrameType.JOINT:
                continue
            if body is None and frame.type == pinocchio.FrameType.BODY:
                body = frame
            if frame.type in (pinocchio.FrameType.FIXED_JOINT, pinocchio.FrameType.BODY):
                ends.append(np.array(frame.placement.translation))
        links.append(LinkSegments(joint=joint, frame=model.getFrameId(body.name) if body is not None else 0,
                                  name=body.name if body is not None else model.names[joint],
                                  ends=[end for end in ends if np.linalg.norm(end) > MIN_LENGTH]))
    return links
