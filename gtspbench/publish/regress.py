"""CI regression of gap tables: a deterministic quick sweep compared with a committed baseline.

`gtspbench regress` reruns the sweep of ``configs/regress.yaml`` into a fresh temporary store
and fails when a (solver, family) cell's mean Obj is worse than the baseline by more than
``OBJ_RTOL``, or when a solver or family of the baseline is missing.  `--update` rewrites the
baseline on purpose.  The runs are work-limited, so on one machine they repeat exactly; the
tolerance only absorbs floating-point differences between CPUs.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from gtspbench.analysis.selection import with_tour
from gtspbench.paths import results_dir
from gtspbench.run.config import build_config, embedded_config, load_yaml
from gtspbench.run.runner import run_sweep
from gtspbench.store import Store

OBJ_RTOL = 0.005  # a cell may be at most 0.5% worse than its baseline


def baseline_path() -> Path:
    return results_dir() / "baseline" / "regress.csv"


def regression_table(config: Path | None = None, progress: bool = False) -> pd.DataFrame:
    """Run the regression sweep in a temporary store; per (solver, family): mean Obj, solved."""
    data = load_yaml(config or embedded_config("regress"))
    with tempfile.TemporaryDirectory() as tmp:
        data["store"] = str(Path(tmp) / "regress.sqlite")
        cfg = build_config(data)
        with Store(cfg.store) as store:
            run_sweep(cfg.sweep, store, workers=1, progress=progress)
            runs = store.runs()
    ok = with_tour(runs)
    table = ok.groupby(["solver", "family"]).agg(obj=("cost", "mean"), solved=("instance", "nunique"))
    table["runs"] = runs.groupby(["solver", "family"]).size()
    return table.reindex(runs.groupby(["solver", "family"]).size().index).reset_index()


@dataclass
class Difference:
    solver: str
    family: str
    problem: str


def compare(current: pd.DataFrame, baseline: pd.DataFrame, rtol: float = OBJ_RTOL) -> list[Difference]:
    """Cells of ``baseline`` that are missing or worse in ``current``."""
    cur = current.set_index(["solver", "family"])
    out = []
    for _, row in baseline.iterrows():
        key = (row["solver"], row["family"])
        if key not in cur.index:
            out.append(Difference(*key, "missing: no run of this solver on this family"))
            continue
        now = cur.loc[key]
        if now["solved"] < row["solved"]:
            out.append(Difference(*key, f"solved {int(now['solved'])} instances, baseline {int(row['solved'])}"))
        elif now["obj"] > row["obj"] * (1 + rtol):
            worse = 100 * (now["obj"] / row["obj"] - 1)
            out.append(
                Difference(
                    *key,
                    f"Obj {now['obj']:.6f} vs baseline {row['obj']:.6f} (+{worse:.2f}%, tolerance {100 * rtol:.1f}%)",
                )
            )
    return out


def write_baseline(table: pd.DataFrame, path: Path | None = None) -> Path:
    path = path or baseline_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(path, index=False, float_format="%.9f")
    return path
