"""Reports of a small hand-made store: rows, columns and values are known."""

import re

import numpy as np
import pandas as pd
import pytest
from identities import current_hash

from gtspbench.analysis.references import ReferenceConflictError, references, with_gaps
from gtspbench.analysis.selection import current_runs
from gtspbench.analysis.tables import GAP_PAPER, family_table
from gtspbench.publish.reports import write_report
from gtspbench.store import RunRecord, Store


def write_tables(store, out_dir):
    return [f for f in write_report(store.runs(), out_dir) if f.stem.startswith("table")]


def write_extra_tables(store, out_dir):
    return write_report(store.runs(), out_dir)


def record(solver, instance, cost, cpu, status="ok", family="n20-m4", seed=0, bound=None):
    return RunRecord(
        family=family,
        instance=instance,
        n=21,
        m=5,
        solver=solver,
        solver_name=solver,
        solver_version="1",
        options={},
        seed=seed,
        budget="t=1s",
        time_limit=1.0,
        work_limit=None,
        config_hash=current_hash(solver),
        tour=None if cost is None else [0, 1, 2, 3, 4],
        cost=cost,
        lower_bound=bound,
        status=status,
        message="",
        wall_s=cpu,
        cpu_s=cpu,
        metadata={},
        machine={"cpu": "TestCPU", "host": "h"},
    )


@pytest.fixture
def store(tmp_path):
    with Store(tmp_path / "known.sqlite") as s:
        s.add(record("exact", "n20-m4-000", 10.0, 5.0, status="optimal", bound=10.0))
        s.add(record("exact", "n20-m4-001", 20.0, 7.0, status="feasible", bound=18.0))
        s.add(record("fast", "n20-m4-000", 11.0, 0.5))
        s.add(record("fast", "n20-m4-001", 20.0, 0.5))
        s.add(record("flaky", "n20-m4-000", 12.0, 1.0))
        s.add(record("flaky", "n20-m4-001", None, 1.0, status="failed"))
        yield s


def test_references_and_certification(store):
    refs = references(store.runs())
    r0, r1 = refs.loc[("n20-m4", "n20-m4-000")], refs.loc[("n20-m4", "n20-m4-001")]
    assert (r0["ref"], bool(r0["certified"])) == (10.0, True)
    assert (r1["ref"], bool(r1["certified"]), r1["lower_bound"]) == (20.0, False, 18.0)


def test_a_cost_below_a_certified_optimum_is_a_bug(store):
    store.add(record("buggy", "n20-m4-000", 9.0, 0.1))
    with pytest.raises(ReferenceConflictError, match="buggy found 9, below the certified optimum 10"):
        references(store.runs())


def test_summary_rows_columns_and_values(store):
    runs = with_gaps(store.runs(), references(store.runs()))
    table = family_table(runs, ("n20-m4",))
    assert list(table.index) == ["exact", "fast", "flaky"]
    assert list(table.columns.get_level_values(1)) == [
        "Obj",
        "Obj_lo",
        "Obj_hi",
        "Gap",
        "Gap_lo",
        "Gap_hi",
        "Time",
        "t/inst",
        "solved",
        "stale",
    ]
    assert table[("n20-m4", "stale")].tolist() == [0, 0, 0]  # unselected runs: none stale
    fast = table.loc["fast"]
    assert fast[("n20-m4", "Obj_lo")] <= fast[("n20-m4", "Obj")] <= fast[("n20-m4", "Obj_hi")]
    assert fast[("n20-m4", "Obj_lo")] < fast[("n20-m4", "Obj_hi")]  # two different costs
    assert fast[("n20-m4", "Obj")] == pytest.approx(15.5)
    assert fast[("n20-m4", "Gap")] == pytest.approx(5.0)  # (10% + 0%) / 2
    assert fast[("n20-m4", "Time")] == pytest.approx(1.0)
    assert fast[("n20-m4", "t/inst")] == pytest.approx(0.5)
    assert table.loc["flaky", ("n20-m4", "solved")] == "1/2"
    assert table.loc["flaky", ("n20-m4", "Obj")] == pytest.approx(12.0)
    paper = family_table(runs, ("n20-m4",), gap=GAP_PAPER)
    # the best mean among rows that solved every instance: exact, 15.0 (flaky misses one)
    assert paper.loc["fast", ("n20-m4", "Gap")] == pytest.approx(100 * (15.5 - 15.0) / 15.0)


def test_written_tables(store, tmp_path):
    files = write_tables(store, tmp_path / "tables")
    assert sorted(f.name for f in files) == ["table1_scale.csv", "table1_scale.md", "table1_scale.tex"]
    csv = pd.read_csv(tmp_path / "tables" / "table1_scale.csv", index_col=0)
    assert list(csv.index) == ["exact", "fast", "flaky"]
    assert csv.loc["exact", "n20-m4|Obj"] == pytest.approx(15.0)
    md = (tmp_path / "tables" / "table1_scale.md").read_text()
    assert re.search(r"\| exact \| \*\*15\.000 ± \d+\.\d{3}\*\* \| \*\*0\.00 ± 0\.00\*\* \|", md), md
    assert "12.000 (1/2)" in md
    assert "1 of 2 references certified optimal" in md
    tex = (tmp_path / "tables" / "table1_scale.tex").read_text()
    assert "\\textbf{15.000${\\pm}$" in tex and "\\multicolumn{3}{c}{$n{=}20,\\,m{=}4$}" in tex
    assert "12.000$^\\dagger$" in tex


