"""Verdicts against the paper: the rule on hand-made cells of each kind, the paper's internal
inconsistencies found by rule, and CLAIMS.md written from a small fixture store."""
import numpy as np
import pandas as pd
import pytest
from identities import current_hash

from gtspbench import claims
from gtspbench.claims import (
    BASELINE_STRONGER,
    BASELINE_WEAKER,
    BELOW_OPTIMUM,
    CONSISTENT,
    DIFFERS,
    MODEL_ABOVE,
    MODEL_BELOW,
    NOT_MEASURED,
    REASONS,
    Measured,
    judge,
    model_cards,
    widened,
    write_claims,
)
from gtspbench.families import FAMILIES
from gtspbench.paper import (
    PAPER_SOURCE,
    ablation_text_claims,
    gap_inconsistencies,
    paper_training_instances,
    pomo_against_ablation,
)
from gtspbench.statistics import Interval
from gtspbench.store import RunRecord, Store

needs_paper = pytest.mark.skipif(not PAPER_SOURCE.exists(), reason="the paper's source is in ../shared")

OURS = Measured(Interval(2.0, 1.95, 2.05), sd=0.1)
OPTIMUM = Measured(Interval(1.9, 1.85, 1.95), sd=0.1)
HALF = 0.005  # the paper prints two decimals


def verdict(paper, neural=False, baseline=True, ours=OURS):
    return judge(paper, HALF, ours, OPTIMUM, 30, neural=neural, baseline=baseline)


def test_the_paper_sampling_error_widens_our_interval():
    low, high = widened(OURS, 30, HALF)
    paper_half = claims.Z * 0.1 / np.sqrt(30)
    assert high == pytest.approx(2.0 + np.hypot(0.05, paper_half) + HALF)
    assert low == pytest.approx(2.0 - np.hypot(0.05, paper_half) - HALF)
    # outside our own interval, inside the widened one: the paper's 30 draws explain it
    assert OURS.interval.high < 2.06 < high and verdict(2.06) == (CONSISTENT, "")


def test_verdict_rule_on_cells_of_each_kind():
    low, _ = widened(OURS, 30, HALF)
    opt_low, _ = widened(OPTIMUM, 30, HALF)
    between = (low + opt_low) / 2  # shorter than ours, not shorter than the optimum
    assert verdict(2.0) == (CONSISTENT, "")
    assert verdict(opt_low - 0.01, neural=True) == (DIFFERS, BELOW_OPTIMUM)
    assert verdict(opt_low - 0.01) == (DIFFERS, BELOW_OPTIMUM)
    assert verdict(2.3) == (DIFFERS, BASELINE_WEAKER)
    assert verdict(2.3, neural=True) == (DIFFERS, BASELINE_WEAKER)  # POMO is a baseline
    assert verdict(2.3, neural=True, baseline=False) == (DIFFERS, MODEL_ABOVE)
    assert verdict(between, neural=True) == (DIFFERS, MODEL_BELOW)
    assert verdict(between) == (DIFFERS, BASELINE_STRONGER)
    assert judge(2.0, HALF, None, OPTIMUM, 30, neural=False, baseline=True) == (NOT_MEASURED, "")


def test_a_missing_optimum_never_gives_below_optimum():
    nan = Measured(Interval(np.nan, np.nan, np.nan), np.nan)
    assert judge(1.0, HALF, OURS, nan, 30, neural=True, baseline=False) == (DIFFERS, MODEL_BELOW)


def _cells(rows):
    return pd.DataFrame([{"table": t, "family": f, "solver": s, "paper_algorithm": s, "obj": o, "gap": g,
                          "obj_half_unit": 0.005, "gap_half_unit": 0.005} for t, f, s, o, g in rows])


def test_a_gap_that_does_not_follow_from_its_obj_cells_is_listed():
    cells = _cells([("t", "a", "best", 1.45, 0.00), ("t", "a", "bad", 1.80, 22.45),
                    ("t", "b", "best", 1.45, 0.00), ("t", "b", "good", 1.80, 24.14),
                    ("t", "b", "rounded", 1.81, 24.14),  # 24.83 exactly, within rounding
                    ("ablation", "c", "mmfl", 2.00, 0.00), ("ablation", "c", "wo", 2.20, 5.00),
                    ("ablation", "c", "ok", 2.20, 10.00)])
    found = gap_inconsistencies(cells)
    assert list(zip(found["family"], found["paper_algorithm"])) == [("a", "bad"), ("c", "wo")]
    bad = found.iloc[0]
    assert bad["implied_low"] <= 100 * (1.80 - 1.45) / 1.45 <= bad["implied_high"]


