"""Memory guards: refuse, before any allocation, work whose arrays cannot fit into memory.

Every entry point whose memory grows with an argument (a DP ``grid``, an
audit's or a replay's ``dt``, a multi-start's ``starts``) asks
:func:`memory_guard` first, so that an absurd value is an error that names
it, the memory it needs and the memory there is, not a machine that swaps or
a process the kernel kills.  The estimates per item are measured by
``benchmarks/memory_estimates.py``.
"""

from __future__ import annotations

import numbers
import os
from typing import NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike

from .errors import CpptpValueError
from .validation import ErrorType, describe

try:
    import resource
except ImportError:     # pragma: no cover - not a POSIX system
    resource = None     # type: ignore[assignment]

__all__ = ["MEMORY_SHARE", "SMALL_NEED", "MemoryLimit", "available_memory", "memory_limit", "format_bytes", "memory_guard", "GRID_BYTES_PER_JOINT",
           "GRID_BYTES_PER_LEVEL", "grid_guard"]

#: Largest share of the available memory one allocation may take: the rest is
#: left to the temporaries around it and to everything else on the machine.
MEMORY_SHARE = 0.5
#: A need up to this many bytes is never refused, and no limit is read for it: the guards
#: are for absurd sizes, and reading the limits (a dozen /proc and cgroup files, 0.1–0.3 ms)
#: cost as much as a DP's projection on a UR5 path of 1000 intervals (which needs 3.6 MB).
SMALL_NEED = 16 * 2 ** 20


#: Where the limits are read (module attributes, so that the tests can point them at fake files).
MEMINFO_FILE = "/proc/meminfo"
PROCESS_STATUS_FILE = "/proc/self/status"
PROCESS_CGROUP_FILE = "/proc/self/cgroup"
CGROUP_ROOT = "/sys/fs/cgroup"


class MemoryLimit(NamedTuple):
    """Bytes a new allocation can take, and which limit says so (for the messages)."""

    available: int
    #: e.g. ``"the machine's MemAvailable"``, ``"the process's RLIMIT_AS, ulimit -v"``.
    source: str


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation, or None if unknown (:func:`memory_limit`)."""
    limit = memory_limit()
    return None if limit is None else limit.available


def memory_limit() -> MemoryLimit | None:
    """The tightest of the limits on a new allocation, or None if none is known.

    The smallest of: Linux's ``MemAvailable`` (what can be allocated without
    swapping; else the physical memory); the process's ``RLIMIT_AS`` and
    ``RLIMIT_DATA`` soft limits (``ulimit -v``, ``ulimit -d``) less its
    address space (``VmSize``) and data segment (``VmData``) in use; and the
    memory limit of its cgroup and of each cgroup above it (v2 ``memory.max``,
    v1 ``memory.limit_in_bytes``) less that cgroup's usage without its
    reclaimable page cache (``inactive_file``).  A cap that is reached raises
    MemoryError (or gets the process killed) long before ``MemAvailable`` does.
    """
    limits = [limit for limit in (_machine_limit(), *_rlimits(), *_cgroup_limits()) if limit is not None]
    return min(limits, key=lambda limit: limit.available) if limits else None


def _read(path: str) -> str | None:
    """The text of ``path``, None where it cannot be read."""
    try:
        with open(path, encoding="ascii", errors="replace") as f:
            return f.read()
    except OSError:
        return None


def _field_kib(text: str | None, name: str) -> int | None:
    """The value of the ``name:  123 kB`` line of a /proc file, bytes; None where absent."""
    for line in (text or "").splitlines():
        if line.startswith(name + ":"):
            try:
                return int(line.split()[1]) * 1024
            except (ValueError, IndexError):
                return None
    return None


def _machine_limit() -> MemoryLimit | None:
    """``MemAvailable``, else the physical memory."""
    avail = _field_kib(_read(MEMINFO_FILE), "MemAvailable")
    if avail is not None:
        return MemoryLimit(avail, "the machine's MemAvailable")
    try:
        return MemoryLimit(int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")), "the machine's physical memory")
    except (AttributeError, ValueError, OSError):
        return None


def _rlimits() -> list[MemoryLimit]:
    """``RLIMIT_AS`` less ``VmSize`` and ``RLIMIT_DATA`` less ``VmData``, where a soft limit is set."""
    if resource is None:    # pragma: no cover - not a POSIX system
        return []
    status = None
    out = []
    for limit_name, field, flag in (("RLIMIT_AS", "VmSize", "-v"), ("RLIMIT_DATA", "VmData", "-d")):
        soft, _ = resource.getrlimit(getattr(resource, limit_name))
        if soft == resource.RLIM_INFINITY or soft < 0:
            continue
        status = _read(PROCESS_STATUS_FILE) if status is None else status
        used = _field_kib(status, field) or 0
        out.append(MemoryLimit(max(int(soft) - used, 0), f"the process's {limit_name}, ulimit {flag}"))
    return out


def _cgroup_limits() -> list[MemoryLimit]:
    """The memory limit less the usage of the process's cgroup and every cgroup above it (v2 and v1)."""
    out = []
    for line in (_read(PROCESS_CGROUP_FILE) or "").splitlines():
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, controllers, path = parts
        if controllers == "":       # v2: "0::/path"
            root, files = CGROUP_ROOT, ("memory.max", "memory.current", "inactive_file")
        elif "memory" in controllers.split(","):
            root, files = os.path.join(CGROUP_ROOT, "memory"), (
                "memory.limit_in_bytes", "memory.usage_in_bytes", "total_inactive_file")
        else:
            continue
        # the cgroup and its ancestors, up to the root of the mount (a container sees its own as "/")
        parts = [p for p in path.strip().split("/") if p]
        for depth in range(len(parts), -1, -1):
            limit = _cgroup_limit(os.path.join(root, *parts[:depth]), *files)
            if limit is not None:
                out.append(limit)
    return out


