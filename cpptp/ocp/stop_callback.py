"""IPOPT's iteration callback that ends a solve once Ctrl-C was pressed (see :mod:`cpptp.interrupts`).

CasADi calls it after every IPOPT iteration; a non-zero return ends the
solve with ``User_Requested_Stop``.  It takes none of the iterate (every
input is empty), so an iteration costs one Python call more and no copy.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca

from ..interrupts import interrupt_requested

__all__ = ["StopOnInterrupt", "with_stop_callback"]


class StopOnInterrupt(ca.Callback):
    """The callback: 1 (stop) where SIGINT arrived under :func:`cpptp.interrupts.stop_on_interrupt`, else 0."""

    def __init__(self) -> None:
        ca.Callback.__init__(self)
        self.construct("stop_on_interrupt", {})

    def get_n_in(self) -> int:
        return int(ca.nlpsol_n_out())

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return str(ca.nlpsol_out(i))

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity(0, 0)

    def eval(self, arg: Sequence[ca.DM]) -> list[int]:
        return [1 if interrupt_requested() else 0]


#: One callback serves every solver object: it holds no state.
_CALLBACK: StopOnInterrupt | None = None


def with_stop_callback(options: dict[str, Any]) -> dict[str, Any]:
    """``options`` for ``ca.nlpsol`` with the stop callback as ``iteration_callback`` (a copy)."""
    global _CALLBACK
    if _CALLBACK is None:
        _CALLBACK = StopOnInterrupt()
    return {**options, "iteration_callback": _CALLBACK}
