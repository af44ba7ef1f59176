"""Verdicts against the paper: the rule on hand-made cells of each kind, the paper's internal
inconsistencies found by rule, and CLAIMS.md written from a small fixture store."""

import numpy as np
import pandas as pd
import pytest
from identities import current_hash

from gtspbench.analysis.references import references
from gtspbench.analysis.selection import current_runs
from gtspbench.analysis.statistics import Interval
from gtspbench.errors import FormatError
from gtspbench.instances.families import FAMILIES
from gtspbench.paper import claims
from gtspbench.paper.cells import (
    PAPER_SOURCE,
    ablation_text_claims,
    gap_inconsistencies,
    paper_ablation,
    paper_tables,
    paper_test_instances,
    paper_title,
    paper_training_budget,
    paper_training_instances,
    pomo_against_ablation,
)
from gtspbench.paper.claims import (
    BASELINE_STRONGER,
    BASELINE_WEAKER,
    BELOW_OPTIMUM,
    DIFFERS,
    EQUIVALENCE_MARGIN,
    EQUIVALENT,
    INCONCLUSIVE,
    MODEL_ABOVE,
    MODEL_BELOW,
    NOT_MEASURED,
    NOT_PRINTED,
    REASONS,
    Measured,
    claims_text,
    compare,
    difference_se,
    judge_cells,
    model_cards,
    nothing_to_judge,
    reason,
    verdict,
    widened,
)
from gtspbench.store import RunRecord, Store

needs_paper = pytest.mark.skipif(not PAPER_SOURCE.exists(), reason="the paper's source is in ../shared")

OURS = Measured(Interval(2.0, 1.95, 2.05), sd=0.1)
OPTIMUM = Measured(Interval(1.9, 1.85, 1.95), sd=0.1)
HALF = 0.005  # the paper prints two decimals
SE = float(np.hypot(0.05 / claims.Z, 0.1 / np.sqrt(30)))


def test_the_difference_joins_our_interval_and_the_paper_sampling_error():
    assert difference_se(OURS, 30) == pytest.approx(SE)
    skewed = Measured(Interval(2.0, 1.99, 2.05), sd=0.1)  # the wider side counts
    assert difference_se(skewed, 30) == pytest.approx(SE)
    low, high = widened(OURS, 30, HALF)
    assert high == pytest.approx(2.0 + claims.Z * SE + HALF) and low == pytest.approx(2.0 - claims.Z * SE - HALF)


def test_difference_test_gives_rounding_to_the_paper():
    at = compare(2.0 + claims.Z * SE + HALF, HALF, OURS, 30)  # exactly at the edge of the range
    assert at.p_differs == pytest.approx(0.05)
    assert compare(2.0 + HALF, HALF, OURS, 30).p_differs == 1.0  # within rounding: no difference at all
    far = compare(2.3, HALF, OURS, 30)
    assert far.difference == pytest.approx(-0.3) and far.p_differs < 1e-6


def test_equivalence_needs_a_narrow_interval():
    wide = compare(2.0, HALF, OURS, 30)  # same value, but ±5% uncertainty: not equivalent within 2%
    assert wide.p_differs == 1.0 and wide.p_equivalent > 0.05
    narrow = Measured(Interval(2.0, 1.999, 2.001), sd=0.005)
    assert compare(2.0, HALF, narrow, 30).p_equivalent < 1e-6
    # 1.8% off, rounding counted against equivalence: the margin left is 2% * 1.98 - 0.005
    near = compare(2.0 / 1.018, HALF, narrow, 30)
    assert near.p_equivalent > 0.05
    assert compare(2.0, 0.05, narrow, 30).p_equivalent > 0.5  # rounding wider than the margin


