"""SIGTERM handled as SIGINT: a terminated sweep or study keeps its parts like an interrupted one.

``with sigterm_as_interrupt():`` turns SIGTERM into :class:`Terminated`, a subclass of
:class:`KeyboardInterrupt`, so the one interrupt path (parts kept, one "kept" line) serves both
signals; the command line maps it to exit status 143 (128 + SIGTERM) instead of 130.

An exception raised by a signal handler lands wherever the main thread happens to be. Inside a
``__del__`` (a Dask future released by the garbage collector, say) Python cannot propagate it:
it prints "Exception ignored in …" with a traceback and goes on, and the signal is lost — a
terminated study then ran to its end (seen 3 times in 25 when SIGTERM came a moment after the
first part). So the handler also records the signal: :func:`termination_pending` tells the
loops, which check it at their safe points (after each part) and stop as for the exception;
and inside the block such a report is not printed (the one "kept" line stays the only one).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from typing import Iterator

__all__ = ["Terminated", "sigterm_as_interrupt", "termination_pending", "raise_if_terminated"]


class Terminated(KeyboardInterrupt):
    """The process received SIGTERM."""

    exit_status = 128 + signal.SIGTERM


#: Set by the handler, cleared when a block is entered and left (main thread only).
_received = threading.Event()


def _raise_terminated(signum, frame):
    _received.set()
    raise Terminated()


def termination_pending() -> bool:
    """True inside :func:`sigterm_as_interrupt` once SIGTERM arrived, whether or not its
    :class:`Terminated` got through where it landed."""
    return _received.is_set()


def raise_if_terminated() -> None:
    """Raise :class:`Terminated` if SIGTERM arrived (a loop's safe point)."""
    if _received.is_set():
        raise Terminated()


def _quiet_about_terminated(previous):
    def hook(unraisable) -> None:
        if isinstance(unraisable.exc_value, Terminated):
            return  # recorded by the handler: the loops raise it again at their next check
        previous(unraisable)

    return hook


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Raise :class:`Terminated` on SIGTERM inside the block (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _received.clear()
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    previous_hook = sys.unraisablehook
    sys.unraisablehook = _quiet_about_terminated(previous_hook)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = previous_hook
        _received.clear()
