"""Ctrl-C and SIGTERM that never land inside an FMU.

The Python FMUs run in this process: a KeyboardInterrupt raised by the default
SIGINT handler in the middle of an FMU's own Python code becomes an fmi2Fatal
status of that FMU and a lost run.  Under :func:`handled` the signals are
caught; while a co-simulation is in progress (:func:`deferred`, entered by the
master) they are only noted, and the master raises them between two
communication steps (:func:`check`), where the records are consistent and the
partial results can be written.  Outside a co-simulation they are raised at
once.  SIGTERM is raised as :class:`Terminated`, a KeyboardInterrupt, so that
one ``except KeyboardInterrupt`` serves both.
"""
from __future__ import annotations

import contextlib
import signal
import threading

#: the exception class of a signal received during a co-simulation, or None
pending = None
_depth = 0


class Terminated(KeyboardInterrupt):
    """SIGTERM (what ``timeout``, batch schedulers and container runtimes send)."""


def _handler(signum, frame):
    global pending
    exc = Terminated if signum == signal.SIGTERM else KeyboardInterrupt
    if _depth > 0:
        pending = exc
        return
    raise exc()


@contextlib.contextmanager
def handled():
    """Catch SIGINT and SIGTERM (main thread only; elsewhere a no-op) for the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def deferred():
    """A block during which the signals of :func:`handled` are noted, not raised."""
    global _depth
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1


def check() -> None:
    """Raise the signal noted during a :func:`deferred` block, if any."""
    global pending
    if pending is not None:
        exc, pending = pending, None
        raise exc()
