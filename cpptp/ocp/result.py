"""Result of :func:`cpptp.ocp.solve` and IPOPT's return statuses as :class:`cpptp.Status`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..keywords import checked_keywords
from ..rate_audit import JERK, RATE_TOLERANCE, rate_refusal, worst_rate
from ..result import Timing
from ..status import Status

if TYPE_CHECKING:
    from ..robots.base import Robot
    from ..scene import Clearance
    from ..trajectory import Trajectory
    from .options import SolverOptions
    from .problems import Problem
    from .transcription import Method

#: IPOPT's return status (as CasADi reports it) -> (its verdict as a :class:`cpptp.Status`, IPOPT's
#: own EXIT message).  A stop at a limit of iterations or time, or a step too small to go on, is
#: NOT_CONVERGED; a failure of the numerics (restoration, step computation, non-finite values,
#: diverging iterates) NUMERICAL_FAILURE; a stop for any other reason (the user, the problem's
#: definition, an option, memory, an exception) FAILED.
IPOPT_STATUS = {
    "Solve_Succeeded": (Status.OK, "Optimal Solution Found."),
    "Solved_To_Acceptable_Level": (Status.ACCEPTABLE, "Solved To Acceptable Level."),
    "Feasible_Point_Found": (Status.ACCEPTABLE, "Feasible point for square problem found."),
    "Infeasible_Problem_Detected": (Status.INFEASIBLE,
                                    "Converged to a point of local infeasibility. Problem may be infeasible."),
    "Search_Direction_Becomes_Too_Small": (Status.NOT_CONVERGED, "Search Direction is becoming Too Small."),
    "Diverging_Iterates": (Status.NUMERICAL_FAILURE, "Iterates diverging; problem might be unbounded."),
    "User_Requested_Stop": (Status.FAILED, "Stopping optimization at current point as requested by user."),
    "Maximum_Iterations_Exceeded": (Status.NOT_CONVERGED, "Maximum Number of Iterations Exceeded."),
    "Maximum_CpuTime_Exceeded": (Status.NOT_CONVERGED, "Maximum CPU time exceeded."),
    "Maximum_WallTime_Exceeded": (Status.NOT_CONVERGED, "Maximum wallclock time exceeded."),
    "Restoration_Failed": (Status.NUMERICAL_FAILURE, "Restoration Failed!"),
    "Error_In_Step_Computation": (Status.NUMERICAL_FAILURE, "Error in step computation!"),
    "Not_Enough_Degrees_Of_Freedom": (Status.FAILED, "Problem has too few degrees of freedom."),
    "Invalid_Problem_Definition": (Status.FAILED, "Problem has inconsistent variable bounds or constraint sides."),
    "Invalid_Option": (Status.FAILED, "Invalid option encountered."),
    "Invalid_Number_Detected": (Status.NUMERICAL_FAILURE, "Invalid number in NLP function or derivative detected."),
    "Unrecoverable_Exception": (Status.FAILED, "Some uncaught Ipopt exception encountered."),
    "NonIpopt_Exception_Thrown": (Status.FAILED, "Unknown Exception caught in Ipopt."),
    "Insufficient_Memory": (Status.FAILED, "Not enough memory."),
    "Internal_Error": (Status.FAILED, "INTERNAL ERROR: Unknown SolverReturn value - Notify IPOPT Authors."),
}

#: IPOPT's verdicts of a converged solve (its motion is then checked by :func:`judge_motion`).
CONVERGED = (Status.OK, Status.ACCEPTABLE)


def classify(return_status: str) -> tuple[Status, str]:
    """IPOPT's verdict on ``return_status`` and the message ``"EXIT: <IPOPT's text> [<return status>]"``.

    A return status not in :data:`IPOPT_STATUS` is :attr:`cpptp.Status.FAILED`.
    """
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
    gaps: NDArray[np.float64] | None
    refinements: int
    coulomb: bool


def judge_motion(verdict: Status, check: MotionCheck, options: SolverOptions, intervals: int) -> tuple[Status, str]:
    """The result's status and the sentence that explains it ("" where the motion holds).

    ``verdict`` is IPOPT's (:func:`classify`); one that is not converged
    stands as it is.  A converged solve is :attr:`cpptp.Status.LIMITS_EXCEEDED` where ``limit_excess > 1 +
    options.limit_status_tolerance(check.coulomb)``, else :attr:`cpptp.Status.INACCURATE` where the
    largest replay gap is above ``options.replay_tolerance`` or a replay
    diverged, else IPOPT's ok or acceptable.  The sentence names the
    limit, joint and interval, or the gap, joint and interval, and what to
    change; where both checks fail it names both.
    """
    if verdict not in CONVERGED:
        return verdict, ""
    found = []
    status = verdict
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
            found.append(f"inaccurate: the control of interval {i} replayed through the robot's dynamics "
                         f"ends {gap:.3g} rad from node {i + 1} at joint {k} (replay_tolerance "
                         f"{options.replay_tolerance:g} rad), so the motion jumps there; use more intervals "
                         f"(N = {intervals} now), {fix}a higher-order integrator (RK4) or collocation")
    return status, "; ".join(found)


def rate_status(trajectory: Trajectory, robot: Robot, options: SolverOptions, torque_state: bool,
                intervals: int) -> str | None:
    """Why ``trajectory`` fails the robot's jerk or torque-rate limit at ``options.period``, or None.

    The audit's own check (:func:`cpptp.rate_audit.worst_rate`, the period's
    windows, steps from and to rest included).  With held torques
    (``torque_state`` False) the sentence says that they do not plan with
    these limits; with the torque as a state, what to change.
    """
    period = options.period
    if not torque_state:
        return rate_refusal(trajectory, robot, period,
                            "cpptp.ocp with held torques (SolverOptions.torque_state=False)")
    worst = worst_rate(trajectory, robot, period)
    if worst is None or worst.ratio <= 1.0 + RATE_TOLERANCE:
        return None
    unit, key = ("rad/s³", "max_joint_jerk") if worst.limit == JERK else ("Nm/s", "max_torque_rate")
    return (f"the motion passes the {worst.limit} limit of joint {worst.joint} "
            f"({robot.joint_names[worst.joint]!r}): {worst.ratio:.4g} x the limit ({worst.value:.6g} "
            f"{unit} against {key} = {worst.bound:g}) at t = {worst.time:.6g} s, at a controller period of "
            f"{period:g} s; raise SolverOptions.limit_refinements (now {options.limit_refinements}) "
            f"or use more intervals (N = {intervals} now)")


@checked_keywords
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

    torque_arcs: tuple[str, ...]
    speed_reversals: tuple[int, ...]
    label: str

    @classmethod
    def from_solution(cls, u: NDArray[np.float64], qd_nodes: NDArray[np.float64], max_torque: NDArray[np.float64],
                      max_joint_speed: ArrayLike | None = None,
                      saturation: float = 0.98) -> OptimumSignature:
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
            runs: list[list[Any]] = []            # [arc symbol, its length in intervals]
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


@checked_keywords
@dataclass(frozen=True, eq=False)
class OCPResult:
    """Outcome of :func:`cpptp.ocp.solve`.

    Attributes
    ----------
    status : cpptp.Status
        IPOPT's verdict on its return status (:data:`IPOPT_STATUS`: ``OK``,
        ``ACCEPTABLE``, ``INFEASIBLE``, ``NOT_CONVERGED``,
        ``NUMERICAL_FAILURE`` or ``FAILED``), or, where IPOPT converged but
        the motion does not hold, ``LIMITS_EXCEEDED`` or ``INACCURATE``, or,
        where no motion can start or end at the problem's boundaries,
        ``INFEASIBLE_POSITION`` or ``INFEASIBLE_SPEED``.  ``ok`` only for
        ``OK`` and ``ACCEPTABLE``: then the motion meets every limit between
        the nodes too and its replay stays within
        ``SolverOptions.replay_tolerance`` of every node.  On a robot that
        sets ``max_joint_jerk`` or ``max_torque_rate`` the torque is a state
        and its rate the control (``SolverOptions.torque_state``), and ``ok``
        also says that the motion passes both at ``SolverOptions.period``
        (``Trajectory.audit(robot, period=...)``, :mod:`cpptp.rate_audit`),
        from and to rest included; with held torques
        (``torque_state=False``) they jump at every node, so a converged
        solve on such a robot is ``LIMITS_EXCEEDED``.
    message : str
        For ``LIMITS_EXCEEDED`` and ``INACCURATE``, what failed (limit, joint and
        interval, or gap, joint and interval) and what to change, then
        ``"solver: "`` and IPOPT's message; for ``INFEASIBLE_POSITION`` and
        ``INFEASIBLE_SPEED`` the boundary, joint, value and range; otherwise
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
        Torque held on each interval, Nm; with the torque as a state, the
        torque at each interval's start (it then changes at ``torque_rate``).
    constraint_violation : float
        Largest violation of the NLP's constraints and bounds at the iterate.
    replay_gap : float
        Largest ``|q|`` gap between the end of an interval replayed through the
        robot's dynamics and the next node, rad: the transcription's error
        (NaN where that replay diverged).  Above
        ``SolverOptions.replay_tolerance`` the status is ``INACCURATE``.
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
        ``LIMITS_EXCEEDED`` and the ``message`` names the limit, joint and
        interval.
    solver_status : str
        IPOPT's own return status (``"Solve_Succeeded"``,
        ``"Maximum_Iterations_Exceeded"``, ...) of the solve returned,
        whatever the check of the motion found; ``""`` where IPOPT did not run
        (``INFEASIBLE_POSITION`` and ``INFEASIBLE_SPEED``).
    converged : bool
        Whether IPOPT converged (``solver_status`` is one whose verdict is
        ``OK`` or ``ACCEPTABLE``), whether or not the motion holds: the NLP's
        optimum, which :func:`cpptp.ocp.multistart` counts among the optima.
    clearance : cpptp.scene.Clearance or None
        With a ``scene``: the exact check of the motion's clearance (coal's
        distances, proved between 1 ms samples, :meth:`cpptp.scene.Scene.audit`)
        against ``safety_distance``; where it fails on a converged solve the
        status is ``CONSTRAINT_VIOLATED``.  None without a scene or a motion.
    torque_rate : ndarray (N, n) or None
        With the torque as a state: the torque rate held on each interval,
        Nm/s (the change of the node torques over the interval, so that the
        sampled torque is continuous); None with held torques.
    """

    status: Status
    message: str
    duration: float
    cost: float
    trajectory: Trajectory | None
    iterations: int
    timing: Timing
    method: Method
    problem: Problem
    t_nodes: NDArray[np.float64] = field(repr=False)
    x_nodes: NDArray[np.float64] = field(repr=False)
    u: NDArray[np.float64] = field(repr=False)
    constraint_violation: float = float("nan")
    replay_gap: float = float("nan")
    optimum: OptimumSignature | None = None
    guess: str = ""
    refinements: int = 0
    limit_excess: float = float("nan")
    solver_status: str = ""
    clearance: Clearance | None = None
    torque_rate: NDArray[np.float64] | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        """True for ``OK`` or ``ACCEPTABLE`` (``status.ok``)."""
        return self.status.ok

    @property
    def converged(self) -> bool:
        """Whether IPOPT converged, whatever the check of the motion found (see the class docstring)."""
        return bool(self.solver_status) and classify(self.solver_status)[0] in CONVERGED

    def summary(self) -> str:
        """One line: problem, transcription, status (and IPOPT's return status where it differs), numbers."""
        label = getattr(self.method, "label", type(self.method).__name__)
        verdict = classify(self.solver_status)[0] if self.solver_status else self.status
        return (f"{type(self.problem).__name__} {label} N={getattr(self.method, 'N', '?')}: "
                f"{self.status.value}"
                + (f" (solver: {self.solver_status})" if verdict is not self.status else "")
                + f", t_e={self.duration:.5f} s, J={self.cost:.6g}, "
                f"iter={self.iterations}, build={self.timing.build:.3f} s, setup={self.timing.setup:.3f} s, "
                f"solve={self.timing.solve:.3f} s"
                + (f", {self.optimum.label}" if self.optimum else ""))
