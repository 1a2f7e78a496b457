"""IPOPT solver objects of one NLP that share its expanded graph and its derivatives (internal).

Before IPOPT starts, ``ca.nlpsol("ipopt")`` spends seconds on a 6- or 7-joint
robot: CasADi expands the NLP's MX graph into SX and differentiates it, the
constraint Jacobian taking most of the time (benchmarks/RESULTS.md, "Where an
OCP build spends its time").  A :class:`cpptp.ocp.PreparedOCP` needs up to
three solver objects of the same NLP that differ only in IPOPT's options: the
first solve, the warm start from a trajectory guess and the restarts from the
multipliers.  :class:`IpoptObjects` builds the functions with the first object
and hands them to the others (``nlpsol``'s ``grad_f``, ``jac_g`` and
``hess_lag`` options, over the first object's expanded oracle).  That is
sound: they are the very functions the others would build from the same graph
with the same ``expand``, so IPOPT's iterates are bit for bit those of a fresh
object (tests/test_casadi_cache.py).

No object builds CasADi's ``nlp_grad`` (option ``no_nlp_grad``): CasADi
evaluates it only after a solve, for ``lam_p``, the multiplier of the NLP's
parameter (the Coulomb smoothing width), which cpptp does not read; a
solution's ``lam_p`` is NaN.

Nothing is kept on disk between runs: CasADi deserialises these SX functions
no faster than it builds them, and the robot's own CasADi functions
(:func:`cpptp.ocp.symbolic_dynamics`) take a hundredth of the build (the same
section of benchmarks/RESULTS.md), so a cache file would cost disk space and a
trust question (a file that is loaded) and save no time.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import casadi as ca

__all__ = ["IpoptObjects", "WITHOUT_NLP_GRAD", "SHARED_FUNCTIONS"]

#: ``nlpsol`` options of every object: no ``nlp_grad`` function, so no ``lam_p`` (NaN).
WITHOUT_NLP_GRAD: Mapping[str, bool] = MappingProxyType({"no_nlp_grad": True, "calc_lam_p": False})

#: The derivatives handed on: IPOPT interface option -> the name of the function it replaces.
SHARED_FUNCTIONS: Mapping[str, str] = MappingProxyType(
    {"grad_f": "nlp_grad_f", "jac_g": "nlp_jac_g", "hess_lag": "nlp_hess_l"})


class IpoptObjects:
    """Makes IPOPT solver objects of one NLP; each after the first reuses the first's functions.

    Parameters
    ----------
    nlp : dict
        CasADi's NLP, ``{"x": MX (n_x,), "p": MX, "f": MX (1,), "g": MX (n_g,)}``
        (:class:`cpptp.ocp.nlp.NLP`'s ``nlp``).
    """

    def __init__(self, nlp: dict[str, ca.MX]) -> None:
        self._nlp = nlp
        #: Whether the functions below come from an expanded (SX) oracle; None: none built yet.
        self._expand: bool | None = None
        self._oracle: ca.Function | None = None
        self._functions: dict[str, ca.Function] = {}

    def solver(self, name: str, options: dict[str, Any]) -> ca.Function:
        """``ca.nlpsol(name, "ipopt", nlp, options)``, on the functions already built where there are some.

        Parameters
        ----------
        name : str
            The solver object's name.
        options : dict
            ``nlpsol``'s options (IPOPT's as ``"ipopt.<name>"``); ``expand``
            decides which functions can be shared: those of an object built
            with the same ``expand``.

        Returns
        -------
        casadi.Function
            The solver object.
        """
        expand = bool(options.get("expand", False))
        opts = {**options, **WITHOUT_NLP_GRAD}
        if self._oracle is None or expand != self._expand:
            solver = ca.nlpsol(name, "ipopt", self._nlp, opts)
            self._oracle, self._expand, self._functions = solver.oracle(), expand, {}
        else:
            solver = ca.nlpsol(name, "ipopt", self._oracle, {**opts, **self._functions})
        # an object with the exact Hessian after one with L-BFGS adds nlp_hess_l
        for option, function in SHARED_FUNCTIONS.items():
            if option not in self._functions and solver.has_function(function):
                self._functions[option] = solver.get_function(function)
        return solver
