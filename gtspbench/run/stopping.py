"""Stopping on SIGINT and SIGTERM: promptly, and never by raising inside a lock.

An exception raised by a signal handler lands wherever the main thread happens to be.  While
a sweep executes, that can be inside a lock of the thread pool (a future's condition): the
pool's threads then wait for it forever, and a sweep sent SIGTERM hung with no worker alive.
So inside :func:`deferred` -- a sweep's execution and storing -- the handler only records the
signal, and the sweep's loop polls :func:`check` between results and stops itself, killing
its workers.  Outside it (reading the config, loading instances: no pool, no lock of ours)
the handler raises :class:`Stopped` at once, as Python's own Ctrl-C does.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_requested: list[int] = []  # the signals received since handled() began


class Stopped(KeyboardInterrupt):
    """A sweep or command stopped by a signal; ``exit_status`` is the shell's 128 + signal."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.exit_status = 128 + signum


def _raise(signum: int, frame: FrameType | None) -> None:
    _requested.append(signum)
    raise Stopped(signum)


def _record(signum: int, frame: FrameType | None) -> None:
    _requested.append(signum)


def requested() -> int | None:
    """The first signal received, or None."""
    return _requested[0] if _requested else None


def check() -> None:
    """Raise :class:`Stopped` if a signal came: called where stopping is safe."""
    if _requested:
        raise Stopped(_requested[0])


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def handled() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Stopped` (the CLI: SIGTERM then unwinds like Ctrl-C,
    so workers are stopped and the exit status says which signal it was)."""
    if not _in_main_thread():
        yield
        return
    _requested.clear()
    previous = {sig: signal.signal(sig, _raise) for sig in SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextmanager
def deferred() -> Iterator[None]:
    """Inside, a signal is only recorded (the code inside polls :func:`check`); on leaving,
    one that came is raised.  A signal whose handler is the operating system's (SIG_DFL,
    SIG_IGN) keeps it: only handlers that would raise are deferred."""
    if not _in_main_thread():
        yield
        return
    _requested.clear()  # any earlier one was raised where it came
    previous = {}
    for sig in SIGNALS:
        current = signal.getsignal(sig)
        if callable(current):  # Python's default_int_handler, or handled()'s
            previous[sig] = signal.signal(sig, _record)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    check()
