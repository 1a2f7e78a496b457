"""Optimal control by direct methods with CasADi + IPOPT (docs/theory.md section 7).

Importing this package imports CasADi; ``import cpptp`` does not import it.

    >>> import numpy as np, cpptp.ocp as ocp
    >>> from cpptp.robots import Planar2DoF
    >>> arm = Planar2DoF()
    >>> res = ocp.solve(arm, ocp.MinimumTime(start=[-5, -4], goal=[np.pi / 2, 0]),
    ...                 ocp.Collocation(N=50))                     # doctest: +SKIP
    >>> res.status, res.duration, res.trajectory.audit(arm).ok    # doctest: +SKIP

See docs/ocp.md for the transcriptions, the problems and the IPOPT settings.
"""

from __future__ import annotations

from .dynamics import DEFAULT_COULOMB_EPSILON, SymbolicDynamics, symbolic_dynamics
from .guess import Guess, LinearGuess, duration_estimate
from .problems import Compromise, MinimumEnergy, MinimumTime, Problem, Quadratic, TimeEnergy
from .result import OCPResult, OptimumSignature
from .sampler import HeldControlSampler
from .options import Hessian, MuStrategy, SolverOptions
from .multistart import multistart
from .solver import PreparedOCP, prepare, solve
from .transcription import Collocation, CollocationScheme, HermiteSimpson, Integrator, Method, MultipleShooting

__all__ = [
    "solve", "prepare", "PreparedOCP", "multistart", "SolverOptions", "Hessian", "MuStrategy",
    "OCPResult", "OptimumSignature",
    "Method", "MultipleShooting", "Integrator", "Collocation", "CollocationScheme", "HermiteSimpson",
    "Problem", "MinimumEnergy", "Quadratic", "MinimumTime", "Compromise", "TimeEnergy",
    "Guess", "LinearGuess", "duration_estimate", "HeldControlSampler",
    "SymbolicDynamics", "symbolic_dynamics", "DEFAULT_COULOMB_EPSILON",
]
