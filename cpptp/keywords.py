"""Unknown keyword arguments as named errors: the decorator of every public constructor and entry point.

Python answers ``Planar2DoF(max_torgue=...)`` with a TypeError that names the
keyword but not the ones the call takes, and that is no
:class:`~cpptp.errors.CpptpValueError`, which the contract promises for bad
input.  :func:`checked_keywords` checks the keywords of a call against the
signature before the call, and raises a CpptpValueError that names the
keyword, its value and the keywords that are taken.  Functions with
``**kwargs`` check their own (``load``, ``from_urdf``).
"""

from __future__ import annotations

import difflib
import functools
import inspect
from collections.abc import Callable
from typing import Any, TypeVar, cast

from .errors import CpptpValueError
from .validation import describe

__all__ = ["checked_keywords"]

_T = TypeVar("_T")


def _keywords_taken(func: Callable[..., Any], skip_first: bool) -> tuple[str, ...] | None:
    """The names ``func`` takes as keywords, in order (None: it takes any, ``**kwargs``)."""
    parameters = list(inspect.signature(func).parameters.values())
    if skip_first:
        parameters = parameters[1:]
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters):
        return None
    return tuple(p.name for p in parameters
                 if p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY))


def _checked(func: Callable[..., Any], label: str, skip_first: bool) -> Callable[..., Any]:
    taken = _keywords_taken(func, skip_first)
    if taken is None:
        return func
    allowed = frozenset(taken)

    @functools.wraps(func)
    def call(*args: Any, **kwargs: Any) -> Any:
        if kwargs and not allowed.issuperset(kwargs):
            unknown = [k for k in kwargs if k not in allowed]
            close = difflib.get_close_matches(unknown[0], taken, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise CpptpValueError(f"{label}: {unknown[0]} = {describe(kwargs[unknown[0]])} is not a keyword it "
                                  f"takes{hint}; it takes {', '.join(taken) if taken else 'none'}")
        return func(*args, **kwargs)

    return call


def checked_keywords(target: _T) -> _T:
    """Decorate a class (its ``__init__``) or a function so that an unknown keyword is a named error.

    Put it above ``@dataclass``, so that it wraps the generated ``__init__``.
    """
    if inspect.isclass(target):
        init = target.__dict__.get("__init__")
        if init is not None:
            # type.__setattr__: frozen dataclasses refuse setattr on instances, not on the class
            type.__setattr__(target, "__init__", _checked(init, target.__name__, skip_first=True))
        return target
    if not callable(target):
        raise TypeError(f"checked_keywords decorates a class or a function, not {target!r}")
    return cast(_T, _checked(target, getattr(target, "__name__", repr(target)), skip_first=False))
