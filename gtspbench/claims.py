"""results/CLAIMS.md: every cell of the paper's Tables 1-3 and its ablation table beside
gtspbench's measurement on the same family, with a verdict decided by rule and, when the two
differ, the one reason why.

The paper gives only means over its own 30 instances, drawn from the same generators as ours
but not the same draws, so a fixed tolerance would either hide real differences or call noise a
difference.  A paper value is *consistent* when it lies in our mean's 95% bootstrap interval
widened for the paper's own sampling error (same per-instance spread, its 30 instances) and
for its rounding; otherwise it *differs*, with exactly one reason (:func:`judge`).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats as scipy_stats

from gtspbench.paper import (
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
from gtspbench.references import TOUR_STATUSES, references, with_gaps
from gtspbench.reports import stale_notes
from gtspbench.selection import current_runs
from gtspbench.statistics import CONFIDENCE, Interval, format_interval, mean_interval

NEURAL = ("mmfl", "mmfl-nofusion", "pomo")
# the cards of the committed models (data files, read as JSON: the core imports no solver)
MODEL_CARDS = REPO_ROOT / "solvers" / "mmfl" / "checkpoints"
Z = float(scipy_stats.norm.ppf(0.5 + CONFIDENCE / 2))

CONSISTENT, DIFFERS, NOT_MEASURED = "consistent", "differs", "not measured"
BELOW_OPTIMUM = "below the certified optimum"
BASELINE_WEAKER = "paper's baseline weaker than measured"
MODEL_BELOW = "our model below the paper's"
BASELINE_STRONGER = "paper's baseline stronger than measured"
MODEL_ABOVE = "our model above the paper's"
REASONS = (BELOW_OPTIMUM, BASELINE_WEAKER, MODEL_BELOW, BASELINE_STRONGER, MODEL_ABOVE)
TABLES = (("table:gtsp-comparison", "Table 1 (scale)"), ("table:instance-types", "Table 2 (grouping)"),
          ("table:group-size", "Table 3 (group size)"), ("ablation", "Ablation table"))


@dataclass(frozen=True)
class Measured:
    """Our side of a cell: the mean's interval and the per-instance spread behind it."""
    interval: Interval
    sd: float


def widened(ours: Measured, n_paper: int, half_unit: float) -> tuple[float, float]:
    """Our interval widened for the paper's sampling error (its mean over ``n_paper``
    instances with our per-instance spread: half-width Z sd / sqrt(n_paper), added in
    quadrature to each side of ours) and for its rounding (``half_unit``)."""
    ci, paper_half = ours.interval, Z * ours.sd / np.sqrt(n_paper)
    below = 0.0 if np.isnan(ci.low) else ci.mean - ci.low
    above = 0.0 if np.isnan(ci.high) else ci.high - ci.mean
    return (ci.mean - np.hypot(below, paper_half) - half_unit,
            ci.mean + np.hypot(above, paper_half) + half_unit)


def judge(paper: float, half_unit: float, ours: Measured | None, optimum: Measured | None,
          n_paper: int, neural: bool, baseline: bool) -> tuple[str, str]:
    """(verdict, reason) of one cell, in this order:
    consistent when ``paper`` lies in our widened interval; else *below the certified optimum*
    when it lies below the widened interval of our optimal mean (no solver reaches it on our
    distribution: the instances differ); else by direction and row: a longer paper value is
    *paper's baseline weaker than measured* for a baseline row and *our model above the
    paper's* for the paper's own models; a shorter one is *our model below the paper's* for a
    neural row and *paper's baseline stronger than measured* for a classical one."""
    if ours is None or np.isnan(ours.interval.mean):
        return NOT_MEASURED, ""
    low, high = widened(ours, n_paper, half_unit)
    if low <= paper <= high:
        return CONSISTENT, ""
    if optimum is not None and not np.isnan(optimum.interval.mean) and paper < widened(optimum, n_paper, half_unit)[0]:
        return DIFFERS, BELOW_OPTIMUM
    if paper > high:
        return DIFFERS, BASELINE_WEAKER if baseline else MODEL_ABOVE
    return DIFFERS, MODEL_BELOW if neural else BASELINE_STRONGER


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
        rows.append({"family": fam, "solver": solver, "obj": m.interval.mean, "ci_low": m.interval.low,
                     "ci_high": m.interval.high, "sd": m.sd, "gap": per_inst["gap"].mean(),
                     "solved": len(per_inst), "instances": int(total[fam]),
                     "cpu_s": all_runs["cpu_s"].sum() / max(all_runs["seed"].nunique(), 1),
                     "model": ", ".join(models), "device": ", ".join(devices)})
    return pd.DataFrame(rows, columns=["family", "solver", "obj", "ci_low", "ci_high", "sd", "gap", "solved",
                                       "instances", "cpu_s", "model", "device"])


