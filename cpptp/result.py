"""The result protocol every cpptp solver follows, and its shared :class:`Timing` record.

Every solver result (:class:`cpptp.cp.CPResult`, :class:`cpptp.ptp.PtPResult`,
:class:`MultiStartResult`, :class:`cpptp.ocp.OCPResult`,
:class:`cpptp.mpc.ClosedLoopResult`, the references) has

- ``status``: a :class:`cpptp.Status`, whose ``.ok`` is a bool,
- ``ok``: ``status.ok``,
- ``message``: what happened, in words (where and why for a failure),
- ``solver_status``: the underlying solver's own code in its own words
  (``""`` where cpptp's own algorithm ran),
- ``duration``: the motion's length ``t_e``, s (``nan`` where there is none),
- ``cost``: the solver's objective in its own units (``nan`` where there is none),
- ``trajectory``: a :class:`cpptp.Trajectory`, or None where there is no motion,
- ``timing``: a :class:`Timing`.

:class:`Result` states this as a :class:`typing.Protocol`, so
``isinstance(res, cpptp.Result)`` checks that the attributes exist.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Generic, Protocol, TypeVar, runtime_checkable

from .errors import CpptpValueError
from .keywords import checked_keywords
from .status import Status

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from .trajectory import Trajectory


@checked_keywords
@dataclass(frozen=True)
class Timing:
    """Wall times of one solver call, s.

    Attributes
    ----------
    build : float
        Building a reusable model of the problem (the OCP's CasADi NLP and
        IPOPT objects; 0 where nothing reusable is built).
    setup : float
        Preparing this solve (cp: the projection of the dynamics onto the
        path; ptp: the initial path; ocp: the initial guess; mpc: the
        controller's preparation at the start state).
    solve : float
        The numerical solve (DP, NLopt search and re-solve, IPOPT, the
        closed-loop solver calls).
    total : float
        The whole call, >= each of the others (it also holds validation and
        the assembly of the result).
    """

    build: float = 0.0
    setup: float = 0.0
    solve: float = 0.0
    total: float = 0.0

    def __post_init__(self) -> None:
        for name in ("build", "setup", "solve", "total"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value < 0:
                raise CpptpValueError(f"Timing.{name} = {value!r} must be a finite number of seconds >= 0")
            object.__setattr__(self, name, float(value))


@runtime_checkable
class Result(Protocol):
    """What every solver result offers (see the module docstring), each read-only."""

    @property
    def status(self) -> Status: ...

    @property
    def ok(self) -> bool: ...

    @property
    def message(self) -> str: ...

    @property
    def solver_status(self) -> str: ...

    @property
    def duration(self) -> float: ...

    @property
    def cost(self) -> float: ...

    @property
    def trajectory(self) -> Trajectory | None: ...

    @property
    def timing(self) -> Timing: ...


@checked_keywords
@dataclass(frozen=True)
class Optimum:
    """A distinct local optimum of a multi-start: runs whose costs agree within the search's tolerance.

    Attributes
    ----------
    cost : float
        Objective of the best run in the group (ptp: on the search grid), solver's units.
    duration : float
        ``t_e`` of that run's motion, s.
    runs : tuple of int
        Start indices that ended here, best first.
    theta : ndarray or None, shape (size,)
        Decision vector of the best run (ptp's intermediate-point variables; None for ocp).
    label : str
        What tells the optimum apart besides its cost (ocp: the torque-arc structure; "" otherwise).
    """

    cost: float
    duration: float
    runs: tuple[int, ...]
    theta: NDArray[np.float64] | None = field(default=None, repr=False)
    label: str = ""


#: The result type of a multi-start's best run (``MultiStartResult.best``).
BestT = TypeVar("BestT", bound=Result)
#: The record type of each of its runs (``MultiStartResult.runs``).
RunT = TypeVar("RunT")


@checked_keywords
@dataclass(frozen=True, eq=False)
class MultiStartResult(Generic[BestT, RunT]):
    """Result of a multi-start (:func:`cpptp.ptp.multistart`, :func:`cpptp.ocp.multistart`).

    Generic in the best run's result type and the runs' record type: ptp's is
    ``MultiStartResult[PtPResult, StartRun]``, ocp's ``MultiStartResult[OCPResult, OCPResult]``.

    Attributes
    ----------
    status : cpptp.Status
        ``OK`` (or the best run's success) where at least one run ended ok, else a failure.
    message : str
        How many runs ended ok (converged apart from stopped at their budget) and what the best one says.
    best : Result
        The best run's result (:class:`cpptp.ptp.PtPResult` re-solved on the final grid, or
        :class:`cpptp.ocp.OCPResult`): the motion handed out.
    runs : list
        Every run, ordered by start index (ptp: :class:`cpptp.ptp.StartRun`; ocp: ``OCPResult``).
    optima : list of Optimum
        Distinct optima, best first.
    timing : Timing
        ``build``: a model built once for every run (ocp's NLP; 0 for ptp); ``setup``, ``solve``;
        ``total``: the whole call, s.
    run_timing : object or None
        Solver-specific detail of the runs' wall times (ptp: :class:`cpptp.ptp.MultiStartTiming`).
    duration, cost, solver_status, trajectory, ok
        Of ``best`` (``ok`` is ``status.ok``).
    """

    status: Status
    message: str
    best: BestT = field(repr=False)
    runs: list[RunT] = field(repr=False)
    optima: list[Optimum]
    timing: Timing = field(default_factory=Timing)
    run_timing: object | None = None

    @property
    def ok(self) -> bool:
        return self.status.ok

    @property
    def duration(self) -> float:
        return self.best.duration

    @property
    def cost(self) -> float:
        return self.best.cost

    @property
    def solver_status(self) -> str:
        return self.best.solver_status

    @property
    def trajectory(self) -> Trajectory | None:
        return self.best.trajectory
