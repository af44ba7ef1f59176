"""Scratch folders of a solve, named after the process that made them, so none outlives it.

A solver's temporary files (LKH's problem and tour files) live in
``$TMPDIR/gtspbench-<kind>-<pid>-<random>``.  The solver removes its folder when it ends; if
its worker is killed (hard limit, memory, a crash), the sweep that reaped the worker removes
the folders of that pid (:func:`remove_scratch_of`); if the sweep itself is killed, its
workers die with it and the next sweep or solve removes the folders of processes that are
gone (:func:`remove_orphaned_scratch`).
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

PREFIX = "gtspbench-"
_NAME = re.compile(rf"^{PREFIX}[a-z]+-(\d+)-")


@contextmanager
def scratch_dir(kind: str) -> Iterator[Path]:
    """A fresh folder owned by this process, removed on leaving (``kind``: lowercase word)."""
    with tempfile.TemporaryDirectory(prefix=f"{PREFIX}{kind}-{os.getpid()}-") as tmp:
        yield Path(tmp)


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs; a zombie (dead, not yet reaped by whoever adopted it) does not."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True  # no /proc here: trust kill(0)
    return stat.rpartition(")")[2].split()[0] not in ("Z", "X")


def _owned_folders(root: Path | None) -> Iterator[tuple[Path, int]]:
    root = Path(root or tempfile.gettempdir())
    try:
        entries = list(root.iterdir())
    except OSError:
        return
    uid = os.getuid()
    for path in entries:
        match = _NAME.match(path.name)
        if not match:
            continue
        try:
            st = path.lstat()
        except OSError:
            continue
        if st.st_uid == uid and path.is_dir() and not path.is_symlink():
            yield path, int(match.group(1))


def remove_scratch_of(pid: int, root: Path | None = None) -> int:
    """Remove the scratch folders of process ``pid`` (call once it is reaped); how many."""
    removed = 0
    for path, owner in _owned_folders(root):
        if owner == pid:
            shutil.rmtree(path, ignore_errors=True)
            removed += 1
    return removed


def remove_orphaned_scratch(root: Path | None = None) -> int:
    """Remove the scratch folders whose process is gone (a killed sweep's); how many."""
    removed = 0
    for path, owner in _owned_folders(root):
        if owner != os.getpid() and not _alive(owner):
            shutil.rmtree(path, ignore_errors=True)
            removed += 1
    return removed
