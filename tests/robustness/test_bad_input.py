"""Bad input: every malformed GTSPLIB file or YAML config is one line naming file, line and
problem, exit status 2, no traceback; the reader, fuzzed, raises nothing but FormatError."""

import csv
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import TESTS_DIR
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gtspbench.cli import main
from gtspbench.errors import FormatError, GtspbenchError
from gtspbench.instances.gtsplib import parse_gtsplib
from gtspbench.paths import datasets_dir
from gtspbench.run.config import build_config, load_yaml

CORPUS = TESTS_DIR / "malformed"
INDEX = list(csv.DictReader((CORPUS / "index.csv").read_text().splitlines()))
# one of each kind of file the reader takes: coordinates of every type, each matrix layout
FUZZ_BASES = ("10att48", "11eil51", "4br17", "4gr17", "6bayg29", "4ulysses16", "3burma14")


def _cli_args(path: Path, store: Path) -> list[str]:
    if path.suffix == ".gtsp":
        return ["solve", str(path), "--solver", "insertion"]
    return ["run", "--config", str(path), "--store", str(store), "--no-progress"]


def test_the_corpus_is_indexed_and_large_enough():
    files = sorted(p.name for p in CORPUS.iterdir() if p.suffix in (".gtsp", ".yaml"))
    assert files == sorted(row["file"] for row in INDEX)
    assert len(files) >= 50
    assert {p.rsplit(".", 1)[1] for p in files} == {"gtsp", "yaml"}


@pytest.mark.parametrize("row", INDEX, ids=[row["file"] for row in INDEX])
def test_a_malformed_file_gives_one_line_with_file_line_and_problem(row, capsys, tmp_path):
    path = CORPUS / row["file"]
    assert main(_cli_args(path, tmp_path / "never.sqlite")) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"gtspbench: error: {path}:{row['line']}: "), err
    assert row["fragment"] in err, err
    assert not (tmp_path / "never.sqlite").exists()  # nothing ran


@pytest.mark.parametrize(
    "name",
    [
        "vertex-in-two-sets.gtsp",
        "not-utf8.gtsp",
        "passwd-like.gtsp",
        "carriage-return.gtsp",
        "explicit-format-function.gtsp",
        "weight-near-float-max.gtsp",
        "unknown-family.yaml",
        "nan-budget.yaml",
    ],
)
def test_the_real_command_exits_2_without_a_traceback(name, tmp_path):
    path = CORPUS / name
    row = next(r for r in INDEX if r["file"] == name)
    res = subprocess.run(
        [sys.executable, "-m", "gtspbench.cli", *_cli_args(path, tmp_path / "s.sqlite")], capture_output=True, text=True
    )
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [res.stderr.strip()]
    assert f"{path}:{row['line']}: " in res.stderr and row["fragment"] in res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""


# --- fuzzing ------------------------------------------------------------------------------

TOKENS = st.one_of(
    st.sampled_from(
        [
            "-1",
            "0",
            "1",
            "-3",
            "nan",
            "inf",
            "-inf",
            "1e400",
            "1e200",
            "x",
            ":",
            "EOF",
            "99999999999999",
            "2.5",
            "EDGE_WEIGHT_SECTION",
            "NODE_COORD_SECTION",
            "GTSP_SET_SECTION",
            "DEPOT_SECTION",
            "DIMENSION",
            "GTSP_SETS : 0",
            "EDGE_WEIGHT_FORMAT : UPPER_ROW",
            "EDGE_WEIGHT_TYPE : EXPLICIT",
            "EDGE_WEIGHT_TYPE : GEO",
            "TYPE : AGTSP",
            "\x00",
            "\u00e9",
            "",
            "1_000",
            "0x1f",
            "\u0664",
            "\r",
            "\u2028",
            "1.7e308",
            "1e-320",
            "EDGE_WEIGHT_FORMAT : FUNCTION",
            "COMMENT : DIMENSION : 9",
        ]
    ),
    st.text(max_size=6),
    st.integers(-5, 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)
MUTATIONS = st.one_of(
    st.tuples(st.just("delete"), st.integers(0, 10**4)),
    st.tuples(st.just("insert"), st.integers(0, 10**4), TOKENS),
    st.tuples(st.just("token"), st.integers(0, 10**4), st.integers(0, 50), TOKENS),
    st.tuples(st.just("truncate"), st.integers(0, 10**5)),
    st.tuples(st.just("swap"), st.integers(0, 10**4), st.integers(0, 10**4)),
    st.tuples(st.just("duplicate"), st.integers(0, 10**4)),
)


def _mutate(text: str, mutations) -> str:
    lines = text.splitlines()
    for op, *args in mutations:
        if not lines:
            break
        i = args[0] % len(lines)
        if op == "delete":
            del lines[i]
        elif op == "insert":
            lines.insert(i, args[1])
        elif op == "token":
            parts = lines[i].split() or [""]
            parts[args[1] % len(parts)] = args[2]
            lines[i] = " ".join(parts)
        elif op == "truncate":
            joined = "\n".join(lines)
            lines = joined[: args[0] % (len(joined) + 1)].splitlines()
        elif op == "swap":
            j = args[1] % len(lines)
            lines[i], lines[j] = lines[j], lines[i]
        else:
            lines.insert(i, lines[i])
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def fuzz_bases(gtsplib_path):
    texts = [(gtsplib_path / f"{name}.gtsp").read_text() for name in FUZZ_BASES]
    return texts + [(datasets_dir() / "n20-m4" / "n20-m4-000.gtsp").read_text()]


@settings(
    max_examples=3000,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(base=st.integers(0, len(FUZZ_BASES)), mutations=st.lists(MUTATIONS, min_size=1, max_size=4))
def test_the_reader_raises_only_format_errors_on_mutated_files(fuzz_bases, base, mutations):
    text = _mutate(fuzz_bases[base], mutations)
    try:
        inst = parse_gtsplib(text, "fuzz.gtsp")
    except FormatError as exc:
        assert str(exc).startswith("fuzz.gtsp:") and "\n" not in str(exc)
    else:  # whatever it accepted is a well-formed instance
        assert inst.costs.shape == (inst.n, inst.n) and inst.m >= 1


@settings(max_examples=500, deadline=None, derandomize=True)
@given(text=st.text(alphabet=st.sampled_from("0123456789 -.:\nEOFDIMENSGTSP_CTYAXW"), max_size=300))
def test_the_reader_raises_only_format_errors_on_noise(text):
    try:
        parse_gtsplib(text, "noise.gtsp")
    except FormatError as exc:
        assert "\n" not in str(exc)


CONFIG = (
    "families: [n20-m4]\ninstances: 0-1\nsolvers: [insertion]\nseeds: [0, 1]\n"
    "budget: {work_limit: 1}\nsolver_budgets:\n  insertion: {time_limit: 2}\nworkers: 1\n"
)


@settings(
    max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(mutations=st.lists(MUTATIONS, min_size=1, max_size=3))
def test_configs_raise_only_gtspbench_errors(tmp_path, mutations):
    path = tmp_path / "fuzz.yaml"
    path.write_text(_mutate(CONFIG, mutations))
    try:
        build_config(load_yaml(path))
    except GtspbenchError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)