def optimal_means(refs: pd.DataFrame) -> pd.DataFrame:
    """Per family: the mean over instances of the certified optimum (the exact solver's lower
    bound where it proved none, so the mean never exceeds the optimal mean), its interval and
    spread, and how many instances are certified; NaN where an instance has neither."""
    rows = []
    for fam, grp in refs.groupby(level="family"):
        values = grp["optimum"].fillna(grp["lower_bound"])
        m = _measured(values) if values.notna().all() else Measured(Interval(np.nan, np.nan, np.nan), np.nan)
        rows.append({"family": fam, "opt": m.interval.mean, "opt_low": m.interval.low, "opt_high": m.interval.high,
                     "opt_sd": m.sd, "certified": int(grp["certified"].sum()), "instances": len(grp)})
    return pd.DataFrame(rows).set_index("family")


def model_cards(directory: Path = MODEL_CARDS) -> dict[str, dict]:
    """Model name -> its card, with ``total_instances`` (its own and those of the model it was
    initialised from) and ``trained_at`` (``n100-m20``)."""
    cards = {}
    for path in sorted(directory.glob("*.json")):
        card = json.loads(path.read_text())
        init = card.get("init_from") or {}
        card["total_instances"] = int(card["instances_seen"]) + int(init.get("instances_seen", 0))
        card["trained_at"] = f"n{card['n']}-m{card['m']}"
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
        notes.append(f"trained at {card['trained_at']} on {card['total_instances']:,} instances "
                     f"({share:.2g}% of {paper_instances:,})")
    return "; ".join(notes)


def judge_cells(paper: pd.DataFrame, ours: pd.DataFrame, optimum: pd.DataFrame, n_paper: int) -> pd.DataFrame:
    """The paper's cells joined with ours, with verdict, reason and the widened interval."""
    merged = paper.merge(ours, on=["family", "solver"], how="left", suffixes=("_paper", "_ours"))
    merged = merged.join(optimum[["opt", "opt_low", "opt_high", "opt_sd", "certified"]], on="family")
    verdicts, reasons, lows, highs = [], [], [], []
    for _, r in merged.iterrows():
        ours_m = (None if np.isnan(r["obj_ours"])
                  else Measured(Interval(r["obj_ours"], r["ci_low"], r["ci_high"]), r["sd"]))
        opt_m = Measured(Interval(r["opt"], r["opt_low"], r["opt_high"]), r["opt_sd"])
        baseline = r["table"] != "ablation" and r["solver"] != "mmfl"
        v, why = judge(r["obj_paper"], r["obj_half_unit"], ours_m, opt_m, n_paper, r["solver"] in NEURAL, baseline)
        low, high = widened(ours_m, n_paper, r["obj_half_unit"]) if ours_m else (np.nan, np.nan)
        verdicts.append(v)
        reasons.append(why)
        lows.append(low)
        highs.append(high)
    merged["verdict"], merged["reason"] = verdicts, reasons
    merged["consistent_low"], merged["consistent_high"] = lows, highs
    return merged


def _fmt(x, digits=3) -> str:
    return "-" if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.{digits}f}"


def _counts(cells: pd.DataFrame) -> str:
    """``consistent 12, differs 18 (below the certified optimum 4, ...)``: every reason shown."""
    n_consistent = int((cells["verdict"] == CONSISTENT).sum())
    differs = cells[cells["verdict"] == DIFFERS]
    parts = ", ".join(f"{why} {int((differs['reason'] == why).sum())}" for why in REASONS)
    text = f"{len(cells)} cells: consistent {n_consistent}, differs {len(differs)} ({parts})"
    missing = int((cells["verdict"] == NOT_MEASURED).sum())
    return text + (f", not measured {missing}" if missing else "")


def _hardware(runs: pd.DataFrame) -> str:
    cpus = sorted({json.loads(m).get("cpu", "?") for m in runs["machine"].dropna()})
    return ", ".join(cpus) or "?"


