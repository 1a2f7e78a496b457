"""Seeded random CP problems (issue 9): every result is safe to send, or a located infeasibility.

Each problem (tests/robustness_cases.py) is either feasible, and then its
trajectory passes ``Trajectory.audit`` at the default tolerance at 1 ms, or
infeasible with a status whose message names the ``s`` where it fails; a path
that leaves the joint range is ``INFEASIBLE_POSITION``.  Without friction (and
without a joint range, which toppra does not know) toppra agrees on
feasibility (where toppra's own profile meets the limits at its grid points:
it can end faster than a joint-speed limit allows), and the DP's t_e lies between toppra's (same grid, constraints at
both ends of every interval) and toppra's plus the stated cost of holding the
limits between grid points.
"""

import math
from functools import lru_cache

import numpy as np
import pytest

from cpptp import Status
from cpptp.cp import DPOptions, solve
from cpptp.reference import Scheme, toppra_solve
from robustness_cases import QUICK_GRIDS, SLOW_GRIDS, leaves_range, problem, toppra_profile_admissible

QUICK_SEED, QUICK_COUNT = 9, 100
SLOW_SEED, SLOW_COUNT = 90, 500
#: toppra's seidel solver and the DP agree this closely on the same discretisation.
TOPPRA_RTOL = 5e-4


def throughout_cost_bound(grid: int) -> float:
    """Largest relative t_e cost of holding the limits between grid points (docs/cp.md).

    It falls as 1/N²; the constant covers the worst of the measured suites
    (benchmarks/robustness.py: 4.1 % at N = 100, 0.75 % at N = 200), and 0.1 % from N = 708 on.
    """
    return max(500.0 / grid ** 2, 1e-3)


def check(p, res=None):
    res = solve(p.robot, p.path, options=DPOptions(grid=p.grid), **p.speeds) if res is None else res
    if leaves_range(p):
        assert res.status is Status.INFEASIBLE_POSITION, p.label
    else:
        assert res.status is not Status.INFEASIBLE_POSITION, (p.label, res.message)
    if res.ok:
        audit = res.trajectory.audit(p.robot, dt=1e-3)
        assert audit.ok, f"{p.label}: {audit}"
        assert math.isfinite(res.duration) and res.duration > 0
    else:
        assert res.trajectory is None and math.isnan(res.duration)
        assert res.fail_s is not None and 0.0 <= res.fail_s <= 1.0, p.label
        assert f"s = {res.fail_s:.6g}" in res.message, (p.label, res.message)
    if p.frictionless and not p.has_range:
        ref = toppra_solve(p.robot, p.path, grid=p.grid, scheme=Scheme.INTERPOLATION, **p.speeds)
        toppra_feasible = bool(np.isfinite(ref.duration)) and toppra_profile_admissible(p, ref)
        assert res.ok == toppra_feasible, (p.label, res.message)
        if res.ok:
            excess = res.duration / ref.duration - 1.0
            assert -TOPPRA_RTOL <= excess <= throughout_cost_bound(p.grid) + TOPPRA_RTOL, (p.label, excess)
    return res


@lru_cache(maxsize=None)
def _quick(k):
    p = problem(QUICK_SEED, k, QUICK_GRIDS)
    return p, solve(p.robot, p.path, options=DPOptions(grid=p.grid), **p.speeds)


@pytest.mark.parametrize("k", range(QUICK_COUNT))
def test_random_problem(k):
    check(*_quick(k))


def test_quick_suite_has_both_outcomes():
    """The suite is not trivially feasible (or infeasible): both kinds occur, also in range."""
    statuses = [_quick(k)[1].status for k in range(QUICK_COUNT)]
    assert sum(s.ok for s in statuses) >= 30
    assert sum(not s.ok for s in statuses) >= 5
    assert Status.INFEASIBLE_POSITION in statuses


@pytest.mark.slow
def test_random_problems_slow():
    failures = []
    for k in range(SLOW_COUNT):
        p = problem(SLOW_SEED, k, SLOW_GRIDS)
        try:
            check(p)
        except AssertionError as exc:
            failures.append(f"{p.label}: {exc}")
    assert not failures, "\n".join(failures[:20])
