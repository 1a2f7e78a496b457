"""Driving NLopt over a :class:`cpptp.ptp.PtPProblem`: the optimiser, its callbacks and its verdict.

:func:`cpptp.ptp.solve` checks the arguments and builds the problem; this
module runs the search and says how it ended.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import validation as check
from ..memory import grid_guard
from ..errors import CpptpValueError
from ..status import Status
from .problem import Evaluation, PtPProblem
from .variables import PathVariables

#: NLopt's tolerance on the clearance constraint, m: a micrometre, far below any safety distance.
CLEARANCE_CONSTRAINT_TOLERANCE = 1e-6
#: Constraint value of a path that cannot be built (its clearance is -inf), m: NLopt needs a
#: finite number, and 1 km is a violation no robot's path comes near.
UNBUILDABLE_VIOLATION = 1e3
#: Fewest intervals of the final re-solve: the DP needs two grid intervals at least (cp.DPOptions).
MIN_FINAL_GRID = 2
#: Default initial step of NLopt as a share of the narrowest bound width: a quarter lets the
#: first simplex span a good part of the box without starting at its corners.
INITIAL_STEP_SHARE = 0.25
#: NLopt's return codes (``nlopt_result``) as NLopt names them: ``solver_status`` of a search.
NLOPT_RESULTS = ("SUCCESS", "STOPVAL_REACHED", "FTOL_REACHED", "XTOL_REACHED", "MAXEVAL_REACHED",
                 "MAXTIME_REACHED", "FAILURE", "INVALID_ARGS", "OUT_OF_MEMORY", "ROUNDOFF_LIMITED",
                 "FORCED_STOP")


class Algorithm(enum.Enum):
    """The NLopt method."""

    BOBYQA = "LN_BOBYQA"
    COBYLA = "LN_COBYLA"
    #: Augmented Lagrangian (``AUGLAG``) with BOBYQA inside: bounds and obstacles.
    AUGLAG_BOBYQA = "AUGLAG"


@dataclass(frozen=True)
class SearchSettings:
    """The checked NLopt arguments of ``ptp.solve`` and ``ptp.multistart``."""

    algorithm: Algorithm
    max_evaluations: int
    relative_tolerance: float
    initial_step: float | None
    final_grid: int | None
    progress: bool


def checked_settings(algorithm: Algorithm, max_evaluations: int, relative_tolerance: float,
                     initial_step: float | None, final_grid: int | None, progress: bool) -> SearchSettings:
    """The :class:`SearchSettings` of these arguments, each checked (raises naming the argument)."""
    algorithm = check.member("algorithm", algorithm, Algorithm)
    max_evaluations = check.integer("max_evaluations", max_evaluations, lower=1)
    relative_tolerance = check.real("relative_tolerance", relative_tolerance, lower=0.0, upper=1.0,
                                    lower_open=True, upper_open=True)
    initial_step = check.positive("initial_step", initial_step, allow_none=True)
    # checked here, before the search, and not by the re-solve after it (which would name ``grid``)
    final_grid = check.integer("final_grid", final_grid, lower=MIN_FINAL_GRID, allow_none=True)
    return SearchSettings(algorithm=algorithm, max_evaluations=max_evaluations,
                          relative_tolerance=relative_tolerance, initial_step=initial_step, final_grid=final_grid,
                          progress=check.boolean("progress", progress))


def final_grid_guard(final_grid: int | None, n_dof: int, levels: int) -> None:
    """Refuse, before the search, a ``final_grid`` whose re-solve cannot fit in memory."""
    if final_grid is not None:
        grid_guard(final_grid, n_dof, levels, name="final_grid")


def initial_step_of(variables: PathVariables, initial_step: float | None) -> float:
    """NLopt's initial step: ``initial_step``, or a share of the narrowest bound that has a width."""
    width = variables.upper - variables.lower
    if not np.any(width > 0):
        raise CpptpValueError("every bound has zero width (lower == upper): nothing to optimise")
    return initial_step if initial_step is not None else INITIAL_STEP_SHARE * float(width[width > 0].min())


class Search:
    """NLopt's objective and constraint on a :class:`PtPProblem`, keeping the best path that keeps clear."""

    def __init__(self, problem: PtPProblem) -> None:
        self.problem = problem
        first = problem.initial
        #: The cheapest feasible evaluation with clearance >= 0 so far (None: none yet).
        self.best: Evaluation | None = first if first.clearance >= 0 else None
        #: Its ``theta``, clipped onto the bounds.
        self.best_theta = problem.variables.initial
        #: The evaluation with the largest clearance so far (what a search that finds none reports).
        self.clearest: Evaluation = first
        #: The tqdm bar of the DP solves while NLopt runs (None: no progress shown).
        self.bar: Any = None

    def evaluate(self, theta: ArrayLike) -> Evaluation:
        """The problem's evaluation of ``theta``; keeps it as the best where it is."""
        out = self.problem.evaluate(theta)
        if out.clearance > self.clearest.clearance:
            self.clearest = out
        if out.feasible and out.clearance >= 0 and (self.best is None or out.cost < self.best.cost):
            variables = self.problem.variables
            self.best = out
            self.best_theta = np.clip(np.array(theta, dtype=float), variables.lower, variables.upper)
        if self.bar is not None:
            self.bar.update(1)
            if self.best is not None:
                self.bar.set_postfix(best=f"{self.best.cost:.6g}", refresh=False)
        return out

    def objective(self, theta: NDArray[np.float64], grad: NDArray[np.float64]) -> float:
        """NLopt's objective (derivative-free: ``grad`` is empty): the cost of ``theta``."""
        return float(self.evaluate(theta).cost)

    def constraint(self, theta: NDArray[np.float64], grad: NDArray[np.float64]) -> float:
        """NLopt's inequality constraint ``d_safe − dist <= 0``, m (finite for a path that cannot be built)."""
        clear = self.evaluate(theta).clearance
        return float(-clear) if np.isfinite(clear) else UNBUILDABLE_VIOLATION