def render(cells: pd.DataFrame, refs: pd.DataFrame, optimum: pd.DataFrame, runs: pd.DataFrame,
           n_paper: int, paper_instances: int, cards: dict[str, dict]) -> str:
    gpu = sorted({d for d in cells["device"].dropna() for d in d.split(", ") if d and d != "cpu"})
    lines = ["# The paper's claims against gtspbench's measurements", "",
             "Generated by `gtspbench claims` from the store and the paper's LaTeX source "
             f"(`{PAPER_SOURCE.name}`); no number here is typed by hand.", "",
             *[f"**{note}**" for note in stale_notes(runs)], *([""] if stale_notes(runs) else []),
             "## How a cell is judged", "",
             f"- Our Obj: mean tour length over our {n_paper} instances of the family ± half the width "
             f"of its {CONFIDENCE:.0%} BCa bootstrap interval over instances (9,999 resamples, seeded: "
             "`gtspbench.statistics`, so this file is byte-stable for the same store).",
             f"- The paper's mean is over its own {n_paper} instances (not ours), so it carries its own "
             f"sampling error: we estimate it from our per-instance spread s of the same solver and family "
             f"as {Z:.2f} s / sqrt({n_paper}), add it in quadrature to each side of our interval, and widen "
             "by half the paper's last printed digit (its rounding). *Consistent range* is that widened "
             "interval.",
             "- *consistent*: the paper's Obj lies in the consistent range. Otherwise *differs*, with one "
             "reason decided in this order (`gtspbench.claims.judge`):",
             f"  1. *{BELOW_OPTIMUM}*: the paper's Obj lies below the consistent range of our optimal "
             "mean (mean over instances of the optimum certified by `exact`, its lower bound where it "
             "proved none): no solver reaches it on instances drawn as ours, so the paper's instances "
             "differ from ours.",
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
             f"(its own and those of the model it started from) against the paper's {paper_instances:,} "
             "(200 epochs x 100,000).",
             "- The instance sets differ: the paper's draws per family against gtspbench's seeded ones "
             "(`datasets/`); for `density`, `hybrid` and the group-size families the paper's generator "
             "is not public in full, so gtspbench's rule (README) may differ.", ""]
    head = ("| family | algorithm | paper Obj | our Obj (95% CI) | consistent range | paper Gap % | "
            "our Gap % | solved | paper Time s | our CPU s | model | verdict | reason |")
    for label, title in TABLES:
        sub = cells[cells["table"] == label]
        lines += [f"## {title}", "", head, "|" + "---|" * 13]
        for _, r in sub.iterrows():
            solved = "-" if np.isnan(r["solved"]) else f"{int(r['solved'])}/{int(r['instances'])}"
            algo = r["paper_algorithm"] + f" ({r['solver']})"
            model = _model_note(r["model"], cards, paper_instances) if r["solver"] in NEURAL else "-"
            rng = "-" if np.isnan(r["consistent_low"]) else f"{r['consistent_low']:.3f} - {r['consistent_high']:.3f}"
            lines.append(f"| {r['family']} | {algo} | {_fmt(r['obj_paper'], 2)} | "
                         f"{format_interval(r['obj_ours'], r['ci_low'], r['ci_high'])} | {rng} | "
                         f"{_fmt(r['gap_paper'], 2)} | {_fmt(r['gap_ours'], 2)} | {solved} | "
                         f"{_fmt(r['time'], 2)} | {_fmt(r['cpu_s'], 2)} | {model} | {r['verdict']} | "
                         f"{r['reason'] or '-'} |")
        lines += ["", f"Counts: {_counts(sub)}.", ""]
        if label == "ablation":
            lines += _ablation_notes()
    lines += _inconsistency_notes()
    lines += _interval_notes(optimum, n_paper)
    lines += _summary(cells)
    return "\n".join(lines) + "\n"


def _ablation_notes() -> list[str]:
    diff = pomo_against_ablation()
    differs = diff[diff["obj_differs"] | diff["gap_differs"]]
    listed = ", ".join(f"{fam} ({r['obj_pomo']:.2f}/{r['gap_pomo']:.2f} vs {r['obj_wo_image']:.2f}/"
                       f"{r['gap_wo_image']:.2f})" for fam, r in differs.iterrows())
    return ["Ablation mapping: the paper's *MMFL* column is our `mmfl` (the same cells as its Tables 1-3); "
            "*w/o Multimodal Fusion* is our `mmfl-nofusion` (graph and image encoders, fusion layers "
            "removed); *w/o Image Encoder* is our `pomo` (graph encoder only, no image), the model of "
            "the POMO rows of Tables 1-3. The paper prints different numbers for the two: its POMO row "
            f"and its w/o Image Encoder column differ in Obj in {int(diff['obj_differs'].sum())} of "
            f"{len(diff)} families, in Gap in {int(diff['gap_differs'].sum())}, in Obj or Gap in "
            f"{len(differs)} (POMO Obj/Gap vs w/o Image Encoder Obj/Gap: {listed}), and in Time in "
            f"{int(diff['time_differs'].sum())}; both are judged against the same `pomo` runs. The ablation's "
            "paper Gap is to the MMFL Obj of the same row (the paper's); ours is to the reference, as above.", ""]


