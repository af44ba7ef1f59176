"""A study is a sweep config (YAML) read for its results: which (solver label, budget) rows,
families and instances its tables count, and which tables it writes.

`gtspbench run --config NAME` runs it; `gtspbench report --config NAME` writes its tables to
``results/tables/NAME/``.  The embedded configs listed in :data:`COMMITTED` have committed
tables, rebuilt and checked by `gtspbench rebuild`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

import pandas as pd

from gtspbench.analysis.references import references, with_gaps
from gtspbench.analysis.reports import GAP_REFERENCE
from gtspbench.analysis.selection import current_runs, sweep_pairs
from gtspbench.errors import FormatError
from gtspbench.instances.collections import GTSPLIB, expand_families, parse_selection
from gtspbench.instances.datasets import INSTANCES_PER_FAMILY
from gtspbench.paper.layout import TABLES, table_files, write_files
from gtspbench.run.config import build_config, embedded_config, kind_of, load_yaml

# the embedded studies whose tables are committed under results/tables/<name>/
COMMITTED = ("bench", "gtsplib", "glns", "glns-compare", "lkh-gtsplib", "ortools-time", "mmfl", "anytime")


@dataclass(frozen=True)
class Study:
    name: str
    path: Path
    pairs: frozenset[tuple[str, str]]  # (solver label, budget label)
    families: tuple[str, ...]
    instances: frozenset[str] | None  # None: every stored instance of the families
    tables: tuple[str, ...] | None  # None: every table the runs have data for
    seeds: frozenset[int] = frozenset({0})

    def select(self, runs: pd.DataFrame) -> pd.DataFrame:
        """The current runs (:func:`gtspbench.analysis.selection.current_runs`) of this study's rows,
        families, instances and seeds: another study's extra seeds of the same solver and
        budget (glns-compare's seeds 4-10 on two instances) are not this study's runs."""
        keep = [
            (s, b) in self.pairs and f in self.families
            for s, b, f in zip(runs["solver"], runs["budget"], runs["family"])
        ]
        chosen = runs[keep]
        chosen = chosen[chosen["seed"].isin(self.seeds)]
        if self.instances is not None:
            chosen = chosen[chosen["instance"].isin(self.instances)]
        return current_runs(chosen)


def config_path(name: str) -> Path:
    """A config file, or the embedded config of that name."""
    path = Path(name)
    return path if path.exists() or path.suffix else embedded_config(name)


def check_tables(data: dict) -> None:
    """A config's ``tables`` (read by :func:`~gtspbench.run.config.load_yaml`) names tables
    the report can write: checked here, where the tables are known, and by ``run`` before
    any solve (the sweep itself ignores them)."""
    if "tables" not in data:
        return
    value, path, line = data["tables"], data["__path__"], data["__lines__"].get("tables")
    known = [table.key for table in TABLES]
    if not isinstance(value, list) or not all(isinstance(t, str) for t in value):
        raise FormatError(
            path, line, f"tables must be a list of table names, not {kind_of(value)}; known: {', '.join(known)}"
        )
    for table in value:
        if table not in known:
            raise FormatError(path, line, f"unknown table {table!r}; known: {', '.join(known)}")


def load_study(name: str) -> Study:
    """The study of a config file or embedded config name (instances are not loaded: only
    their names are needed, so a clone without GTSPLIB can still select its runs)."""
    path = config_path(name)
    data = load_yaml(path)
    check_tables(data)
    families = tuple(expand_families([str(f) for f in data.get("families", ["all"])]))
    tables = data.get("tables")
    names = _instance_names(data, families)
    data = {k: v for k, v in data.items() if k != "tables"}
    data["families"], data["instances"] = ["n20-m4"], "0"  # instances do not matter here
    cfg = build_config(data)
    # an external program absent here still has its stored rows in the study's tables
    pairs = sweep_pairs(replace(cfg.sweep, solvers=[*cfg.sweep.solvers, *cfg.unavailable_specs]))
    return Study(
        path.stem,
        path,
        frozenset(pairs),
        families,
        names,
        None if tables is None else tuple(tables),
        frozenset(cfg.sweep.seeds),
    )


def _instance_names(data: dict, families: tuple[str, ...]) -> frozenset[str] | None:
    names: set[str] = set()
    for fam in families:
        if fam == GTSPLIB:
            sel = str((data.get("gtsplib") or {}).get("instances") or "")
            if not re.search(r"[A-Za-z]", sel):
                return None  # a filter or a range over the files: every stored GTSPLIB run
            names.update(s.strip() for s in sel.split(","))
        else:
            sel = data.get("instances")
            names.update(
                f"{fam}-{i:03d}" for i in parse_selection(None if sel is None else str(sel), INSTANCES_PER_FAMILY)
            )
    return frozenset(names)


def study_runs(runs: pd.DataFrame, study: Study | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(the study's current runs with gaps, the references): references use every run;
    without a study, the current runs of every row."""
    refs = references(runs)
    gapped = with_gaps(runs, refs)
    return (current_runs(gapped) if study is None else study.select(gapped)), refs


def write_report(runs: pd.DataFrame, out_dir: Path, study: Study | None = None, gap: str = GAP_REFERENCE) -> list[Path]:
    """Write the study's tables (every table with data, without a study) into ``out_dir``."""
    chosen, refs = study_runs(runs, study)
    return write_files(table_files(chosen, refs, study.tables if study else None, gap), out_dir)
