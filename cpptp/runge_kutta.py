"""One explicit Runge–Kutta step, shared by every replay and shooting transcription.

Written with arithmetic only (``+``, ``*``, ``/``), so the same function
serves NumPy arrays (``cpptp.simulate``, the OCP's exact sampler) and CasADi
expressions (the multiple-shooting constraints, the OCP's replay functions):
one copy of the formula, and the numeric and symbolic replays cannot drift
apart.
"""

from __future__ import annotations

#: Slack in counting the steps of length at most ``h`` over a span: a span
#: that is a whole number of steps up to round-off gets no extra tiny step.
STEP_COUNT_SLACK = 1e-9


def rk4_step(f, x, h, u, u_mid=None, u_end=None):
    """The classical fourth-order Runge–Kutta step of ``ẋ = f(x, u)``.

    Parameters
    ----------
    f : callable
        ``f(x, u) -> ẋ``, same type and shape as ``x``.
    x : ndarray or casadi.SX/MX
        State at the step's start, shape ``(2n,)`` for a robot ``(q, q̇)``.
    h : float or casadi expression
        Step length, s.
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
    k1 = f(x, u)
    k2 = f(x + 0.5 * h * k1, u_mid)
    k3 = f(x + 0.5 * h * k2, u_mid)
    k4 = f(x + h * k3, u_end)
    return x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
