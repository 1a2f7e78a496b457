"""``cpptp.ocp.multistart``: one prepared NLP solved from several initial guesses, the best kept."""

from __future__ import annotations

import time

import numpy as np

from ..errors import CpptpValueError
from ..result import Timing
from .guess import GuessEvaluator, LinearGuess
from .options import SolverOptions
from .result import MultiStartResult
from .solver import PreparedOCP


def multistart(robot, problem, method, starts: int = 8, seed: int = 0, spread: float = 1.0,
               include_default: bool = True, options: SolverOptions | None = None,
               relative_tolerance: float = 1e-3) -> MultiStartResult:
    """Solve from several initial guesses and keep the best.

    Guesses: the default linear one (if ``include_default``), then ``starts``
    random ones, each a :class:`LinearGuess` through one via point
    ``(start + goal)/2 + spread · N(0, 1)`` rad per joint and, for free-time
    problems, a duration drawn from ``[0.7, 1.5] ×`` the default estimate.

    ``relative_tolerance``: results whose costs differ by less than this
    (relative) are one optimum.

    Returns
    -------
    MultiStartResult
        ``best``, every result, and the distinct optima found.
    """
    t_start = time.perf_counter()
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 0:
        raise CpptpValueError(f"starts = {starts!r} must be an integer >= 0")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise CpptpValueError(f"seed = {seed!r} must be an integer >= 0")
    for name, val in (("spread", spread), ("relative_tolerance", relative_tolerance)):
        if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)) \
                or not (np.isfinite(val) and val >= 0):
            raise CpptpValueError(f"{name} = {val!r} must be a finite number >= 0")
    if starts == 0 and not include_default:
        raise CpptpValueError("multistart needs starts >= 1 or include_default=True")
    prepared = PreparedOCP(robot, problem, method, options)
    terms = prepared.terms
    n = robot.n_dof
    rng = np.random.default_rng(seed)
    base = GuessEvaluator(robot, terms, LinearGuess()).duration
    guesses = [LinearGuess()] if include_default else []
    for _ in range(int(starts)):
        via = 0.5 * (terms.x0[:n] + terms.xe[:n]) + spread * rng.normal(size=n)
        dur = base * rng.uniform(0.7, 1.5) if terms.duration is None else None
        guesses.append(LinearGuess(duration=dur, via=(via,)))
    results = [prepared.solve(g) for g in guesses]
    ok = [r for r in results if r.ok]
    # an NLP optimum whose motion misses a node or passes a limit is still an optimum of the NLP
    converged = [r for r in results if r.solver_status.ok]
    if ok or converged:
        best = min(ok or converged, key=lambda r: r.cost)
    else:   # none converged: the least infeasible one
        best = min(results, key=lambda r: r.constraint_violation if np.isfinite(r.constraint_violation) else np.inf)
    optima = []
    for r in sorted(converged, key=lambda r: r.cost):
        if optima and abs(r.cost - optima[-1][0]) <= relative_tolerance * abs(optima[-1][0]):
            o = optima[-1]
            optima[-1] = (o[0], o[1], o[2], o[3] + 1)
        else:
            optima.append((r.cost, r.duration, r.optimum.label if r.optimum else "", 1))
    build = prepared.build_time
    timing = Timing(build=build, setup=sum(r.timing.setup for r in results),
                    solve=sum(r.timing.solve for r in results), total=time.perf_counter() - t_start)
    return MultiStartResult(best=best, results=results, optima=optima, timing=timing)
