"""results/CLAIMS.md: every cell of the paper's Tables 1-3 and its ablation table beside
gtspbench's measurement on the same family, with a verdict decided by rule and, when the two
differ, the one reason why.

The paper gives only means over its own 30 instances, drawn from the same generators as ours
but not the same draws, so a fixed tolerance would either hide real differences or call noise a
difference.  Each cell is two tests of ours - paper, whose standard error joins our bootstrap
interval and the paper's own sampling error (same per-instance spread, its 30 instances), with
the paper's rounding given to the side it helps: a two-sided test of a difference and a TOST
equivalence test at :data:`EQUIVALENCE_MARGIN`, each Holm-adjusted over its table's family of
cells.  A cell *differs*, is *equivalent within the margin*, or is *inconclusive* (neither
test rejects: our interval is too wide to tell), with exactly one reason for a difference
(:func:`reason`).  The file opens with what a reviewer reads first: the paper by its title, the
verdicts counted per table, and the three caveats (training budget, draws, hardware and
latency), each a sentence generated from the same cells, model cards and paper source.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as scipy_stats

from gtspbench.analysis.references import has_tour, references, with_gaps
from gtspbench.analysis.selection import with_external
from gtspbench.analysis.statistics import ALPHA, CONFIDENCE, Interval, format_interval, holm, mean_interval
from gtspbench.analysis.tables import DECLARED_MARK, declared_notes, stale_notes
from gtspbench.errors import FormatError
from gtspbench.paper.cells import (
    PAPER_SOURCE,
    ablation_text_claims,
    gap_inconsistencies,
    paper_ablation,
    paper_hardware,
    paper_tables,
    paper_test_instances,
    paper_title,
    paper_training_budget,
    paper_training_instances,
    pomo_against_ablation,
)
from gtspbench.paths import REPO_ROOT
from gtspbench.run.declared_times import declared
from gtspbench.solver_api import SolverKind
from gtspbench.store import decoded_mapping

# the cards of the committed models (data files, read as JSON: the core imports no solver)
MODEL_CARDS = REPO_ROOT / "solvers" / "mmfl" / "checkpoints"
Z = float(scipy_stats.norm.ppf(0.5 + CONFIDENCE / 2))
# equivalent: |ours - paper| within this share of the paper's value, for every table.  2% is
# below the spread of the classical solvers' mean gaps (0-7% on Table 1), so "equivalent"
# means a reader could not tell the two apart in the paper's ranking.
EQUIVALENCE_MARGIN = 0.02

EQUIVALENT, DIFFERS, INCONCLUSIVE, NOT_MEASURED = "equivalent", "differs", "inconclusive", "no runs"
KINDS = (EQUIVALENT, DIFFERS, INCONCLUSIVE)
NOT_PRINTED = "not printed by the paper"
BELOW_OPTIMUM = "below the certified optimum"
BASELINE_WEAKER = "paper's baseline weaker than measured"
MODEL_BELOW = "our model below the paper's"
BASELINE_STRONGER = "paper's baseline stronger than measured"
MODEL_ABOVE = "our model above the paper's"
REASONS = (BELOW_OPTIMUM, BASELINE_WEAKER, MODEL_BELOW, BASELINE_STRONGER, MODEL_ABOVE)
TABLES = (
    ("table:gtsp-comparison", "Table 1 (scale)"),
    ("table:instance-types", "Table 2 (grouping)"),
    ("table:group-size", "Table 3 (group size)"),
    ("ablation", "Ablation table"),
)


@dataclass(frozen=True)
class Measured:
    """Our side of a cell: the mean's interval and the per-instance spread behind it."""

    interval: Interval
    sd: float


def difference_se(ours: Measured, n_paper: int) -> float:
    """Standard error of ours - paper: our bootstrap interval's wider side over Z (symmetric,
    so never narrower than the interval) in quadrature with the paper's sampling error (its
    mean over ``n_paper`` instances with our per-instance spread: sd / sqrt(n_paper))."""
    ci = ours.interval
    below = 0.0 if np.isnan(ci.low) else ci.mean - ci.low
    above = 0.0 if np.isnan(ci.high) else ci.high - ci.mean
    return float(np.hypot(max(below, above) / Z, ours.sd / np.sqrt(n_paper)))


def widened(ours: Measured, n_paper: int, half_unit: float) -> tuple[float, float]:
    """The paper values no two-sided test at level 1 - CONFIDENCE (unadjusted) tells from our
    mean: Z standard errors of the difference and the paper's rounding (``half_unit``)."""
    half = Z * difference_se(ours, n_paper) + half_unit
    return ours.interval.mean - half, ours.interval.mean + half


@dataclass(frozen=True)
class Comparison:
    """Ours against one paper cell, before any adjustment for the table's other cells."""

    difference: float  # our mean - the paper's value
    se: float  # of the difference (:func:`difference_se`)
    p_differs: float  # two-sided test of no difference, the paper's rounding in its favour
    p_equivalent: float  # TOST of |difference| >= margin, the paper's rounding against it


def _sf(x: float, se: float) -> float:
    """P(N(0, se^2) > x), with a zero ``se`` read as a certain sign."""
    if se > 0:
        return float(scipy_stats.norm.sf(x / se))
    return 0.0 if x > 0 else 1.0


