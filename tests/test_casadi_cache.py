"""IPOPT solver objects of one NLP share its derivatives (cpptp/ocp/ipopt_objects.py) and solve as fresh ones.

The reference is what each object was before: ``ca.nlpsol`` on the NLP's MX
graph with the same options, its own derivatives and CasADi's ``nlp_grad``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

ca = pytest.importorskip("casadi")

from cpptp import ocp  # noqa: E402
from cpptp.ocp import ipopt_objects  # noqa: E402
from cpptp.ocp.guess import GuessEvaluator  # noqa: E402
from cpptp.ocp.options import GUESS_WARM_START  # noqa: E402
from cpptp.ocp.solver import MULTIPLIER_WARM_START  # noqa: E402
from cpptp.ocp.stop_callback import with_stop_callback  # noqa: E402
from cpptp.robots import Planar2DoF  # noqa: E402

START, GOAL = np.array([-5.0, -4.0]), np.array([math.pi / 2, 0.0])
DERIVATIVES = ("nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


@pytest.fixture(scope="module")
def arm():
    return Planar2DoF()


def _prepared(arm, hessian="exact", expand=True):
    options = ocp.SolverOptions(hessian=hessian, expand=expand, warm_start_guess=True)
    return ocp.prepare(arm, ocp.MinimumTime(START, GOAL), ocp.Collocation(N=15), options)


def _run(solver, prep, x0, lam=None):
    """One IPOPT call from ``x0`` (and multipliers): (solution arrays, iterations, IPOPT's return status)."""
    nlp = prep.nlp
    warm = {} if lam is None else dict(lam_x0=lam[0], lam_g0=lam[1])
    sol = solver(x0=x0, p=prep.options.coulomb_epsilon, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg,
                 **warm)
    stats = solver.stats()
    return ({k: np.asarray(v, dtype=float).ravel() for k, v in sol.items()}, int(stats["iter_count"]),
            stats["return_status"])


def _assert_same_solve(ours, fresh):
    (a, it_a, st_a), (b, it_b, st_b) = ours, fresh
    assert (it_a, st_a) == (it_b, st_b)
    assert it_a > 0                                  # a solve that did iterate, not a start at the optimum
    for key in ("x", "f", "g", "lam_x", "lam_g"):
        np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9, err_msg=key)
    assert np.all(np.isnan(a["lam_p"])) and np.all(np.isfinite(b["lam_p"]))   # the one output dropped


@pytest.mark.parametrize("hessian", ["exact", "limited-memory"])
def test_later_objects_take_the_first_ones_derivatives_and_solve_as_fresh_ones(arm, hessian):
    prep = _prepared(arm, hessian)
    first = prep.solver
    guess_obj, _ = prep.guess_solver("trajectory")
    warm_obj, _ = prep.warm_solver()
    shared = [f for f in DERIVATIVES if first.has_function(f)]
    assert shared == (list(DERIVATIVES) if hessian == "exact" else ["nlp_grad_f", "nlp_jac_g"])
    for later in (guess_obj, warm_obj):
        assert not later.has_function("nlp_grad")
        # the very functions of the first object, not a second differentiation of the graph
        assert [hash(later.get_function(f)) for f in shared] == [hash(first.get_function(f)) for f in shared]
    base = with_stop_callback(prep.options.casadi_options(arm))
    x0 = prep.nlp.initial(GuessEvaluator(arm, prep.terms, None))
    fresh_first = ca.nlpsol("fresh", "ipopt", prep.nlp.nlp, base)
    first_run = _run(first, prep, x0)
    _assert_same_solve(first_run, _run(fresh_first, prep, x0))
    guess_opts = {**base, **{k: v for k, v in GUESS_WARM_START.items() if k not in base}}
    fresh_guess = ca.nlpsol("fresh_guess", "ipopt", prep.nlp.nlp, guess_opts)
    _assert_same_solve(_run(guess_obj, prep, x0), _run(fresh_guess, prep, x0))
    # multipliers of the solution, from the default guess's point: a warm start that has to iterate
    lam = (first_run[0]["lam_x"], first_run[0]["lam_g"])
    fresh_warm = ca.nlpsol("fresh_warm", "ipopt", prep.nlp.nlp, {**base, **MULTIPLIER_WARM_START})
    _assert_same_solve(_run(warm_obj, prep, x0, lam), _run(fresh_warm, prep, x0, lam))


def test_a_later_object_keeps_the_stop_callback(arm, monkeypatch):
    prep = _prepared(arm)
    warm_obj, _ = prep.warm_solver()
    assert hash(warm_obj.get_function("nlp_jac_g")) == hash(prep.solver.get_function("nlp_jac_g"))
    monkeypatch.setattr("cpptp.ocp.stop_callback.interrupt_requested", lambda: True)
    x0 = prep.nlp.initial(GuessEvaluator(arm, prep.terms, None))
    lam = (np.zeros(x0.size), np.zeros(prep.nlp.lbg.size))
    assert _run(warm_obj, prep, x0, lam)[2] == "User_Requested_Stop"


def test_prepared_solve_is_the_one_of_fresh_objects(arm, monkeypatch):
    """A whole ``solve`` (guess warm start, tightening restarts from multipliers) as with the objects of before."""
    options = ocp.SolverOptions(hessian="limited-memory", warm_start_guess=True)
    problem, method = ocp.MinimumTime(START, GOAL), ocp.Collocation(N=15)
    guess = ocp.solve(arm, problem, ocp.Collocation(N=8)).trajectory
    ours = ocp.prepare(arm, problem, method, options)
    res = ours.solve(guess)
    assert not ours.warm_solver()[0].has_function("nlp_grad")

    def fresh(self, name, opts):
        return ca.nlpsol(name, "ipopt", self._nlp, opts)

    monkeypatch.setattr(ipopt_objects.IpoptObjects, "solver", fresh)
    before = ocp.prepare(arm, problem, method, options)
    ref = before.solve(guess)
    assert before.warm_solver()[0].has_function("nlp_grad")       # the monkeypatch took: objects of before
    assert res.refinements == ref.refinements and res.refinements >= 1   # the multiplier warm start ran
    assert (res.status, res.iterations, res.guess) == (ref.status, ref.iterations, ref.guess)
    assert res.guess == "trajectory"
    np.testing.assert_allclose(res.x_nodes, ref.x_nodes, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.u, ref.u, rtol=0, atol=1e-9)
    assert abs(res.duration - ref.duration) <= 1e-9


def test_objects_of_another_expand_build_their_own_functions(arm):
    prep = _prepared(arm)
    objects = ipopt_objects.IpoptObjects(prep.nlp.nlp)
    base = with_stop_callback(prep.options.casadi_options(arm))
    sx = objects.solver("sx", {**base, "expand": True})
    mx = objects.solver("mx", {**base, "expand": False})
    assert sx.oracle().is_a("SXFunction") and mx.oracle().is_a("MXFunction")
    assert hash(mx.get_function("nlp_jac_g")) != hash(sx.get_function("nlp_jac_g"))
    again = objects.solver("mx_again", {**base, "expand": False})
    assert hash(again.get_function("nlp_jac_g")) == hash(mx.get_function("nlp_jac_g"))
    x0 = prep.nlp.initial(GuessEvaluator(arm, prep.terms, None))
    fresh_mx = ca.nlpsol("fresh_mx", "ipopt", prep.nlp.nlp, {**base, "expand": False})
    _assert_same_solve(_run(again, prep, x0), _run(fresh_mx, prep, x0))
