"""The command line's manners (issue 34): reports never overwrite committed artifacts from
another store, row labels, help with descriptions, examples and defaults, `configs`,
`--version`, "did you mean", and the "compiling kernels" line of a sweep."""

import argparse
import importlib.metadata
import shutil
from pathlib import Path

import pandas as pd
import pytest

from gtspbench.cli import EXAMPLES, build_parser, main
from gtspbench.errors import ConfigError
from gtspbench.run import jit_notice
from gtspbench.run.config import embedded_names
from gtspbench.run.solver_labels import parse_spec

SWEEP = ["run", "--family", "n20-m4", "--solvers", "insertion", "--time-per-cluster", "0.05", "--no-progress"]
FIRST_VERTEX = "command:run=python3 examples/first_vertex.py {instance} {tour}"
REPO = Path(__file__).resolve().parents[1]


def _one_line_error(capsys, argv: list[str]) -> str:
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """A committed export of two runs (the store `committed`) and a store with one run more
    (`private`), made once for the module."""
    tmp = tmp_path_factory.mktemp("stores")
    export = tmp / "runs.csv.gz"
    committed, private = tmp / "committed.sqlite", tmp / "private.sqlite"
    assert main(SWEEP + ["--instances", "0-1", "--store", str(committed)]) == 0
    assert main(["export", "--store", str(committed), "--out", str(export)]) == 0
    assert main(["import", str(export), "--store", str(private)]) == 0
    assert main(SWEEP + ["--instances", "2", "--store", str(private)]) == 0
    return export, committed, private


@pytest.fixture
def results(stores, tmp_path, monkeypatch, capsys):
    """A results folder holding that export and committed files that must survive."""
    export, committed, private = stores
    folder = tmp_path / "results"
    monkeypatch.setenv("GTSPBENCH_RESULTS", str(folder))
    kept = {
        folder / "tables" / "bench" / "table1_scale.md": "committed table\n",
        folder / "figures" / "marker.json": "committed figure\n",
        folder / "CLAIMS.md": "committed claims\n",
        folder / "time-to-quality" / "readme.md": "committed ttq\n",
    }
    for path, text in kept.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    shutil.copy(export, folder / "runs.csv.gz")
    capsys.readouterr()
    return folder, committed, private, kept


@pytest.mark.parametrize("argv", [["report", "--config", "bench"], ["figures"], ["claims"], ["time-to-quality"]])
def test_a_private_store_never_overwrites_committed_artifacts(results, capsys, argv):
    _folder, _, private, kept = results
    err = _one_line_error(capsys, argv + ["--store", str(private)])
    assert "not overwriting" in err and "--out" in err and "holds 1 runs the export lacks" in err
    assert {p: p.read_text() for p in kept} == kept  # untouched


def test_with_out_a_private_store_reports_elsewhere(results, tmp_path, capsys):
    _, _, private, kept = results
    assert main(["report", "--config", "bench", "--store", str(private), "--out", str(tmp_path / "mine")]) == 0
    assert (tmp_path / "mine" / "table1_scale.md").exists()
    assert {p: p.read_text() for p in kept} == kept


def test_the_committed_exports_runs_may_rewrite_the_committed_tables(results, capsys):
    folder, committed, _, kept = results
    assert main(["report", "--config", "bench", "--store", str(committed)]) == 0
    table = folder / "tables" / "bench" / "table1_scale.md"
    assert table.read_text() != kept[table] and "insertion" in table.read_text()


def test_a_study_without_committed_tables_goes_to_scratch(results, capsys):
    folder, _, private, _ = results
    assert main(["report", "--config", "bench-quick", "--store", str(private)]) == 0
    assert (folder / "scratch" / "tables" / "bench-quick" / "table1_scale.md").exists()
    assert not (folder / "tables" / "bench-quick").exists()


def test_out_takes_only_the_named_configs_runs(tmp_path, capsys):
    store = str(tmp_path / "s.sqlite")
    assert main(SWEEP + ["--instances", "0-1", "--store", store]) == 0
    assert (
        main(
            SWEEP[:4]
            + [
                "insertion:label=other-row",
                "--instances",
                "0-1",
                "--work-limit",
                "5",
                "--store",
                store,
                "--no-progress",
            ]
        )
        == 0
    )
    config = tmp_path / "mine.yaml"
    config.write_text("families: [n20-m4]\ninstances: 0-1\nsolvers: [insertion]\nbudget: {time_per_cluster: 0.05}\n")
    assert main(["report", "--config", str(config), "--store", store, "--out", str(tmp_path / "a")]) == 0
    rows = pd.read_csv(tmp_path / "a" / "table1_scale.csv")
    assert "other-row" not in rows.to_string() and "insertion" in rows.to_string()
    capsys.readouterr()
    assert main(["report", "--store", store, "--out", str(tmp_path / "b")]) == 0  # every row
    assert "no --config" in capsys.readouterr().err
    assert "other-row" in pd.read_csv(tmp_path / "b" / "table1_scale.csv").to_string()


# --- labels ---------------------------------------------------------------------------------


