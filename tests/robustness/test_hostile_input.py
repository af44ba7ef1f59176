"""Issue 21, defects 3 and 5 to 8, as a hostile user tries them: each probe ends in one line
on stderr and exit status 2 (or, for the quiet-nonsense class, in the right answer)."""

import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import TESTS_DIR, cli_status, one_line_exit_2

from gtspbench.cli import main
from gtspbench.run.runner import SolverSpec, Sweep, run_sweep
from gtspbench.store import Store

TESTS = TESTS_DIR
REPO = TESTS.parent
RUN = ["run", "--family", "n20-m4", "--instances", "0", "--solvers", "insertion", "--no-progress"]


def _cli(args, env=None, **kw) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(TESTS)]), **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "gtspbench.cli", *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=300,
        **kw,
    )


# --- unusable stores: a directory, a parent that is a file, read-only, empty, foreign ------


def _store_probes(tmp: Path) -> dict[str, tuple[Path, str]]:
    (tmp / "a-file").write_text("x")
    (tmp / "zero.sqlite").write_bytes(b"")
    (tmp / "text.sqlite").write_text("not a database\n")
    (tmp / "noise.sqlite").write_bytes(os.urandom(8192))
    (tmp / "header-only.sqlite").write_bytes(b"SQLite format 3\x00" + b"\x00" * 84)
    foreign = sqlite3.connect(tmp / "foreign.sqlite")
    foreign.execute("CREATE TABLE people (name TEXT)")
    foreign.commit()
    foreign.close()
    other_runs = sqlite3.connect(tmp / "other-runs.sqlite")
    other_runs.execute("CREATE TABLE runs (x INTEGER)")
    other_runs.commit()
    other_runs.close()
    with Store(tmp / "good.sqlite"):
        pass
    data = bytearray((tmp / "good.sqlite").read_bytes())
    data[100:4096] = os.urandom(3996)  # the schema page, overwritten
    (tmp / "damaged.sqlite").write_bytes(bytes(data))
    (tmp / "truncated.sqlite").write_bytes(bytes(data[:50]))
    return {
        "directory": (tmp, "is a directory"),
        "parent-is-a-file": (tmp / "a-file" / "s.sqlite", "cannot create its folder|no such store"),
        "text": (tmp / "text.sqlite", "not an SQLite database"),
        "noise": (tmp / "noise.sqlite", "not an SQLite database"),
        "header-only": (tmp / "header-only.sqlite", "store"),
        "foreign": (tmp / "foreign.sqlite", "not a gtspbench store (no runs table; tables: people)"),
        "foreign-runs": (tmp / "other-runs.sqlite", "its runs table lacks family"),
        "damaged": (tmp / "damaged.sqlite", "store"),
        "truncated": (tmp / "truncated.sqlite", "malformed"),
    }


@pytest.mark.parametrize("command", ["run", "report", "export", "import"])
def test_an_unusable_store_is_one_line_for_every_command(command, tmp_path, capsys):
    for name, (store, fragment) in _store_probes(tmp_path).items():
        before = store.read_bytes() if store.is_file() else None
        argv = {
            "run": RUN + ["--store", str(store)],
            "report": ["report", "--store", str(store), "--out", str(tmp_path / "t")],
            "export": ["export", "--store", str(store), "--out", str(tmp_path / "e.csv.gz")],
            "import": ["import", str(REPO / "results" / "runs.csv.gz"), "--store", str(store)],
        }[command]
        err = one_line_exit_2(capsys, argv, str(store))
        assert any(f in err for f in fragment.split("|")), (name, err)
        assert (store.read_bytes() if store.is_file() else None) == before, name  # untouched


def test_a_zero_byte_file_is_no_store_to_read_but_a_new_store_to_write(tmp_path, capsys):
    """A sweep that created its store and has not written yet leaves 0 bytes (SQLite writes
    nothing before its first table): a second sweep starting then must take it as new."""
    store = tmp_path / "zero.sqlite"
    store.write_bytes(b"")
    one_line_exit_2(capsys, ["report", "--store", str(store), "--out", str(tmp_path / "t")], "empty file (0 bytes)")
    assert store.read_bytes() == b""
    assert main(RUN + ["--store", str(store)]) == 0
    with Store(store, readonly=True) as s:
        assert len(s.runs()) == 1


