"""Helpers shared by the test modules (tests/ is on sys.path: pytest's ``pythonpath`` in
pyproject.toml): where tests/ and the repository are, the CLI's exit status and one-line
errors, polling, the processes a sweep started (found by a marker in their environment), and
the seeded random instances of the solver tests."""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from gtspbench.cli import main
from gtspbench.instance import Instance

TESTS_DIR = Path(__file__).resolve().parent  # tests/: the shared modules and data
REPO_ROOT = TESTS_DIR.parent


def needs(*modules: str) -> pytest.MarkDecorator:
    """Skip a test without the optional libraries it needs (a solver whose class cannot be
    imported has no kind, no options and no runs here)."""
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    return pytest.mark.skipif(bool(missing), reason=f"needs {', '.join(missing)}")


def cli_status(argv: list[str]) -> int:
    """main()'s exit status; argparse's errors leave by SystemExit."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


def one_line_exit_2(capsys, argv: list[str], *fragments: str) -> str:
    """Run the CLI; it must exit 2 with one error line holding every fragment."""
    assert cli_status(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("gtspbench: error: "), err
    for fragment in fragments:
        assert fragment in err, err
    return err


def wait_for(predicate: Callable[[], bool], timeout: float) -> bool:
    """Poll ``predicate`` until it holds or ``timeout`` seconds pass (its last answer)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def marked_processes(marker: str) -> list[int]:
    """Processes whose environment carries ``marker``: a sweep and its worker processes."""
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and marker.encode() in (entry / "environ").read_bytes():
                pids.append(int(entry.name))
        except OSError:
            pass
    return pids


def random_costs(rng: np.random.Generator, n: int, *, symmetric: bool, integral: bool) -> np.ndarray:
    """An n x n cost matrix: integers 1..99 or uniform floats in [0, 1); ``symmetric`` mirrors
    the upper triangle (the diagonal is 0 either way once it is an :class:`Instance`)."""
    costs = rng.integers(1, 100, (n, n)).astype(float) if integral else rng.random((n, n))
    if symmetric:
        costs = np.triu(costs, 1) + np.triu(costs, 1).T
    return costs


def random_labels(rng: np.random.Generator, n: int, m: int, *, depot: bool = False, at_least: int = 1) -> np.ndarray:
    """Uniform random cluster labels of n vertices, each of the m clusters with at least
    ``at_least`` vertices; with ``depot`` vertex 0 is cluster 0 alone."""
    if depot:
        return np.concatenate([[0], 1 + random_labels(rng, n - 1, m - 1, at_least=at_least)])
    return rng.permutation(np.concatenate([np.tile(np.arange(m), at_least), rng.integers(0, m, n - at_least * m)]))


def random_instance(
    seed: int, n: int, m: int, symmetric: bool, *, integral: bool = True, depot: bool = False
) -> Instance:
    """The solver tests' seeded random instance: :func:`random_costs`, then :func:`random_labels`."""
    rng = np.random.default_rng(seed)
    costs = random_costs(rng, n, symmetric=symmetric, integral=integral)
    labels = random_labels(rng, n, m, depot=depot)
    return Instance(f"rand-{seed}", labels, costs, depot=0 if depot else None)