def compare(
    paper: float, half_unit: float, ours: Measured, n_paper: int, margin: float = EQUIVALENCE_MARGIN
) -> Comparison:
    """Both tests of one cell (normal: the two means are over 30 instances each).  The paper's
    value is known only to ``half_unit``: the difference test uses the closest value it can
    stand for, the equivalence test the farthest, so rounding never makes a verdict."""
    diff, se = ours.interval.mean - paper, difference_se(ours, n_paper)
    p_differs = min(1.0, 2 * _sf(max(0.0, abs(diff) - half_unit), se))
    m = margin * abs(paper) - half_unit
    p_equivalent = max(_sf(m + diff, se), _sf(m - diff, se))  # H0: diff <= -m; H0: diff >= m
    return Comparison(diff, se, p_differs, p_equivalent)


def verdict(
    p_differs: float,
    p_equivalent: float,
    half_width_pct: float,
    alpha: float = ALPHA,
    margin: float = EQUIVALENCE_MARGIN,
) -> tuple[str, str]:
    """(kind, text) from the Holm-adjusted p-values of a cell: *differs* when the difference
    test rejects; else *equivalent within the margin* when the equivalence test does; else
    *inconclusive*, stating the half-width of the 95% interval of the difference."""
    if p_differs < alpha:
        return DIFFERS, DIFFERS
    if p_equivalent < alpha:
        return EQUIVALENT, f"equivalent within ±{100 * margin:g}%"
    return INCONCLUSIVE, f"inconclusive: our interval is ±{half_width_pct:.1f}%"


def reason(
    paper: float, half_unit: float, ours: Measured, optimum: Measured | None, n_paper: int, neural: bool, baseline: bool
) -> str:
    """Why a cell differs, in this order: *below the certified optimum* when ``paper`` lies
    below the range of our optimal mean (:func:`widened`; no solver reaches it on our
    distribution: the instances differ); else by direction and row: a longer paper value is
    *paper's baseline weaker than measured* for a baseline row and *our model above the
    paper's* for the paper's own models; a shorter one is *our model below the paper's* for a
    neural row and *paper's baseline stronger than measured* for a classical one."""
    if optimum is not None and not np.isnan(optimum.interval.mean) and paper < widened(optimum, n_paper, half_unit)[0]:
        return BELOW_OPTIMUM
    if paper > ours.interval.mean:
        return BASELINE_WEAKER if baseline else MODEL_ABOVE
    return MODEL_BELOW if neural else BASELINE_STRONGER


def _measured(values: pd.Series) -> Measured:
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    return Measured(mean_interval(x), float(x.std(ddof=1)) if len(x) > 1 else 0.0)


