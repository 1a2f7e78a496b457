"""IPOPT and output settings of :func:`cpptp.ocp.solve`: :class:`SolverOptions`."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType
from typing import Any

from .. import validation as check
from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..robots.base import Robot
from .dynamics import DEFAULT_COULOMB_EPSILON
from .ipopt_options import check_ipopt_options

#: IPOPT's ``tol`` with the exact Hessian (Newton steps converge fast enough to reach it).
EXACT_HESSIAN_TOL = 1e-7
#: IPOPT's ``tol`` with L-BFGS: on the UR5 tasks its dual infeasibility stalls near
#: 3e-7 while ``t_e`` agrees with the tolerance = 1e-7 iterate to 1e-5 (docs/ocp.md).
LIMITED_MEMORY_TOL = 1e-6
#: Default ``SolverOptions.replay_tolerance``, rad: the largest per-interval replay gap of the
#: defaults measured (UR5 collocation N = 50 with Coulomb friction, 6.1e-4 rad; seed arm
#: midpoint/Heun N = 50, 3.8e-4; RK4 and collocation below 1e-6) passes, explicit Euler at
#: N = 100 (3.3e-3) and N = 10 (0.24) does not (docs/ocp.md, "Statuses").
REPLAY_TOL = 1e-3
#: Relative excess over a limit between nodes below which a result's status stays ok however
#: small ``limit_tolerance`` is: ``Trajectory.audit``'s default tolerance, the check the status
#: promises to pass (the tightening aims 10x below it, ``limit_tolerance = 1e-7``).
LIMIT_PROMISE_TOL = 1e-6
#: The same for robots with Coulomb friction, whose between-node check is an RK4 replay across
#: the jumps of the exact ``sign(v)``: on the UR5 task ``large`` from the DP guess it finds
#: 1.0000014 where ``Trajectory.audit`` at 0.1 ms finds 0.99999 (docs/ocp.md, "Statuses").
COULOMB_LIMIT_PROMISE_TOL = 1e-5
#: Default ``SolverOptions.period``, s: the jerk and torque-rate check of a 1 kHz controller.
DEFAULT_PERIOD = 1e-3


#: IPOPT options that keep its first iterate near a trajectory guess (see
#: ``SolverOptions.warm_start_guess``): first barrier parameter 1e-3 instead of 0.1,
#: bound push and fraction 1e-5 instead of 1e-2.
GUESS_WARM_START = MappingProxyType({"ipopt.mu_init": 1e-3, "ipopt.bound_push": 1e-5,
                                     "ipopt.bound_frac": 1e-5})


class Hessian(Enum):
    """IPOPT's Hessian: exact (CasADi's second derivatives), L-BFGS, or chosen by the robot."""

    AUTO = "auto"                      #: exact for closed-form models, L-BFGS for Pinocchio robots
    EXACT = "exact"
    LIMITED_MEMORY = "limited-memory"


class MuStrategy(Enum):
    """IPOPT's barrier parameter update."""

    AUTO = "auto"                      #: adaptive with the exact Hessian, monotone with L-BFGS
    ADAPTIVE = "adaptive"
    MONOTONE = "monotone"