def test_a_new_configuration_on_one_family_keeps_the_rows_of_the_others(store):
    """The trap: a newer configuration of a (solver, budget) on GTSPLIB must not hide that
    row's runs on the generated families."""
    newer = record("fast", "40kroa200", 13406.0, 0.5, family="gtsplib")
    newer.config_hash = "new"
    store.add(newer)
    latest = current_runs(store.runs())
    fast = latest[latest["solver"] == "fast"]
    assert sorted(fast["config_hash"]) == ["h", "h", "new"]
    assert set(fast[fast["family"] == "n20-m4"]["cost"]) == {11.0, 20.0}


def test_a_solver_not_buildable_here_shows_only_its_latest_configuration(store):
    """The solver "fast" cannot be built here (its identity is unknown, as an external
    program's or a tours file's): its configuration stored last replaces the older one on the
    family, whose runs of other instances are not shown beside it (a new file replaces the old)."""
    newer = record("fast", "n20-m4-000", 30.0, 0.5)
    newer.config_hash = "new"  # the same label and budget, changed code: it replaces the old runs
    store.add(newer)
    latest = current_runs(store.runs())
    fast = latest[latest["solver"] == "fast"]
    assert list(fast["config_hash"]) == ["new"] and list(fast["cost"]) == [30.0]
    assert not fast["stale"].any()
    assert len(latest[latest["solver"] == "exact"]) == 2 and not latest[latest["solver"] == "exact"]["stale"].any()
    # references keep every stored tour: the old configuration's 11.0 is not forgotten
    assert references(store.runs()).loc[("n20-m4", "n20-m4-000"), "ref"] == 10.0


def test_a_solver_without_runs_on_a_family_is_an_incomplete_row(store, tmp_path):
    other = record("fast", "n50-m10-000", 2.0, 0.5, family="n50-m10")
    store.add(other)  # "exact" and "flaky" have no runs on n50-m10
    files = write_tables(store, tmp_path / "tables")
    md = (tmp_path / "tables" / "table1_scale.md").read_text()
    assert re.search(r"\| exact \| \*\*15\.000 ± \d+\.\d{3}\*\* \|", md) and "| - | - |" in md
    assert files


def test_gtsplib_table_sets_the_published_best_known_beside_the_reference(tmp_path):
    with Store(tmp_path / "gtsplib.sqlite") as s:
        s.add(record("fast", "40kroa200", 13406.0, 1.0, family="gtsplib"))  # = best known
        s.add(record("fast", "31pr152", 51000.0, 1.0, family="gtsplib"))  # below it
        s.add(record("fast", "11eil51", 174.0, 1.0, family="gtsplib"))  # none published
        s.add(record("fast", "200dsj1000", 9187884.0, 1.0, family="gtsplib"))
        write_extra_tables(s, tmp_path / "out")
    text = (tmp_path / "out" / "gtsplib.csv").read_text()
    assert ",9187884.0," in text  # full precision: never rounded to 9187880
    table = pd.read_csv(tmp_path / "out" / "gtsplib.csv", index_col=0)
    assert table.loc["40kroa200", "best_known"] == 13406
    assert table.loc["31pr152", "best_known"] == 51576
    assert np.isnan(table.loc["11eil51", "best_known"])
    md = (tmp_path / "out" / "gtsplib.md").read_text()
    assert "| best known |" in md
    assert "for 3 of 4 instances; the reference equals it on 2" in md
    assert "BELOW it on 1 (31pr152)" in md


def test_gtsplib_summaries_are_scale_free_and_incomplete_rows_are_never_bold(tmp_path):
    sizes = {"11eil51": (51, 174.0), "40kroa200": (200, 13406.0), "200dsj1000": (1000, 9187884.0)}
    with Store(tmp_path / "gtsplib.sqlite") as s:
        for instance, (n, cost) in sizes.items():
            for solver, factor in (("good", 1.0), ("worse", 1.1)):
                rec = record(solver, instance, cost * factor, 1.0, family="gtsplib")
                rec.n = n
                s.add(rec)
        rec = record("partial", "11eil51", 174.0, 1.0, family="gtsplib")  # as good, on one instance
        rec.n = 51
        s.add(rec)
        write_extra_tables(s, tmp_path / "out")
    paired = (tmp_path / "out" / "paired_gtsplib.md").read_text()
    assert "Obj (" not in paired  # no mean of raw lengths across sizes
    assert "| partial | 1/3 (incomplete) | 0.00 | 1.0000 |" in paired  # as short, never bold
    assert "| good | 3/3 | **0.00 ± 0.00** | **1.0000 ± 0.0000** |" in paired
    # 10% worse on all 3 instances: the exact one-sided p is 1/8, so 3 instances cannot show it
    assert "| worse | 3/3 | **10.00 ± 0.00** | **1.1000 ± 0.0000** |" in paired
    summary = pd.read_csv(tmp_path / "out" / "summary.csv", index_col=0)
    assert summary.loc["worse", "geo_ratio"] == pytest.approx(1.1)
    assert summary.loc["partial", "geo_ratio"] == pytest.approx(1.0)