def measured(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (family, solver): Obj (mean over instances of the per-instance mean over seeds) with
    its interval and spread, Gap, instances solved, Time (CPU s per dataset, as the paper's), and
    the neural model that solved it (from the run metadata)."""
    total = runs.groupby("family")["instance"].nunique()
    ok = runs[has_tour(runs)]
    rows = []
    for (fam, solver), grp in ok.groupby(["family", "solver"]):
        per_inst = grp.groupby("instance")[["cost", "gap"]].mean()
        m = _measured(per_inst["cost"])
        all_runs = runs[(runs["family"] == fam) & (runs["solver"] == solver)]
        meta = [decoded_mapping(x) for x in grp["metadata"].dropna()]
        models = sorted({x["model"] for x in meta if "model" in x})
        devices = sorted({x["device"] for x in meta if "device" in x})
        rows.append(
            {
                "family": fam,
                "solver": solver,
                "obj": m.interval.mean,
                "ci_low": m.interval.low,
                "ci_high": m.interval.high,
                "sd": m.sd,
                "gap": per_inst["gap"].mean(),
                "solved": len(per_inst),
                "instances": int(total[fam]),
                "cpu_s": all_runs["cpu_s"].sum() / max(all_runs["seed"].nunique(), 1),
                "model": ", ".join(models),
                "device": ", ".join(devices),
                "solver_kind": grp["solver_kind"].dropna().iloc[0] if grp["solver_kind"].notna().any() else None,
            }
        )
    return pd.DataFrame(
        rows,
        columns=[
            "family",
            "solver",
            "obj",
            "ci_low",
            "ci_high",
            "sd",
            "gap",
            "solved",
            "instances",
            "cpu_s",
            "model",
            "device",
            "solver_kind",
        ],
    )


def optimal_means(refs: pd.DataFrame) -> pd.DataFrame:
    """Per family: the mean over instances of the certified optimum (the exact solver's lower
    bound where it proved none, so the mean never exceeds the optimal mean), its interval and
    spread, and how many instances are certified; NaN where an instance has neither (no row
    for a family without references)."""
    rows = []
    for fam, grp in refs.groupby(level="family"):
        values = grp["optimum"].fillna(grp["lower_bound"])
        m = _measured(values) if values.notna().all() else Measured(Interval(np.nan, np.nan, np.nan), np.nan)
        rows.append(
            {
                "family": fam,
                "opt": m.interval.mean,
                "opt_low": m.interval.low,
                "opt_high": m.interval.high,
                "opt_sd": m.sd,
                "certified": int(grp["certified"].sum()),
                "instances": len(grp),
            }
        )
    columns = ["family", "opt", "opt_low", "opt_high", "opt_sd", "certified", "instances"]
    return pd.DataFrame(rows, columns=columns).set_index("family")


def _size_key(size: str) -> tuple[int, str]:
    found = re.match(r"n(\d+)", size)
    return (int(found.group(1)) if found else 0, size)


def training_by_size(card: dict[str, Any], path: Path) -> dict[str, int]:
    """Training instances per size, every warm-start level counted: the card's
    ``instances_by_size``; a card without it (trained in one warm start) counts its own
    ``instances_seen`` and those of the model in ``init_from``."""
    by_size = card.get("instances_by_size")
    if by_size is None:
        init = card.get("init_from") or {}
        by_size = {f"n{card['n']}-m{card['m']}": card["instances_seen"]}
        if init:
            size = f"n{init['n']}-m{init['m']}"
            by_size[size] = by_size.get(size, 0) + init["instances_seen"]
    if not isinstance(by_size, dict) or not all(
        isinstance(k, str) and isinstance(v, int) and not isinstance(v, bool) and v >= 0 for k, v in by_size.items()
    ):
        raise FormatError(str(path), None, "instances_by_size must map sizes to non-negative integers")
    return {k: by_size[k] for k in sorted(by_size, key=_size_key)}


def model_cards(directory: Path = MODEL_CARDS) -> dict[str, dict[str, Any]]:
    """Model name -> its card, with ``by_size`` (:func:`training_by_size`), ``total_instances``
    (their sum) and ``trained_at`` (``n100-m20``)."""
    cards = {}
    for path in sorted(directory.glob("*.json")):
        try:
            card = json.loads(path.read_text())
            card["trained_at"] = f"n{card['n']}-m{card['m']}"
            card["by_size"] = training_by_size(card, path)
        except (ValueError, KeyError, TypeError) as err:
            raise FormatError(str(path), None, f"not a model card ({type(err).__name__}: {err})") from None
        card["total_instances"] = sum(card["by_size"].values())
        cards[path.stem] = card
    return cards


def _model_note(model: str, cards: dict[str, dict[str, Any]], paper_instances: int) -> str:
    if not isinstance(model, str) or not model:  # NaN: a cell gtspbench did not measure
        return "-"
    notes = []
    for name in model.split(", "):
        card = cards.get(name)
        if card is None:
            notes.append(f"{name} (no card)")
            continue
        share = 100 * card["total_instances"] / paper_instances
        levels = ", ".join(f"{size} {count:,}" for size, count in card["by_size"].items())
        notes.append(
            f"trained at {card['trained_at']} on {card['total_instances']:,} instances in all "
            f"({levels}; {share:.2g}% of {paper_instances:,})"
        )
    return "; ".join(notes)


def repeats_tables(cells: pd.DataFrame) -> pd.Series:
    """Whether each cell is an ablation MMFL cell that repeats Tables 1-3 (same family, same
    value): the same comparison, judged once, in its table's family."""
    main = cells[cells["table"] != "ablation"]
    mmfl_main = main[main["solver"] == "mmfl"].set_index("family")["obj_paper"]
    return (
        (cells["table"] == "ablation")
        & (cells["solver"] == "mmfl")
        & (cells["obj_paper"] == cells["family"].map(mmfl_main))
    )


def judge_cells(paper: pd.DataFrame, ours: pd.DataFrame, optimum: pd.DataFrame, n_paper: int) -> pd.DataFrame:
    """The paper's cells joined with ours: both tests, their Holm adjustment over each table's
    family (the ablation's MMFL cells that repeat Tables 1-3 take those cells' values), the
    difference's interval (% of the paper's value), verdict and reason."""
    merged = paper.merge(ours, on=["family", "solver"], how="left", suffixes=("_paper", "_ours"))
    # a neural row: its solver's stored kind, from any family where we measured it
    kinds = merged["solver_kind"] if "solver_kind" in merged else pd.Series(None, index=merged.index, dtype=object)
    merged["neural"] = (kinds == SolverKind.NEURAL.value).groupby(merged["solver"]).transform("any")
    merged = merged.join(optimum[["opt", "opt_low", "opt_high", "opt_sd", "certified"]], on="family")
    tests = []
    for _, r in merged.iterrows():
        ours_m = Measured(Interval(r["obj_ours"], r["ci_low"], r["ci_high"]), r["sd"])
        c = (
            compare(r["obj_paper"], r["obj_half_unit"], ours_m, n_paper)
            if not np.isnan(r["obj_ours"])
            else Comparison(np.nan, np.nan, np.nan, np.nan)
        )
        tests.append(
            {
                "difference_pct": 100 * c.difference / r["obj_paper"],
                "difference_half_pct": 100 * Z * c.se / r["obj_paper"],
                "p_differs": c.p_differs,
                "p_equivalent": c.p_equivalent,
            }
        )
    merged = pd.concat([merged, pd.DataFrame(tests, index=merged.index)], axis=1)
    repeat = repeats_tables(merged)
    merged["holm_family"] = merged["table"].where(~repeat)
    for column in ("p_differs", "p_equivalent"):
        merged[f"{column}_holm"] = np.nan
        for _, grp in merged[~repeat].groupby("table"):
            merged.loc[grp.index, f"{column}_holm"] = holm(grp[column])
    main = merged[merged["table"] != "ablation"].set_index(["family", "solver"])
    for i in merged.index[repeat]:
        key = (merged.at[i, "family"], merged.at[i, "solver"])
        for column in ("p_differs_holm", "p_equivalent_holm", "holm_family"):
            merged.at[i, column] = main.at[key, column]
    kinds, texts, reasons = [], [], []
    for _, r in merged.iterrows():
        if np.isnan(r["obj_ours"]):
            kinds.append(NOT_MEASURED)
            texts.append(NOT_MEASURED)
            reasons.append("")
            continue
        kind, text = verdict(r["p_differs_holm"], r["p_equivalent_holm"], r["difference_half_pct"])
        kinds.append(kind)
        texts.append(text)
        ours_m = Measured(Interval(r["obj_ours"], r["ci_low"], r["ci_high"]), r["sd"])
        opt_m = Measured(Interval(r["opt"], r["opt_low"], r["opt_high"]), r["opt_sd"])
        baseline = r["table"] != "ablation" and r["solver"] != "mmfl"
        reasons.append(
            reason(r["obj_paper"], r["obj_half_unit"], ours_m, opt_m, n_paper, r["neural"], baseline)
            if kind == DIFFERS
            else ""
        )
    merged["kind"], merged["verdict"], merged["reason"] = kinds, texts, reasons
    return merged


def _fmt(x: float | None, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.{digits}f}"


def _paper_cell(x: float | None, digits: int = 2) -> str:
    """A paper cell; NaN is a cell the paper left empty, never a zero."""
    return NOT_PRINTED if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.{digits}f}"


def _tally(cells: pd.DataFrame) -> dict[str, int]:
    """``cells``' count, and per verdict kind, reason of a difference and cells without runs
    (every one, zeros included): the one count behind every count this file prints."""
    differs = cells[cells["kind"] == DIFFERS]
    counts = {"cells": len(cells)}
    counts |= {kind: int((cells["kind"] == kind).sum()) for kind in (*KINDS, NOT_MEASURED)}
    return counts | {why: int((differs["reason"] == why).sum()) for why in REASONS}


def _counts(cells: pd.DataFrame) -> str:
    """``30 cells: equivalent 0, differs 9 (below the certified optimum 0, ...), inconclusive
    21``: every kind and reason shown."""
    t = _tally(cells)
    parts = ", ".join(f"{why} {t[why]}" for why in REASONS)
    text = (
        f"{t['cells']} cells: {EQUIVALENT} {t[EQUIVALENT]}, {DIFFERS} {t[DIFFERS]} ({parts}), "
        f"{INCONCLUSIVE} {t[INCONCLUSIVE]}"
    )
    return text + (f", {NOT_MEASURED} {t[NOT_MEASURED]}" if t[NOT_MEASURED] else "")


def _family_note(cells: pd.DataFrame, title: str) -> str:
    """The Holm family of one table, in words."""
    tested = cells[cells["holm_family"] == cells["table"]]
    tested = tested[tested["kind"] != NOT_MEASURED]
    text = f"Holm over the {len(tested)} comparisons of {title}"
    repeated = int(cells["holm_family"].ne(cells["table"]).sum())
    if repeated:
        text += (
            f"; its {repeated} MMFL cells repeat Tables 1-3 (same family, same value) and carry "
            "the verdicts of their own table"
        )
    return text


def _gpu_devices(cells: pd.DataFrame) -> list[str]:
    """The devices other than the CPU that our runs of the cells ran on (run metadata)."""
    return sorted({d for d in cells["device"].dropna() for d in d.split(", ") if d and d != "cpu"})


def _hardware(runs: pd.DataFrame) -> str:
    measured_here = runs[~declared(runs)]  # tours made elsewhere ran on no machine of ours
    cpus = sorted({decoded_mapping(m).get("cpu", "?") for m in measured_here["machine"].dropna()})
    return ", ".join(cpus) or "?"


def render(
    cells: pd.DataFrame,
    refs: pd.DataFrame,
    optimum: pd.DataFrame,
    runs: pd.DataFrame,
    n_paper: int,
    paper_instances: int,
    cards: dict[str, dict[str, Any]],
    external: pd.DataFrame | None = None,
) -> str:
    """CLAIMS.md's text, to be read top down: the paper by its title, the verdicts counted per
    table, the three caveats and the contents; then how a cell is judged, ``cells``
    (:func:`judge_cells`) per table, ``external`` (the cells of tours made elsewhere,
    :func:`external_cells`) and the notes."""
    gpu = _gpu_devices(cells)
    epochs, per_epoch = paper_training_budget()
    head = [
        "# The paper's claims against gtspbench's measurements",
        "",
        f"The paper: *{paper_title()}*.",
        "",
        "Generated by `gtspbench claims` from the store and the paper's LaTeX source "
        f"(`{PAPER_SOURCE.name}`); no number here is typed by hand.",
        "",
        *[f"**{note}**" for note in stale_notes(runs)],
        *([""] if stale_notes(runs) else []),
        *_verdict_summary(cells),
        *_caveats(cells, runs, n_paper, cards),
    ]
    lines = [
        "## How a cell is judged",
        "",
        f"- Our Obj: mean tour length over our {n_paper} instances of the family ± half the width "
        f"of its {CONFIDENCE:.0%} BCa bootstrap interval over instances (9,999 resamples, seeded: "
        "`gtspbench.analysis.statistics`, so this file is byte-stable for the same store).",
        f"- The paper's mean is over its own {n_paper} instances (not ours), so it carries its own "
        "sampling error: we estimate it from our per-instance spread s of the same solver and family "
        f"as s / sqrt({n_paper}) and add it in quadrature to our standard error (the wider side of our "
        f"interval over {Z:.2f}): *ours - paper* is our Obj minus the paper's, as % of the paper's, "
        f"± {Z:.2f} of these standard errors (the ± is the X of *inconclusive*).",
        "- Two tests per cell (`gtspbench.paper.claims.compare`): a two-sided test of no difference, with "
        "the paper's rounding (half its last printed digit) given to the paper; and a TOST "
        f"equivalence test that |ours - paper| < {100 * EQUIVALENCE_MARGIN:g}% of the paper's value "
        "(one margin for every table), with its rounding given against it. Each is Holm-adjusted "
        f"over its table's family of cells (stated under each table), at level {ALPHA}.",
        f"- Verdict: *{DIFFERS}* when the adjusted difference test rejects; else *equivalent within "
        f"±{100 * EQUIVALENCE_MARGIN:g}%* when the adjusted equivalence test rejects; else "
        "*inconclusive: our interval is ±X%*: no evidence of a difference, and none of equivalence "
        "(30 instances a side cannot resolve it). A difference has one reason, decided in this order "
        "(`gtspbench.paper.claims.reason`):",
        f"  1. *{BELOW_OPTIMUM}*: the paper's Obj lies below {Z:.2f} standard errors (and its rounding) "
        "under our optimal mean (mean over instances of the optimum certified by `exact`, its lower "
        "bound where it proved none): no solver reaches it on instances drawn as ours, so the paper's "
        "instances differ from ours.",
        f"  2. *{BASELINE_WEAKER}*: the paper's value is longer than ours for one of its baselines "
        "(every row but MMFL; POMO included).",
        f"  3. *{MODEL_BELOW}*: the paper's value is shorter than ours for a neural row "
        "(our models are trained on a small fraction of the paper's budget: see the model column).",
        f"  4. *{BASELINE_STRONGER}* (classical rows, shorter paper value) and *{MODEL_ABOVE}* "
        "(the paper's own models, longer paper value) close the rule; counted like the others.",
        "- Paper Gap: the paper's definition (to the best mean Obj of its column). Our Gap: mean over "
        "instances of the gap to the best stored cost per instance "
        f"({int(refs['certified'].sum())} of {len(refs)} references of these families certified optimal).",
        f"- Time: the paper's Time (s per dataset, on {paper_hardware()}) beside our CPU seconds per "
        f"dataset (on {_hardware(runs)}); "
        + (f"GPU runs stored: {', '.join(gpu)}." if gpu else "no GPU run is stored: ours are CPU only."),
        f"- Model: the committed checkpoint that solved the family (run metadata; its card under "
        f"`solvers/mmfl/checkpoints/`), the size it was trained at and its training instances "
        "in all, every warm-start level counted (the card's instances per size), against the paper's "
        f"{paper_instances:,} ({epochs} epochs x {per_epoch:,}).",
        f"- *{NOT_PRINTED}*: a cell the paper leaves empty (MMFL's Gap in the ablation table).",
        "- The instance sets differ: the paper's draws per family against gtspbench's seeded ones "
        "(`datasets/`); for `density`, `hybrid` and the group-size families the paper's generator "
        "is not public in full, so gtspbench's rule (README) may differ.",
        "",
    ]
    columns = (
        "| family | algorithm | paper Obj | our Obj (95% CI) | ours - paper % (95% CI) | p, Holm | "
        "paper Gap % | our Gap % | solved | paper Time s | our CPU s | model | verdict | reason |"
    )
    for label, title in TABLES:
        sub = cells[cells["table"] == label]
        lines += [f"## {title}", "", columns, "|" + "---|" * 14]
        for _, r in sub.iterrows():
            solved = "-" if np.isnan(r["solved"]) else f"{int(r['solved'])}/{int(r['instances'])}"
            algo = r["paper_algorithm"] + f" ({r['solver']})"
            model = _model_note(r["model"], cards, paper_instances) if r["neural"] else "-"
            diff = format_interval(
                r["difference_pct"],
                r["difference_pct"] - r["difference_half_pct"],
                r["difference_pct"] + r["difference_half_pct"],
                1,
            )
            p = "-" if np.isnan(r["p_differs_holm"]) else f"{r['p_differs_holm']:.2g}"
            lines.append(
                f"| {r['family']} | {algo} | {_paper_cell(r['obj_paper'])} | "
                f"{format_interval(r['obj_ours'], r['ci_low'], r['ci_high'])} | {diff} | {p} | "
                f"{_paper_cell(r['gap_paper'])} | {_fmt(r['gap_ours'], 2)} | {solved} | "
                f"{_paper_cell(r['time'])} | {_fmt(r['cpu_s'], 2)} | {model} | {r['verdict']} | "
                f"{r['reason'] or '-'} |"
            )
        lines += ["", f"{_family_note(sub, title)}. Counts: {_counts(sub)}.", ""]
        if label == "ablation":
            lines += _ablation_notes()
    lines += _external_section(external, runs)
    lines += _inconsistency_notes()
    lines += _interval_notes(optimum, n_paper)
    return "\n".join([*head, *_contents(lines), *lines]) + "\n"


EXTERNAL_TABLE = "external"  # the Holm family of the tours made elsewhere


def external_cells(
    paper: pd.DataFrame, ours: pd.DataFrame, rows: set[str], optimum: pd.DataFrame, n_paper: int
) -> pd.DataFrame:
    """Each of ``rows`` (labels of tours made elsewhere, ``gtspbench evaluate``) per family in
    ``ours``, beside the paper's MMFL cell of Tables 1-3 on that family (what a paper's released
    tours or a batched model's are scored against), judged as any cell (:func:`judge_cells`)
    in a Holm family of their own.  No reason is given: the reasons name a paper row's role
    (baseline or model), which these rows have not."""
    mine = ours.loc[ours["solver"].isin(rows), ["family", "solver"]]
    beside = mine.merge(paper[paper["solver"] == "mmfl"].drop(columns="solver"), on="family")
    if beside.empty:
        return beside
    return judge_cells(beside.assign(table=EXTERNAL_TABLE), ours, optimum, n_paper).assign(reason="")


def _external_section(cells: pd.DataFrame | None, runs: pd.DataFrame) -> list[str]:
    """The tours made elsewhere among the study's runs, their times marked declared."""
    if cells is None or cells.empty:
        return []
    lines = [
        f"## Tours made elsewhere{DECLARED_MARK} (declared times)",
        "",
        "Rows scored with `gtspbench evaluate` on this study's instances: every tour validated and "
        "costed here, with gaps to the same references. Each is set beside the paper's MMFL cell "
        f"of Tables 1-3 on its family and judged as the cells above (Holm over the {len(cells)} "
        "comparisons of this section; counted in no summary). Their times are declared, not "
        f"measured ({DECLARED_MARK.strip()}): from another machine and clock, so comparable with "
        "neither ours nor the paper's.",
        "",
        "| family | row | paper MMFL Obj | our Obj (95% CI) | ours - paper % (95% CI) | p, Holm | "
        "paper Gap % | our Gap % | solved | paper Time s | declared s | verdict |",
        "|" + "---|" * 12,
    ]
    for _, r in cells.iterrows():
        solved = "-" if np.isnan(r["solved"]) else f"{int(r['solved'])}/{int(r['instances'])}"
        diff = format_interval(
            r["difference_pct"],
            r["difference_pct"] - r["difference_half_pct"],
            r["difference_pct"] + r["difference_half_pct"],
            1,
        )
        p = "-" if np.isnan(r["p_differs_holm"]) else f"{r['p_differs_holm']:.2g}"
        seconds = "-" if np.isnan(r["cpu_s"]) or r["cpu_s"] == 0 else f"{r['cpu_s']:.3g}{DECLARED_MARK}"
        lines.append(
            f"| {r['family']} | {r['solver']}{DECLARED_MARK} | {_paper_cell(r['obj_paper'])} | "
            f"{format_interval(r['obj_ours'], r['ci_low'], r['ci_high'])} | {diff} | {p} | "
            f"{_paper_cell(r['gap_paper'])} | {_fmt(r['gap_ours'], 2)} | {solved} | "
            f"{_paper_cell(r['time'])} | {seconds} | {r['verdict']} |"
        )
    counts = ", ".join(f"{kind} {int((cells['kind'] == kind).sum())}" for kind in KINDS)
    mine = runs[runs["solver"].isin(set(cells["solver"]))]
    return lines + ["", f"Counts: {len(cells)} cells: {counts}.", "", *declared_notes(mine), ""]


def _ablation_notes() -> list[str]:
    diff = pomo_against_ablation()
    differs = diff[diff["obj_differs"] | diff["gap_differs"]]
    listed = ", ".join(
        f"{fam} ({r['obj_pomo']:.2f}/{r['gap_pomo']:.2f} vs {r['obj_wo_image']:.2f}/{r['gap_wo_image']:.2f})"
        for fam, r in differs.iterrows()
    )
    return [
        "Ablation mapping: the paper's *MMFL* column is our `mmfl` (the same cells as its Tables 1-3); "
        "*w/o Multimodal Fusion* is our `mmfl-nofusion` (graph and image encoders, fusion layers "
        "removed); *w/o Image Encoder* is our `pomo` (graph encoder only, no image), the model of "
        "the POMO rows of Tables 1-3. The paper prints different numbers for the two: its POMO row "
        f"and its w/o Image Encoder column differ in Obj in {int(diff['obj_differs'].sum())} of "
        f"{len(diff)} families, in Gap in {int(diff['gap_differs'].sum())}, in Obj or Gap in "
        f"{len(differs)} (POMO Obj/Gap vs w/o Image Encoder Obj/Gap: {listed}), and in Time in "
        f"{int(diff['time_differs'].sum())}; both are judged against the same `pomo` runs. The ablation's "
        "paper Gap is to the MMFL Obj of the same row (the paper's); ours is to the reference, as above.",
        "",
    ]


def _inconsistency_notes() -> list[str]:
    lines = [
        "## The paper's internal inconsistencies",
        "",
        "Found by rule (`gtspbench.paper.cells`): a Gap that cannot follow from the paper's own Obj cells "
        "even with both rounded (Tables 1-3: to the best Obj of the column; ablation: to the MMFL Obj "
        "of the row); a sentence of the ablation text whose figures are not the column it names.",
        "",
    ]
    gaps = gap_inconsistencies(pd.concat([paper_tables(), paper_ablation()], ignore_index=True))
    for _, g in gaps.iterrows():
        lines.append(
            f"- {g['table']}, {g['family']}, {g['paper_algorithm']}: Gap {g['gap']:.2f} printed, but "
            f"Obj {g['obj']:.2f} against the best {g['best']:.2f} gives "
            f"{100 * (g['obj'] - g['best']) / g['best']:.2f} ({g['implied_low']:.2f} - "
            f"{g['implied_high']:.2f} with rounding)."
        )
    for _, c in ablation_text_claims().iterrows():
        if c["matches"]:
            continue
        claimed = (
            f"up to {c['claimed_high']:.2f}"
            if np.isnan(c["claimed_low"])
            else f"{c['claimed_low']:.2f} to {c['claimed_high']:.2f}"
        )
        other = f"; the figures fit the {c['matching_column']} column" if c["matching_column"] else ""
        lines.append(
            f'- Ablation text: "{c["claim"]}": gaps {claimed} for {c["variant"]}, whose column\'s '
            f"nonzero Gaps range {c['column_low']:.2f} - {c['column_high']:.2f}{other}."
        )
    if len(lines) == 4:
        lines.append("- none found.")
    return lines + [""]


def _interval_notes(optimum: pd.DataFrame, n_paper: int) -> list[str]:
    half = (optimum["opt_high"] - optimum["opt_low"]) / 2
    rel = (100 * half / optimum["opt"]).sort_values(ascending=False)
    lines = [
        "## Interval widths per family",
        "",
        f"Our optimal mean per family ({CONFIDENCE:.0%} interval over instances) and the half-width of "
        f"the {CONFIDENCE:.0%} interval of a difference from it (paper's {n_paper} instances added), "
        f"widest first: where it exceeds {100 * EQUIVALENCE_MARGIN:g}%, no cell of the family can be "
        "found equivalent.",
        "",
        "| family | optimal mean | certified | half-width % of mean | difference half-width % |",
        "|---|---|---|---|---|",
    ]
    for fam in rel.index:
        r = optimum.loc[fam]
        low, high = widened(Measured(Interval(r["opt"], r["opt_low"], r["opt_high"]), r["opt_sd"]), n_paper, 0.0)
        lines.append(
            f"| {fam} | {format_interval(r['opt'], r['opt_low'], r['opt_high'])} | "
            f"{int(r['certified'])}/{int(r['instances'])} | {rel[fam]:.2f} | "
            f"{100 * (high - low) / 2 / r['opt']:.2f} |"
        )
    return lines + [""]


def _summary_groups(cells: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """The summary's rows: each table, then every distinct cell (the ablation's MMFL cells
    repeat Tables 1-3's, same family and value, so they are counted there only), neural and
    classical rows apart."""
    repeat = repeats_tables(cells)
    distinct = cells[~repeat]
    return [
        *[(title, cells[cells["table"] == label]) for label, title in TABLES],
        (f"**all distinct cells** ({int(repeat.sum())} ablation MMFL cells repeat Tables 1-3)", distinct),
        ("of which neural rows", distinct[distinct["neural"]]),
        ("of which classical rows", distinct[~distinct["neural"]]),
    ]


def _verdict_summary(cells: pd.DataFrame) -> list[str]:
    """The verdicts counted per table (:func:`_tally`, the counts under each table below), and
    one sentence on all distinct cells."""
    groups = _summary_groups(cells)
    t = _tally(groups[len(TABLES)][1])
    missing = any(_tally(grp)[NOT_MEASURED] for _, grp in groups)
    kinds = [DIFFERS, EQUIVALENT, INCONCLUSIVE, *([NOT_MEASURED] if missing else [])]
    titles = {EQUIVALENT: f"equivalent within ±{100 * EQUIVALENCE_MARGIN:g}%"}
    header = ["cells", *(titles.get(k, k) for k in kinds), *(f"{DIFFERS}: {why}" for why in REASONS)]
    top = max(REASONS, key=lambda why: t[why])
    lines = [
        "## Verdicts",
        "",
        f"Of the paper's {t['cells']} distinct cells, {t[DIFFERS]} differ from our measurement, "
        f"{t[EQUIVALENT]} are {titles[EQUIVALENT]} and {t[INCONCLUSIVE]} are inconclusive (no "
        "evidence either way: our interval is too wide)"
        + (f"; {t[NOT_MEASURED]} have no runs" if t[NOT_MEASURED] else "")
        + (f". The most common reason for a difference: *{top}* ({t[top]} cells)." if t[DIFFERS] else "."),
        "",
        "| | " + " | ".join(header) + " |",
        "|" + "---|" * (len(header) + 1),
    ]
    for title, grp in groups:
        g = _tally(grp)
        lines.append(f"| {title} | {g['cells']} | " + " | ".join(str(g[k]) for k in (*kinds, *REASONS)) + " |")
    return lines + [""]


def _share(count: int, total: int) -> str:
    return f"{100 * count / total:.2g}%"


def _training_caveat(cells: pd.DataFrame, cards: dict[str, dict[str, Any]]) -> str:
    """Our MMFL checkpoints' training instances (their cards, every warm-start level) against
    the paper's budget."""
    epochs, per_epoch = paper_training_budget()
    paper = epochs * per_epoch
    used = cells.loc[(cells["solver"] == "mmfl") & (cells["kind"] != NOT_MEASURED), "model"].dropna()
    names = sorted({name for models in used for name in models.split(", ") if name})
    totals = sorted(cards[name]["total_instances"] for name in names if name in cards)
    budget = f"the paper's {paper:,} ({epochs} epochs x {per_epoch:,} instances)"
    if not totals:
        return f"**Training budget.** No MMFL cell has a run with a model card here, against {budget}."
    low, high = totals[0], totals[-1]
    ours = f"{low:,}" if low == high else f"{low:,} to {high:,}"
    share = _share(low, paper) if low == high else f"{_share(low, paper)} to {_share(high, paper)}"
    below = int((cells.loc[~repeats_tables(cells), "reason"] == MODEL_BELOW).sum())
    uncarded = len(names) - len(totals)
    models = f"{len(totals)} MMFL checkpoints were" if len(totals) > 1 else "MMFL checkpoint was"
    return (
        f"**Training budget.** Our {models} trained on {ours} instances{' each' if len(totals) > 1 else ''}, "
        f"every warm-start level counted (their model cards), against {budget}: {share} of its budget, "
        f"so a cell where our model is worse than the paper's ({below} distinct cells *{MODEL_BELOW}*) "
        "measures our undertrained model, not the paper's"
        + (f" ({uncarded} checkpoint(s) without a card not counted)" if uncarded else "")
        + "."
    )


def _draws_caveat(cells: pd.DataFrame, n_paper: int) -> str:
    """Our instances are other draws of the paper's families; where the paper's value is below
    our certified optimum, its draws (or generator) are not ours."""
    judged = cells[cells["kind"] != NOT_MEASURED]
    ours = sorted({int(n) for n in judged["instances"].dropna()})
    counts = f"{ours[0]}" if len(ours) == 1 else f"{ours[0]} to {ours[-1]}" if ours else "no"
    distinct = cells[~repeats_tables(cells)]
    below = distinct[distinct["reason"] == BELOW_OPTIMUM]
    families = list(dict.fromkeys(below["family"]))
    where = (
        f"on {len(families)} of them ({', '.join(families)}) the paper's value lies below our "
        f"certified optimal mean ({len(below)} distinct cells *{BELOW_OPTIMUM}*): no solver reaches it "
        "on instances drawn as ours, so there the paper's draws, or its generator, are not ours"
        if families
        else "on none of them does the paper's value lie below our certified optimal mean"
    )
    return (
        f"**Draws.** The paper's {n_paper} test instances per family are not published: ours "
        f"({counts} per family, seeded, `datasets/`) are different draws of the same "
        f"{cells['family'].nunique()} families, so every cell compares a mean over the paper's draws "
        f"with a mean over ours (the paper's sampling error is added to each test); {where}."
    )


def _ms_range(seconds: pd.Series) -> str:
    low, high = f"{1000 * seconds.min():.3g}", f"{1000 * seconds.max():.3g}"
    return f"{low} ms" if low == high else f"{low} to {high} ms"


def _latency_caveat(cells: pd.DataFrame, runs: pd.DataFrame, n_paper: int) -> str:
    """The paper's Time (a GPU batch over its test set, nearly flat in n) beside our CPU times
    of one instance at a time."""
    mmfl = cells[(cells["solver"] == "mmfl") & (cells["table"] != "ablation")].copy()
    mmfl["n"] = [_size_key(f)[0] for f in mmfl["family"]]
    sized = mmfl[mmfl["n"] > 0].sort_values("n")
    small, large = sized.iloc[0], sized.iloc[-1]
    ours = mmfl[mmfl["kind"] != NOT_MEASURED]
    gpu = _gpu_devices(cells)
    our_mmfl = f"; our MMFL: {_ms_range(ours['cpu_s'] / ours['instances'])} per instance" if len(ours) else ""
    stored = f"GPU runs stored: {', '.join(gpu)}" if gpu else "no GPU run stored"
    return (
        f"**Hardware and latency.** The paper's Time is seconds per test set of {n_paper} instances "
        f"on a machine equipped with {paper_hardware()}; its MMFL's is {small['time']:.2f} s at {small['family']} and "
        f"{large['time']:.2f} s at {large['family']} while n grows {large['n'] / small['n']:g}-fold "
        f"({_ms_range(mmfl['time'] / n_paper)} per instance): the throughput of a batched pass over "
        f"the set, not the latency of one instance. Ours are CPU seconds of one instance at a time "
        f"on {_hardware(runs)}, summed over the set ({stored}{our_mmfl}), so the "
        "Time columns set a throughput beside a latency on other machines; they are not "
        "calibration-normalised here (the time-to-quality report, `results/time-to-quality/`, "
        "states normalised times; our MMFL one instance at a time against padded batches of 5-30 "
        "on this CPU: `results/mmfl/latency_throughput.md`)."
    )


def _caveats(cells: pd.DataFrame, runs: pd.DataFrame, n_paper: int, cards: dict[str, dict[str, Any]]) -> list[str]:
    """The three caveats a reviewer raises first, each one generated sentence."""
    return [
        "## Three caveats",
        "",
        f"1. {_training_caveat(cells, cards)}",
        f"2. {_draws_caveat(cells, n_paper)}",
        f"3. {_latency_caveat(cells, runs, n_paper)}",
        "",
    ]


def _anchor(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


def _contents(body: list[str]) -> list[str]:
    """A link to each section of ``body``."""
    headings = [line[3:] for line in body if line.startswith("## ")]
    return ["## Contents", "", *[f"- [{h}](#{_anchor(h)})" for h in headings], ""]


def nothing_to_judge(runs: pd.DataFrame, chosen: pd.DataFrame) -> str | None:
    """Why no cell of the paper can be judged from ``chosen`` (no tour of any of its rows on
    any of its families, nor a tour made elsewhere on them), or None: a file of empty cells
    would read as a result."""
    tables = pd.concat([paper_tables(), paper_ablation()], ignore_index=True)
    cells = set(zip(tables["family"], tables["solver"]))
    families = set(tables["family"])
    runs = runs[runs["family"].isin(families)]
    candidates = with_external(chosen[chosen["family"].isin(families)], runs)
    ok = candidates[has_tour(candidates)]
    if declared(ok).any() or any(cell in cells for cell in zip(ok["family"], ok["solver"])):
        return None
    return (
        f"CLAIMS.md: none of the paper's {len(tables)} cells has runs: the study's runs have no tour "
        f"of {', '.join(tables['solver'].unique())} on {', '.join(tables['family'].unique())}"
    )


def claims_text(runs: pd.DataFrame, chosen: pd.DataFrame) -> str:
    """CLAIMS.md: the paper's cells beside ``chosen`` (a study's current runs,
    :mod:`gtspbench.publish.studies`), and the tours made elsewhere on its instances
    (:func:`gtspbench.analysis.selection.with_external`) in a section of their own; the
    references and optima use every run of ``runs``.  A cell without runs says so
    (``gtspbench claims`` refuses to write a file of such cells alone: :func:`nothing_to_judge`)."""
    tables, ablation = paper_tables(), paper_ablation()
    families = set(tables["family"])
    runs = runs[runs["family"].isin(families)]
    refs = references(runs)
    chosen = with_external(chosen[chosen["family"].isin(families)], runs)
    chosen = with_gaps(chosen.drop(columns=["ref", "certified", "gap"], errors="ignore"), refs)
    ours = measured(chosen)
    optimum = optimal_means(refs)
    n_paper, paper_instances = paper_test_instances(), paper_training_instances()
    cells = judge_cells(pd.concat([tables, ablation], ignore_index=True), ours, optimum, n_paper)
    external = external_cells(tables, ours, set(chosen.loc[declared(chosen), "solver"]), optimum, n_paper)
    return render(cells, refs, optimum, chosen, n_paper, paper_instances, model_cards(), external)
