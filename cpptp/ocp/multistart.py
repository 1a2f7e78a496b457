"""``cpptp.ocp.multistart``: one prepared NLP solved from several initial guesses, the best kept."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..result import MultiStartResult, Optimum, Timing
from ..robots.base import Robot
from .guess import GuessEvaluator, LinearGuess
from .options import SolverOptions
from .problems import Problem
from .result import OCPResult
from .solver import PreparedOCP
from .transcription import Method

if TYPE_CHECKING:
    from ..scene import Scene


@checked_keywords
def multistart(robot: Robot, problem: Problem, method: Method, starts: int = 8, seed: int = 0, spread: float = 1.0,
               include_default: bool = True, options: SolverOptions | None = None,
               relative_tolerance: float = 1e-3, *, scene: Scene | None = None,
               safety_distance: float = 0.0) -> MultiStartResult:
    """Solve from several initial guesses and keep the best.

    Guesses: the default linear one (if ``include_default``), then ``starts``
    random ones, each a :class:`LinearGuess` through one via point
    ``(start + goal)/2 + spread · N(0, 1)`` rad per joint and, for free-time
    problems, a duration drawn from ``[0.7, 1.5] ×`` the default estimate.

    Parameters
    ----------
    robot, problem, method, options
        As for :func:`cpptp.ocp.solve`; the NLP is built once for every start.
    starts : int
        Random guesses, >= 0.
    seed : int
        Seed of ``numpy.random.default_rng`` drawing the via points and durations.
    spread : float
        Standard deviation of the via points about the middle of the motion, rad.
    include_default : bool
        Solve from the default linear guess first.
    relative_tolerance : float
        Converged starts whose costs differ by less than this (relative) are one optimum.
    scene, safety_distance
        As for :func:`cpptp.ocp.solve`: every start keeps the links clear of the
        obstacles, and each run's motion is checked exactly (a start whose
        motion collides is ``CONSTRAINT_VIOLATED``, not ok).

    Returns
    -------
    cpptp.MultiStartResult
        ``best``: the ok :class:`OCPResult` with the lowest cost; if none is
        ok, the converged one (``OCPResult.converged``: its motion exceeds a
        limit or misses a node) with the lowest cost; if none converged, the
        one with the smallest constraint violation.  ``status`` is the best
        run's; ``message`` says how many starts ended ok and gives the best
        run's message.  ``runs``: every start's :class:`OCPResult`, in order
        (the default guess first when included).  ``optima``: the distinct
        optima of the NLP found by the converged starts (ok or not), best
        first, each an :class:`cpptp.Optimum` whose ``runs`` are start indices
        and whose ``label`` is the torque-arc structure
        (:class:`OptimumSignature`).  ``timing``: ``build`` the NLP, once;
        ``setup`` and ``solve`` summed over the starts; ``total`` the whole call, s.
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
    prepared = PreparedOCP(robot, problem, method, options, scene=scene, safety_distance=safety_distance)
    terms = prepared.terms
    n = robot.n_dof
    rng = np.random.default_rng(seed)
    base = GuessEvaluator(robot, terms, LinearGuess()).duration
    guesses = [LinearGuess()] if include_default else []
    for _ in range(int(starts)):
        via = 0.5 * (terms.x0[:n] + terms.xe[:n]) + spread * rng.normal(size=n)
        dur = base * rng.uniform(0.7, 1.5) if terms.duration is None else None
        guesses.append(LinearGuess(duration=dur, via=(via,)))
    runs = [prepared.solve(g) for g in guesses]
    best = _best(runs)
    ended_ok = sum(r.ok for r in runs)
    timing = Timing(build=prepared.build_time, setup=sum(r.timing.setup for r in runs),
                    solve=sum(r.timing.solve for r in runs), total=time.perf_counter() - t_start)
    return MultiStartResult(status=best.status,
                            message=f"{ended_ok} of {len(runs)} starts ended ok; the best: {best.message}",
                            best=best, runs=runs, optima=_optima(runs, relative_tolerance), timing=timing)


def _best(runs: list[OCPResult]) -> OCPResult:
    """The cheapest ok run, else the cheapest converged one, else the one with the smallest violation."""
    ok = [r for r in runs if r.ok]
    # an NLP optimum whose motion misses a node or passes a limit is still an optimum of the NLP
    converged = [r for r in runs if r.converged]
    if ok or converged:
        return min(ok or converged, key=lambda r: r.cost)
    return min(runs, key=lambda r: r.constraint_violation if np.isfinite(r.constraint_violation) else np.inf)


def _optima(runs: list[OCPResult], relative_tolerance: float) -> list[Optimum]:
    """The converged runs grouped by cost, cheapest first: a group spans ``relative_tolerance`` of its first cost."""
    groups: list[tuple[OCPResult, list[int]]] = []          # (first run, start indices)
    for i, r in sorted(((i, r) for i, r in enumerate(runs) if r.converged), key=lambda ir: ir[1].cost):
        if groups and abs(r.cost - groups[-1][0].cost) <= relative_tolerance * abs(groups[-1][0].cost):
            groups[-1][1].append(i)
        else:
            groups.append((r, [i]))
    return [Optimum(cost=r.cost, duration=r.duration, runs=tuple(indices),
                    label=r.optimum.label if r.optimum else "") for r, indices in groups]