def optimizer(problem: PtPProblem, settings: SearchSettings, step: float, search: Search) -> Any:
    """The ``nlopt.opt`` of the search: algorithm, bounds, objective, constraint, budget, tolerances, step."""
    import nlopt

    variables = problem.variables
    algorithm = settings.algorithm
    constrained = bool(problem.obstacles) or problem.scene is not None
    if constrained and algorithm is Algorithm.BOBYQA:
        algorithm = Algorithm.AUGLAG_BOBYQA
    if algorithm is Algorithm.AUGLAG_BOBYQA:
        opt = nlopt.opt(nlopt.AUGLAG, variables.size)
        local = nlopt.opt(nlopt.LN_BOBYQA, variables.size)
        local.set_ftol_rel(settings.relative_tolerance)
        local.set_xtol_rel(settings.relative_tolerance)
        opt.set_local_optimizer(local)
    else:
        opt = nlopt.opt(getattr(nlopt, algorithm.value), variables.size)
    opt.set_lower_bounds(variables.lower)
    opt.set_upper_bounds(variables.upper)
    opt.set_min_objective(search.objective)
    if constrained:
        # one constraint, the smaller margin of the tool's spheres and the links' scene clearance
        opt.add_inequality_constraint(search.constraint, CLEARANCE_CONSTRAINT_TOLERANCE)
    opt.set_maxeval(int(settings.max_evaluations))
    opt.set_ftol_rel(settings.relative_tolerance)
    opt.set_xtol_rel(settings.relative_tolerance)
    opt.set_initial_step(step)
    return opt


def result_name(code: int) -> str:
    """The name of NLopt's return code ``code`` (``"XTOL_REACHED"``; the number where NLopt has no name for it)."""
    import nlopt

    for name in NLOPT_RESULTS:
        if getattr(nlopt, name) == code:
            return name
    return str(code)


@dataclass(frozen=True)
class NLoptOutcome:
    """How NLopt ended.

    Attributes
    ----------
    code : int or None
        NLopt's result code where ``optimize`` returned; None where it raised.
    message : str
        That in words (the exception where it raised).
    solver_status : str
        The name of NLopt's last result code (:data:`NLOPT_RESULTS`), where it raised too
        (``"FORCED_STOP"`` where the objective raised, ``"ROUNDOFF_LIMITED"``, ...).
    """

    code: int | None
    message: str
    solver_status: str


def run_nlopt(problem: PtPProblem, settings: SearchSettings, start: NDArray[np.float64], step: float,
              search: Search) -> NLoptOutcome:
    """Run NLopt from ``theta = start`` (with a tqdm bar where asked); ``search`` keeps the best path."""
    import nlopt

    opt = optimizer(problem, settings, step, search)
    if settings.progress:
        from tqdm import tqdm

        search.bar = tqdm(total=int(settings.max_evaluations), desc="PtP search", unit="solve", leave=False)
    try:
        opt.optimize(start)
        code = opt.last_optimize_result()
    except (nlopt.RoundoffLimited, RuntimeError, ValueError) as exc:
        return NLoptOutcome(code=None, message=f"NLopt stopped: {type(exc).__name__}: {exc}",
                            solver_status=result_name(opt.last_optimize_result()))
    finally:
        if search.bar is not None:
            search.bar.close()
    return NLoptOutcome(code=code, message=f"NLopt result {code}", solver_status=result_name(code))


@dataclass(frozen=True, eq=False)
class Verdict:
    """How a search ended (status, NLopt's code name, message), with the evaluation and ``theta`` it hands out."""

    status: Status
    solver_status: str
    message: str
    chosen: Evaluation
    theta: NDArray[np.float64]


def closest_text(clearest: Evaluation) -> str:
    """What the clearest evaluated path came to, in words (the closest pair and its depth in a scene)."""
    if not np.isfinite(clearest.clearance):
        return ""
    text = f"; the clearest evaluated path comes {-clearest.clearance:.6g} m short of it"
    links = clearest.link_clearance
    if links is not None and not links.ok:
        text += f" ({links.message})"
    return text


def verdict_of(outcome: NLoptOutcome, search: Search) -> Verdict:
    """The :class:`Verdict` of NLopt's ``outcome``: the initial path if no path kept the safety distance.

    ``OK`` where NLopt stopped on a tolerance (a positive code other than its budget),
    ``MAX_EVALUATIONS`` at its evaluation budget (the best path so far is a feasible motion),
    ``FAILED`` where it failed or raised; ``CONSTRAINT_VIOLATED`` before all of these.
    """
    import nlopt

    if search.best is None:
        return Verdict(status=Status.CONSTRAINT_VIOLATED, solver_status=outcome.solver_status,
                       message=f"{outcome.message}; no evaluated path kept the safety distance"
                               f"{closest_text(search.clearest)}",
                       chosen=search.problem.initial, theta=search.problem.variables.initial)
    if outcome.code == nlopt.MAXEVAL_REACHED:
        status, message = Status.MAX_EVALUATIONS, f"{outcome.message} (evaluation budget spent)"
    elif outcome.code is not None and outcome.code > 0:
        status, message = Status.OK, f"{outcome.message} (tolerance reached)"
    else:
        status, message = Status.FAILED, outcome.message
    return Verdict(status=status, solver_status=outcome.solver_status, message=message, chosen=search.best,
                   theta=search.best_theta)
