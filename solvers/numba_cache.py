"""Numba's on-disk cache for every compiled kernel, in a folder named by the solvers' source.

Numba keys a cached function by its own file's time stamp only: a kernel compiled with an
inlined callee from another module keeps the callee's old code when only that module
changes (the stale-callee problem).  So the cache lives in ``<base>/<hash>``, where the hash
covers every ``.py`` file under ``solvers/``: any change there gives a fresh folder, and an
unchanged tree finds every kernel compiled.  The base is ``$GTSPBENCH_NUMBA_CACHE``, else
``$XDG_CACHE_HOME/gtspbench/numba`` (``~/.cache/gtspbench/numba``).

:func:`configure` must run before the first ``@njit(cache=True)`` is applied (numba picks a
function's cache folder when it is decorated): ``solvers/__init__.py`` calls it, so any
``import solvers.x`` configures first.  It sets ``NUMBA_CACHE_DIR`` (the environment, read
again by numba's compiler and by child processes) and ``numba.config.CACHE_DIR``.

Each start marks its folder as used (its time stamp); the folders of source trees not used for
:data:`UNUSED_DAYS` days are removed then, so the cache does not grow with every edit.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
import time
from pathlib import Path

SOLVERS_DIR = Path(__file__).resolve().parent
UNUSED_DAYS = 14
_HASH_NAME = re.compile(r"[0-9a-f]{16}")


def source_hash(root: Path = SOLVERS_DIR) -> str:
    """A hash of the relative paths and contents of every ``.py`` file under ``root``."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def cache_base() -> Path:
    if os.environ.get("GTSPBENCH_NUMBA_CACHE"):
        return Path(os.environ["GTSPBENCH_NUMBA_CACHE"])
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(xdg) / "gtspbench" / "numba"


def configure(root: Path = SOLVERS_DIR) -> Path:
    """Point numba's cache at ``<base>/<source hash of root>``; returns that folder."""
    folder = cache_base() / source_hash(root)
    _mark_used_and_prune(folder)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.config.CACHE_DIR = str(folder)
    return folder


def _mark_used_and_prune(folder: Path) -> None:
    """Stamp ``folder`` as used now (numba creates it on its first write); remove its sibling
    hash folders unused for UNUSED_DAYS."""
    try:
        if folder.is_dir():
            os.utime(folder)
        cutoff = time.time() - UNUSED_DAYS * 86400
        for other in folder.parent.iterdir():
            if (
                other != folder
                and other.is_dir()
                and _HASH_NAME.fullmatch(other.name)
                and other.stat().st_mtime < cutoff
            ):
                shutil.rmtree(other, ignore_errors=True)
    except OSError:  # no cache base yet, or a read-only one: nothing to prune
        pass
