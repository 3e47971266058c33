"""SIGTERM handled as SIGINT: a terminated sweep or study keeps its parts like an interrupted one.

``with sigterm_as_interrupt():`` turns SIGTERM into :class:`Terminated`, a subclass of
:class:`KeyboardInterrupt`, so the one interrupt path (parts kept, one "kept" line) serves both
signals; the command line maps it to exit status 143 (128 + SIGTERM) instead of 130.

An exception raised by a signal handler lands wherever the main thread happens to be. Inside a
``__del__`` (a Dask future released by the garbage collector, say) Python cannot propagate it:
it prints "Exception ignored in …" with a traceback and goes on, and the signal is lost — a
terminated study then ran to its end (seen 3 times in 25 when SIGTERM came a moment after the
first part), and Ctrl-C could print a traceback and change nothing. So inside the block both
handlers also record the signal: :func:`interrupt_pending` tells the loops, which check it at
their safe points (after each part) and stop as for the exception; and such a report is not
printed (the one "kept" line stays the only one).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from typing import Iterator

__all__ = ["Terminated", "sigterm_as_interrupt", "interrupt_pending", "raise_if_interrupted", "silence_late_reports"]


class Terminated(KeyboardInterrupt):
    """The process received SIGTERM."""

    exit_status = 128 + signal.SIGTERM


#: The interrupt the handlers raised in the current block, the first one (None: none yet).
_received: list[type[KeyboardInterrupt]] = []


def _raise_terminated(signum, frame):
    _received.append(Terminated)
    raise Terminated()


def _raise_interrupt(signum, frame):
    _received.append(KeyboardInterrupt)
    raise KeyboardInterrupt()


def interrupt_pending() -> KeyboardInterrupt | None:
    """Inside :func:`sigterm_as_interrupt`: the interrupt (:class:`Terminated` for SIGTERM,
    :class:`KeyboardInterrupt` for Ctrl-C) that arrived first, whether or not it got through
    where it landed; None if none did."""
    return _received[0]() if _received else None


def raise_if_interrupted() -> None:
    """Raise :func:`interrupt_pending`'s interrupt, if there is one (a loop's safe point)."""
    pending = interrupt_pending()
    if pending is not None:
        raise pending


def _quiet_about_interrupts(previous):
    def hook(unraisable) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            return  # recorded by the handler: the loops raise it again at their next check
        previous(unraisable)

    return hook


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Raise :class:`Terminated` on SIGTERM inside the block, and record it and Ctrl-C for
    :func:`interrupt_pending` (main thread only; elsewhere a no-op). A SIGINT handler other than
    Python's own is left alone."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _received.clear()
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    own_sigint = signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if own_sigint:
        signal.signal(signal.SIGINT, _raise_interrupt)
    previous_hook = sys.unraisablehook
    sys.unraisablehook = _quiet_about_interrupts(previous_hook)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        if own_sigint:
            signal.signal(signal.SIGINT, signal.default_int_handler)
        sys.unraisablehook = previous_hook
        _received.clear()


def silence_late_reports() -> None:
    """After an interrupt, with the process about to exit: drop "Exception ignored" reports from
    here on. An interrupt can land inside a library's constructor (a Dask future's, seen once in
    25 Ctrl-Cs), and the half-built object fails in its ``__del__`` when it is freed at exit,
    after the one "kept" line — a traceback that is not the user's news."""
    sys.unraisablehook = lambda unraisable: None
