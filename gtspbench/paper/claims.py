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
(:func:`reason`).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats as scipy_stats

from gtspbench.analysis.references import TOUR_STATUSES, references, with_gaps
from gtspbench.analysis.reports import stale_notes
from gtspbench.analysis.selection import current_runs
from gtspbench.analysis.statistics import ALPHA, CONFIDENCE, Interval, format_interval, holm, mean_interval
from gtspbench.errors import FormatError
from gtspbench.paper.cells import (
    PAPER_SOURCE,
    ablation_text_claims,
    gap_inconsistencies,
    paper_ablation,
    paper_hardware,
    paper_tables,
    paper_test_instances,
    paper_training_instances,
    pomo_against_ablation,
)
from gtspbench.paths import REPO_ROOT

NEURAL = ("mmfl", "mmfl-nofusion", "pomo")
# the cards of the committed models (data files, read as JSON: the core imports no solver)
MODEL_CARDS = REPO_ROOT / "solvers" / "mmfl" / "checkpoints"
Z = float(scipy_stats.norm.ppf(0.5 + CONFIDENCE / 2))
# equivalent: |ours - paper| within this share of the paper's value, for every table.  2% is
# below the spread of the classical solvers' mean gaps (0-7% on Table 1), so "equivalent"
# means a reader could not tell the two apart in the paper's ranking.
EQUIVALENCE_MARGIN = 0.02

EQUIVALENT, DIFFERS, INCONCLUSIVE, NOT_MEASURED = "equivalent", "differs", "inconclusive", "not measured"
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


def _measured(values) -> Measured:
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    return Measured(mean_interval(x), float(x.std(ddof=1)) if len(x) > 1 else 0.0)