@checked_keywords
@dataclass(frozen=True)
class SolverOptions:
    """IPOPT and output settings for :func:`solve`.

    The defaults are the ones found robust for minimum time on the seed task
    and the UR5 (docs/ocp.md): MUMPS, exact Hessian, adaptive barrier update,
    gradient-based NLP scaling, and (in :class:`MinimumTime`) a small effort
    term.

    Attributes
    ----------
    tolerance : float or None
        IPOPT's ``tol`` (its convergence tolerance on the scaled KKT error).
        None (default): :data:`EXACT_HESSIAN_TOL` (``1e-7``) with the exact
        Hessian and :data:`LIMITED_MEMORY_TOL` (``1e-6``) with L-BFGS, whose
        dual infeasibility stalls near ``3e-7`` on the UR5 tasks while the
        objective no longer moves (docs/ocp.md, "UR5 tasks").
    acceptable_tolerance : float
        IPOPT's ``acceptable_tol``: the looser tolerance at which it stops
        after ``acceptable_iter`` (15) iterations in a row meet it (status
        ACCEPTABLE).
    max_iter : int
        Iteration limit.
    max_wall_time : float or None
        Wall-time limit of one solve, s.
    hessian : Hessian or str
        ``"auto"`` (default), ``"exact"`` or ``"limited-memory"``.  Auto: the
        exact Hessian for the closed-form seed arm; L-BFGS for Pinocchio
        robots, whose exact Hessian of the rigid-body recursions costs more
        to build and evaluate than the extra iterations (docs/ocp.md).
    mu_strategy : MuStrategy or str
        IPOPT's ``mu_strategy``: ``"auto"`` (default: adaptive with the exact
        Hessian, monotone with L-BFGS), ``"adaptive"`` or ``"monotone"``.
    print_level : int
        IPOPT's print level 0 … 12 (0: silent).
    coulomb_epsilon : float
        Coulomb smoothing ``tanh(v / eps)``, rad/s.
    coulomb_homotopy : float or None
        For robots with Coulomb friction, first solve with this (wider)
        smoothing width and shrink it by √10 per solve down to
        ``coulomb_epsilon``, each solve starting from the last (IPOPT rarely
        converges directly at a small width: the friction torque then jumps
        by ``2 r`` within a few ``eps`` of zero speed).  None (default): no
        continuation; on the UR5 it cost more iterations than it saved.
    samples_per_interval : int
        Extra trajectory samples inside each interval (0: nodes only).
    replay_step : float
        Largest RK4 substep of the sampler, s.
    expand : bool
        Expand the NLP to CasADi SX (faster evaluation, slower set-up).
    limit_refinements : int
        Limits are imposed at the nodes and collocation points only; between
        them the held control can carry a joint position, speed or
        acceleration past its limit by O(h²).  After a successful solve the
        controls are replayed through the robot's dynamics (as the sampler
        does); where a limit is exceeded by more than ``limit_tolerance``
        (relative), the bounds of that joint are tightened by twice the excess
        on every interval that comes that close to the limit, and IPOPT is
        restarted from the solution, up to this many times (0: never).  The
        result is the converged iterate with the smallest excess
        (``OCPResult.limit_excess``).
    limit_tolerance : float
        Relative excess tolerated between nodes before the bounds are
        tightened (default 1e-7).  A result whose ``limit_excess`` stays above
        ``1 +`` :meth:`limit_status_tolerance` (``max(limit_tolerance, 1e-6)``,
        1e-6 being ``Trajectory.audit``'s default tolerance; ``1e-5`` with
        Coulomb friction) has status ``LIMITS_EXCEEDED``.
    replay_tolerance : float
        Largest ``|q|`` gap, rad, between the end of an interval replayed
        through the robot's dynamics under its held torque and the next node
        (``OCPResult.replay_gap``) for which the result is ok; above it the
        status is ``INACCURATE``: the returned motion jumps by that much at the
        node, and the nodes are not where the torques take the robot.
        Default :data:`REPLAY_TOL` (``1e-3``).
    warm_start_guess : bool or None
        Start IPOPT close to a trajectory guess (:data:`GUESS_WARM_START`:
        a small first barrier parameter and bound push) instead of re-centring
        it between its bounds.  None (default): with L-BFGS only, whose
        monotone barrier update otherwise starts at ``mu = 0.1`` and pushes
        the guess away; from the DP guess the UR5 tasks then take 75, 48 and
        174 iterations instead of 208, 98 and 337.  With the exact Hessian and
        the adaptive barrier it sent Hermite–Simpson from a PtP path on the
        seed arm into the worse optimum (docs/ocp.md).  Nor with a ``scene``
        (obstacle constraints), where it stalled IPOPT (docs/ocp.md,
        "Obstacles").  Costs a second IPOPT object (built on first use,
        counted in ``OCPResult.timing.build``).
    torque_state : bool or None
        Take the torque as a state and its rate as the control (held on each
        interval): the torque is then piecewise linear and continuous, the
        acceleration continuous, ``|τ̇| <= max_torque_rate`` a bound on the
        control and the jerk bounded by the change of ``q̈`` across each
        interval (docs/ocp.md, "Jerk and torque-rate limits").  The torque
        starts and ends at the boundary's static torque, so the acceleration
        starts and ends at 0.  False: the torque held on each interval (it
        jumps at every node).  None (default): True where the robot sets
        ``max_joint_jerk`` or ``max_torque_rate``.
    period : float
        Controller period ``T``, s, at which the motion's jerk and torque rate
        are checked (``Trajectory.audit(robot, period=T)``: a jump of ``q̈``
        or of the torque counts as ``Δ / T``); default 1 ms, a 1 kHz
        controller.  The replayed motion is continuous only up to its replay
        gap at the nodes, which continuous time would count as an infinite
        jerk.
    ipopt : dict
        Further raw IPOPT options (``{"bound_push": 1e-6}``), applied last.
        Each is checked here against IPOPT's own registry of options: an
        unknown name, a value of the wrong type or out of range, or a string
        IPOPT does not take raises :class:`cpptp.errors.CpptpValueError`
        naming the option, the value and what IPOPT allows.
    """

    tolerance: float | None = None
    acceptable_tolerance: float = 1e-5
    max_iter: int = 1000
    max_wall_time: float | None = None
    hessian: Hessian = Hessian.AUTO
    mu_strategy: MuStrategy = MuStrategy.AUTO
    print_level: int = 0
    coulomb_epsilon: float = DEFAULT_COULOMB_EPSILON
    coulomb_homotopy: float | None = None
    samples_per_interval: int = 0
    replay_step: float = 1e-3
    expand: bool = True
    limit_refinements: int = 4
    limit_tolerance: float = 1e-7
    replay_tolerance: float = REPLAY_TOL
    warm_start_guess: bool | None = None
    torque_state: bool | None = None
    period: float = DEFAULT_PERIOD
    ipopt: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("tolerance", "acceptable_tolerance", "coulomb_epsilon", "replay_step", "limit_tolerance",
                     "replay_tolerance"):
            check.positive(f"SolverOptions.{name}", getattr(self, name), allow_none=name == "tolerance")
        check.positive("SolverOptions.coulomb_homotopy", self.coulomb_homotopy, allow_none=True)
        check.positive("SolverOptions.max_wall_time", self.max_wall_time, allow_none=True, unit="s")
        for name, lo in (("max_iter", 0), ("print_level", 0), ("samples_per_interval", 0),
                         ("limit_refinements", 0)):
            check.integer(f"SolverOptions.{name}", getattr(self, name), lower=lo)
        check.boolean("SolverOptions.expand", self.expand)
        if self.print_level > 12:
            raise CpptpValueError(f"SolverOptions.print_level = {self.print_level!r} must be <= 12")
        for name, cls in (("hessian", Hessian), ("mu_strategy", MuStrategy)):
            object.__setattr__(self, name, check.member(f"SolverOptions.{name}", getattr(self, name), cls,
                                                        by_value=True))
        if self.warm_start_guess is not None:
            check.boolean("SolverOptions.warm_start_guess", self.warm_start_guess)
        if self.torque_state is not None:
            check.boolean("SolverOptions.torque_state", self.torque_state)
        check.positive("SolverOptions.period", self.period, unit="s")
        check_ipopt_options("SolverOptions.ipopt", self.ipopt)

    def resolved_torque_state(self, robot: Robot) -> bool:
        """Whether the torque is a state (its rate the control) for ``robot`` (None: where it sets a rate limit)."""
        if self.torque_state is not None:
            return self.torque_state
        return robot.limits.max_joint_jerk is not None or robot.limits.max_torque_rate is not None

    def limit_status_tolerance(self, coulomb: bool = False) -> float:
        """Relative excess between nodes above which the status is ``LIMITS_EXCEEDED``.

        ``max(limit_tolerance, LIMIT_PROMISE_TOL)``; for a robot with Coulomb
        friction (``coulomb=True``) ``max(limit_tolerance, COULOMB_LIMIT_PROMISE_TOL)``.
        """
        floor = COULOMB_LIMIT_PROMISE_TOL if coulomb else LIMIT_PROMISE_TOL
        return max(float(self.limit_tolerance), floor)

    def resolved(self, robot: Robot) -> tuple[Hessian, MuStrategy]:
        """The Hessian and barrier strategy used for ``robot`` (AUTO resolved)."""
        hess = self.hessian
        if hess is Hessian.AUTO:
            closed_form = getattr(robot, "has_closed_form_dynamics", False)
            hess = Hessian.EXACT if closed_form else Hessian.LIMITED_MEMORY
        mu = self.mu_strategy
        if mu is MuStrategy.AUTO:
            mu = MuStrategy.ADAPTIVE if hess is Hessian.EXACT else MuStrategy.MONOTONE
        return hess, mu

    def resolved_warm_start_guess(self, robot: Robot) -> bool:
        """Whether a trajectory guess starts IPOPT warm for ``robot`` (None resolved by the Hessian)."""
        if self.warm_start_guess is not None:
            return self.warm_start_guess
        return self.resolved(robot)[0] is Hessian.LIMITED_MEMORY

    def resolved_tolerance(self, robot: Robot) -> float:
        """IPOPT's ``tol`` used for ``robot`` (a ``tolerance`` of None resolved by the Hessian)."""
        if self.tolerance is not None:
            return float(self.tolerance)
        hess, _ = self.resolved(robot)
        return EXACT_HESSIAN_TOL if hess is Hessian.EXACT else LIMITED_MEMORY_TOL

    def casadi_options(self, robot: Robot) -> dict[str, Any]:
        """The options of CasADi's ``nlpsol("ipopt")`` for ``robot``: IPOPT's as ``"ipopt.<name>"``."""
        hess, mu = self.resolved(robot)
        opts: dict[str, Any] = {
            "ipopt.linear_solver": "mumps",
            "ipopt.tol": self.resolved_tolerance(robot),
            "ipopt.acceptable_tol": self.acceptable_tolerance,
            "ipopt.max_iter": int(self.max_iter),
            "ipopt.print_level": int(self.print_level),
            "ipopt.sb": "yes",
            "ipopt.mu_strategy": mu.value,
            "ipopt.nlp_scaling_method": "gradient-based",
            "ipopt.hessian_approximation": hess.value,
            "print_time": False,
            "expand": bool(self.expand),
            "error_on_fail": False,
        }
        if self.max_wall_time is not None:
            opts["ipopt.max_wall_time"] = float(self.max_wall_time)
        for key, val in self.ipopt.items():
            opts[key if key.startswith("ipopt.") else "ipopt." + key] = val
        return opts
