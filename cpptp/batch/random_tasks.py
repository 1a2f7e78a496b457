"""Seeded random tasks made in memory (:func:`random_tasks`), so that a batch can be tried without files.

Each task is a straight joint path between two random configurations
within the robot's joint range (and within ``spread`` rad of zero, since
the UR5's range of ±2π would make most motions several turns long), each
one the robot can hold at rest (its gravity torque within the torque
limits).  The same ``(robot, seed, n)`` gives the same tasks, on any machine.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from .. import validation as check
from ..errors import CpptpValueError
from ..keywords import checked_keywords
from ..tasks import ComparisonMethod
from .items import MAX_GRID, BatchTask

__all__ = ["random_tasks", "RANDOM_METHODS"]

#: The methods of a random task where none are named: the straight path's DP and a single PtP search.
RANDOM_METHODS = (ComparisonMethod.DP_INITIAL, ComparisonMethod.PTP)
#: Draws per configuration before giving up on one the robot can hold at rest.
_DRAWS = 100


@checked_keywords
def random_tasks(n: int, robot: str = "ur5", seed: int = 0, *,
                 methods: Iterable[ComparisonMethod] = RANDOM_METHODS, spread: float = 1.2, points: int = 4,
                 bound: float = 0.5, grid: int = 300, final_grid: int = 1000,
                 max_evaluations: int = 150) -> list[BatchTask]:
    """``n`` seeded random rest-to-rest tasks of the shipped ``robot``, named ``random_<robot>_s<seed>_<k>``.

    Parameters
    ----------
    n : int
        Number of tasks (≥ 1).
    robot : str
        A shipped robot (:func:`cpptp.robots.available`).
    seed : int
        Seed of ``numpy.random.default_rng``: the same seed gives the same tasks.
    methods : iterable of ComparisonMethod
        The rows of each task.
    spread : float
        Configurations are drawn uniformly in the joint range intersected with ``[-spread, spread]``, rad.
    points, bound : int, float
        Points of the straight initial path (ends included) and the bound of its free points'
        moves (``path.lower = -bound``, ``path.upper = bound``), rad.
    grid, final_grid, max_evaluations : int
        ``dp.grid`` (the PtP search's), ``dp.final_grid`` and ``ptp.max_evaluations``.

    Returns
    -------
    list of BatchTask
        Keyed by the canonical text of each task's mapping and the cpptp version.
    """
    from ..robots import available, load

    n = check.integer("n", n, lower=1)
    seed = check.integer("seed", seed, lower=0)
    spread = check.real("spread", spread, lower=0.0, lower_open=True, unit="rad")
    bound = check.real("bound", bound, lower=0.0, lower_open=True, unit="rad")
    if not isinstance(robot, str) or robot.lower() not in available():
        raise CpptpValueError(f"robot = {robot!r} is not a shipped robot {list(available())}")
    points = check.integer("points", points, lower=3)
    grid = check.integer("grid", grid, lower=2, upper=MAX_GRID)
    final_grid = check.integer("final_grid", final_grid, lower=2, upper=MAX_GRID)
    max_evaluations = check.integer("max_evaluations", max_evaluations, lower=1)
    names = [check.member("methods", m, ComparisonMethod, by_value=True).value for m in methods]
    if not names:
        raise CpptpValueError("methods = () names no method: a task needs at least one row")
    model = load(robot.lower())
    lower, upper = _range(model.limits.lower_position, model.limits.upper_position, model.n_dof, spread)
    rng = np.random.default_rng(seed)
    tasks = []
    for k in range(n):
        start, goal = (_holdable(model, rng, lower, upper) for _ in range(2))
        name = f"random_{robot.lower()}_s{seed}_{k:04d}"
        data: Mapping[str, Any] = {
            "name": name, "description": f"random straight joint path, seed {seed}, task {k}",
            "robot": {"name": robot.lower()}, "start": {"q": start.tolist()}, "goal": {"q": goal.tolist()},
            "path": {"space": "joint", "points": points, "lower": -bound, "upper": bound},
            "dp": {"grid": grid, "final_grid": final_grid}, "ptp": {"max_evaluations": max_evaluations},
            "methods": {"run": names}}
        tasks.append(BatchTask.from_mapping(data, f"<random {robot.lower()} seed {seed} task {k}>"))
    return tasks


def _range(lower: np.ndarray | None, upper: np.ndarray | None, n_dof: int,
           spread: float) -> tuple[np.ndarray, np.ndarray]:
    """The box configurations are drawn from: the joint range (None: unbounded) within ``±spread``, rad."""
    lo = np.full(n_dof, -spread) if lower is None else np.maximum(lower, -spread)
    hi = np.full(n_dof, spread) if upper is None else np.minimum(upper, spread)
    return lo, hi


def _holdable(model: Any, rng: np.random.Generator, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """A configuration in ``[lower, upper]`` whose gravity torque the drives can give (a state at rest)."""
    zero = np.zeros(len(lower))
    for _ in range(_DRAWS):
        q = rng.uniform(lower, upper)
        if np.all(np.abs(model.rnea(q, zero, zero)) <= model.limits.max_torque):
            return q
    raise CpptpValueError(f"no configuration in {_DRAWS} draws within [{lower}, {upper}] rad that the robot "
                          "can hold at rest: its torque limits are below its gravity torque")