def _read_only(folder: Path, argv: list[str]) -> subprocess.CompletedProcess:
    """Run the CLI with ``folder`` read-only: chmod for a user, a read-only bind mount for root
    (which chmod does not stop)."""
    if os.geteuid() != 0:
        folder.chmod(0o555)
        try:
            return _cli(argv)
        finally:
            folder.chmod(0o755)
    if shutil.which("unshare") is None:
        pytest.skip("root without unshare: cannot make a read-only folder")
    script = 'mount --bind "$0" "$0" && mount -o remount,ro,bind "$0" "$0" && exec "$@"'
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(TESTS)])}
    res = subprocess.run(
        ["unshare", "-m", "sh", "-c", script, str(folder), sys.executable, "-m", "gtspbench.cli", *argv],
        capture_output=True,
        text=True,
        cwd=REPO,
        env=env,
        timeout=300,
    )
    if "mount:" in res.stderr or "unshare:" in res.stderr:
        pytest.skip(f"cannot make a read-only folder here: {res.stderr.strip()}")
    return res


def test_a_read_only_folder_refuses_a_sweep_in_one_line_and_still_gives_reports(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    assert main(RUN + ["--store", str(folder / "s.sqlite")]) == 0
    for argv in (
        RUN + ["--store", str(folder / "s.sqlite")],
        RUN + ["--store", str(folder / "new.sqlite")],
        RUN + ["--store", str(folder / "sub" / "new.sqlite")],
    ):
        res = _read_only(folder, argv)
        assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
        assert "Traceback" not in res.stderr and str(folder) in res.stderr
    res = _read_only(folder, ["report", "--store", str(folder / "s.sqlite"), "--out", str(tmp_path / "tables")])
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "tables" / "table1_scale.csv").exists()