def test_verdict_kinds_each_with_its_interval():
    assert verdict(0.01, 0.9, 5.0) == (DIFFERS, DIFFERS)
    assert verdict(0.5, 0.01, 1.0) == (EQUIVALENT, f"equivalent within ±{100 * EQUIVALENCE_MARGIN:g}%")
    assert verdict(0.2, 0.3, 13.46) == (INCONCLUSIVE, "inconclusive: our interval is ±13.5%")
    assert verdict(0.06, 0.06, 3.0)[0] == INCONCLUSIVE  # neither test below alpha


def test_reason_rule_on_cells_of_each_kind():
    opt_low, _ = widened(OPTIMUM, 30, HALF)
    between = opt_low + 0.01  # shorter than ours, not shorter than the optimum
    assert reason(opt_low - 0.01, HALF, OURS, OPTIMUM, 30, neural=True, baseline=False) == BELOW_OPTIMUM
    assert reason(opt_low - 0.01, HALF, OURS, OPTIMUM, 30, neural=False, baseline=True) == BELOW_OPTIMUM
    assert reason(2.3, HALF, OURS, OPTIMUM, 30, neural=False, baseline=True) == BASELINE_WEAKER
    assert reason(2.3, HALF, OURS, OPTIMUM, 30, neural=True, baseline=True) == BASELINE_WEAKER  # POMO
    assert reason(2.3, HALF, OURS, OPTIMUM, 30, neural=True, baseline=False) == MODEL_ABOVE
    assert reason(between, HALF, OURS, OPTIMUM, 30, neural=True, baseline=False) == MODEL_BELOW
    assert reason(between, HALF, OURS, OPTIMUM, 30, neural=False, baseline=True) == BASELINE_STRONGER
    nan = Measured(Interval(np.nan, np.nan, np.nan), np.nan)
    assert reason(1.0, HALF, OURS, nan, 30, neural=True, baseline=False) == MODEL_BELOW


def _judged(table_values: dict[str, list[float]]) -> pd.DataFrame:
    """judge_cells on hand-made cells: per table, paper values against OURS, one family each."""
    paper, ours, i = [], [], 0
    for table, values in table_values.items():
        for value in values:
            i += 1
            paper.append(
                {
                    "family": f"f{i}",
                    "solver": "lkh",
                    "paper_algorithm": "LKH",
                    "obj": value,
                    "gap": 0.0,
                    "time": 1.0,
                    "table": table,
                    "obj_half_unit": HALF,
                    "gap_half_unit": HALF,
                }
            )
            ours.append(
                {
                    "family": f"f{i}",
                    "solver": "lkh",
                    "obj": 2.0,
                    "ci_low": 1.95,
                    "ci_high": 2.05,
                    "sd": 0.1,
                    "gap": 0.0,
                    "solved": 30,
                    "instances": 30,
                    "cpu_s": 1.0,
                    "model": "",
                    "device": "",
                }
            )
    families = [p["family"] for p in paper]
    optimum = pd.DataFrame(
        {"opt": 1.0, "opt_low": 0.99, "opt_high": 1.01, "opt_sd": 0.01, "certified": 30},
        index=pd.Index(families, name="family"),
    )
    return judge_cells(pd.DataFrame(paper), pd.DataFrame(ours), optimum, 30)


def test_holm_over_each_tables_family():
    z = 2.5  # significant alone (p = 0.012), not among 5 tests (Holm's first step needs 0.01)
    edge = 2.0 + z * SE + HALF
    alone = _judged({"t": [edge]})
    assert alone["p_differs"].iloc[0] == pytest.approx(0.0124, abs=1e-4)
    assert alone["kind"].iloc[0] == DIFFERS
    crowded = _judged({"t": [edge, 2.0, 2.0, 2.0, 2.0], "u": [edge]})
    assert crowded["p_differs_holm"].iloc[0] == pytest.approx(5 * crowded["p_differs"].iloc[0])
    assert list(crowded["kind"]) == [INCONCLUSIVE] * 5 + [DIFFERS]
    assert crowded["verdict"].iloc[1].startswith("inconclusive: our interval is ±")
    assert (crowded["reason"].iloc[:5] == "").all() and crowded["reason"].iloc[5] == BASELINE_WEAKER


