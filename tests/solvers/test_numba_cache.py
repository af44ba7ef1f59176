"""Numba's on-disk cache folder follows the solvers' source, so a changed callee in another
module is never served stale from the cache (solvers/numba_cache.py)."""

import os
import subprocess
import sys

from helpers import REPO_ROOT

from solvers.numba_cache import configure, source_hash

REPO = REPO_ROOT


def test_the_hash_changes_with_any_source_file_and_only_then(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    (tmp_path / "notes.txt").write_text("not source\n")
    first = source_hash(tmp_path)
    assert source_hash(tmp_path) == first
    (tmp_path / "notes.txt").write_text("changed, still not source\n")
    assert source_hash(tmp_path) == first
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    assert source_hash(tmp_path) != first


def test_configure_points_numba_and_children_at_the_hashed_folder(tmp_path, monkeypatch):
    import numba

    monkeypatch.setenv("GTSPBENCH_NUMBA_CACHE", str(tmp_path))
    before = numba.config.CACHE_DIR
    try:
        folder = configure()
        assert folder == tmp_path / source_hash()
        assert os.environ["NUMBA_CACHE_DIR"] == str(folder) == numba.config.CACHE_DIR
    finally:
        numba.config.CACHE_DIR = before
        configure()  # back to the session's folder


def test_configure_removes_the_folders_of_sources_unused_for_weeks(tmp_path, monkeypatch):
    import time

    import numba

    from solvers.numba_cache import UNUSED_DAYS

    monkeypatch.setenv("GTSPBENCH_NUMBA_CACHE", str(tmp_path))
    old, recent, other = tmp_path / ("a" * 16), tmp_path / ("b" * 16), tmp_path / "not-a-hash"
    for folder in (old, recent, other):
        (folder / "sub").mkdir(parents=True)
    weeks_ago = time.time() - (UNUSED_DAYS + 1) * 86400
    for folder in (old, other):
        os.utime(folder, (weeks_ago, weeks_ago))
    before = numba.config.CACHE_DIR
    try:
        configure()
    finally:
        numba.config.CACHE_DIR = before
        configure()
    assert not old.exists()
    assert recent.exists() and other.exists()


CALLER = """from numba import njit
from pkg.callee import value

@njit(cache=True)
def caller():
    return value() + 0
"""
CALLEE = """from numba import njit

@njit(cache=True)
def value():
    return {}
"""
INIT = """from pathlib import Path
from solvers.numba_cache import configure
configure(Path(__file__).parent)
"""


def test_a_changed_callee_is_recompiled_into_its_cached_caller(tmp_path):
    """The stale-callee case: only the callee's file changes; the caller's cached machine code
    (which inlined the old callee) must not be reused."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(INIT)
    (pkg / "caller.py").write_text(CALLER)
    env = dict(os.environ, PYTHONPATH=f"{tmp_path}{os.pathsep}{REPO}", GTSPBENCH_NUMBA_CACHE=str(tmp_path / "cache"))

    def run() -> str:
        code = "from pkg.caller import caller; print(caller())"
        return subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        ).stdout.strip()

    (pkg / "callee.py").write_text(CALLEE.format(1))
    assert run() == "1"
    (pkg / "callee.py").write_text(CALLEE.format(2))
    assert run() == "2"
    assert len(list((tmp_path / "cache").iterdir())) == 2
