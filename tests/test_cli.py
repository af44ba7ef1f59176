import json
import subprocess
import sys

import pytest

from gtspbench.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "gtspbench.cli", *args], capture_output=True, text=True)


def test_solve_json(gtsplib_path, capsys):
    code = main(["solve", str(gtsplib_path / "11berlin52.gtsp"), "--solver", "insertion", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(out) >= {"cost", "tour", "status", "wall_s", "cpu_s"}
    assert out["status"] == "ok" and len(out["tour"]) == 11 and out["cost"] > 0


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["run", "--family", "nope"], "unknown family 'nope'"),
        (["run", "--family", "n20-m4", "--solvers", "nosuch"], "unknown solver 'nosuch'"),
        (["run", "--family", "n20-m4", "--instances", "5-99"], "indices must lie in 0..29"),
        (["solve", "/nonexistent.gtsp", "--solver", "insertion"], "/nonexistent.gtsp: cannot read"),
        (["run", "--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_arguments_give_one_line_and_status_2(args, fragment):
    res = run_cli(*args)
    assert res.returncode == 2
    assert len(res.stderr.strip().splitlines()) == 1 and fragment in res.stderr
    assert "Traceback" not in res.stderr


def test_solvers_lists_capabilities(capsys):
    assert main(["solvers"]) == 0
    assert "insertion" in capsys.readouterr().out


def test_run_then_report(tmp_path, capsys):
    store = tmp_path / "s.sqlite"
    assert (
        main(
            [
                "run",
                "--family",
                "n20-m4",
                "--family",
                "uniform",
                "--instances",
                "0-1",
                "--solvers",
                "insertion",
                "--store",
                str(store),
                "--no-progress",
            ]
        )
        == 0
    )
    assert "4 runs (ok 4)" in capsys.readouterr().out
    assert main(["report", "--store", str(store), "--out", str(tmp_path / "t")]) == 0
    assert (tmp_path / "t" / "table1_scale.md").exists() and (tmp_path / "t" / "table3_group_size.tex").exists()
    assert not (tmp_path / "t" / "table2_grouping.md").exists()


def test_export_writes_every_run_and_the_same_bytes_twice(tmp_path, capsys):
    import pandas as pd

    store = tmp_path / "s.sqlite"
    assert (
        main(
            [
                "run",
                "--family",
                "n20-m4",
                "--instances",
                "0-2",
                "--solvers",
                "insertion",
                "--store",
                str(store),
                "--no-progress",
            ]
        )
        == 0
    )
    out = tmp_path / "runs.csv.gz"
    assert main(["export", "--store", str(store), "--out", str(out)]) == 0
    first = out.read_bytes()
    assert main(["export", "--store", str(store), "--out", str(out)]) == 0
    assert "3 runs ->" in capsys.readouterr().out
    runs = pd.read_csv(out)
    assert len(runs) == 3 and {"instance", "solver", "cost", "tour", "config_hash"} <= set(runs)
    assert out.read_bytes() == first
    assert main(["export", "--store", str(tmp_path / "missing.sqlite")]) == 2
