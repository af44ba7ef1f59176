"""The software a run ran with: package versions, the gtspbench commit and thread settings.

Recorded with every stored run (collected in the worker process that solved it) and printed
under every table, so a number can be traced to the code and settings that produced it.
Versions come from package metadata, so nothing heavy (torch, ortools) is imported to learn
them; thread counts are read from libraries only when the solver already imported them.
"""

from __future__ import annotations

import functools
import importlib.metadata
import os
import platform
import subprocess
import sys
from typing import TYPE_CHECKING, Any

from gtspbench.paths import REPO_ROOT
from gtspbench.store import decoded_mapping

if TYPE_CHECKING:
    import pandas as pd

PACKAGES = ("numpy", "torch", "ortools", "elkai", "numba", "highspy", "pyvrp")
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")


def _version(package: str) -> str | None:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return None


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(REPO_ROOT), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The gtspbench git commit (short), ``+dirty`` when tracked files differ from it."""
    commit = _git("rev-parse", "--short=12", "HEAD")
    if commit is None:
        return f"unknown (gtspbench {_version('gtspbench') or '?'}, no git checkout)"
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", "gtspbench", "solvers")
    return commit + ("+dirty" if dirty else "")


@functools.lru_cache(maxsize=1)
def software_versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {"python": platform.python_version()}
    versions.update({p: _version(p) for p in PACKAGES})
    versions["gtspbench"] = code_version()
    return versions


def thread_settings() -> dict[str, Any]:
    """Thread variables as set, and the live thread counts of numba and torch if loaded."""
    threads: dict[str, Any] = {v: os.environ.get(v) for v in THREAD_VARIABLES}
    numba = sys.modules.get("numba")
    threads["numba_threads"] = numba.get_num_threads() if numba is not None else None
    torch = sys.modules.get("torch")
    threads["torch_threads"] = torch.get_num_threads() if torch is not None else None
    return threads


def environment_info() -> dict[str, Any]:
    """What the ``environment`` column of a run holds."""
    return {"versions": software_versions(), "threads": thread_settings()}


def _describe(env: dict[str, Any]) -> str:
    got = env.get("versions", {})
    order = ["python", *PACKAGES, "gtspbench"]
    versions = ", ".join(
        f"{k} {got[k]}"
        for k in sorted(got, key=lambda k: (k not in order, order.index(k) if k in order else k))
        if got[k]
    )
    threads = env.get("threads", {})
    variables = [f"{k}={threads[k]}" for k in THREAD_VARIABLES if threads.get(k) is not None]
    counts = [f"{k}={v}" for k, v in threads.items() if k not in THREAD_VARIABLES and v is not None]
    return f"{versions}; threads: {', '.join(variables) or 'no thread variables set'}" + (
        f" ({', '.join(counts)})" if counts else ""
    )


def environment_notes(runs: pd.DataFrame) -> list[str]:
    """Table notes: the software and thread settings of the runs in ``runs`` (a DataFrame)."""
    if "environment" not in runs.columns:
        return ["Software: not recorded (store written before gtspbench recorded it)."]
    recorded = runs["environment"].dropna()
    described = sorted({_describe(decoded_mapping(e)) for e in recorded if e and e != "{}"})
    notes = []
    if len(described) == 1:
        notes.append(f"Software: {described[0]}.")
    elif described:
        notes.append(f"Software differs across runs ({len(described)} settings): " + " | ".join(described) + ".")
    missing = len(runs) - sum(1 for e in recorded if e and e != "{}")
    if missing:
        notes.append(f"Software not recorded for {missing} of {len(runs)} runs.")
    return notes