def _inconsistency_notes() -> list[str]:
    lines = ["## The paper's internal inconsistencies", "",
             "Found by rule (`gtspbench.paper`): a Gap that cannot follow from the paper's own Obj cells "
             "even with both rounded (Tables 1-3: to the best Obj of the column; ablation: to the MMFL Obj "
             "of the row); a sentence of the ablation text whose figures are not the column it names.", ""]
    gaps = gap_inconsistencies(pd.concat([paper_tables(), paper_ablation()], ignore_index=True))
    for _, g in gaps.iterrows():
        lines.append(f"- {g['table']}, {g['family']}, {g['paper_algorithm']}: Gap {g['gap']:.2f} printed, but "
                     f"Obj {g['obj']:.2f} against the best {g['best']:.2f} gives "
                     f"{100 * (g['obj'] - g['best']) / g['best']:.2f} ({g['implied_low']:.2f} - "
                     f"{g['implied_high']:.2f} with rounding).")
    for _, c in ablation_text_claims().iterrows():
        if c["matches"]:
            continue
        claimed = (f"up to {c['claimed_high']:.2f}" if np.isnan(c["claimed_low"])
                   else f"{c['claimed_low']:.2f} to {c['claimed_high']:.2f}")
        other = f"; the figures fit the {c['matching_column']} column" if c["matching_column"] else ""
        lines.append(f"- Ablation text: \"{c['claim']}\": gaps {claimed} for {c['variant']}, whose column's "
                     f"nonzero Gaps range {c['column_low']:.2f} - {c['column_high']:.2f}{other}.")
    if len(lines) == 4:
        lines.append("- none found.")
    return lines + [""]


def _interval_notes(optimum: pd.DataFrame, n_paper: int) -> list[str]:
    half = (optimum["opt_high"] - optimum["opt_low"]) / 2
    rel = (100 * half / optimum["opt"]).sort_values(ascending=False)
    lines = ["## Interval widths per family", "",
             f"Our optimal mean per family ({CONFIDENCE:.0%} interval over instances) and the half-width of "
             f"the consistent range it gives (paper's {n_paper} instances added), widest first.", "",
             "| family | optimal mean | certified | half-width % of mean | consistent range half-width % |",
             "|---|---|---|---|---|"]
    for fam in rel.index:
        r = optimum.loc[fam]
        low, high = widened(Measured(Interval(r["opt"], r["opt_low"], r["opt_high"]), r["opt_sd"]), n_paper, 0.0)
        lines.append(f"| {fam} | {format_interval(r['opt'], r['opt_low'], r['opt_high'])} | "
                     f"{int(r['certified'])}/{int(r['instances'])} | {rel[fam]:.2f} | "
                     f"{100 * (high - low) / 2 / r['opt']:.2f} |")
    return lines + [""]


def _summary(cells: pd.DataFrame) -> list[str]:
    """Counts per table and overall; the ablation's MMFL cells repeat Tables 1-3's (same family,
    same value), so the overall count takes them once."""
    main = cells[cells["table"] != "ablation"]
    abl = cells[cells["table"] == "ablation"]
    mmfl_main = main[main["solver"] == "mmfl"].set_index("family")["obj_paper"]
    repeat = (abl["solver"] == "mmfl") & (abl["obj_paper"].to_numpy() == abl["family"].map(mmfl_main).to_numpy())
    distinct = pd.concat([main, abl[~repeat]])
    lines = ["## Summary", ""]
    for label, title in TABLES:
        lines.append(f"- {title}: {_counts(cells[cells['table'] == label])}.")
    lines += [f"- All distinct cells ({int(repeat.sum())} ablation MMFL cells repeat Tables 1-3 and are "
              f"counted there only): {_counts(distinct)}."]
    neural = distinct[distinct["solver"].isin(NEURAL)]
    lines += [f"- Of which neural rows: {_counts(neural)}; classical rows: "
              f"{_counts(distinct[~distinct['solver'].isin(NEURAL)])}."]
    return lines


def claims_text(runs: pd.DataFrame, chosen: pd.DataFrame) -> str:
    """CLAIMS.md: the paper's cells beside ``chosen`` (a study's current runs,
    :mod:`gtspbench.studies`); the references and optima use every run of ``runs``."""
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
    of every row, :func:`gtspbench.selection.current_runs`)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(claims_text(runs, current_runs(runs) if chosen is None else chosen))
    return path
