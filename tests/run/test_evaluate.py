"""`gtspbench evaluate`: tours made elsewhere, validated, costed and stored as runs whose times
are marked declared; malformed files refused with one line."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from gtspbench.cli import main
from gtspbench.instances import datasets
from gtspbench.paths import REPO_ROOT
from gtspbench.publish.export import read_export, write_export
from gtspbench.run.declared_times import BATCH_SPREAD, NOT_GIVEN, PER_INSTANCE, declared
from gtspbench.store import Store

FAMILY = "n20-m4"


def write_tours(folder: Path, *extra: str) -> tuple[Path, Path]:
    """Nearest-neighbour tours of instances 0-4 and their times, by the example script."""
    tours, times = folder / "tours.jsonl", folder / "times.jsonl"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "examples.write_tours",
            FAMILY,
            str(tours),
            "--times",
            str(times),
            "--instances",
            "0-4",
            *extra,
        ],
        cwd=REPO_ROOT,
        check=True,
    )
    return tours, times


def stored(store: Path):
    with Store(store, readonly=True) as s:
        return s.runs()


def evaluate(tours: Path, store: Path, *args: str) -> int:
    return main(
        ["evaluate", "--family", FAMILY, "--tours", str(tours), "--label", "nn-elsewhere", "--store", str(store), *args]
    )


def test_tours_are_validated_costed_and_stored_with_declared_times(tmp_path, capsys):
    tours, times = write_tours(tmp_path)
    lines = tours.read_text().splitlines()
    given = [json.loads(line) for line in lines]
    bad = dict(given[4], tour=given[4]["tour"][:-1] + given[4]["tour"][:1])  # a cluster twice
    tours.write_text("\n".join(lines[:4] + [json.dumps(bad)]) + "\n")
    store = tmp_path / "s.sqlite"
    assert evaluate(tours, store, "--times", str(times)) == 0
    out = capsys.readouterr().out
    assert "5 tours of 5 of 30 instances" in out and "failed 1, ok 4" in out and "5 runs new" in out

    runs = stored(store).set_index("instance")
    declared_s = {json.loads(t)["instance"]: json.loads(t)["seconds"] for t in times.read_text().splitlines()}
    for row in given[:4]:
        inst = datasets.load(FAMILY, int(row["instance"][-3:]))
        run = runs.loc[row["instance"]]
        assert run["status"] == "ok" and run["solver"] == "nn-elsewhere" and run["solver_name"] == "external"
        expected = inst.tour_cost(inst.validate([v - 1 for v in row["tour"]]))
        assert run["cost"] == pytest.approx(expected, rel=1e-12)
        assert sorted(json.loads(run["tour"])) == sorted(v - 1 for v in row["tour"])  # 0-based
        assert run["wall_s"] == run["cpu_s"] == pytest.approx(declared_s[row["instance"]])
        assert json.loads(run["environment"])["timing"] == PER_INSTANCE
    failed = runs.loc[given[4]["instance"]]
    assert failed["status"] == "failed" and failed["cost"] != failed["cost"]  # NaN: no cost
    assert "visited 2 times" in failed["message"]
    assert declared(stored(store)).all()

    # the same files again add nothing; the rows pass the export's checks, like any run's
    assert evaluate(tours, store, "--times", str(times)) == 0
    assert "0 runs new, 5 already stored" in capsys.readouterr().out
    export = tmp_path / "runs.csv.gz"
    write_export(stored(store), export)
    assert len(read_export(export)) == 5


def test_report_shows_the_tours_beside_measured_solvers_marked_declared(tmp_path, capsys):
    tours, times = write_tours(tmp_path)
    store = tmp_path / "s.sqlite"
    assert evaluate(tours, store, "--times", str(times)) == 0
    assert (
        main(
            [
                "run",
                "--family",
                FAMILY,
                "--instances",
                "0-4",
                "--solvers",
                "insertion",
                "--store",
                str(store),
                "--no-progress",
            ]
        )
        == 0
    )
    assert main(["report", "--store", str(store), "--out", str(tmp_path / "t")]) == 0
    table = (tmp_path / "t" / "table1_scale.md").read_text()
    rows = {line.split(" | ")[0].lstrip("| ") for line in table.splitlines() if line.startswith("| ")}
    assert "nn-elsewhere ‡" in rows and any(r.startswith("insertion") and "‡" not in r for r in rows)
    assert "‡ Declared: tours made elsewhere" in table and "declared per instance" in table
    summary = (tmp_path / "t" / "summary.md").read_text()
    assert "| nn-elsewhere ‡ | n20-m4 | external | 5 | 0 | 5 | 0 |" in summary


def test_a_batch_total_is_spread_evenly_and_a_changed_file_gives_new_rows(tmp_path, capsys):
    tours, times = write_tours(tmp_path, "--batch")
    store = tmp_path / "s.sqlite"
    assert evaluate(tours, store, "--times", str(times)) == 0
    batch = json.loads(times.read_text())
    runs = stored(store)
    assert runs["wall_s"].tolist() == pytest.approx([batch["batch_total_s"] / 5] * 5)
    env = json.loads(runs["environment"].iloc[0])
    assert env["timing"] == BATCH_SPREAD and env["batch_size"] == 5

    tours.write_text("".join(tours.read_text().splitlines(keepends=True)[:3]))  # a changed file
    assert evaluate(tours, store) == 0  # and no times
    runs = stored(store)
    assert len(runs) == 8 and runs["config_hash"].nunique() == 2
    new = runs.iloc[5:]
    assert new["wall_s"].isna().all() and (new["environment"].map(lambda e: json.loads(e)["timing"]) == NOT_GIVEN).all()
    assert main(["report", "--store", str(store), "--out", str(tmp_path / "t")]) == 0
    table = (tmp_path / "t" / "table1_scale.md").read_text()
    row = next(line for line in table.splitlines() if line.startswith("| nn-elsewhere"))
    assert row.split(" | ")[3] == "-"  # Time: none given, none shown (the latest file's 3 runs)
    summary = (tmp_path / "t" / "summary.md").read_text()
    assert "| nn-elsewhere ‡ | n20-m4 | external | 3 | 0 | 3 | 0 |" in summary  # the latest file's runs only


TOUR = '{"instance": "n20-m4-000", "tour": [1, 7, 13, 18, 8]}'


@pytest.mark.parametrize(
    "tours_text, times_text, args, fragment",
    [
        ("not json\n", None, (), "tours.jsonl:1: not JSON"),
        (TOUR + "\n[1, 2]\n", None, (), "tours.jsonl:2: expected a JSON object"),
        ('{"instance": "n20-m4-000", "tours": [1]}\n', None, (), "tours.jsonl:1: unknown key 'tours'"),
        ('{"instance": "n20-m4-099", "tour": [1]}\n', None, (), "tours.jsonl:1: unknown instance 'n20-m4-099'"),
        ('{"instance": 3, "tour": [1, "2"]}\n', None, (), "tours.jsonl:1: tour must be a list of integer"),
        (
            TOUR + "\n\n" + TOUR.replace('"n20-m4-000"', "0") + "\n",
            None,
            (),
            "tours.jsonl:3: n20-m4-000 seed 0 is given twice",
        ),
        ("\n", None, (), "tours.jsonl: no tours"),
        (TOUR + "\n", '{"instance": "n20-m4-000", "seconds": -1}\n', (), "times.jsonl:1: seconds -1"),
        (
            TOUR + "\n",
            '{"instance": "n20-m4-001", "seconds": 1}\n',
            (),
            "times.jsonl:1: 'n20-m4-001' seed 0 has no tour",
        ),
        (
            TOUR + "\n" + TOUR.replace("000", "001") + "\n",
            '{"instance": "n20-m4-000", "seconds": 1}\n',
            (),
            "times.jsonl: no time for n20-m4-001 seed 0 (tours file line 2)",
        ),
        (TOUR + "\n", '{"batch_total_s": 2, "batch_size": 0}\n', (), "times.jsonl:1: batch_size 0"),
        (
            TOUR + "\n",
            '{"batch_total_s": 2, "batch_size": 1}\n{"batch_total_s": 2}\n',
            (),
            "times.jsonl:2: a batch total is the file's only line",
        ),
        (TOUR + "\n", None, ("--label", "lkh:preset=fast"), "names a gtspbench solver"),
        (TOUR + "\n", None, ("--family", "nope"), "unknown family 'nope'"),
    ],
)
def test_a_malformed_file_is_refused_with_one_line_and_nothing_stored(tmp_path, tours_text, times_text, args, fragment):
    tours = tmp_path / "tours.jsonl"
    tours.write_text(tours_text)
    argv = [
        "evaluate",
        "--family",
        FAMILY,
        "--tours",
        str(tours),
        "--label",
        "mine",
        "--store",
        str(tmp_path / "s.sqlite"),
    ]
    if times_text is not None:
        (tmp_path / "times.jsonl").write_text(times_text)
        argv += ["--times", str(tmp_path / "times.jsonl")]
    res = subprocess.run([sys.executable, "-m", "gtspbench.cli", *argv, *args], capture_output=True, text=True)
    assert res.returncode == 2, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and fragment in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "s.sqlite").exists()


def test_an_out_of_range_vertex_id_is_a_failed_run_that_says_ids_are_1_based(tmp_path, capsys):
    tours = tmp_path / "tours.jsonl"
    tours.write_text('{"instance": 0, "tour": [0, 6, 12, 17, 7]}\n')  # 0-based by mistake
    store = tmp_path / "s.sqlite"
    assert evaluate(tours, store) == 0
    assert "first failure: n20-m4-000 (line 1): invalid tour: vertex id 0 is not in 1..21" in capsys.readouterr().out
    (run,) = stored(store).itertuples()
    assert run.status == "failed" and run.tour is None and "1-based" in run.message


def test_gtsplib_tours_are_named_by_file(tmp_path, gtsplib_path, monkeypatch, capsys):
    from gtspbench.instances.gtsplib import read_gtsplib

    monkeypatch.setenv("GTSPBENCH_GTSPLIB", str(gtsplib_path))
    inst = read_gtsplib(gtsplib_path / "11berlin52.gtsp")
    ids = [int(c[-1]) + 1 for c in inst.clusters]
    tours = tmp_path / "tours.jsonl"
    tours.write_text(json.dumps({"instance": "11berlin52", "tour": ids}) + "\n")
    store = tmp_path / "s.sqlite"
    assert (
        main(
            ["evaluate", "--family", "gtsplib", "--tours", str(tours), "--label", "last-vertex", "--store", str(store)]
        )
        == 0
    )
    (run,) = stored(store).itertuples()
    assert (run.family, run.instance, run.status) == ("gtsplib", "11berlin52", "ok")
    assert run.cost == inst.tour_cost([v - 1 for v in ids])


def test_a_missing_tours_file_is_one_line(tmp_path, capsys):
    assert evaluate(tmp_path / "none.jsonl", tmp_path / "s.sqlite") == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "none.jsonl: cannot read" in err
    assert not (tmp_path / "s.sqlite").exists()
