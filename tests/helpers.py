"""Helpers shared by the test modules (tests/ is on sys.path: pytest's ``pythonpath`` in
pyproject.toml): where tests/ and the repository are, the CLI's exit status and one-line
errors, polling, and the processes a sweep started (found by a marker in their environment)."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from gtspbench.cli import main

TESTS_DIR = Path(__file__).resolve().parent  # tests/: the shared modules and data
REPO_ROOT = TESTS_DIR.parent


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
