"""`gtspbench report --beside-committed`: a remeasurement beside the committed runs, with
both machines' calibration."""

import json

import pytest
from helpers import cli_status, one_line_exit_2

from gtspbench.instances.collections import load_collection
from gtspbench.publish import beside_committed, rebuild
from gtspbench.publish.studies import load_study
from gtspbench.run.runner import BudgetSpec, SolverSpec, Sweep, run_sweep
from gtspbench.store import Store


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """Bench's insertion row on two instances, stored, and exported as a committed export."""
    tmp = tmp_path_factory.mktemp("beside")
    sweep = Sweep(
        load_collection("n20-m4", "0-1"), [SolverSpec("insertion")], budgets=[BudgetSpec(time_per_cluster=0.05)]
    )
    with Store(tmp / "mine.sqlite") as store:
        run_sweep(sweep, store, progress=False)
        stored = store.runs()
    (tmp / "results").mkdir()
    stored.to_csv(tmp / "results" / "runs.csv.gz", index=False)
    return tmp, stored, rebuild.read_runs(tmp / "results" / "runs.csv.gz")


def _with_speed(runs, factor):
    def scaled(text):
        meta = json.loads(text)
        meta["speed_score"] = f"{float(meta['speed_score']) * factor:.3f}"
        meta["host"] = f"{meta.get('host')}-x{factor:g}"
        return json.dumps(meta)

    return runs.assign(machine=runs["machine"].map(scaled))


def test_each_side_has_its_gaps_and_times_against_one_reference(measured):
    _, mine, committed = measured
    table = beside_committed.beside_committed(mine, committed, load_study("bench"))
    row = table.set_index(["solver", "family"]).loc[("insertion", "n20-m4")]
    assert row["runs_committed"] == row["runs_mine"] == 2
    assert row["mean_gap_mine"] == pytest.approx(row["mean_gap_committed"])
    assert row["wall_ratio"] == pytest.approx(row["mean_wall_s_mine"] / row["mean_wall_s_committed"])


def test_a_row_only_one_side_ran_is_kept_with_the_other_side_empty(measured):
    _, mine, committed = measured
    fewer = mine[mine["instance"] != mine["instance"].iloc[0]]
    none_mine = beside_committed.beside_committed(fewer.iloc[0:0], committed, load_study("bench"))
    assert len(none_mine) == 1 and none_mine["runs_mine"].isna().all()
    assert "| insertion | n20-m4 |" in beside_committed.markdown(none_mine, [], "bench", "mine.sqlite")


def test_both_machines_calibrations_and_the_ratio_speed_alone_would_give(measured):
    _, mine, committed = measured
    faster = _with_speed(mine, 2.0)
    lines = beside_committed.machine_lines(faster, committed)
    assert any(line.startswith("- committed:") and "speed score" in line for line in lines)
    assert any(line.startswith("- mine:") and "-x2" in line for line in lines)
    assert "wall_ratio about 0.50" in lines[-1]


def test_the_command_writes_both_files_and_needs_a_study(measured, monkeypatch, capsys):
    tmp, _, _ = measured
    monkeypatch.setenv("GTSPBENCH_RESULTS", str(tmp / "results"))
    out = tmp / "tables"
    args = ["report", "--config", "bench", "--store", str(tmp / "mine.sqlite"), "--out", str(out)]
    assert cli_status(args + ["--beside-committed"]) == 0
    page = (out / "beside_committed.md").read_text()
    assert "your runs" in page and "speed score" in page and "| insertion | n20-m4 | tpc=0.05s | 2 | 2 |" in page
    assert (out / "beside_committed.csv").read_text().startswith("solver,family,budget,runs_committed,runs_mine")
    capsys.readouterr()
    one_line_exit_2(capsys, ["report", "--store", str(tmp / "mine.sqlite"), "--beside-committed"], "needs --config")
