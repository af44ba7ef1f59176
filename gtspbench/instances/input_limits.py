"""Size limits on instance input, checked before anything large is read or allocated.

Without them a 2 GB sparse file grew the reader to 6.3 GB before a MemoryError traceback, and
a DIMENSION under the vertex cap asked numpy for 3.2 GB matrices until one failed.  Each
limit is one :class:`FormatError` line that says how much memory the input would need.
"""

from __future__ import annotations

import os
import resource
import stat
from pathlib import Path
from typing import BinaryIO

from gtspbench.errors import FormatError

MAX_FILE_BYTES = 10**9  # GTSPLIB's largest file is 2.2 MB; 1 GB holds a FULL_MATRIX of ~11,000 vertices
# reading holds the bytes and the decoded text; a line being parsed is a third copy at most
TEXT_COPIES = 3
# n x n float64 matrices alive at once during a solve: the parent's instance and the pickled
# task sent to the worker, the worker's received bytes and instance, and up to four of a
# solver's own (e.g. LKH's integer weights, its Noon-Bean matrix and its problem text)
COST_MATRIX_COPIES = 8


def available_memory() -> int:
    """Bytes this process can still allocate: /proc/meminfo's MemAvailable (else the free
    physical pages), capped by the process's own address-space and data limits."""
    available = None
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    available = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if available is None:
        available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    for limit in (resource.RLIMIT_AS, resource.RLIMIT_DATA):
        soft = resource.getrlimit(limit)[0]
        if soft != resource.RLIM_INFINITY:
            available = min(available, soft)
    return available


def describe_bytes(count: float) -> str:
    """``1.8 GB``, ``512.0 MB``: decimal units, one decimal."""
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if count >= size:
            return f"{count / size:.1f} {unit}"
    return f"{count / 1e3:.1f} kB"


def matrix_memory(n: int) -> int:
    """Bytes of the cost matrices a solve of an ``n``-vertex instance keeps at once."""
    return COST_MATRIX_COPIES * 8 * n * n


def require_memory(need: int, path: str, line: int | None, what: str) -> None:
    """A FormatError at ``path:line`` unless ``need`` bytes are available for ``what``."""
    have = available_memory()
    if need > have:
        raise FormatError(
            path, line, f"{what} needs {describe_bytes(need)} of memory; {describe_bytes(have)} are available"
        )


def _read_at_most(fh: BinaryIO, limit: int) -> bytes:
    """Up to ``limit`` bytes, read in chunks: ``read(limit)`` would reserve the whole limit at
    once (1 GB), which a memory limit refuses even for a small file."""
    chunks: list[bytes] = []
    size = 0
    while size < limit:
        chunk = fh.read(min(1 << 24, limit - size))
        if not chunk:
            break
        chunks.append(chunk)
        size += len(chunk)
    return b"".join(chunks)


def read_instance_bytes(path: Path) -> bytes:
    """The bytes of a regular file of at most :data:`MAX_FILE_BYTES`, refused before reading
    when it is larger or its text would not fit in memory (a FIFO or device never is read)."""
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused just below
        with os.fdopen(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb") as fh:
            info = os.fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise FormatError(str(path), None, "not a regular file")
            if info.st_size > MAX_FILE_BYTES:
                raise FormatError(
                    str(path),
                    None,
                    f"{describe_bytes(info.st_size)}: larger than "
                    f"gtspbench's limit of {describe_bytes(MAX_FILE_BYTES)} for an "
                    "instance file",
                )
            require_memory(TEXT_COPIES * info.st_size, str(path), None, "reading this file")
            data = _read_at_most(fh, MAX_FILE_BYTES + 1)  # a file that grows stops here
    except OSError as exc:
        raise FormatError(str(path), None, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise FormatError(
            str(path), None, f"larger than gtspbench's limit of {describe_bytes(MAX_FILE_BYTES)} for an instance file"
        )
    return data