def test_a_cell_we_did_not_measure():
    cells = _judged({"t": [2.0]})
    paper = cells[
        [
            "family",
            "solver",
            "paper_algorithm",
            "obj_paper",
            "gap_paper",
            "time",
            "table",
            "obj_half_unit",
            "gap_half_unit",
        ]
    ].rename(columns={"obj_paper": "obj", "gap_paper": "gap"})
    empty = pd.DataFrame(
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
        ]
    )
    out = judge_cells(
        paper,
        empty.astype({"obj": float}),
        pd.DataFrame(
            {"opt": [1.0], "opt_low": [1.0], "opt_high": [1.0], "opt_sd": [0.0], "certified": [1]},
            index=pd.Index(["f1"], name="family"),
        ),
        30,
    )
    assert out["kind"].iloc[0] == NOT_MEASURED and np.isnan(out["p_differs_holm"].iloc[0])


def _cells(rows):
    return pd.DataFrame(
        [
            {
                "table": t,
                "family": f,
                "solver": s,
                "paper_algorithm": s,
                "obj": o,
                "gap": g,
                "obj_half_unit": 0.005,
                "gap_half_unit": 0.005,
            }
            for t, f, s, o, g in rows
        ]
    )


def test_a_gap_that_does_not_follow_from_its_obj_cells_is_listed():
    cells = _cells(
        [
            ("t", "a", "best", 1.45, 0.00),
            ("t", "a", "bad", 1.80, 22.45),
            ("t", "b", "best", 1.45, 0.00),
            ("t", "b", "good", 1.80, 24.14),
            ("t", "b", "rounded", 1.81, 24.14),  # 24.83 exactly, within rounding
            ("ablation", "c", "mmfl", 2.00, 0.00),
            ("ablation", "c", "wo", 2.20, 5.00),
            ("ablation", "c", "ok", 2.20, 10.00),
        ]
    )
    found = gap_inconsistencies(cells)
    assert list(zip(found["family"], found["paper_algorithm"])) == [("a", "bad"), ("c", "wo")]
    bad = found.iloc[0]
    assert bad["implied_low"] <= 100 * (1.80 - 1.45) / 1.45 <= bad["implied_high"]


@needs_paper
def test_the_papers_own_inconsistencies():
    from gtspbench.paper.cells import paper_ablation, paper_tables

    found = gap_inconsistencies(pd.concat([paper_tables(), paper_ablation()], ignore_index=True))
    assert ("table:instance-types", "density", "OR-Tools") in set(
        zip(found["table"], found["family"], found["paper_algorithm"])
    )
    text = ablation_text_claims().set_index("variant")
    assert not text["matches"].any()
    assert text.loc["w/o Image Encoder", "matching_column"] == "w/o Multimodal Fusion"
    assert pomo_against_ablation()["obj_differs"].any()
    assert paper_training_instances() == 200 * 100_000


def test_model_cards_count_every_warm_start_level(tmp_path):
    (tmp_path / "mmfl-n200-m40.json").write_text(
        '{"n": 200, "m": 40, "instances_seen": 28672, "instances_by_size": {"n20-m4": 32000, '
        '"n100-m20": 14400, "n150-m30": 28672, "n200-m40": 28672}, "init_from": {"n": 150, "m": 30, '
        '"instances_seen": 28672}}'
    )
    (tmp_path / "mmfl-n100-m20.json").write_text(
        '{"n": 100, "m": 20, "instances_seen": 1000, "init_from": {"n": 20, "m": 4, "instances_seen": 300}}'
    )
    (tmp_path / "mmfl-n20-m4.json").write_text('{"n": 20, "m": 4, "instances_seen": 300}')
    cards = model_cards(tmp_path)
    assert cards["mmfl-n200-m40"]["total_instances"] == 103_744  # not 57,344: every level counted
    assert list(cards["mmfl-n200-m40"]["by_size"]) == ["n20-m4", "n100-m20", "n150-m30", "n200-m40"]
    assert cards["mmfl-n100-m20"]["total_instances"] == 1300
    assert cards["mmfl-n100-m20"]["trained_at"] == "n100-m20"
    assert cards["mmfl-n20-m4"]["total_instances"] == 300


