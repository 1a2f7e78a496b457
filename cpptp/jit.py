"""Numba's ``njit`` with an on-disk cache that never stops an import.

``njit(cache=True)`` asks Numba for a folder to cache the compiled kernels in
when a kernel is decorated, that is when the module defining it is imported
(:mod:`cpptp.cp`; :mod:`cpptp.robots.tree_kernels` on a URDF robot's first
projection): the
folder of ``NUMBA_CACHE_DIR``, else the ``__pycache__`` beside the source
file, else Numba's user-wide cache folder.  Where none of them is writable (a
system install, a container with a read-only root and home) Numba raises
"cannot cache function ...: no locator available", and the import fails.
:func:`kernel` asks in turn:

1. Numba's own folders, as above;
2. cpptp's own cache folder, :func:`fallback_cache_dir` (``cpptp-numba-<uid>`` in
   the temporary folder, made with mode 0700), handed to Numba through
   ``numba.config.CACHE_DIR`` (as ``NUMBA_CACHE_DIR`` would be, for the whole process);
3. no cache: every process compiles the kernels again (seconds on a first
   solve), with one :class:`cpptp.errors.KernelCacheWarning` that says how to
   give Numba a folder (``NUMBA_CACHE_DIR``).

The first of them that works for one kernel is used for the kernels decorated
after it, so a read-only install tries Numba's folders once, not once per kernel.
"""

from __future__ import annotations

import os
import stat
import tempfile
import warnings
from typing import TYPE_CHECKING, Any

from numba.core import config as numba_config
from numba import njit

from .errors import KernelCacheWarning

if TYPE_CHECKING:
    from collections.abc import Callable
    from typing import Protocol, TypeVar

    from numba.core.dispatcher import Dispatcher

    _F = TypeVar("_F", bound=Callable[..., object])

    class _Jit(Protocol):
        """``njit`` with options: a decorator that makes a function a Numba dispatcher of its signature."""

        def __call__(self, fn: _F, /) -> Dispatcher[_F]: ...

__all__ = ["fallback_cache_dir", "kernel"]

#: Numba's message when no cache folder is writable (numba.core.caching.CacheImpl).
_NO_LOCATOR = "no locator available"

#: Where the kernels decorated next are cached: "numba" (Numba's own folders),
#: "fallback" (cpptp's folder, set as numba.config.CACHE_DIR) or "none".
_where = "numba"


def fallback_cache_dir() -> str:
    """cpptp's own Numba cache folder: ``<temporary folder>/cpptp-numba-<uid>``.

    The temporary folder is :func:`tempfile.gettempdir` (``TMPDIR``, else
    ``/tmp``); the user's id in the name keeps users apart in a shared ``/tmp``.
    """
    user = str(os.getuid()) if hasattr(os, "getuid") else os.environ.get("USERNAME", "user")
    return os.path.join(tempfile.gettempdir(), f"cpptp-numba-{user}")


def _private_folder(path: str) -> str | None:
    """Make ``path`` a folder only this user can enter (0700); why not, or None when it is one.

    Numba's cache files are pickles that it loads and runs: a folder in a
    shared ``/tmp`` made (or left open) by someone else is not used.
    """
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        info = os.lstat(path)
        if not stat.S_ISDIR(info.st_mode):
            return f"{path!r} is not a folder"
        if hasattr(os, "getuid") and info.st_uid != os.getuid():
            return f"{path!r} belongs to another user (uid {info.st_uid})"
        if stat.S_IMODE(info.st_mode) & 0o077:
            os.chmod(path, 0o700)
    except OSError as exc:
        return f"{path!r} cannot be made: {exc}"
    return None


def _decorate(fn: _F, options: dict[str, Any], cache: bool) -> Dispatcher[_F] | None:
    """``njit(cache=cache, **options)(fn)``, or None where Numba finds no cache folder."""
    try:
        return njit(cache=cache, **options)(fn)
    except RuntimeError as exc:
        if _NO_LOCATOR not in str(exc):
            raise
        return None


def _without_cache(fn: _F, options: dict[str, Any], why: str | None) -> Dispatcher[_F]:
    """``fn`` compiled without a cache; the first time (``why`` given) with the one warning."""
    global _where
    if why is not None:
        _where = "none"
        warnings.warn(
            f"cpptp cannot cache its compiled Numba kernels: no writable cache folder ({why}); each "
            f"process compiles them again on its first solve (seconds).  Set NUMBA_CACHE_DIR to a "
            f"folder you can write to, e.g. NUMBA_CACHE_DIR=$HOME/.cache/numba",
            KernelCacheWarning, stacklevel=2)
    return njit(cache=False, **options)(fn)


def _cached(fn: _F, options: dict[str, Any]) -> Dispatcher[_F]:
    """``fn`` compiled and cached in the first folder of the module's list that works."""
    global _where
    if _where == "numba":
        dispatcher = _decorate(fn, options, cache=True)
        if dispatcher is not None:
            return dispatcher
        _where = "fallback"
    if _where == "fallback":
        folder = fallback_cache_dir()
        refused = _private_folder(folder)
        if refused is not None:
            return _without_cache(fn, options, f"Numba's folders are read-only and {refused}")
        # What NUMBA_CACHE_DIR sets; Numba's locator reads it when a kernel is decorated.  (setattr:
        # Numba's config module makes its names from the environment, so they have no types.)
        setattr(numba_config, "CACHE_DIR", folder)
        dispatcher = _decorate(fn, options, cache=True)
        if dispatcher is not None:
            return dispatcher
        return _without_cache(fn, options, f"Numba's folders and {folder!r} are read-only")
    return _without_cache(fn, options, None)


def kernel(**options: Any) -> _Jit:
    """``numba.njit(cache=True, **options)`` that falls back to another cache folder, then to none.

    Parameters
    ----------
    **options
        Numba's ``njit`` options (``error_model``, ``inline``, ``no_cpython_wrapper``, ...).

    Returns
    -------
    decorator
        Makes a function a Numba dispatcher, cached where a folder can be
        written (see the module's description); never raises for want of one.
    """
    def decorate(fn: _F) -> Dispatcher[_F]:
        return _cached(fn, options)

    return decorate
