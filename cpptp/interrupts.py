"""Ctrl-C that stops the work: an interrupt the compiled solvers cannot swallow.

Python turns SIGINT into a KeyboardInterrupt at the next line of Python code.
Inside IPOPT there is none: CasADi notices the signal during a function
evaluation, reports that evaluation as failed, and IPOPT answers a failed
evaluation by shortening its step and going on, or ends the solve as failed,
which a multi-start follows by its next start.  A run then goes on for tens
of seconds after Ctrl-C.

While :func:`stop_on_interrupt` is active, SIGINT also sets a flag that
outlives the swallowed exception: IPOPT's iteration callback
(:mod:`cpptp.ocp.stop_callback`) stops the solve at its next iteration when
the flag is set, and :func:`raise_if_interrupted`, called after every
compiled solve and in the loops around them, raises the KeyboardInterrupt
again in Python.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["stop_on_interrupt", "interrupt_requested", "raise_if_interrupted"]

_requested = threading.Event()


def _on_sigint(signum: int, frame: FrameType | None) -> None:
    _requested.set()
    raise KeyboardInterrupt


def interrupt_requested() -> bool:
    """Whether SIGINT arrived while :func:`stop_on_interrupt` was active (and the work has not stopped yet)."""
    return _requested.is_set()


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt where a SIGINT arrived that a compiled solver swallowed."""
    if _requested.is_set():
        raise KeyboardInterrupt


@contextmanager
def stop_on_interrupt() -> Iterator[None]:
    """Make SIGINT stop the work inside: Python's KeyboardInterrupt, and a flag the solvers check.

    Installs the handler only where it can and should: in the main thread
    (the only one that may set signal handlers), where SIGINT still has
    Python's default handler (a handler the application set is left alone),
    and not again inside an active one.  Leaving it raises KeyboardInterrupt
    where a SIGINT arrived, in place of the exception a solver made of it
    (CasADi's RuntimeError) or where nothing raised it yet: none is lost.
    """
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return
    _requested.clear()
    signal.signal(signal.SIGINT, _on_sigint)
    try:
        yield
    except BaseException:
        if _requested.is_set():      # CasADi wraps the KeyboardInterrupt into its RuntimeError
            raise KeyboardInterrupt from None
        raise
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        requested = _requested.is_set()
        _requested.clear()
    if requested:
        raise KeyboardInterrupt
