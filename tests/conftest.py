"""Shared fixtures: GTSPLIB files for the tests.

``gtsplib_path`` is ``tests/data/gtsplib``: verbatim copies of the few GTSPLIB files the tests
name, so the suite runs in any clone.  ``shared_gtsplib`` is the full shared set beside the
repository (``../shared/gtsplib`` or $GTSPBENCH_GTSPLIB); tests of the whole set skip where
it is absent, and where it is present the copies are checked against it.

Test modules of solvers behind an optional extra are not collected where the extra is not
installed (the core-only CI job); the header says which were left out.
"""

import importlib.util
from pathlib import Path

import pytest
from hypothesis import settings

from gtspbench.paths import gtsplib_dir

settings.register_profile("deterministic", derandomize=True, database=None)
settings.load_profile("deterministic")  # the same examples on every run and machine

# test module (relative to tests/) -> (the extra it needs, the modules that extra installs)
ALL = ("elkai", "ortools", "pyvrp", "highspy", "torch")  # a whole study or several solvers
EXTRA_TESTS = {
    "solvers/test_lkh.py": ("lkh", ("elkai",)),
    "run/test_lifecycle.py": ("lkh", ("elkai",)),
    "solvers/test_ortools.py": ("ortools", ("ortools",)),
    "solvers/test_pyvrp.py": ("pyvrp", ("pyvrp",)),
    "solvers/test_exact.py": ("exact", ("highspy",)),
    "solvers/test_exact_limits.py": ("exact", ("highspy",)),
    "solvers/test_mmfl.py": ("mmfl", ("torch",)),
    "run/test_dask.py": ("dask", ("distributed",)),
    "robustness/test_time_limits.py": ("all", ALL),
    "publish/test_time_to_quality.py": ("all", ALL),
    "publish/test_rebuild.py": ("all", ALL),
    # their sweeps, configs or walkthrough name solvers of every extra (a missing one adds a
    # notice line where these tests expect exactly one line)
    "test_api.py": ("all", ALL),
    "robustness/test_bad_paths.py": ("all", ALL),
    "test_cli_ux.py": ("all", ALL),
    "identity/test_identity.py": ("all", ALL),
    "run/test_options.py": ("all", ALL),
}
MISSING_EXTRAS = {
    name: extra
    for name, (extra, modules) in EXTRA_TESTS.items()
    if any(importlib.util.find_spec(m) is None for m in modules)
}
collect_ignore = list(MISSING_EXTRAS)


def pytest_report_header(config):
    if MISSING_EXTRAS:
        left = ", ".join(f"{name} (gtspbench[{extra}])" for name, extra in MISSING_EXTRAS.items())
        return f"extras not installed, left out: {left}"
    return None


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
