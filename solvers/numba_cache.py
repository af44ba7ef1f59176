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
"""
from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

SOLVERS_DIR = Path(__file__).resolve().parent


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
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    numba = sys.modules.get("numba")
    if numba is not None:
        numba.config.CACHE_DIR = str(folder)
    return folder