@pytest.mark.parametrize(
    "text",
    ['{"n": 20, "m": 4, "instances_seen": 1, "instances_by_size": {"n20-m4": -1}}', '{"n": 20, "m": 4}', "not json"],
)
def test_a_malformed_model_card_is_named(tmp_path, text):
    (tmp_path / "bad.json").write_text(text)
    with pytest.raises(FormatError, match=r"bad.json"):
        model_cards(tmp_path)


def test_the_committed_cards_count_every_level():
    cards = model_cards()
    assert cards["mmfl-n200-m40"]["total_instances"] == 103_744
    assert cards["mmfl-n150-m30"]["total_instances"] == 75_072
    assert cards["mmfl-n50-m10"]["total_instances"] == 56_000


@needs_paper
def test_the_ablation_mmfl_gap_is_not_printed():
    mmfl = paper_ablation().query("solver == 'mmfl'")
    assert len(mmfl) == 13 and mmfl["gap"].isna().all()


# the fixture's neural rows, stated (not asked of the registry: a core-only install lacks torch)
FIXTURE_NEURAL = {"pomo", "mmfl", "mmfl-nofusion"}
SOLVER_FACTORS = {
    "exact": 1.0,
    "lkh": 1.0,
    "ortools": 1.05,
    "memetic": 1.0,
    "alns": 1.01,
    "pomo": 1.3,
    "mmfl": 1.2,
    "mmfl-nofusion": 1.25,
}


@pytest.fixture
def fixture_store(tmp_path):
    rng = np.random.default_rng(3)
    hashes = {solver: current_hash(solver, solver) for solver in SOLVER_FACTORS}  # slow: once each
    with Store(tmp_path / "claims.sqlite") as store:
        for fam in FAMILIES:
            optima = rng.normal(2.5, 0.3, 6)
            for i, opt in enumerate(optima):
                for solver, factor in SOLVER_FACTORS.items():
                    neural = solver in FIXTURE_NEURAL
                    store.add(
                        RunRecord(
                            family=fam,
                            instance=f"{fam}-{i:03d}",
                            n=21,
                            m=5,
                            solver=solver,
                            solver_name=solver,
                            solver_version="1",
                            solver_kind="neural" if neural else "exact" if solver == "exact" else "anytime",
                            options={},
                            seed=0,
                            budget="default" if neural else "t=1s",
                            time_limit=None if neural else 1.0,
                            work_limit=None,
                            config_hash=hashes[solver],
                            tour=[0, 1, 2],
                            cost=opt * factor,
                            lower_bound=opt if solver == "exact" else None,
                            status="optimal" if solver == "exact" else "ok",
                            message="",
                            wall_s=0.1,
                            cpu_s=0.1,
                            metadata={"model": f"{solver}-n20-m4", "device": "cpu"} if neural else {},
                            machine={"cpu": "TestCPU", "host": "h"},
                        )
                    )
        yield store


