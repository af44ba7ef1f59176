"""Exports never lose runs: written atomically, never shrunk unasked; rows of a dirty tree are
provisional: not stored for a sweep, replaced by a clean rerun."""

import gzip
import json

import pandas as pd
import pytest
from helpers import needs

from gtspbench.errors import GtspbenchError
from gtspbench.publish.export import write_export
from gtspbench.store import RunRecord, Store


def record(instance: str, commit: str = "abc", cost: float = 1.0) -> RunRecord:
    return RunRecord(
        family="n20-m4",
        instance=instance,
        n=3,
        m=3,
        solver="s",
        solver_name="s",
        solver_version="1",
        options={},
        seed=0,
        budget="default",
        time_limit=None,
        work_limit=None,
        config_hash="h",
        tour=[0, 1, 2],
        cost=cost,
        lower_bound=None,
        status="ok",
        message="",
        wall_s=0.1,
        cpu_s=0.1,
        metadata={},
        machine={},
        environment={"versions": {"gtspbench": commit}},
        instance_hash="i",
    )


def test_an_export_is_replaced_only_by_one_holding_its_runs(tmp_path):
    out = tmp_path / "runs.csv.gz"
    with Store(tmp_path / "a.sqlite") as store:
        store.add(record("a"))
        store.add(record("b"))
        write_export(store.runs(), out)
    with Store(tmp_path / "fresh.sqlite") as fresh:
        fresh.add(record("c"))
        with pytest.raises(GtspbenchError, match="holds 2 runs the store lacks"):
            write_export(fresh.runs(), out)
        assert len(pd.read_csv(out)) == 2  # untouched
        fresh.import_runs(pd.read_csv(out))
        write_export(fresh.runs(), out)  # a superset: fine
        assert len(pd.read_csv(out)) == 3
        write_export(fresh.runs().iloc[:1], out, force=True)
        assert len(pd.read_csv(out)) == 1


def test_a_failed_export_leaves_the_previous_one_whole(tmp_path, monkeypatch):
    out = tmp_path / "runs.csv.gz"
    with Store(tmp_path / "a.sqlite") as store:
        store.add(record("a"))
        write_export(store.runs(), out)
        before = out.read_bytes()
        store.add(record("b"))

        def killed(*args, **kwargs):
            raise KeyboardInterrupt  # as if killed between the write and the rename

        monkeypatch.setattr("gtspbench.publish.export.os.replace", killed)
        with pytest.raises(KeyboardInterrupt):
            write_export(store.runs(), out)
    assert out.read_bytes() == before and gzip.decompress(before)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".runs")] == []


def test_rows_of_a_dirty_tree_are_provisional(tmp_path):
    with Store(tmp_path / "s.sqlite") as store:
        assert store.add(record("a", commit="abc+dirty", cost=2.0))
        assert store.keys(dirty=False) == set()  # a sweep from a clean tree reruns it
        assert len(store.keys(dirty=True)) == 1  # one from a dirty tree resumes
        assert store.add(record("a", commit="abc", cost=1.0))  # the clean rerun replaces it
        runs = store.runs()
        assert len(runs) == 1 and runs["cost"].iloc[0] == 1.0
        assert json.loads(runs["environment"].iloc[0])["versions"]["gtspbench"] == "abc"
        assert not store.add(record("a", commit="abc", cost=3.0))  # a clean row is final


def _honest_row(tmp_path) -> tuple[dict, object]:
    from gtspbench.instances import datasets

    inst = datasets.load("n20-m4", 0)
    tour = [int(c[0]) for c in inst.clusters]
    rec = record("n20-m4-000", cost=inst.tour_cost(tour))
    rec.tour, rec.n, rec.m, rec.instance_hash = tour, inst.n, inst.m, ""
    with Store(tmp_path / "honest.sqlite") as store:
        store.add(rec)
        row = store.runs().iloc[0].to_dict()
    return row, inst


@pytest.mark.parametrize(
    "forgery, problem",
    [
        ({"cost": 0.001}, "is not the tour's cost"),
        ({"tour": "[999, -5, 1000000]"}, "invalid tour"),
        ({"tour": "not json"}, "invalid tour"),
        ({"cost": float("nan")}, "is not the tour's cost"),
        ({"cost": -1.0}, "not a finite non-negative number"),
        ({"wall_s": float("inf")}, "not a finite non-negative number"),
        ({"status": "optimal", "lower_bound": None}, "optimal without a lower bound"),
        ({"status": "great"}, "unknown status"),
        ({"family": "moon"}, "unknown family"),
        ({"instance": "n20-m4-999"}, "unknown instance"),
        ({"instance_hash": "0123456789abcdef"}, "instance hash"),
        ({"status": "failed"}, "a tour with status failed"),
        ({"solver_kind": "heuristic"}, "unknown solver kind 'heuristic'"),
        ({"solver_name": "insertion", "solver_kind": "neural"}, r"solver kind 'neural' is not insertion's \(anytime\)"),
    ],
)
def test_a_forged_row_is_refused_with_its_line(tmp_path, forgery, problem):
    from gtspbench.errors import FormatError
    from gtspbench.publish.export import read_export

    row, _ = _honest_row(tmp_path)
    good = pd.DataFrame([row, {**row, "id": 2, "seed": 1}])
    good.to_csv(tmp_path / "good.csv.gz", index=False)
    assert len(read_export(tmp_path / "good.csv.gz")) == 2
    forged = pd.DataFrame([row, {**row, "id": 2, "seed": 1, **forgery}])
    forged.to_csv(tmp_path / "forged.csv.gz", index=False)
    with pytest.raises(FormatError, match=problem) as raised:
        read_export(tmp_path / "forged.csv.gz")
    assert str(raised.value).startswith(f"{tmp_path / 'forged.csv.gz'}:3: ")


