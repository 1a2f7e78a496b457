"""Pickling a multi-start's inputs once, Pinocchio robots included, for any executor."""

from __future__ import annotations

import io
import pickle


def _rebuild_pinocchio_robot(model, tool_frame, limits, friction, name):
    """The :class:`PinocchioRobot` that :class:`_Pickler` took apart."""
    from ..robots.urdf import PinocchioRobot

    return PinocchioRobot(model, tool_frame, limits=limits, friction=friction, name=name)


class _Pickler(pickle.Pickler):
    """Pickles a :class:`PinocchioRobot` by its model and settings (it holds a module and a
    Pinocchio workspace, which do not pickle); everything else as usual."""

    def reducer_override(self, obj):
        """The rebuild recipe of a :class:`PinocchioRobot`; ``NotImplemented`` (pickle as usual) otherwise."""
        from ..robots.urdf import PinocchioRobot

        if type(obj) is PinocchioRobot:
            return _rebuild_pinocchio_robot, (obj.model, obj.tool_frame, obj.limits, obj.friction, obj.name)
        return NotImplemented


def dumps(obj) -> bytes:
    """``pickle.dumps`` that also handles cpptp's Pinocchio robots."""
    buf = io.BytesIO()
    _Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(obj)
    return buf.getvalue()