def measured(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (family, solver): Obj (mean over instances of the per-instance mean over seeds) with
    its interval and spread, Gap, instances solved, Time (CPU s per dataset, as the paper's), and
    the neural model that solved it (from the run metadata)."""
    total = runs.groupby("family")["instance"].nunique()
    ok = runs[runs["status"].isin(TOUR_STATUSES) & runs["cost"].notna()]
    rows = []
    for (fam, solver), grp in ok.groupby(["family", "solver"]):
        per_inst = grp.groupby("instance")[["cost", "gap"]].mean()
        m = _measured(per_inst["cost"])
        all_runs = runs[(runs["family"] == fam) & (runs["solver"] == solver)]
        meta = [json.loads(x) for x in grp["metadata"].dropna()]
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
        ],
    )


def optimal_means(refs: pd.DataFrame) -> pd.DataFrame:
    """Per family: the mean over instances of the certified optimum (the exact solver's lower
    bound where it proved none, so the mean never exceeds the optimal mean), its interval and
    spread, and how many instances are certified; NaN where an instance has neither."""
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
    return pd.DataFrame(rows).set_index("family")


def _size_key(size: str) -> tuple[int, str]:
    found = re.match(r"n(\d+)", size)
    return (int(found.group(1)) if found else 0, size)


def training_by_size(card: dict, path: Path) -> dict[str, int]:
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


def model_cards(directory: Path = MODEL_CARDS) -> dict[str, dict]:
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


def _model_note(model: str, cards: dict[str, dict], paper_instances: int) -> str:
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
            kinds.append(NOT_MEASURED), texts.append(NOT_MEASURED), reasons.append("")
            continue
        kind, text = verdict(r["p_differs_holm"], r["p_equivalent_holm"], r["difference_half_pct"])
        kinds.append(kind)
        texts.append(text)
        ours_m = Measured(Interval(r["obj_ours"], r["ci_low"], r["ci_high"]), r["sd"])
        opt_m = Measured(Interval(r["opt"], r["opt_low"], r["opt_high"]), r["opt_sd"])
        baseline = r["table"] != "ablation" and r["solver"] != "mmfl"
        reasons.append(
            reason(r["obj_paper"], r["obj_half_unit"], ours_m, opt_m, n_paper, r["solver"] in NEURAL, baseline)
            if kind == DIFFERS
            else ""
        )
    merged["kind"], merged["verdict"], merged["reason"] = kinds, texts, reasons
    return merged


def _fmt(x, digits=3) -> str:
    return "-" if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.{digits}f}"


def _paper_cell(x, digits=2) -> str:
    """A paper cell; NaN is a cell the paper left empty, never a zero."""
    return NOT_PRINTED if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.{digits}f}"


def _counts(cells: pd.DataFrame) -> str:
    """``30 cells: equivalent 0, differs 9 (below the certified optimum 0, ...), inconclusive
    21``: every kind and reason shown."""
    differs = cells[cells["kind"] == DIFFERS]
    parts = ", ".join(f"{why} {int((differs['reason'] == why).sum())}" for why in REASONS)
    text = (
        f"{len(cells)} cells: {EQUIVALENT} {int((cells['kind'] == EQUIVALENT).sum())}, {DIFFERS} "
        f"{len(differs)} ({parts}), {INCONCLUSIVE} {int((cells['kind'] == INCONCLUSIVE).sum())}"
    )
    missing = int((cells["kind"] == NOT_MEASURED).sum())
    return text + (f", not measured {missing}" if missing else "")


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


def _hardware(runs: pd.DataFrame) -> str:
    cpus = sorted({json.loads(m).get("cpu", "?") for m in runs["machine"].dropna()})
    return ", ".join(cpus) or "?"


def render(
    cells: pd.DataFrame,
    refs: pd.DataFrame,
    optimum: pd.DataFrame,
    runs: pd.DataFrame,
    n_paper: int,
    paper_instances: int,
    cards: dict[str, dict],
) -> str:
    gpu = sorted({d for d in cells["device"].dropna() for d in d.split(", ") if d and d != "cpu"})
    lines = [
        "# The paper's claims against gtspbench's measurements",
        "",
        "Generated by `gtspbench claims` from the store and the paper's LaTeX source "
        f"(`{PAPER_SOURCE.name}`); no number here is typed by hand.",
        "",
        *[f"**{note}**" for note in stale_notes(runs)],
        *([""] if stale_notes(runs) else []),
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
        f"{paper_instances:,} (200 epochs x 100,000).",
        f"- *{NOT_PRINTED}*: a cell the paper leaves empty (MMFL's Gap in the ablation table).",
        "- The instance sets differ: the paper's draws per family against gtspbench's seeded ones "
        "(`datasets/`); for `density`, `hybrid` and the group-size families the paper's generator "
        "is not public in full, so gtspbench's rule (README) may differ.",
        "",
    ]
    head = (
        "| family | algorithm | paper Obj | our Obj (95% CI) | ours - paper % (95% CI) | p, Holm | "
        "paper Gap % | our Gap % | solved | paper Time s | our CPU s | model | verdict | reason |"
    )
    for label, title in TABLES:
        sub = cells[cells["table"] == label]
        lines += [f"## {title}", "", head, "|" + "---|" * 14]
        for _, r in sub.iterrows():
            solved = "-" if np.isnan(r["solved"]) else f"{int(r['solved'])}/{int(r['instances'])}"
            algo = r["paper_algorithm"] + f" ({r['solver']})"
            model = _model_note(r["model"], cards, paper_instances) if r["solver"] in NEURAL else "-"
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
    lines += _inconsistency_notes()
    lines += _interval_notes(optimum, n_paper)
    lines += _summary(cells)
    return "\n".join(lines) + "\n"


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


def _summary(cells: pd.DataFrame) -> list[str]:
    """Counts per table and overall; the ablation's MMFL cells repeat Tables 1-3's (same family,
    same value), so the overall count takes them once."""
    repeat = repeats_tables(cells)
    distinct = cells[~repeat]
    lines = ["## Summary", ""]
    for label, title in TABLES:
        lines.append(f"- {title}: {_counts(cells[cells['table'] == label])}.")
    lines += [
        f"- All distinct cells ({int(repeat.sum())} ablation MMFL cells repeat Tables 1-3 and are "
        f"counted there only): {_counts(distinct)}."
    ]
    neural = distinct[distinct["solver"].isin(NEURAL)]
    lines += [
        f"- Of which neural rows: {_counts(neural)}; classical rows: "
        f"{_counts(distinct[~distinct['solver'].isin(NEURAL)])}."
    ]
    return lines


def claims_text(runs: pd.DataFrame, chosen: pd.DataFrame) -> str:
    """CLAIMS.md: the paper's cells beside ``chosen`` (a study's current runs,
    :mod:`gtspbench.publish.studies`); the references and optima use every run of ``runs``."""
    tables, ablation = paper_tables(), paper_ablation()
    families = set(tables["family"])
    runs = runs[runs["family"].isin(families)]
    refs = references(runs)
    chosen = chosen[chosen["family"].isin(families)].drop(columns=["ref", "certified", "gap"], errors="ignore")
    chosen = with_gaps(chosen, refs)
    ours = measured(chosen)
    optimum = optimal_means(refs)
    n_paper, paper_instances = paper_test_instances(), paper_training_instances()
    cells = judge_cells(pd.concat([tables, ablation], ignore_index=True), ours, optimum, n_paper)
    return render(cells, refs, optimum, chosen, n_paper, paper_instances, model_cards())


def write_claims(runs: pd.DataFrame, path: Path, chosen: pd.DataFrame | None = None) -> Path:
    """Write CLAIMS.md; ``chosen``: the runs gtspbench's side counts (default: the current runs
    of every row, :func:`gtspbench.analysis.selection.current_runs`)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(claims_text(runs, current_runs(runs) if chosen is None else chosen))
    return path
