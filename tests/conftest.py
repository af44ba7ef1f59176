"""Shared fixtures: GTSPLIB files for the tests.

``gtsplib_path`` is ``tests/data/gtsplib``: verbatim copies of the few GTSPLIB files the tests
name, so the suite runs in any clone.  ``shared_gtsplib`` is the full shared set beside the
repository (``../shared/gtsplib`` or $GTSPBENCH_GTSPLIB); tests of the whole set skip where
it is absent, and where it is present the copies are checked against it.
"""
from pathlib import Path

import pytest

from gtspbench.paths import gtsplib_dir

TEST_GTSPLIB = Path(__file__).parent / "data" / "gtsplib"


@pytest.fixture(scope="session")
def gtsplib_path() -> Path:
    return TEST_GTSPLIB


@pytest.fixture(scope="session")
def shared_gtsplib() -> Path:
    path = gtsplib_dir()
    if not path.is_dir():
        pytest.skip(f"the shared GTSPLIB set {path} is not here (set GTSPBENCH_GTSPLIB)")
    return path