@needs_paper
def test_the_papers_own_inconsistencies():
    from gtspbench.paper import paper_ablation, paper_tables
    found = gap_inconsistencies(pd.concat([paper_tables(), paper_ablation()], ignore_index=True))
    assert ("table:instance-types", "density", "OR-Tools") in set(
        zip(found["table"], found["family"], found["paper_algorithm"]))
    text = ablation_text_claims().set_index("variant")
    assert not text["matches"].any()
    assert text.loc["w/o Image Encoder", "matching_column"] == "w/o Multimodal Fusion"
    assert pomo_against_ablation()["obj_differs"].any()
    assert paper_training_instances() == 200 * 100_000


def test_model_cards_count_the_instances_of_the_model_started_from(tmp_path):
    (tmp_path / "mmfl-n100-m20.json").write_text(
        '{"n": 100, "m": 20, "instances_seen": 1000, "init_from": {"instances_seen": 300}}')
    (tmp_path / "mmfl-n20-m4.json").write_text('{"n": 20, "m": 4, "instances_seen": 300}')
    cards = model_cards(tmp_path)
    assert cards["mmfl-n100-m20"]["total_instances"] == 1300
    assert cards["mmfl-n100-m20"]["trained_at"] == "n100-m20"
    assert cards["mmfl-n20-m4"]["total_instances"] == 300


SOLVER_FACTORS = {"exact": 1.0, "lkh": 1.0, "ortools": 1.05, "memetic": 1.0, "alns": 1.01,
                  "pomo": 1.3, "mmfl": 1.2, "mmfl-nofusion": 1.25}


@pytest.fixture
def fixture_store(tmp_path):
    rng = np.random.default_rng(3)
    with Store(tmp_path / "claims.sqlite") as store:
        for fam in FAMILIES:
            optima = rng.normal(2.5, 0.3, 6)
            for i, opt in enumerate(optima):
                for solver, factor in SOLVER_FACTORS.items():
                    neural = solver in claims.NEURAL
                    store.add(RunRecord(
                        family=fam, instance=f"{fam}-{i:03d}", n=21, m=5, solver=solver, solver_name=solver,
                        solver_version="1", options={}, seed=0, budget="default" if neural else "t=1s",
                        time_limit=None if neural else 1.0, work_limit=None, config_hash=current_hash(solver, solver),
                        tour=[0, 1, 2], cost=opt * factor, lower_bound=opt if solver == "exact" else None,
                        status="optimal" if solver == "exact" else "ok", message="", wall_s=0.1, cpu_s=0.1,
                        metadata={"model": f"{solver}-n20-m4", "device": "cpu"} if neural else {},
                        machine={"cpu": "TestCPU", "host": "h"}))
        yield store


@needs_paper
def test_claims_from_a_fixture_store_are_complete_and_byte_stable(fixture_store, tmp_path):
    first = write_claims(fixture_store.runs(), tmp_path / "a.md").read_bytes()
    assert write_claims(fixture_store.runs(), tmp_path / "b.md").read_bytes() == first
    text = first.decode()
    rows = [line.split(" | ") for line in text.splitlines()
            if line.startswith("| ") and line.split(" | ")[0][2:] in FAMILIES and "(" in line.split(" | ")[1]]
    assert len(rows) == 30 + 24 + 24 + 39
    for row in rows:
        verdict_, reason = row[-2], row[-1].rstrip(" |")
        assert verdict_ in (CONSISTENT, DIFFERS)
        assert (reason in REASONS) == (verdict_ == DIFFERS)
    assert "All distinct cells (13 ablation MMFL cells repeat Tables 1-3 and are counted there only): 104 cells" in text
    assert "Gap 22.45 printed" in text
    assert "of 20,000,000" in text and "trained at n20-m4" in text
    assert "no GPU run is stored" in text
