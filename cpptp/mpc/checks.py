"""Input checks of :mod:`cpptp.mpc` and their error :class:`MPCValueError`, raised by its entry points."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .. import validation as check
from ..validation import finite_array
from ..errors import CpptpValueError
from ..robots.base import check_boundary_state


class MPCValueError(CpptpValueError):
    """Bad input to :mod:`cpptp.mpc`: a weight, horizon, period, state or option."""


def positive_number(name: str, value: object) -> float:
    """A finite float > 0; bools and strings raise, naming ``name``."""
    return check.positive(name, value, error=MPCValueError)


def nonnegative_number(name: str, value: object) -> float:
    """A finite float >= 0; bools and strings raise, naming ``name``."""
    return check.nonnegative(name, value, error=MPCValueError)


def count(name: str, value: object, minimum: int = 1) -> int:
    """An integer >= ``minimum`` (bools are not integers), naming ``name`` where it is not."""
    return check.integer(name, value, lower=minimum, error=MPCValueError)


def weight(name: str, value: object, size: int, definite: bool) -> NDArray[np.float64]:
    """A symmetric weight matrix ``(size, size)``: positive definite or semidefinite.

    A scalar becomes ``value * I``, a vector the diagonal.
    """
    return check.weight_matrix(name, value, size, definite=definite, error=MPCValueError)


def full_state(name: str, value: object, n: int) -> NDArray[np.float64]:
    """A state ``(q, q̇)`` of shape ``(2n,)``; a joint vector ``(n,)`` means at rest."""
    return check_boundary_state(name, value, n, error=MPCValueError)


def measured_state(name: str, value: object, n: int) -> NDArray[np.float64]:
    """A measured state: exactly shape ``(2n,)``, finite."""
    arr = finite_array(name, value, error=MPCValueError)
    if arr.shape != (2 * n,):
        raise MPCValueError(f"{name} must have shape ({2 * n},) (q, qd) for a robot with {n} joints, "
                            f"got shape {arr.shape}")
    return arr
