"""How the kernels of the search loops are compiled: without numba's reference counting.

numba's runtime (NRT) counts references to every array it sees: each array argument, row view
and slice held in a variable costs two atomic operations, about 10 ns, that numba's pruning
pass cannot always remove; a GLNS iteration of a few microseconds paid for some hundred of
them (alns was 10-14% faster on GTSPLIB's smaller instances without them).  A kernel that
never allocates does not need the runtime: it only reads and writes arrays that its caller
owns for the whole call.  ``_nrt=False`` is numba's own switch for that (used by its
developers to measure this cost, numba issue #2350); it also makes "no allocation in the
loop" a rule the compiler checks: an allocation, a slice assignment or an array returned
fails to compile with "NRT required but not enabled".
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from numba import njit

F = TypeVar("F", bound=Callable[..., Any])


def allocation_free(function: F | None = None, *, inline: bool = False) -> Any:
    """``njit(cache=True)`` without the runtime, for kernels that never allocate; callers may
    be ordinary ``njit`` functions (callees that set no ``_nrt`` inherit their caller's)."""
    options: dict[str, Any] = {"cache": True, "_nrt": False}
    if inline:
        options["inline"] = "always"
    decorate = njit(**options)
    return decorate if function is None else decorate(function)