@needs_paper
def test_claims_from_a_fixture_store_are_complete_and_byte_stable(fixture_store, tmp_path):
    runs = fixture_store.runs()
    text = claims_text(runs, current_runs(runs))
    assert claims_text(fixture_store.runs(), current_runs(fixture_store.runs())) == text  # byte-stable
    rows = [
        line.split(" | ")
        for line in text.splitlines()
        if line.startswith("| ") and line.split(" | ")[0][2:] in FAMILIES and "(" in line.split(" | ")[1]
    ]
    assert len(rows) == 30 + 24 + 24 + 39
    for row in rows:
        verdict_, why = row[-2], row[-1].rstrip(" |")
        assert verdict_ in (DIFFERS, f"equivalent within ±{100 * EQUIVALENCE_MARGIN:g}%") or verdict_.startswith(
            "inconclusive: our interval is ±"
        )
        assert (why in REASONS) == (verdict_ == DIFFERS)
    assert "| **all distinct cells** (13 ablation MMFL cells repeat Tables 1-3) | 104 |" in text
    assert "Holm over the 30 comparisons of Table 1 (scale)" in text
    assert "Holm over the 26 comparisons of Ablation table; its 13 MMFL cells repeat" in text
    ablation_mmfl = [row for row in rows if row[1] == "MMFL (mmfl)"]
    assert sum(NOT_PRINTED in row for row in ablation_mmfl) == 13
    assert "Gap 22.45 printed" in text
    assert "of 20,000,000" in text and "trained at n20-m4" in text
    assert "no GPU run is stored" in text


def _sections(text: str) -> dict[str, str]:
    """CLAIMS.md's ``## `` sections by heading."""
    return {part.split("\n", 1)[0]: part for part in text.split("\n## ")[1:]}


def _cell_tally(section: str) -> dict[str, int]:
    """Verdict kinds and reasons counted from a table section's per-cell rows."""
    rows = [line.split(" | ") for line in section.splitlines() if line.startswith("| ") and line.count(" | ") == 13]
    verdicts = [row[-2] for row in rows[1:]]  # the first row is the header
    reasons = [row[-1].rstrip(" |") for row in rows[1:]]
    kinds = {
        DIFFERS: sum(v == DIFFERS for v in verdicts),
        f"equivalent within ±{100 * EQUIVALENCE_MARGIN:g}%": sum(v.startswith("equivalent") for v in verdicts),
        INCONCLUSIVE: sum(v.startswith("inconclusive") for v in verdicts),
        NOT_MEASURED: sum(v == NOT_MEASURED for v in verdicts),
    }
    return {"cells": len(verdicts), **kinds, **{f"{DIFFERS}: {why}": reasons.count(why) for why in REASONS}}


def _summary_rows(section: str) -> dict[str, dict[str, int]]:
    """The verdict summary table: row title -> column -> count."""
    lines = [line.strip("| ").split(" | ") for line in section.splitlines() if line.startswith("| ")]
    header = lines[0]  # its first column has no title
    return {row[0]: dict(zip(header, map(int, row[1:]))) for row in lines[1:]}