def test_a_label_option_names_the_row_and_is_no_option():
    spec = parse_spec(f"{FIRST_VERTEX}:label=first-vertex")
    assert spec.label == "first-vertex" and spec.name == "command"
    assert dict(spec.options) == {"run": "python3 examples/first_vertex.py {instance} {tour}"}
    assert spec.config_hash() == parse_spec(FIRST_VERTEX).config_hash()  # relabelling: same runs
    assert parse_spec("lkh:preset=fast").label == "lkh:preset=fast"  # the committed labels stay


def test_a_class_spec_is_labelled_by_the_class_name():
    assert parse_spec("examples.nearest_neighbour:NearestNeighbour").label == "nearest-neighbour"
    assert parse_spec("examples.nearest_neighbour:NearestNeighbour:k=3").label == "nearest-neighbour:k=3"


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("label=first-vertex", "a label goes inside its solver's spec"),
        ("insertion:label=", "label= is empty"),
        (f"{FIRST_VERTEX}:label=lkh", "the name of another solver"),
    ],
)
def test_bad_labels_are_refused(text, fragment):
    with pytest.raises(ConfigError, match=fragment):
        parse_spec(text)


def test_a_labelled_command_solver_is_stored_under_its_label(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(REPO)  # the spec names examples/first_vertex.py
    store = tmp_path / "s.sqlite"
    assert (
        main(
            [
                "run",
                "--family",
                "n20-m4",
                "--instances",
                "0",
                "--time-limit",
                "5",
                "--solvers",
                f"{FIRST_VERTEX}:label=first-vertex",
                "--store",
                str(store),
                "--no-progress",
            ]
        )
        == 0
    )
    assert "1 runs (ok 1)" in capsys.readouterr().out
    from gtspbench.store import Store

    with Store(store, readonly=True) as s:
        assert list(s.runs()["solver"]) == ["first-vertex"]


# --- help, configs, version, did you mean ---------------------------------------------------


def _commands(parser: argparse.ArgumentParser, prefix: str = ""):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                if sub.add_help:
                    yield f"{prefix}{name}", sub
                    yield from _commands(sub, f"{prefix}{name} ")


def test_every_command_has_a_description_an_example_and_its_defaults():
    commands = dict(_commands(build_parser()))
    assert {"run", "report", "configs", "identity prove"} <= set(commands)
    for name, sub in commands.items():
        text = sub.format_help()
        assert sub.description, name
        assert f"example:\n  {EXAMPLES[name.split()[-1]]}" in text, name
        for action in sub._actions:
            if action.option_strings and action.default not in (None, False, argparse.SUPPRESS):
                assert "default" in (action.help or "") or f"(default: {action.default})" in text, (name, action.dest)
    assert "(default: reference)" in commands["report"].format_help()


def test_configs_lists_every_embedded_study_with_a_line(capsys):
    assert main(["configs"]) == 0
    lines = capsys.readouterr().out.splitlines()[1:]
    assert [line.split()[0] for line in lines] == embedded_names()
    assert all(len(line.split(None, 2)) == 3 for line in lines)
    assert any(line.startswith("bench ") and "committed" in line for line in lines)


def test_version_comes_from_the_installed_metadata(capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"gtspbench {importlib.metadata.version('gtspbench')}"


@pytest.mark.parametrize(
    "argv, hint",
    [
        (["run", "--config", "bnech", "--dry-run"], "did you mean 'bench'?"),
        (["run", "--family", "hybird", "--dry-run"], "did you mean 'hybrid'?"),
        (["run", "--family", "n20-m4", "--solvers", "lhk", "--dry-run"], "did you mean 'lkh'?"),
        (["report", "--config", "benhc-quick", "--out", "x"], "did you mean 'bench-quick'?"),
    ],
)
def test_a_typo_gets_a_suggestion(capsys, argv, hint):
    assert hint in _one_line_error(capsys, argv)


# --- the compiling line ---------------------------------------------------------------------


def test_a_real_compilation_is_told_once_and_a_compiled_kernel_not_at_all():
    numba = pytest.importorskip("numba")

    @numba.njit  # no cache: compiled on its first call, in this test
    def add_one(x):
        return x + 1

    told = []
    with jit_notice.watching(lambda: told.append("compiling")):
        assert add_one(1) == 2 and add_one(2.5) == 3.5  # two compilations, one line
    with jit_notice.watching(lambda: told.append("again")):
        assert add_one(3) == 4  # compiled already
    assert told == ["compiling"]


def test_the_sweep_prints_each_solvers_compile_line_once():
    lines = []
    jit_notice.compiling("alns")  # outside a sweep: nobody listens
    with jit_notice.printing(lines.append):
        for solver in ("alns", "alns", "memetic"):
            jit_notice.compiling(solver)
    jit_notice.compiling("exact")
    assert len(lines) == 2 and "compiling kernels of alns" in lines[0] and "memetic" in lines[1]


def test_a_sweep_says_when_its_worker_compiles_kernels(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("GTSPBENCH_NUMBA_CACHE", str(tmp_path / "numba"))  # the worker's: empty
    for store, compiled in (("first.sqlite", True), ("second.sqlite", False)):  # then cached
        assert main(SWEEP + ["--instances", "0", "--store", str(tmp_path / store)]) == 0
        err = capsys.readouterr().err
        assert ("gtspbench: compiling kernels of insertion" in err) is compiled, err
