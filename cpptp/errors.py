"""Exception types raised by cpptp.

Every error caused by bad input derives from :class:`CpptpValueError`, itself a
``ValueError``, so callers can catch either.  Infeasible problems are *not*
errors: solvers return a result whose status says so.
"""

from __future__ import annotations


class CpptpError(Exception):
    """Base class of every exception raised by cpptp."""


class CpptpValueError(CpptpError, ValueError):
    """An argument has the wrong shape, a non-finite value or is out of range."""


class UnknownRobotError(CpptpValueError):
    """``cpptp.robots.load`` was given a name it does not ship."""


class ModelFileError(CpptpValueError):
    """A URDF file or one of its frames could not be found or parsed."""


class PathError(CpptpValueError):
    """A path cannot be built or evaluated (bad points, IK failure, singularity)."""


class TrajectoryFileError(CpptpValueError):
    """A trajectory file cannot be read: missing, truncated, corrupted or of another layout.

    The message names the file and what is wrong with it.
    """


class CpptpWarning(UserWarning):
    """Base class of every warning issued by cpptp."""


class KernelCacheWarning(CpptpWarning):
    """No folder could be written to cache the compiled Numba kernels in (a read-only install).

    cpptp still runs: each process compiles the kernels again on its first
    solve.  Setting ``NUMBA_CACHE_DIR`` to a writable folder gives them a cache.
    """