@needs_paper
def test_the_head_counts_the_cells_below_and_states_the_caveats_with_their_numbers(fixture_store):
    runs = fixture_store.runs()
    chosen = current_runs(runs)
    chosen = chosen[chosen["solver"] != "mmfl-nofusion"]  # its cells have no runs
    text = claims_text(runs, chosen)
    sections = _sections(text)
    assert list(sections)[:3] == ["Verdicts", "Three caveats", "Contents"]  # the head before the tables
    summary = _summary_rows(sections["Verdicts"])
    for _, title in claims.TABLES:
        assert summary[title] == _cell_tally(sections[title]), title
    assert summary[claims.TABLES[-1][1]][NOT_MEASURED] == 13  # the ablation's w/o Multimodal Fusion column
    distinct = next(row for title, row in summary.items() if title.startswith("**all distinct cells**"))
    assert distinct["cells"] == 104
    ablation = sections["Ablation table"].splitlines()
    repeated = _cell_tally("\n".join([ablation[2], *(line for line in ablation if "| MMFL (mmfl) |" in line)]))
    assert repeated["cells"] == 13
    for column in distinct:  # the tables' counts, less the ablation's MMFL cells that repeat Tables 1-3
        assert distinct[column] == sum(summary[t][column] for _, t in claims.TABLES) - repeated[column], column
    for heading in list(sections)[3:]:
        assert f"- [{heading}](#{claims._anchor(heading)})" in sections["Contents"]

    caveats = sections["Three caveats"]
    total = model_cards()["mmfl-n20-m4"]["total_instances"]  # the fixture's MMFL model
    epochs, per_epoch = paper_training_budget()
    assert f"Our MMFL checkpoint was trained on {total:,} instances, every warm-start level counted" in caveats
    assert f"the paper's {epochs * per_epoch:,} ({epochs} epochs x {per_epoch:,} instances)" in caveats
    assert f"{100 * total / (epochs * per_epoch):.2g}% of its budget" in caveats
    below = [
        row.split(" | ")[0][2:]
        for title in ("Table 1 (scale)", "Table 2 (grouping)", "Table 3 (group size)", "Ablation table")
        for row in sections[title].splitlines()
        if row.rstrip(" |").endswith(BELOW_OPTIMUM)
    ]
    assert below, "the fixture's optimum lies above some paper values"
    families = list(dict.fromkeys(below))
    assert f"on {len(families)} of them ({', '.join(families)}) the paper's value lies below" in caveats
    assert f"{paper_test_instances()} test instances per family are not published: ours (6 per family" in caveats
    mmfl = paper_tables().query("solver == 'mmfl' and family in ('n20-m4', 'n200-m40')").set_index("family")["time"]
    assert f"its MMFL's is {mmfl['n20-m4']:.2f} s at n20-m4 and {mmfl['n200-m40']:.2f} s at n200-m40" in caveats
    assert "one instance at a time on TestCPU" in caveats
    assert "our MMFL: 100 ms per instance" in caveats  # 0.1 CPU s per run of the fixture
    assert f"The paper: *{paper_title()}*." in text
    assert "Tours made elsewhere" not in text  # none in the fixture


def test_the_title_is_read_from_the_paper_source(tmp_path):
    source = tmp_path / "paper.tex"
    source.write_text("\\documentclass{article}\n\\title{Learning to Route\n   Robots}\n\\begin{document}\n")
    assert paper_title(source) == "Learning to Route Robots"
    source.write_text("\\documentclass{article}\n")
    with pytest.raises(FormatError, match=r"paper\.tex"):
        paper_title(source)


def _store_of_one_run(path, family: str) -> None:
    with Store(path) as store:
        store.add(
            RunRecord(
                family=family,
                instance=f"{family}-000",
                n=21,
                m=5,
                solver="lkh",
                solver_name="lkh",
                solver_version="1",
                options={},
                seed=0,
                budget="t=1s",
                time_limit=1.0,
                work_limit=None,
                config_hash=current_hash("lkh", "lkh"),
                tour=[0, 1, 2],
                cost=1.0,
                lower_bound=None,
                status="ok",
                message="",
                wall_s=0.1,
                cpu_s=0.1,
                metadata={},
                machine={"cpu": "TestCPU", "host": "h"},
            )
        )


@needs_paper
def test_claims_without_a_run_of_any_paper_cell_is_one_line(tmp_path, capsys):
    """Once a KeyError: a store with no run on the paper's families (here a robot family's)."""
    from gtspbench.cli import main

    store = tmp_path / "s.sqlite"
    _store_of_one_run(store, "warehouse")
    out = tmp_path / "CLAIMS.md"
    assert main(["claims", "--store", str(store), "--out", str(out)]) == 2
    # a missing extra adds a notice line per solver left out; the error itself is one line
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("gtspbench: notice:")]
    assert len(err) == 1 and "none of the paper's 117 cells has runs" in err[0] and "n20-m4" in err[0]
    assert not out.exists()
    with Store(store) as s:  # the rebuild still writes the file: every cell says it has no runs
        assert "none of the paper's" in nothing_to_judge(s.runs(), current_runs(s.runs()))
        assert "| no runs |" in claims_text(s.runs(), current_runs(s.runs()))
    with Store(store) as s:
        assert claims.optimal_means(references(s.runs().iloc[:0])).empty  # no family: no row, no KeyError
