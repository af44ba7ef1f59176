"""The studies' tables and the claims as data frames for the site, computed by the same code
that writes the committed tables and the time-to-quality folder (their reports,
:mod:`gtspbench.publish.reports`) and CLAIMS.md (:mod:`gtspbench.paper.claims`), so the site
never shows a number those files do not."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from gtspbench.analysis.references import references, with_gaps
from gtspbench.paper import claims
from gtspbench.paper.cells import PAPER_SOURCE, paper_ablation, paper_tables, paper_test_instances
from gtspbench.publish.artifacts import Inputs
from gtspbench.publish.reports import build_study
from gtspbench.publish.studies import Study

# judge_cells' columns the claims page shows (those it has), with their titles
CLAIM_COLUMNS = (
    ("obj_paper", "paper Obj"),
    ("obj_ours", "our Obj"),
    ("ci_low", "our CI low"),
    ("ci_high", "our CI high"),
    ("consistent_low", "consistent from"),
    ("consistent_high", "consistent to"),
    ("difference_pct", "difference %"),
    ("difference_half_pct", "difference ± %"),
    ("p_differs_holm", "p differs (Holm)"),
    ("p_equivalent_holm", "p equivalent (Holm)"),
    ("gap_paper", "paper Gap %"),
    ("gap_ours", "our Gap %"),
    ("verdict", "verdict"),
    ("reason", "reason"),
)


@dataclass(frozen=True)
class StudyTable:
    name: str  # the committed file's stem: table1_scale, paired_n20-m4, ...
    caption: str
    frame: pd.DataFrame
    notes: list[str]


def _caption_and_notes(markdown: str) -> tuple[str, list[str]]:
    """The bold caption line and the ``- `` notes of a table's Markdown."""
    lines = markdown.splitlines()
    caption = next((ln.strip("*") for ln in lines if ln.startswith("**")), "")
    return caption, [ln[2:] for ln in lines if ln.startswith("- ")]


def _frame(csv_text: str) -> pd.DataFrame:
    return pd.read_csv(io.StringIO(csv_text), keep_default_na=False, na_values=[""])


def _texts(inputs: Inputs, study: Study, report: str) -> dict[str, str]:
    """The files a report of the study writes (file name -> text), built as `gtspbench
    rebuild` builds them; none where it cannot be built here."""
    return {Path(a.path).name: a.text for a in build_study(inputs, study, [report]).artifacts}


def study_tables(inputs: Inputs, study: Study) -> list[StudyTable]:
    """Every table the study writes, as the CSV it writes (read back) with the Markdown's
    caption and notes."""
    files = _texts(inputs, study, "tables")
    out = []
    for name in [f for f in files if f.endswith(".csv")]:  # the layout's order (paper_layout.TABLES)
        stem = name[:-4]
        caption, notes = _caption_and_notes(files.get(f"{stem}.md", ""))
        out.append(StudyTable(stem, caption or stem, _frame(files[name]), notes))
    return out


TIME_TO_QUALITY_TABLES = (
    "best_at_limit",
    "time_to_target",
    "primal_integral",
    "points",
    "curve",
    "machines",
    "external",  # only where tours made elsewhere are on the study's instances
)


def time_to_quality_tables(inputs: Inputs, study: Study) -> list[StudyTable]:
    """The time-to-quality study's tables as `gtspbench rebuild` writes them to
    results/time-to-quality/; none without the GTSPLIB files its study selects by their headers."""
    texts = _texts(inputs, study, "time-to-quality")
    return [
        StudyTable(name, f"{name}.csv", _frame(texts[f"{name}.csv"]), [])
        for name in TIME_TO_QUALITY_TABLES
        if f"{name}.csv" in texts
    ]


def claim_cells(runs: pd.DataFrame, chosen: pd.DataFrame) -> pd.DataFrame | None:
    """The paper's cells beside ours with verdict and reason, as CLAIMS.md judges them
    (:func:`gtspbench.paper.claims.claims_text`'s steps); None without the paper's source."""
    if not PAPER_SOURCE.exists():
        return None
    tables = paper_tables()
    families = set(tables["family"])
    runs = runs[runs["family"].isin(families)]
    refs = references(runs)
    chosen = chosen[chosen["family"].isin(families)].drop(columns=["ref", "certified", "gap"], errors="ignore")
    ours = claims.measured(with_gaps(chosen, refs))
    cells = claims.judge_cells(
        pd.concat([tables, paper_ablation()], ignore_index=True),
        ours,
        claims.optimal_means(refs),
        paper_test_instances(),
    )
    titles = dict(claims.TABLES)
    out = pd.DataFrame(
        {
            "table": cells["table"].map(titles),
            "family": cells["family"],
            "algorithm": cells["paper_algorithm"] + " (" + cells["solver"] + ")",
        }
    )
    for column, title in CLAIM_COLUMNS:
        if column in cells:
            out[title] = cells[column]
    if "kind" in cells:  # a verdict's category beside its worded verdict
        out["verdict detail"], out["verdict"] = out["verdict"], cells["kind"]
    out["reason"] = out["reason"].replace("", "-")
    return out
