"""The one set of input checks used by every public entry point of cpptp.

Each check returns the value in the form the code below it needs (a float,
an int, a float64 array, an enum member) or raises a
:class:`cpptp.errors.CpptpValueError` (or the subclass given as ``error``)
whose message names the argument and the value, and for per-joint vectors the
joint and the limit, so that a user can find the mistake.

Bools and strings are never numbers here: ``True`` is not 1 Nm and ``"3"`` is
not 3 rad/s.  Values in messages are shown by :func:`describe`, which prints
NumPy scalars as plain numbers (``-1.0``, not ``np.float64(-1.0)``).

The checks here know numbers, arrays, enums and file paths only, and
this module imports nothing of cpptp but its errors.  The checks that know
cpptp's own types sit beside those types: :func:`cpptp.robots.base.check_robot`
and :func:`cpptp.robots.base.check_boundary_state`,
:func:`cpptp.paths.base.check_path`; the memory guards are in
:mod:`cpptp.memory`.
"""

from __future__ import annotations

import numbers
import operator
import os
from enum import Enum
from typing import Any, Literal, Sequence, SupportsIndex, SupportsInt, TypeVar, cast, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import CpptpValueError

#: Longest value representation put into a message; longer ones are cut.
MAX_SHOWN_CHARS = 80
#: Lists up to this many numbers are scanned for bools, which NumPy silently turns
#: into 0.0 and 1.0 when mixed with numbers (``[True, 2.0]``); longer ones are data
#: rather than typed arguments and are not scanned (1.1 s per million entries).
SCANNED_LIST_SIZE = 10_000
#: The type of the ``error`` argument of every check: a subclass of CpptpValueError.
ErrorType = type[CpptpValueError]
_E = TypeVar("_E", bound=Enum)


def describe(value: object) -> str:
    """A short, plain representation of ``value`` for an error message."""
    if isinstance(value, np.generic):
        value = value.item()
    elif isinstance(value, np.ndarray):
        value = value.item() if value.ndim == 0 else (
            value.tolist() if value.size <= 12 else f"<array of shape {value.shape}>")
    text = repr(value)
    if len(text) > MAX_SHOWN_CHARS:
        text = text[:MAX_SHOWN_CHARS - 3] + "..."
    return text


def _is_bool(value: object) -> bool:
    return isinstance(value, (bool, np.bool_)) or (
        isinstance(value, np.ndarray) and value.dtype.kind == "b")


