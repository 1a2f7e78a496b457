"""The one outcome vocabulary of every cpptp result: :class:`Status`.

Every solver result (``cp``, ``ptp`` and its multi-start, ``ocp`` and its
multi-start, ``mpc``, :func:`cpptp.simulate`, the references of
:mod:`cpptp.reference`) carries ``status``, a member of :class:`Status`, and
``solver_status``, the underlying solver's own code in its own words
(IPOPT's return status, NLopt's return code, toppra's return code, the convex
solver's status; ``""`` where cpptp's own algorithm ran).  ``status.ok`` says
whether the result holds a motion that keeps every limit; ``message`` says in
words what happened, and for a failure where (``s``, grid point, joint,
interval) and why.
"""

from __future__ import annotations

import enum

__all__ = ["Status"]


class Status(enum.Enum):
    """Outcome of a solve, shared by every solver.

    Success (``ok`` is True): :attr:`OK`, :attr:`ACCEPTABLE`,
    :attr:`MAX_EVALUATIONS`.  Every other member is a named failure.
    """

    #: Solved: the solver converged to its tolerance and the motion keeps every limit.
    OK = "ok"
    #: Converged to the solver's looser (acceptable) tolerance only; the motion keeps every limit.
    ACCEPTABLE = "acceptable"
    #: A search stopped at its evaluation budget with its best motion so far, which keeps
    #: every limit (PtP: every evaluated path is a feasible motion).
    MAX_EVALUATIONS = "max_evaluations"

    #: No admissible motion along the path, or the constraints are (locally) infeasible;
    #: ``message`` says where.
    INFEASIBLE = "infeasible"
    #: The start state admits no motion (the path's first grid point cannot be left).
    INFEASIBLE_START = "infeasible_start"
    #: The goal state cannot be reached (the path's last grid point at the end speed).
    INFEASIBLE_END = "infeasible_end"
    #: A joint position leaves its range (on the path, or at the start or goal).
    INFEASIBLE_POSITION = "infeasible_position"
    #: A start or goal joint speed is above its ``max_joint_speed``.
    INFEASIBLE_SPEED = "infeasible_speed"
    #: A search's initial path has no feasible profile: there is nothing to improve on.
    INFEASIBLE_INITIAL = "infeasible_initial"
    #: The best motion found violates a constraint of the search (an obstacle clearance).
    CONSTRAINT_VIOLATED = "constraint_violated"

    #: The solver stopped before convergence (iteration, time or step limits).
    NOT_CONVERGED = "not_converged"
    #: The solver failed numerically (non-finite values, restoration or step failure).
    NUMERICAL_FAILURE = "numerical_failure"
    #: The solver converged, but the motion passes a limit between or at the samples.
    LIMITS_EXCEEDED = "limits_exceeded"
    #: The solver converged, but its motion is not accurate enough (a replay misses its
    #: nodes, or the solver reports an inaccurate optimum).
    INACCURATE = "inaccurate"
    #: A forward-dynamics replay or a closed loop's plant became non-finite.
    DIVERGED = "diverged"
    #: A closed loop completed, but some steps applied the previous plan (their solve failed).
    FALLBACK = "fallback"
    #: No run ended ok, or the solver failed for a reason its ``solver_status`` gives.
    FAILED = "failed"

    @property
    def ok(self) -> bool:
        """Whether the result holds a motion that keeps every limit."""
        return self in _SUCCESS


_SUCCESS = frozenset({Status.OK, Status.ACCEPTABLE, Status.MAX_EVALUATIONS})
