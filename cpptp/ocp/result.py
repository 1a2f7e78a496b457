"""Result types of :func:`cpptp.ocp.solve` and :func:`cpptp.ocp.multistart`."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..result import BestOfStarts, Timing


class Status(Enum):
    """Outcome of one solve: IPOPT's verdict, then the check of the motion it returns.

    The first four are IPOPT's (``OCPResult.solver_status`` is one of them
    wherever IPOPT ran); the next two say that IPOPT converged (solved or
    acceptable) but the motion, replayed under the held torques through the
    robot's dynamics, does not keep the promise the nodes make.  The last two
    are found before the NLP is built (IPOPT does not run; ``solver_status``
    is the same), as ``cp.CPStatus.INFEASIBLE_POSITION`` is before the DP.
    """

    SOLVED = "solved"            #: IPOPT converged to its tolerance, and the motion holds
    ACCEPTABLE = "acceptable"    #: converged to the acceptable tolerance only, and the motion holds
    INFEASIBLE = "infeasible"    #: IPOPT found the constraints locally infeasible
    FAILED = "failed"            #: anything else (iteration limit, restoration failure, ...)
    #: converged, but between the nodes a limit is passed by more than
    #: ``SolverOptions.limit_status_tolerance()`` (relative)
    LIMITS_EXCEEDED = "limits_exceeded"
    #: converged, but an interval's replay misses the next node by more than
    #: ``replay_tolerance`` (or the replay diverged)
    INACCURATE = "inaccurate"
    #: the start or goal position of a joint is outside its range: no motion starts or ends there
    INFEASIBLE_POSITION = "infeasible_position"
    #: the start or goal speed of a joint is above its ``max_joint_speed``
    INFEASIBLE_SPEED = "infeasible_speed"

    @property
    def ok(self) -> bool:
        """True for solved or acceptable (as ``CPStatus.ok`` and ``PtPStatus.ok``)."""
        return self in (Status.SOLVED, Status.ACCEPTABLE)


#: IPOPT's return status (as CasADi reports it) -> (Status, IPOPT's own EXIT message).
IPOPT_STATUS = {
    "Solve_Succeeded": (Status.SOLVED, "Optimal Solution Found."),
    "Solved_To_Acceptable_Level": (Status.ACCEPTABLE, "Solved To Acceptable Level."),
    "Feasible_Point_Found": (Status.ACCEPTABLE, "Feasible point for square problem found."),
    "Infeasible_Problem_Detected": (Status.INFEASIBLE,
                                    "Converged to a point of local infeasibility. Problem may be infeasible."),
    "Search_Direction_Becomes_Too_Small": (Status.FAILED, "Search Direction is becoming Too Small."),
    "Diverging_Iterates": (Status.FAILED, "Iterates diverging; problem might be unbounded."),
    "User_Requested_Stop": (Status.FAILED, "Stopping optimization at current point as requested by user."),
    "Maximum_Iterations_Exceeded": (Status.FAILED, "Maximum Number of Iterations Exceeded."),
    "Maximum_CpuTime_Exceeded": (Status.FAILED, "Maximum CPU time exceeded."),
    "Maximum_WallTime_Exceeded": (Status.FAILED, "Maximum wallclock time exceeded."),
    "Restoration_Failed": (Status.FAILED, "Restoration Failed!"),
    "Error_In_Step_Computation": (Status.FAILED, "Error in step computation!"),
    "Not_Enough_Degrees_Of_Freedom": (Status.FAILED, "Problem has too few degrees of freedom."),
    "Invalid_Problem_Definition": (Status.FAILED, "Problem has inconsistent variable bounds or constraint sides."),
    "Invalid_Option": (Status.FAILED, "Invalid option encountered."),
    "Invalid_Number_Detected": (Status.FAILED, "Invalid number in NLP function or derivative detected."),
    "Unrecoverable_Exception": (Status.FAILED, "Some uncaught Ipopt exception encountered."),
    "NonIpopt_Exception_Thrown": (Status.FAILED, "Unknown Exception caught in Ipopt."),
    "Insufficient_Memory": (Status.FAILED, "Not enough memory."),
    "Internal_Error": (Status.FAILED, "INTERNAL ERROR: Unknown SolverReturn value - Notify IPOPT Authors."),
}


def classify(return_status: str) -> tuple[Status, str]:
    """Status and message ``"EXIT: <IPOPT's text> [<return status>]"``."""
    status, text = IPOPT_STATUS.get(return_status, (Status.FAILED, "Unknown IPOPT return status."))
    return status, f"EXIT: {text} [{return_status}]"


@dataclass(frozen=True)
class MotionCheck:
    """What the replay of the held torques found, for :func:`judge_motion` (internal).

    ``limit_excess`` and ``limit_where`` as in :class:`OCPResult` (NaN and
    "" where the replay between nodes diverged); ``gaps`` the per-interval
    ``|q|`` gaps ``(N, n)``, rad (None where the trajectory's replay
    diverged); ``refinements`` the tightening restarts made; ``coulomb``
    whether the robot has Coulomb friction (the gap then also measures the
    smoothing).
    """

    limit_excess: float
    limit_where: str
    gaps: np.ndarray | None
    refinements: int
    coulomb: bool


def judge_motion(solver_status: Status, check: MotionCheck, options, intervals: int) -> tuple[Status, str]:
    """The result's status and the sentence that explains it ("" where the motion holds).

    IPOPT's non-converged statuses stand as they are.  A converged solve is
    :attr:`Status.LIMITS_EXCEEDED` where ``limit_excess > 1 +
    options.limit_status_tolerance(check.coulomb)``, else :attr:`Status.INACCURATE` where the
    largest replay gap is above ``options.replay_tolerance`` or a replay
    diverged, else IPOPT's solved or acceptable.  The sentence names the
    limit, joint and interval, or the gap, joint and interval, and what to
    change; where both checks fail it names both.
    """
    if not solver_status.ok:
        return solver_status, ""
    found = []
    status = solver_status
    limit_tol = options.limit_status_tolerance(check.coulomb)
    if check.limit_excess > 1.0 + limit_tol:
        status = Status.LIMITS_EXCEEDED
        found.append(f"limits exceeded between the nodes: the {check.limit_where} reaches "
                     f"{check.limit_excess:.7g} x its limit (tolerance {limit_tol:g}) after "
                     f"{check.refinements} tightening restart{'s' if check.refinements != 1 else ''}; raise "
                     f"SolverOptions.limit_refinements (now {options.limit_refinements}) or use more "
                     f"intervals (N = {intervals} now)")
    if check.gaps is None or not np.all(np.isfinite(check.gaps)) or not np.isfinite(check.limit_excess):
        status = Status.LIMITS_EXCEEDED if status is Status.LIMITS_EXCEEDED else Status.INACCURATE
        found.append("inaccurate: the replay of the held torques through the robot's dynamics diverged, so "
                     "the motion between the nodes is not checked; lower SolverOptions.replay_step "
                     f"(now {options.replay_step:g} s) or use more intervals (N = {intervals} now)")
    else:
        i, k = np.unravel_index(int(np.argmax(check.gaps)), check.gaps.shape)
        gap = float(check.gaps[i, k])
        if not gap <= options.replay_tolerance:
            status = Status.LIMITS_EXCEEDED if status is Status.LIMITS_EXCEEDED else Status.INACCURATE
            fix = "a smaller coulomb_epsilon, " if check.coulomb else ""
            found.append(f"inaccurate: the held torque of interval {i} replayed through the robot's dynamics "
                         f"ends {gap:.3g} rad from node {i + 1} at joint {k} (replay_tolerance "
                         f"{options.replay_tolerance:g} rad), so the motion jumps there; use more intervals "
                         f"(N = {intervals} now), {fix}a higher-order integrator (RK4) or collocation")
    return status, "; ".join(found)


@dataclass(frozen=True)
class OptimumSignature:
    """Which local optimum a solve found, in words a person can compare.

    Attributes
    ----------
    torque_arcs : tuple of str
        Per joint, the sequence of torque arcs over time: ``+`` / ``-`` at the
        upper / lower limit (within 2 %), ``o`` inside (singular or
        speed-limited), runs merged, arcs of fewer than 2 % of the intervals
        dropped.  Example: ``("+-", "-+o-")``.
    speed_reversals : tuple of int
        Per joint, how often ``q̇`` changes sign (0: monotonic motion).
    label : str
        ``"j0:+- j1:-+-"`` plus reversals, for printing and grouping.
    """

    torque_arcs: tuple
    speed_reversals: tuple
    label: str

    @classmethod
    def from_solution(cls, u: np.ndarray, qd_nodes: np.ndarray, max_torque: np.ndarray,
                      max_joint_speed: np.ndarray | None = None,
                      saturation: float = 0.98) -> "OptimumSignature":
        """Signature of held torques ``u (N, n)`` and node speeds ``qd_nodes (N+1, n)``.

        Speeds below ``1e-3`` of the joint's largest speed (and below ``1e-6``
        of ``max_joint_speed``, if given) count as standing still, so solver
        noise on a joint that does not move is no reversal.
        """
        w = u / max_torque
        n_int = w.shape[0]
        min_run = max(1, int(round(0.02 * n_int)))
        arcs = []
        for k in range(w.shape[1]):
            sym = np.where(w[:, k] >= saturation, "+", np.where(w[:, k] <= -saturation, "-", "o"))
            runs = []
            for s in sym:
                if runs and runs[-1][0] == s:
                    runs[-1][1] += 1
                else:
                    runs.append([s, 1])
            kept = [r[0] for r in runs if r[1] >= min_run]
            merged = "".join(s for i, s in enumerate(kept) if i == 0 or s != kept[i - 1])
            arcs.append(merged or "~")                 # "~": only arcs shorter than min_run
        rev = []
        scale = np.abs(qd_nodes).max(axis=0)
        floor = 1e-3 * scale
        if max_joint_speed is not None:
            floor = np.maximum(floor, 1e-6 * np.asarray(max_joint_speed, dtype=float))
        for k in range(qd_nodes.shape[1]):
            v = qd_nodes[:, k]
            sig = v[np.abs(v) > max(floor[k], 1e-300)]
            rev.append(int(np.count_nonzero(np.diff(np.sign(sig)) != 0)))
        label = " ".join(f"j{k}:{a}" + (f"(rev{r})" if r else "") for k, (a, r) in enumerate(zip(arcs, rev)))
        return cls(tuple(arcs), tuple(rev), label)


@dataclass(frozen=True, eq=False)
class OCPResult:
    """Outcome of :func:`cpptp.ocp.solve`.

    Attributes
    ----------
    status : Status
        solved, acceptable, infeasible or failed (IPOPT's verdict), or, where
        IPOPT converged but the motion does not hold, limits_exceeded or
        inaccurate, or, where no motion can start or end at the problem's
        boundaries, infeasible_position or infeasible_speed (see :class:`Status`).  ``ok`` only for solved and
        acceptable: then the motion meets every limit between the nodes too
        and its replay stays within ``SolverOptions.replay_tolerance`` of
        every node.
    message : str
        For limits_exceeded and inaccurate, what failed (limit, joint and
        interval, or gap, joint and interval) and what to change, then
        ``"solver: "`` and IPOPT's message; for infeasible_position and
        infeasible_speed the boundary, joint, value and range; otherwise
        IPOPT's own EXIT message and return status, with notes on the restarts.
    duration : float
        ``t_e`` of the final iterate, s (NaN where IPOPT did not run).
    cost : float
        The problem's objective at the final iterate, in its own units (not
        the internal scaling; NaN where IPOPT did not run).
    trajectory : cpptp.Trajectory or None
        Samples at the node times (and ``samples_per_interval`` in between),
        with a :class:`HeldControlSampler`; None only if the iterate was not
        finite or its replay through the robot's dynamics diverged.
    iterations : int
        IPOPT iterations.
    timing : cpptp.Timing
        ``build``: the NLP and IPOPT's solver objects (shared by the solves of
        one :func:`prepare`, counted in each); ``setup``: the initial guess;
        ``solve``: IPOPT, restarts and the replays between nodes; ``total``:
        all of it with the result's assembly, s.
    method, problem
        What was solved.
    t_nodes : ndarray (N+1,)
        Node times, s.
    x_nodes : ndarray (N+1, 2n)
        The NLP's node states ``(q, q̇)``.
    u : ndarray (N, n)
        Torque held on each interval, Nm.
    constraint_violation : float
        Largest violation of the NLP's constraints and bounds at the iterate.
    replay_gap : float
        Largest ``|q|`` gap between the end of an interval replayed through the
        robot's dynamics and the next node, rad: the transcription's error
        (NaN where that replay diverged).  Above
        ``SolverOptions.replay_tolerance`` the status is inaccurate.
    optimum : OptimumSignature or None
        Torque-arc structure of the solution, to tell local optima apart.
    guess : str
        Which kind of initial guess was used.
    refinements : int
        How often the bounds were tightened between nodes and IPOPT restarted
        (``SolverOptions.limit_refinements``); ``iterations`` and
        ``timing.solve`` include those restarts.  The result is the converged
        iterate with the smallest ``limit_excess``; ``message`` says so when
        that is not the last one.
    limit_excess : float
        Largest ``|value| / limit`` of a joint position (about the middle of
        its range), speed or acceleration between the nodes, by the replay of
        the held torques (NaN if not measured: no converged iterate, or a
        replay that diverged).  Above ``1 +
        SolverOptions.limit_status_tolerance()`` the status is
        limits_exceeded and the ``message`` names the limit, joint and
        interval.
    solver_status : Status
        IPOPT's own verdict (solved, acceptable, infeasible or failed),
        whatever the check of the motion found; ``status`` where not given
        (infeasible_position and infeasible_speed: IPOPT did not run).
    """

    status: Status
    message: str
    duration: float
    cost: float
    trajectory: object
    iterations: int
    timing: Timing
    method: object
    problem: object
    t_nodes: np.ndarray = field(repr=False)
    x_nodes: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    constraint_violation: float = float("nan")
    replay_gap: float = float("nan")
    optimum: OptimumSignature | None = None
    guess: str = ""
    refinements: int = 0
    limit_excess: float = float("nan")
    solver_status: Status | None = None

    def __post_init__(self):
        if self.solver_status is None:
            object.__setattr__(self, "solver_status", self.status)

    @property
    def ok(self) -> bool:
        """True for solved or acceptable (``status.ok``)."""
        return self.status.ok

    def summary(self) -> str:
        label = getattr(self.method, "label", type(self.method).__name__)
        return (f"{type(self.problem).__name__} {label} N={getattr(self.method, 'N', '?')}: "
                f"{self.status.value}"
                + (f" (solver: {self.solver_status.value})" if self.solver_status is not self.status else "")
                + f", t_e={self.duration:.5f} s, J={self.cost:.6g}, "
                f"iter={self.iterations}, build={self.timing.build:.3f} s, setup={self.timing.setup:.3f} s, "
                f"solve={self.timing.solve:.3f} s"
                + (f", {self.optimum.label}" if self.optimum else ""))


@dataclass(frozen=True, eq=False)
class MultiStartResult(BestOfStarts):
    """Outcome of :func:`cpptp.ocp.multistart`.

    Attributes
    ----------
    best : OCPResult
        The ok result with the lowest cost; if none is ok, the converged one
        (``solver_status`` solved or acceptable: its motion exceeds a limit or
        misses a node) with the lowest cost; if none converged, the one with
        the smallest constraint violation.
    results : list of OCPResult
        Every start, in order (the default guess first when included).
    optima : list of tuple (float, float, str, int)
        Distinct local optima of the NLP found by the converged starts (ok or
        not): ``(cost, duration, label, count)``, best first; costs within
        ``relative_tolerance`` are one optimum.
    timing : cpptp.Timing
        ``build``: the NLP, once; ``setup`` and ``solve``: summed over the
        starts; ``total``: the whole call, s.
    status, ok, message, duration, cost, trajectory
        Of ``best``.
    """

    best: OCPResult
    results: list
    optima: list
    timing: Timing = field(default_factory=Timing)

    @property
    def status(self) -> Status:
        return self.best.status

    @property
    def ok(self) -> bool:
        return self.best.ok

    @property
    def message(self) -> str:
        return f"best of {len(self.results)} starts: {self.best.message}"