def _as_real(name: str, value: object, error: ErrorType) -> float:
    """``value`` as a float if it is a real number (not a bool, a string or an array)."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if _is_bool(value):
        raise error(f"{name} = {describe(value)} must be a number, not a bool")
    if isinstance(value, (str, bytes)):
        raise error(f"{name} = {describe(value)} must be a number, not a string")
    if not isinstance(value, numbers.Real):
        raise error(f"{name} = {describe(value)} must be a real number, not a {type(value).__name__}")
    try:
        return float(value)
    except OverflowError:
        raise error(f"{name} = {describe(value)} is beyond the float64 range") from None


@overload
def real(name: str, value: object, *, lower: float | None = ..., upper: float | None = ...,
         lower_open: bool = ..., upper_open: bool = ..., allow_none: Literal[False] = ...,
         unit: str = ..., error: ErrorType = ...) -> float: ...
@overload
def real(name: str, value: object, *, lower: float | None = ..., upper: float | None = ...,
         lower_open: bool = ..., upper_open: bool = ..., allow_none: bool,
         unit: str = ..., error: ErrorType = ...) -> float | None: ...
def real(name: str, value: object, *, lower: float | None = None, upper: float | None = None,
         lower_open: bool = False, upper_open: bool = False, allow_none: bool = False,
         unit: str = "", error: ErrorType = CpptpValueError) -> float | None:
    """A finite real number within optional bounds.

    Parameters
    ----------
    name : str
        Argument name for the message.
    value
        The argument.
    lower, upper : float, optional
        Bounds; inclusive unless ``lower_open`` / ``upper_open``.
    allow_none : bool
        Return ``None`` for ``None`` instead of raising.
    unit : str
        Unit shown after the bounds in the message (e.g. ``"s"``).
    error : type
        A subclass of :class:`CpptpValueError` to raise.
    """
    if value is None and allow_none:
        return None
    val = _as_real(name, value, error)
    unit_txt = f" {unit}" if unit else ""
    if not np.isfinite(val):
        raise error(f"{name} = {describe(value)} must be a finite number"
                    f"{_bounds_text(lower, upper, lower_open, upper_open)}{unit_txt}")
    below = lower is not None and (val <= lower if lower_open else val < lower)
    above = upper is not None and (val >= upper if upper_open else val > upper)
    if below or above:
        raise error(f"{name} = {describe(value)}{unit_txt} must be a finite number"
                    f"{_bounds_text(lower, upper, lower_open, upper_open)}{unit_txt}")
    return val


def _bounds_text(lower: float | None, upper: float | None, lower_open: bool, upper_open: bool) -> str:
    if lower is not None and upper is not None:
        return (f" in {'(' if lower_open else '['}{describe(lower)}, "
                f"{describe(upper)}{')' if upper_open else ']'}")
    if lower is not None:
        return f" {'>' if lower_open else '>='} {describe(lower)}"
    if upper is not None:
        return f" {'<' if upper_open else '<='} {describe(upper)}"
    return ""


@overload
def positive(name: str, value: object, *, allow_none: Literal[False] = ..., unit: str = ...,
             error: ErrorType = ...) -> float: ...
@overload
def positive(name: str, value: object, *, allow_none: bool, unit: str = ...,
             error: ErrorType = ...) -> float | None: ...
def positive(name: str, value: object, *, allow_none: bool = False, unit: str = "",
             error: ErrorType = CpptpValueError) -> float | None:
    """A finite real number ``> 0``."""
    return real(name, value, lower=0.0, lower_open=True, allow_none=allow_none, unit=unit, error=error)


@overload
def nonnegative(name: str, value: object, *, allow_none: Literal[False] = ..., unit: str = ...,
                error: ErrorType = ...) -> float: ...
@overload
def nonnegative(name: str, value: object, *, allow_none: bool, unit: str = ...,
                error: ErrorType = ...) -> float | None: ...
def nonnegative(name: str, value: object, *, allow_none: bool = False, unit: str = "",
                error: ErrorType = CpptpValueError) -> float | None:
    """A finite real number ``>= 0``."""
    return real(name, value, lower=0.0, allow_none=allow_none, unit=unit, error=error)


@overload
def integer(name: str, value: object, *, lower: int | None = ..., upper: int | None = ...,
            allow_none: Literal[False] = ..., integral_float: bool = ..., error: ErrorType = ...) -> int: ...
@overload
def integer(name: str, value: object, *, lower: int | None = ..., upper: int | None = ...,
            allow_none: bool, integral_float: bool = ..., error: ErrorType = ...) -> int | None: ...
def integer(name: str, value: object, *, lower: int | None = None, upper: int | None = None,
            allow_none: bool = False, integral_float: bool = False,
            error: ErrorType = CpptpValueError) -> int | None:
    """An integer within optional inclusive bounds (bools are not integers).

    ``integral_float=True`` also accepts a float with an integer value (``3.0``).
    """
    if value is None and allow_none:
        return None
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if _is_bool(value):
        raise error(f"{name} = {describe(value)} must be an integer, not a bool")
    try:
        val = operator.index(cast("SupportsIndex", value))   # a TypeError where it is not one
    except TypeError:
        if integral_float and isinstance(value, numbers.Real) and float(value).is_integer():
            val = int(cast("SupportsInt", value))   # typeshed's numbers.Real has no __int__
        else:
            raise error(f"{name} = {describe(value)} must be an integer") from None
    if (lower is not None and val < lower) or (upper is not None and val > upper):
        raise error(f"{name} = {describe(value)} must be an integer{_bounds_text(lower, upper, False, False)}")
    return int(val)


def boolean(name: str, value: object, error: ErrorType = CpptpValueError) -> bool:
    """``True`` or ``False`` (NumPy bools too); 0, 1 and strings are refused."""
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{name} = {describe(value)} must be True or False")
    return bool(value)


def member(name: str, value: object, enum_type: type[_E], *, by_value: bool = False,
           error: ErrorType = CpptpValueError) -> _E:
    """A member of ``enum_type``; with ``by_value`` also its value (``"rk4"`` for ``Integrator.RK4``)."""
    if isinstance(value, enum_type):
        return value
    if by_value:
        try:
            return enum_type(value)
        except (ValueError, TypeError):
            pass
    options = ", ".join(f"{enum_type.__name__}.{m.name}" + (f" ({m.value!r})" if by_value else "")
                        for m in enum_type)
    raise error(f"{name} = {describe(value)} must be one of {options}")


def instance(name: str, value: object, kind: type | tuple[type, ...], what: str,
             error: ErrorType = CpptpValueError) -> Any:
    """``value`` if it is an instance of ``kind``; ``what`` says what was wanted ("a cpptp Robot")."""
    if not isinstance(value, kind):
        raise error(f"{name} must be {what}, got {describe(value)} (a {type(value).__name__})")
    return value


def _first_non_number(value: object) -> object:
    """The first bool or string inside nested lists and tuples, or None."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, (list, tuple)):
            stack.extend(reversed(item))
        elif _is_bool(item) or isinstance(item, (str, bytes)):
            return item
    return None


