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
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from .errors import CpptpValueError
from .validation import ErrorType, describe

__all__ = ["MEMORY_SHARE", "available_memory", "format_bytes", "memory_guard", "GRID_BYTES_PER_JOINT",
           "GRID_BYTES_PER_LEVEL", "grid_guard"]

#: Largest share of the available memory one allocation may take: the rest is
#: left to the temporaries around it and to everything else on the machine.
MEMORY_SHARE = 0.5


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation, or None if unknown.

    Linux's ``MemAvailable`` (what can be allocated without swapping), else the
    physical memory.
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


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
    """
    need = float(items) * float(bytes_per_item)
    avail = available_memory()
    if avail is not None and need > MEMORY_SHARE * avail:
        raise error(f"{name} = {describe(value)} needs {float(items):.4g} {what}, about "
                    f"{format_bytes(need)} of memory; {format_bytes(avail)} is available "
                    f"(at most {MEMORY_SHARE:.0%} of it is used)")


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
