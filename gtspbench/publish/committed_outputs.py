"""Where the report commands write by default, and the rule that keeps them off committed files.

Every committed artifact under ``results/`` is what `gtspbench rebuild` makes of the committed
export (``results/runs.csv.gz``).  `report`, `figures`, `claims` and `time-to-quality` may write
their default, committed place only when their store holds exactly the export's runs (as the
store `make bench` imports it into does): then they write what rebuild would.  From any other
store they refuse in one line unless ``--out`` names another place, so that tables of a private
sweep never silently replace the committed ones.  A study without committed outputs (a user's
config, ``bench-quick``) writes under ``results/scratch/`` instead, which git ignores.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import pandas as pd

from gtspbench.errors import GtspbenchError
from gtspbench.paths import results_dir
from gtspbench.publish.export import RUN_COLUMNS, _runs


def committed_export() -> Path:
    return results_dir() / "runs.csv.gz"


def scratch_dir() -> Path:
    """Reports nobody commits (ignored by git)."""
    return results_dir() / "scratch"


def checked_default(default: Path, store: Path, runs: pd.DataFrame) -> Path:
    """``default`` (a committed artifact), after checking that ``runs``, read from ``store``,
    are the committed export's runs; else a :class:`GtspbenchError` that says what to do."""
    export = committed_export()
    problem = _difference(runs, export)
    if problem:
        raise GtspbenchError(
            f"not overwriting {default}: it is committed, rebuilt from {export} by `gtspbench "
            f"rebuild`, and the store {store} {problem}; give --out DIR to write elsewhere "
            "(e.g. --out my-tables, which git ignores)"
        )
    return default


def _difference(runs: pd.DataFrame, export: Path) -> str:
    """How the store's runs differ from the export's ('' when they are the same runs)."""
    try:
        committed = _runs(pd.read_csv(export, usecols=list(RUN_COLUMNS), dtype=str, keep_default_na=False))
    except FileNotFoundError:
        return f"cannot be compared with it ({export} does not exist)"
    except (OSError, EOFError, ValueError, zlib.error) as exc:
        return f"cannot be compared with it ({export} is not a readable export: {exc})"
    stored = _runs(runs.fillna("")) if len(runs) else set()
    extra, lacking = len(stored - committed), len(committed - stored)
    if not extra and not lacking:
        return ""
    parts = [
        f"holds {extra:,} runs the export lacks" if extra else "",
        f"lacks {lacking:,} of its {len(committed):,} runs" if lacking else "",
    ]
    return " and ".join(p for p in parts if p)