def numeric_array(name: str, value: object, error: ErrorType = CpptpValueError) -> NDArray[np.float64]:
    """``value`` as a float64 array; strings, bools, complex numbers and ragged nesting raise."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise error(f"{name} must be a numeric array, got {describe(value)} (ragged nesting)") from None
    if raw.dtype.kind == "O":
        bad = [v for v in raw.reshape(-1) if _is_bool(v) or not isinstance(v, numbers.Real)]
        if bad:
            raise error(f"{name} must be numeric, got {describe(value)} (contains {describe(bad[0])})")
    elif raw.dtype.kind not in "iuf":
        kind = {"b": "bools", "U": "strings", "S": "bytes", "c": "complex numbers"}.get(
            raw.dtype.kind, f"dtype {raw.dtype}")
        raise error(f"{name} must be numeric, got {describe(value)} ({kind})")
    elif isinstance(value, (list, tuple)) and raw.size <= SCANNED_LIST_SIZE:
        found = _first_non_number(value)
        if found is not None:
            raise error(f"{name} must be numeric, got {describe(value)} (contains {describe(found)})")
    try:
        return raw.astype(float)
    except OverflowError:
        raise error(f"{name} = {describe(value)} is beyond the float64 range") from None


def finite_array(name: str, value: object, shape: Sequence[int | None] | None = None,
                 error: ErrorType = CpptpValueError) -> NDArray[np.float64]:
    """Return ``value`` as a float64 array after checking type, shape and finiteness.

    ``shape`` may contain ``None`` for a free dimension.  Strings, bools and
    complex numbers are refused, also inside sequences.
    """
    arr = numeric_array(name, value, error)
    if shape is not None:
        if arr.ndim != len(shape) or any(
            want is not None and have != want for have, want in zip(arr.shape, shape)
        ):
            want_txt = str(tuple("any" if s is None else int(s) for s in shape)).replace("'", "")
            raise error(f"{name} must have shape {want_txt}, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = "" if not idx else f"[{idx[0]}]" if len(idx) == 1 else f"[{idx}]"
        raise error(f"{name}{where} = {describe(arr[idx])} is not finite")
    return arr


@overload
def per_joint(name: str, value: object, n: int, *, sign: str = ..., joint_names: Sequence[str] | None = ...,
              allow_none: Literal[False] = ..., source: str = ..., upper: float | None = ...,
              error: ErrorType = ...) -> NDArray[np.float64]: ...
@overload
def per_joint(name: str, value: object, n: int, *, sign: str = ..., joint_names: Sequence[str] | None = ...,
              allow_none: bool, source: str = ..., upper: float | None = ...,
              error: ErrorType = ...) -> NDArray[np.float64] | None: ...
def per_joint(name: str, value: object, n: int, *, sign: str = "positive",
              joint_names: Sequence[str] | None = None, allow_none: bool = False, source: str = "",
              upper: float | None = None, error: ErrorType = CpptpValueError) -> NDArray[np.float64] | None:
    """A per-joint vector of shape ``(n,)``; a scalar applies to every joint.

    Parameters
    ----------
    sign : {"positive", "nonnegative", "any"}
        ``> 0`` (limits), ``>= 0`` (friction) or any finite value (positions).
    joint_names : sequence of str, optional
        Shown next to the index in messages.
    source : str
        Appended to messages: where the value came from (e.g. the URDF tag).
    upper : float, optional
        Largest admissible value.
    """
    if value is None:
        if allow_none:
            return None
        raise error(f"{name} is required (a number or one per joint, shape ({n},))")
    if isinstance(value, (str, bytes)) or _is_bool(value):
        raise error(f"{name} = {describe(value)} must be a real number or one per joint, "
                    f"shape ({n},){source}")
    # np.ndim takes any object (0 for one that is no array)
    arr = numeric_array(name, value, error) if np.ndim(cast("ArrayLike", value)) else None
    if arr is None:
        arr = np.full(n, _as_real(name, value, error))
    if arr.shape != (n,):
        raise error(f"{name} must be a scalar or have shape ({n},) (one per joint), got shape {arr.shape}")
    for k, val in enumerate(arr.tolist()):
        label = f" {joint_names[k]!r}" if joint_names is not None else ""
        where = f"{name}[{k}] (joint {k}{label}) = {val!r}"
        if not np.isfinite(val):
            raise error(f"{where} is not finite{source}")
        if (sign == "positive" and val <= 0.0) or (sign == "nonnegative" and val < 0.0):
            raise error(f"{where} must be {'> 0' if sign == 'positive' else '>= 0'}{source}")
        if upper is not None and val > upper:
            raise error(f"{where} must be <= {upper:g}{source}")
    return arr


def nonnegative_vector(name: str, value: object, n: int, error: ErrorType = CpptpValueError) -> NDArray[np.float64]:
    """A per-joint vector of values >= 0 (friction coefficients); scalar broadcast."""
    return per_joint(name, value, n, sign="nonnegative", error=error)


def state(name: str, value: object, n: int, joint_names: Sequence[str] | None = None,
          error: ErrorType = CpptpValueError) -> NDArray[np.float64]:
    """A joint vector (positions, speeds or accelerations) of shape ``(n,)``, finite.

    The common case (a finite float64 array of the right shape) is checked
    without a copy, since robots call this in their inner loops.
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,) \
            and np.isfinite(value).all():
        return value
    try:
        arr = numeric_array(name, value, error)
    except CpptpValueError:
        raise error(f"{name} must be a numeric vector of shape ({n},), got {describe(value)}") from None
    if arr.shape != (n,):
        raise error(f"{name} must have shape ({n},), got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        k = int(np.argmax(bad))
        label = f" {joint_names[k]}" if joint_names is not None else ""
        raise error(f"{name}[{k}] (joint {k}{label}) = {describe(arr[k])} is not finite")
    return arr


#: Relative tolerance of the symmetry and eigenvalue checks of a weight matrix.
WEIGHT_RTOL = 1e-12


def weight_matrix(name: str, value: object, size: int, *, definite: bool = False,
                  error: ErrorType = CpptpValueError) -> NDArray[np.float64]:
    """A symmetric weight matrix ``(size, size)``, positive definite or semidefinite.

    A scalar becomes ``value * I``, a vector of length ``size`` the diagonal.
    Returns the symmetric part (exactly symmetric).
    """
    arr = finite_array(name, value, error=error)
    if arr.ndim == 0:
        arr = np.eye(size) * float(arr)
    elif arr.ndim == 1:
        if arr.size != size:
            raise error(f"{name} must have {size} diagonal entries, got shape {arr.shape}")
        arr = np.diag(arr)
    if arr.shape != (size, size):
        raise error(f"{name} must have shape ({size}, {size}), got shape {arr.shape}")
    scale = max(1.0, float(np.abs(arr).max()))
    if not np.allclose(arr, arr.T, rtol=0.0, atol=WEIGHT_RTOL * scale):
        i, j = np.unravel_index(int(np.argmax(np.abs(arr - arr.T))), arr.shape)
        raise error(f"{name} must be symmetric: {name}[{i}, {j}] = {float(arr[i, j])!r} but "
                    f"{name}[{j}, {i}] = {float(arr[j, i])!r}")
    low = float(np.linalg.eigvalsh(0.5 * (arr + arr.T)).min())
    if definite and low <= WEIGHT_RTOL * scale:
        raise error(f"{name} must be positive definite: its smallest eigenvalue is {low:.6g}")
    if not definite and low < -WEIGHT_RTOL * scale:
        raise error(f"{name} must be positive semidefinite: its smallest eigenvalue is {low:.6g}")
    return 0.5 * (arr + arr.T)


def file_path(name: str, value: object, *, must_exist: bool = False, error: ErrorType = CpptpValueError) -> str:
    """A file path (``str`` or ``os.PathLike``) as a string; ``must_exist``: an existing file."""
    if isinstance(value, bytes) or not isinstance(value, (str, os.PathLike)):
        raise error(f"{name} must be a file path (str or os.PathLike), got {describe(value)} "
                    f"(a {type(value).__name__})")
    text = os.fspath(value)
    if not text:
        raise error(f"{name} = '' is not a file path")
    if must_exist and not os.path.isfile(text):
        raise error(f"{name} = {text!r}: file not found")
    return text
