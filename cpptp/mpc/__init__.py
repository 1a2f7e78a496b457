"""Nonlinear model predictive control and closed-loop simulation (docs/theory.md section 8, seed 001 sections 4–5).

Importing this package imports CasADi; ``import cpptp`` does not import it.

    >>> import numpy as np
    >>> from cpptp.mpc import NMPC, simulate_closed_loop, RealTimeIteration
    >>> from cpptp.robots import Planar2DoF
    >>> nmpc = NMPC(Planar2DoF(), target=[np.pi / 2, 0.0], solver=RealTimeIteration())   # doctest: +SKIP
    >>> run = simulate_closed_loop(nmpc, Planar2DoF(b1=180, b2=45), [-5, -4], 5.0)       # doctest: +SKIP
    >>> run.status, run.final_error(), run.trajectory.audit(run.plant).ok               # doctest: +SKIP

See docs/mpc.md.
"""

from __future__ import annotations

from .checks import MPCValueError
from .closed_loop import simulate_closed_loop
from .controller import Controller, FeedForward, NMPC
from .result import ClosedLoopResult, StepInfo, ValueDecrease
from .solvers import Ipopt, RealTimeIteration, SQP
from .terminal import LQRTerminal, QuadraticTerminal, TerminalDecreaseCheck, TerminalIngredients, \
    check_terminal_decrease

__all__ = [
    "NMPC", "FeedForward", "StepInfo", "Controller",
    "Ipopt", "SQP", "RealTimeIteration",
    "LQRTerminal", "QuadraticTerminal", "TerminalIngredients", "TerminalDecreaseCheck",
    "check_terminal_decrease",
    "simulate_closed_loop", "ClosedLoopResult", "ValueDecrease",
    "MPCValueError",
]
