"""One explicit Runge–Kutta step, shared by every replay and shooting transcription.

Written with arithmetic only (``+``, ``*``, ``/``), so the same function
serves NumPy arrays (``cpptp.simulate``, the OCP's exact sampler) and CasADi
expressions (the multiple-shooting constraints, the OCP's replay functions):
one copy of the formula, and the numeric and symbolic replays cannot drift
apart.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

#: A state: an ndarray, or a CasADi SX or MX expression (whatever supports ``+`` and ``*``).
X = TypeVar("X")
#: An input of the same kind.
U = TypeVar("U")

#: Slack in counting the steps of length at most ``h`` over a span: a span
#: that is a whole number of steps up to round-off gets no extra tiny step.
STEP_COUNT_SLACK = 1e-9


def rk4_step(f: Callable[[X, U], X], x: X, h: Any, u: U, u_mid: U | None = None, u_end: U | None = None) -> X:
    """The classical fourth-order Runge–Kutta step of ``ẋ = f(x, u)``.

    Parameters
    ----------
    f : callable
        ``f(x, u) -> ẋ``, same type and shape as ``x``.
    x : ndarray or casadi.SX/MX
        State at the step's start, shape ``(2n,)`` for a robot ``(q, q̇)``.
    h : float, ndarray or casadi expression
        Step length, s (an array broadcast against ``x``: one per row).
    u : ndarray or casadi expression
        Input at the step's start, shape ``(n,)`` (Nm for a torque).
    u_mid, u_end : optional
        Input at the step's midpoint (stages 2 and 3) and end (stage 4);
        default ``u`` (an input held over the step).

    Returns
    -------
    Same type as ``x``: the state after ``h``.
    """
    u_mid = u if u_mid is None else u_mid
    u_end = u if u_end is None else u_end
    # the arithmetic is duck-typed over NumPy and CasADi, which no single static type covers
    xs: Any = x
    k1: Any = f(x, u)
    k2: Any = f(xs + 0.5 * h * k1, u_mid)
    k3: Any = f(xs + 0.5 * h * k2, u_mid)
    k4: Any = f(xs + h * k3, u_end)
    return xs + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
