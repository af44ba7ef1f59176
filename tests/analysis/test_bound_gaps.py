"""Certified bounds on the true gap, and the robot / scale-up tables, on a hand-made store."""

import pytest
from identities import current_hash

from gtspbench.analysis.bound_gaps import bound_note, bound_table, certified_true_gap
from gtspbench.analysis.references import references, with_gaps
from gtspbench.publish.reports import write_report
from gtspbench.store import RunRecord, Store


def record(solver, instance, cost, status="ok", family="warehouse", bound=None):
    return RunRecord(
        family=family,
        instance=instance,
        n=21,
        m=5,
        solver=solver,
        solver_name=solver,
        solver_version="1",
        options={},
        seed=0,
        budget="t=1s",
        time_limit=1.0,
        work_limit=None,
        config_hash=current_hash(solver),
        tour=[0, 1, 2, 3, 4],
        cost=cost,
        lower_bound=bound,
        status=status,
        message="",
        wall_s=1.0,
        cpu_s=1.0,
        metadata={},
        machine={"cpu": "TestCPU", "host": "h"},
    )


@pytest.fixture
def store(tmp_path):
    with Store(tmp_path / "b.sqlite") as s:
        s.add(record("exact", "warehouse-000", 100.0, status="optimal", bound=100.0))
        s.add(record("exact", "warehouse-001", 110.0, status="feasible", bound=80.0))
        s.add(record("heur", "warehouse-000", 110.0))
        s.add(record("heur", "warehouse-001", 100.0))
        s.add(record("heur", "dubins-000", 50.0, family="dubins"))
        s.add(record("heur", "n1000-m200-000", 5.0, family="n1000-m200"))
        yield s


def test_true_gap_bound_uses_the_optimum_or_the_lower_bound(store):
    runs = store.runs()
    refs = references(runs)
    bound = certified_true_gap(runs, refs)
    heur = runs["solver"] == "heur"
    by_instance = dict(zip(runs.loc[heur, "instance"], bound[heur]))
    assert by_instance["warehouse-000"] == pytest.approx(10.0)  # to the certified optimum 100
    assert by_instance["warehouse-001"] == pytest.approx(25.0)  # to the lower bound 80
    assert by_instance["dubins-000"] != by_instance["dubins-000"]  # NaN: no bound at all
    table = bound_table(runs, refs, ("warehouse", "dubins"))
    assert table.loc["heur", "warehouse"] == "17.50 (2)" and list(table.columns) == ["warehouse"]


def test_note_counts_certificates_and_bound_gaps(store):
    note = bound_note(references(store.runs()), ("warehouse", "dubins"))
    assert "warehouse: 1/2 certified, 1 with an exact lower bound only" in note
    assert "25.00% at most" in note  # ref 100 against LB 80
    assert "dubins: 0/1 certified, 1 with no bound" in note
    assert bound_note(references(store.runs()), ("n20-m4",)) is None


def test_robot_and_scale_up_tables_are_written(store, tmp_path):
    written = {p.name for p in write_report(store.runs(), tmp_path / "t")}
    assert {"table5_robotics.md", "table6_scale_up.md"} <= written
    md = (tmp_path / "t" / "table5_robotics.md").read_text()
    assert "dubins" in md and "Certified upper bound on the mean true gap" in md
    assert with_gaps(store.runs(), references(store.runs()))["gap"].notna().all()
