"""Where gtspbench finds its data; each location can be overridden by an environment variable."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


def datasets_dir() -> Path:
    """The committed family datasets (GTSPBENCH_DATASETS overrides)."""
    return Path(os.environ.get("GTSPBENCH_DATASETS", REPO_ROOT / "datasets"))


def gtsplib_dir() -> Path:
    """The shared GTSPLIB files, read in place (GTSPBENCH_GTSPLIB overrides)."""
    return Path(os.environ.get("GTSPBENCH_GTSPLIB", REPO_ROOT.parent / "shared" / "gtsplib"))


def results_dir() -> Path:
    return Path(os.environ.get("GTSPBENCH_RESULTS", REPO_ROOT / "results"))


def default_store() -> Path:
    return results_dir() / "gtspbench.sqlite"