def _cgroup_limit(folder: str, limit_file: str, usage_file: str, cache_key: str) -> MemoryLimit | None:
    """``folder``'s limit less its usage (its inactive page cache is reclaimed first); None if unlimited."""
    try:
        limit = int((_read(os.path.join(folder, limit_file)) or "max").strip())
        usage = int((_read(os.path.join(folder, usage_file)) or "0").strip())
    except ValueError:      # "max", or a file that is not there
        return None
    if limit >= 2 ** 62:    # v1's "no limit" is a huge number
        return None
    cache = 0
    for line in (_read(os.path.join(folder, "memory.stat")) or "").splitlines():
        key, _, value = line.partition(" ")
        if key == cache_key and value.strip().isdigit():
            cache = int(value)
    return MemoryLimit(max(limit - max(usage - cache, 0), 0), f"the {limit_file} of cgroup {folder}")


def format_bytes(count: float) -> str:
    """``count`` bytes in binary units, e.g. ``'168 GiB'``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if count < 1024.0 or unit == "PiB":
            return f"{count:.3g} {unit}"
        count /= 1024.0
    return f"{count:.3g} EiB"


def memory_guard(name: str, value: object, items: float, bytes_per_item: float, what: str,
                 error: ErrorType = CpptpValueError) -> None:
    """Refuse, before any allocation, work whose arrays cannot fit into memory.

    Parameters
    ----------
    name, value
        The argument that sets the size (e.g. ``"grid"``, ``10**8``).
    items : float
        How many items the work allocates (grid points, time samples); a float
        so that absurd counts do not overflow.
    bytes_per_item : float
        Estimated memory per item at the work's peak, bytes.
    what : str
        What an item is, for the message ("grid points", "time samples").

    A need of at most :data:`SMALL_NEED` bytes passes without reading any limit.
    """
    need = float(items) * float(bytes_per_item)
    if need <= SMALL_NEED:
        return
    limit = memory_limit()
    if limit is not None and need > MEMORY_SHARE * limit.available:
        raise error(f"{name} = {describe(value)} needs {float(items):.4g} {what}, about "
                    f"{format_bytes(need)} of memory; {format_bytes(limit.available)} is available "
                    f"(limited by {limit.source}; at most {MEMORY_SHARE:.0%} of it is used)")


#: Peak memory of ``cp.solve`` per grid point and joint, bytes: measured 398 (seed arm)
#: and 465 (UR5), time-optimal with the limits held between grid points, by
#: benchmarks/memory_estimates.py; with a margin.
GRID_BYTES_PER_JOINT = 600
#: Extra peak memory per grid point and value-function level, bytes (measured 8).
GRID_BYTES_PER_LEVEL = 12


def grid_guard(grid: object, n_dof: int, levels: int = 0, name: str = "grid",
               error: ErrorType = CpptpValueError) -> None:
    """Refuse a DP grid whose projection and DP arrays cannot fit in memory.

    ``grid`` is a count of intervals or an explicit grid array (its points
    counted; its values are validated where it is used); a count's own type is
    checked by the grid builder.  ``name`` is the argument the count came from
    (``final_grid`` for the re-solve of a PtP search, a task file's key).
    Where the value function's ``levels`` take more memory per grid point than
    the projection, the message names ``levels``, the argument to lower.
    """
    if grid is None or isinstance(grid, (bool, np.bool_)):
        return
    ndim = np.ndim(cast("ArrayLike", grid))
    if ndim == 1:
        points = float(np.shape(cast("ArrayLike", grid))[0])
    elif ndim == 0 and isinstance(grid, numbers.Real):
        points = float(grid) + 1.0
    else:
        return
    if not np.isfinite(points):
        return
    per_point = GRID_BYTES_PER_JOINT * n_dof + GRID_BYTES_PER_LEVEL * levels
    if GRID_BYTES_PER_LEVEL * levels > GRID_BYTES_PER_JOINT * n_dof:
        memory_guard("levels", levels, points * levels, per_point / levels,
                     f"value-function entries ({points:.4g} grid points x {levels} levels)", error)
    else:
        memory_guard(name, grid if ndim == 0 else f"<{points:.0f} points>", points, per_point, "grid points", error)
