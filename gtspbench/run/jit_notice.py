"""The "compiling kernels ..." line: a sweep whose first runs sit behind a minute of numba
compilation says so, instead of showing 0/N runs with no word.

In the worker, :func:`watching` wraps a solver's warm-up: numba's ``numba:compile`` event
fires only when a kernel is really compiled (a kernel loaded from numba's on-disk cache does
not fire it), and the worker then tells its parent once.  In the parent, the worker's slot
calls :func:`compiling`, which hands the solver's name to the listener the sweep installed
with :func:`printing` (none outside a sweep: ``gtspbench solve`` stays quiet).
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

_listener: Callable[[str], None] | None = None
_told: set[str] = set()
_lock = threading.Lock()


@contextmanager
def watching(tell: Callable[[], None]) -> Iterator[None]:
    """Call ``tell()`` once, when the first numba compilation inside the block starts.  Only
    a numba that is already imported is watched: a solver without kernels never loads it."""
    numba = sys.modules.get("numba")
    if numba is None:
        yield
        return
    from numba.core import event

    class _FirstCompile(event.Listener):
        told = False

        def on_start(self, ev: event.Event) -> None:
            if not self.told:
                self.told = True
                tell()

        def on_end(self, ev: event.Event) -> None:
            pass

    with event.install_listener("numba:compile", _FirstCompile()):
        yield


def compiling(solver: str) -> None:
    """A worker began compiling ``solver``'s kernels: tell the sweep's listener, once per solver."""
    with _lock:
        if _listener is None or solver in _told:
            return
        _told.add(solver)
        listener = _listener
    listener(solver)


@contextmanager
def printing(write: Callable[[str], None]) -> Iterator[None]:
    """While a sweep runs, write a line for each solver whose kernels a worker compiles."""
    global _listener
    with _lock:
        _told.clear()
        _listener = lambda solver: write(
            f"gtspbench: compiling kernels of {solver} (numba; cached for later sweeps) ..."
        )
    try:
        yield
    finally:
        with _lock:
            _listener = None