def test_an_export_with_sql_in_its_header_is_refused(tmp_path):
    from gtspbench.errors import FormatError
    from gtspbench.publish.export import read_export

    row, _ = _honest_row(tmp_path)
    frame = pd.DataFrame([{**row, "worker) VALUES (?) ON CONFLICT DO UPDATE SET cost = 0 --": 1}])
    frame.to_csv(tmp_path / "sql.csv.gz", index=False)
    with pytest.raises(FormatError, match=":1: columns that are not the store's"):
        read_export(tmp_path / "sql.csv.gz")


@needs("highspy")
def test_the_export_round_trip_keeps_each_runs_kind(tmp_path):
    from gtspbench.publish.export import read_export
    from gtspbench.store import ROW_COLUMNS

    row, _ = _honest_row(tmp_path)
    assert row["solver_kind"] is None  # solver "s" is no registered solver: its kind is unknown
    rows = [{**row, "solver_name": "insertion"}, {**row, "id": 2, "seed": 1, "solver_name": "exact"}]
    with Store(tmp_path / "a.sqlite") as store:
        store.import_runs(pd.DataFrame(rows))
        write_export(store.runs(), tmp_path / "runs.csv.gz")
    with gzip.open(tmp_path / "runs.csv.gz", "rt") as fh:
        assert fh.readline().strip().split(",") == ["id", *ROW_COLUMNS]  # the header is the record's fields
    runs = read_export(tmp_path / "runs.csv.gz")
    assert list(runs["solver_kind"]) == ["anytime", "exact"]
    with Store(tmp_path / "b.sqlite") as again:
        assert again.import_runs(runs) == 2
        assert list(again.runs()["solver_kind"]) == ["anytime", "exact"]


@needs("highspy")
def test_an_export_made_before_the_kind_column_imports_with_kinds_filled(tmp_path, capsys):
    from helpers import cli_status

    row, _ = _honest_row(tmp_path)
    rows = [{**row, "solver_name": "exact"}, {**row, "id": 2, "seed": 1}]
    old = pd.DataFrame(rows).drop(columns=["solver_kind"])
    old.to_csv(tmp_path / "old.csv.gz", index=False)
    assert cli_status(["import", str(tmp_path / "old.csv.gz"), "--store", str(tmp_path / "s.sqlite")]) == 0
    with Store(tmp_path / "s.sqlite", readonly=True) as store:
        kinds = store.runs()["solver_kind"].tolist()
    assert kinds == ["exact", None]  # "s" is installed nowhere: NULL, not a guess


@needs("highspy")
def test_a_forged_kind_is_one_line_naming_the_file_and_line(tmp_path, capsys):
    from helpers import one_line_exit_2

    row, _ = _honest_row(tmp_path)
    forged = pd.DataFrame([row, {**row, "id": 2, "seed": 1, "solver_name": "exact", "solver_kind": "neural"}])
    forged.to_csv(tmp_path / "forged.csv.gz", index=False)
    store = tmp_path / "s.sqlite"
    one_line_exit_2(
        capsys, ["import", str(tmp_path / "forged.csv.gz"), "--store", str(store)], "forged.csv.gz:3: ", "exact's"
    )
    with Store(store, readonly=True) as s:
        assert s.runs().empty  # nothing of the file was stored


def test_an_export_does_not_depend_on_the_order_the_store_took_its_runs_in(tmp_path):
    """A fresh clone imports the committed export and exports it again: the bytes must be the
    committed ones, however the store that wrote them had numbered its rows (workers finish
    out of order; replaced rows leave gaps)."""
    from gtspbench.publish.export import read_export

    late, early = record("a"), record("b")
    late.created_at, early.created_at = "2026-01-02T00:00:00+00:00", "2026-01-01T00:00:00+00:00"
    tie = record("c")
    tie.created_at = late.created_at
    with Store(tmp_path / "history.sqlite") as store:
        for rec in (record("gone"), tie, late, early):  # inserted out of time order, one id skipped
            store.add(rec)
        store._conn.execute("DELETE FROM runs WHERE instance = 'gone'")
        write_export(store.runs(), tmp_path / "committed.csv.gz")
    committed = read_export(tmp_path / "committed.csv.gz", validate=False)
    assert list(committed["instance"]) == ["b", "a", "c"] and list(committed["id"]) == [1, 2, 3]
    with Store(tmp_path / "clone.sqlite") as clone:
        clone.import_runs(committed)
        write_export(clone.runs(), tmp_path / "again.csv.gz")
    assert (tmp_path / "again.csv.gz").read_bytes() == (tmp_path / "committed.csv.gz").read_bytes()