# --- numbers, option values, the GTSPLIB folder, pipes ------------------------------------


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--time-limit", "1e400"], "--time-limit"),
        (["--time-limit", "nan"], "--time-limit"),
        (["--time-limit", "-1"], "--time-limit"),
        (["--time-limit", "0"], "--time-limit"),
        (["--time-per-cluster", "inf"], "--time-per-cluster"),
        (["--work-limit", "99999999999999999999"], "--work-limit"),
        (["--work-limit", "0"], "--work-limit"),
        (["--workers", "10000000000"], "--workers"),
        (["--seeds", "99999999999999999999"], "seeds must be integers"),
        (["--seeds", ","], "seeds: the list is empty"),
        (["--solvers", ","], "solvers: the list is empty"),
        (["--max-vertices", "1" + "0" * 30], "--max-vertices"),
    ],
)
def test_huge_or_empty_command_line_values_are_one_line(args, fragment, tmp_path, capsys):
    argv = [
        "run",
        "--family",
        "n20-m4",
        "--instances",
        "0",
        "--no-progress",
        "--store",
        str(tmp_path / "s.sqlite"),
        *args,
    ]
    if "--solvers" not in args:
        argv += ["--solvers", "insertion"]
    assert cli_status(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err, err
    assert not (tmp_path / "s.sqlite").exists()


@pytest.mark.parametrize(
    "args", [["--time-limit", "-1"], ["--time-limit", "nan"], ["--seed", "-1"], ["--work-limit", "1e3"]]
)
def test_solve_checks_its_limits_when_it_parses_them(args, gtsplib_path, capsys):
    assert cli_status(["solve", str(gtsplib_path / "11berlin52.gtsp"), "--solver", "insertion", *args]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_the_issue_probe_an_lkh_option_cannot_write_files(gtsplib_path, tmp_path, capsys):
    """Defect 3: a newline (or any non-plain text) in an LKH value never reaches LKH."""
    target = tmp_path / "x_$.tour"
    for spec in (
        f"lkh:max_candidates=5\nOUTPUT_TOUR_FILE = {target}",
        f"lkh:max_candidates=5 OUTPUT_TOUR_FILE = {target}",
        "lkh:runs=abc",
        "lkh:backtracking=maybe",
    ):
        one_line_exit_2(capsys, ["solve", str(gtsplib_path / "11berlin52.gtsp"), "--solver", spec], "lkh")
    assert list(tmp_path.iterdir()) == []
    from solvers.lkh.lkh_text import parameter_text

    with pytest.raises(ValueError):
        parameter_text({"MAX_CANDIDATES": f"5\nOUTPUT_TOUR_FILE = {target}"})


@pytest.mark.parametrize("kind", ["directory", "fifo", "broken-link"])
def test_a_non_file_in_the_gtsplib_folder_is_one_line(kind, tmp_path, gtsplib_path, capsys, monkeypatch):
    lib = tmp_path / "lib"
    lib.mkdir()
    shutil.copy(gtsplib_path / "3burma14.gtsp", lib)
    odd = lib / "odd.gtsp"
    {
        "directory": odd.mkdir,
        "fifo": lambda: os.mkfifo(odd),
        "broken-link": lambda: odd.symlink_to(tmp_path / "nowhere"),
    }[kind]()
    monkeypatch.setenv("GTSPBENCH_GTSPLIB", str(lib))
    one_line_exit_2(
        capsys,
        [
            "run",
            "--family",
            "gtsplib",
            "--solvers",
            "insertion",
            "--store",
            str(tmp_path / "s.sqlite"),
            "--no-progress",
        ],
        f"{odd}: not a regular file",
    )


def test_instances_select_gtsplib_files_on_the_command_line(tmp_path, gtsplib_path, capsys, monkeypatch):
    """Defect 5: --instances was ignored for --family gtsplib."""
    lib = tmp_path / "lib"
    lib.mkdir()
    for name in ("3burma14", "4br17", "11berlin52"):
        shutil.copy(gtsplib_path / f"{name}.gtsp", lib)
    monkeypatch.setenv("GTSPBENCH_GTSPLIB", str(lib))
    for i, (selection, expected) in enumerate((("0", ["3burma14"]), ("11berlin52,4br17", ["11berlin52", "4br17"]))):
        store = tmp_path / f"s{i}.sqlite"
        assert (
            main(
                [
                    "run",
                    "--family",
                    "gtsplib",
                    "--instances",
                    selection,
                    "--solvers",
                    "insertion",
                    "--store",
                    str(store),
                    "--no-progress",
                ]
            )
            == 0
        )
        with Store(store) as s:
            assert sorted(s.runs()["instance"]) == expected


def test_a_broken_stdout_pipe_is_one_line(tmp_path):
    read, write = os.pipe()
    os.close(read)  # nobody reads: the first write breaks the pipe
    res = subprocess.run(
        [sys.executable, "-m", "gtspbench.cli", "solvers"],
        stdout=write,
        stderr=subprocess.PIPE,
        text=True,
        cwd=REPO,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    os.close(write)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip() == "gtspbench: error: standard output was closed (broken pipe)"


# --- solve: the same worker and limits as run, one JSON document -------------------------


def test_solve_json_is_one_document_whatever_the_solver_prints(gtsplib_path):
    res = _cli(
        [
            "solve",
            str(gtsplib_path / "11berlin52.gtsp"),
            "--solver",
            "noisy_solver:Noisy",
            "--json",
            "--time-per-cluster",
            "0.5",
        ]
    )
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)  # the whole of stdout is one document
    assert doc["status"] == "ok" and doc["budget"] == "tpc=0.5s"
    assert "fd-level noise from the constructor" in res.stderr
    assert "worker" in doc and f"pid {os.getpid()}" not in doc["worker"]


def test_solve_runs_in_an_isolated_worker(gtsplib_path):
    res = _cli(["solve", str(gtsplib_path / "11berlin52.gtsp"), "--solver", "fault_solvers:Segfault", "--json"])
    doc = json.loads(res.stdout)
    assert res.returncode == 1 and doc["status"] == "killed"
    assert "SIGSEGV" in doc["message"]


# --- quiet nonsense ----------------------------------------------------------------------


def test_a_sweep_counts_only_the_rows_it_stored(tmp_path, monkeypatch):
    """Two sweeps at once on one store: each reports only its own rows."""
    from gtspbench.instances.collections import load_collection

    sweep = Sweep(load_collection("n20-m4", "0-1"), [SolverSpec("insertion")], seeds=[0, 1])
    with Store(tmp_path / "s.sqlite") as store:
        first = run_sweep(sweep, store, progress=False)
        monkeypatch.setattr(Store, "keys", lambda self, dirty=True: set())  # started before the first ended
        second = run_sweep(sweep, store, progress=False)
        assert len(store.runs()) == 4
    assert first.done == 4 and (second.done, second.stored_elsewhere) == (0, 4)


# --- instance files: bounded, strict, and never quoted (issue 31) --------------------------


def _solve_one_line(capsys, path, *fragments) -> str:
    """``gtspbench solve PATH``: exit 2 and one line; returns the problem after ``path:line:``."""
    from gtspbench.errors import one_line

    err = one_line_exit_2(capsys, ["solve", str(path), "--solver", "insertion"], *fragments)
    prefix = f"gtspbench: error: {one_line(str(path))}"
    assert err.startswith(prefix), err
    return re.sub(r"^(:\d+)?: ", "", err[len(prefix) :])


def test_a_file_over_the_size_cap_is_refused_before_it_is_read(tmp_path, capsys):
    from gtspbench.instances.input_limits import MAX_FILE_BYTES

    sparse = tmp_path / "sparse.gtsp"
    with sparse.open("wb") as fh:
        fh.truncate(MAX_FILE_BYTES + 1)  # a hole: no disk used, and never read
    _solve_one_line(capsys, sparse, f"{sparse}: ", "larger than gtspbench's limit of 1.0 GB")


def test_a_fifo_given_to_solve_is_refused_without_waiting_for_a_writer(tmp_path, capsys):
    fifo = tmp_path / "pipe.gtsp"
    os.mkfifo(fifo)
    _solve_one_line(capsys, fifo, f"{fifo}: not a regular file")


def test_the_memory_an_instance_needs_is_checked_before_it_is_allocated(gtsplib_path, capsys, monkeypatch):
    from gtspbench.instances import input_limits

    monkeypatch.setattr(input_limits, "available_memory", lambda: 100_000)
    problem = _solve_one_line(capsys, gtsplib_path / "11berlin52.gtsp", "11berlin52.gtsp:4: ")
    assert problem == (
        "DIMENSION 52 (8 cost matrices of 52 x 52 float64 during a solve) needs "
        "173.1 kB of memory; 100.0 kB are available"
    )
    monkeypatch.setattr(input_limits, "available_memory", lambda: 1_000)
    _solve_one_line(capsys, gtsplib_path / "11berlin52.gtsp", "reading this file needs", "1.0 kB are available")


def test_a_link_to_a_private_file_is_not_quoted(tmp_path, capsys):
    """The probe: an error about a link to /etc/passwd printed the file's first bytes."""
    secret = tmp_path / "secret.txt"
    secret.write_text("s3cr3t_user:x:0:0:Private Name:/home/s3cr3t:/bin/sh\n")
    link = tmp_path / "instance.gtsp"
    link.symlink_to(secret)
    problem = _solve_one_line(capsys, link, f"{link}:1: unknown keyword")
    assert "s3cr3t" not in problem and "Private" not in problem and "/bin" not in problem


TINY = (
    "NAME : {name}\nTYPE : {type}\nDIMENSION : {dim}\nGTSP_SETS : 2\nEDGE_WEIGHT_TYPE : {ewt}\n"
    "NODE_COORD_SECTION\n1 0 0\n2 {x} 0\n3 1 1\n{data}GTSP_SET_SECTION\n1 1 -1\n2 2 {v} -1\n"
    "DEPOT_SECTION\n{depot}\n-1\nEOF\n"
)
FIELDS = {"name": "t", "type": "GTSP", "dim": "3", "ewt": "EUC_2D", "x": "1", "data": "", "v": "3", "depot": "1"}


@pytest.mark.parametrize("field", ["type", "dim", "ewt", "x", "data", "v", "depot", "keyword"])
def test_no_error_quotes_what_the_file_says(field, tmp_path, capsys):
    secret = "Secret_Token_42"
    fields = dict(FIELDS, **{field: secret if field != "data" else f"{secret} 1 2\n"})
    text = TINY.format(**fields) if field != "keyword" else f"{secret} : 1\n" + TINY.format(**FIELDS)
    path = tmp_path / "t.gtsp"
    path.write_text(text)
    problem = _solve_one_line(capsys, path)
    assert secret.lower() not in problem.lower(), problem


@pytest.mark.parametrize("name", ["new\nline", "bar|pipe", "esc\x1b[31mred", "sep\u2028x"])
def test_a_file_name_cannot_break_the_one_line_error(name, tmp_path, capsys):
    path = tmp_path / f"{name}.gtsp"
    path.write_text(TINY.format(**dict(FIELDS, x="1e999")))
    err = one_line_exit_2(capsys, ["solve", str(path), "--solver", "insertion"])
    assert repr(name)[1:-1] in err and err.isprintable()


def test_a_file_name_cannot_break_a_markdown_table():
    import pandas as pd

    from gtspbench.analysis.render import instance_markdown

    table = pd.DataFrame(
        {"n": [3], "m": [2], "ref": [4.0], "certified": [True], "best_known": [float("nan")]}, index=["a|b\nc"]
    )
    text = instance_markdown(table, "caption", ["note on a|b\nc"])
    assert "| a\\|b\\nc | 3 | 2 | 4 | yes | - |" in text.splitlines()
    assert "- note on a|b\\nc" in text.splitlines()


def test_a_comment_is_only_text(tmp_path):
    """A COMMENT may say anything: no keyword is read inside it, and a gtspbench provenance
    line in a file that is not a verified dataset makes no family of it."""
    from gtspbench.instances.gtsplib import read_gtsplib

    path = tmp_path / "t.gtsp"
    path.write_text("COMMENT : DIMENSION : 99 gtspbench family=n20-m4 index=0 seed=0\n" + TINY.format(**FIELDS))
    inst = read_gtsplib(path)
    assert inst.n == 3 and inst.family == "gtsplib" and "seed" not in inst.source
