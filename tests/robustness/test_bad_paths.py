"""Issue 31, the traceback items: each bad file or path a probe found is one line on stderr
and exit status 2 -- ``import`` of an export without ``created_at``, with a seed of 2**70 or
truncated; ``rebuild --runs`` of a missing, truncated, empty, non-gzip or id-less file;
``export``, ``report`` and ``claims --out`` into a missing, read-only or file path -- and a
store with an instance named ``NA`` survives its export and re-import."""

import gzip
import os

import pandas as pd
import pytest

from gtspbench import cli
from gtspbench.errors import FormatError
from gtspbench.identity.run_key import instance_hash
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.publish.rebuild import read_runs
from gtspbench.store import RunRecord, Store


def _main(argv, capsys) -> tuple[int, str]:
    try:
        status = cli.main(argv)
    except SystemExit as exc:  # argparse
        status = exc.code
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return status, captured.err.strip()


def _one_line_exit_2(argv, capsys, *expected: str) -> str:
    status, err = _main(argv, capsys)
    assert status == 2 and len(err.splitlines()) == 1, (status, err)
    for text in expected:
        assert text in err, err
    return err


@pytest.fixture
def library(tmp_path, gtsplib_path, monkeypatch):
    """A GTSPLIB folder holding 3burma14 and the same file named NA."""
    lib = tmp_path / "lib"
    lib.mkdir()
    text = (gtsplib_path / "3burma14.gtsp").read_text()
    (lib / "3burma14.gtsp").write_text(text)
    (lib / "NA.gtsp").write_text(text.replace("NAME : 3burma14", "NAME : NA"))
    monkeypatch.setenv("GTSPBENCH_GTSPLIB", str(lib))
    return lib


def _record(lib, name: str, seed: int = 0) -> RunRecord:
    inst = read_gtsplib(lib / f"{name}.gtsp")
    tour = [int(c[0]) for c in inst.clusters]
    return RunRecord(
        family="gtsplib",
        instance=name,
        n=inst.n,
        m=inst.m,
        solver="s",
        solver_name="s",
        solver_version="1",
        options={},
        seed=seed,
        budget="default",
        time_limit=None,
        work_limit=None,
        config_hash="h",
        tour=tour,
        cost=inst.tour_cost(tour),
        lower_bound=None,
        status="ok",
        message="",
        wall_s=0.1,
        cpu_s=0.1,
        metadata={},
        machine={},
        instance_hash=instance_hash(inst),
    )


@pytest.fixture
def export(tmp_path, library, capsys):
    """A store of two runs (3burma14 and NA) and its export, written by the command."""
    with Store(tmp_path / "s.sqlite") as store:
        store.add(_record(library, "3burma14"))
        store.add(_record(library, "NA"))
    assert (
        _main(["export", "--store", str(tmp_path / "s.sqlite"), "--out", str(tmp_path / "runs.csv.gz")], capsys)[0] == 0
    )
    return tmp_path / "runs.csv.gz"


def test_an_instance_named_na_survives_export_and_reimport(export, tmp_path, capsys):
    assert sorted(read_runs(export)["instance"]) == ["3burma14", "NA"]
    status, err = _main(["import", str(export), "--store", str(tmp_path / "new.sqlite")], capsys)
    assert status == 0, err
    with Store(tmp_path / "new.sqlite") as store:
        assert sorted(store.runs()["instance"]) == ["3burma14", "NA"]


def _rewritten(export, tmp_path, name: str, change) -> str:
    frame = pd.read_csv(export, dtype=str, keep_default_na=False)
    path = tmp_path / name
    change(frame).to_csv(path, index=False)
    return str(path)


def test_import_of_a_bad_export_is_one_line(export, tmp_path, capsys):
    no_created = _rewritten(export, tmp_path, "a.csv.gz", lambda f: f.drop(columns="created_at"))
    huge_seed = _rewritten(export, tmp_path, "b.csv.gz", lambda f: f.assign(seed=str(2**70)))
    bad_seed = _rewritten(export, tmp_path, "c.csv.gz", lambda f: f.assign(seed="x"))
    truncated = tmp_path / "d.csv.gz"
    truncated.write_bytes(export.read_bytes()[:200])
    store = ["--store", str(tmp_path / "new.sqlite")]
    _one_line_exit_2(["import", no_created, *store], capsys, "a.csv.gz:1", "created_at")
    _one_line_exit_2(["import", huge_seed, *store], capsys, "b.csv.gz:2", "seed", "out of range")
    _one_line_exit_2(["import", bad_seed, *store], capsys, "c.csv.gz:2", "not an integer")
    _one_line_exit_2(["import", str(truncated), *store], capsys, "d.csv.gz", "cannot read")
    with Store(tmp_path / "new.sqlite") as s:
        assert s.runs().empty  # nothing of a bad file is stored


def test_rebuild_of_a_bad_runs_file_is_one_line(export, tmp_path, capsys):
    cases = {
        "missing.csv.gz": None,
        "truncated.csv.gz": export.read_bytes()[:200],
        "empty.csv.gz": b"",
        "plain.csv.gz": b"not, an export\n1, 2\n",
        "gzip-of-nothing.csv.gz": gzip.compress(b""),
    }
    for name, data in cases.items():
        if data is not None:
            (tmp_path / name).write_bytes(data)
        with pytest.raises(FormatError, match=name):
            read_runs(tmp_path / name)
    no_id = _rewritten(export, tmp_path, "no-id.csv.gz", lambda f: f.drop(columns="id"))
    with pytest.raises(FormatError, match="no id column"):
        read_runs(tmp_path / "no-id.csv.gz")
    assert len(read_runs(export)) == 2
    # the command checks the file before its quick (manifest) check, which hashes it; --check
    # writes nothing whatever happens
    for path in (tmp_path / "missing.csv.gz", tmp_path):
        _one_line_exit_2(["rebuild", "--check", "--runs", str(path)], capsys, str(path))
    _one_line_exit_2(["rebuild", "--check", "--full", "--runs", no_id], capsys, "no id column")


@pytest.fixture
def read_only(tmp_path):
    """A folder nobody may create files in: a chmod 555 folder, or /sys for root (whom
    permission bits do not stop)."""
    if os.geteuid() == 0:
        if not os.path.isdir("/sys"):
            pytest.skip("running as root without /sys: no folder root cannot write")
        yield "/sys"
        return
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    yield str(folder)
    folder.chmod(0o755)


@pytest.mark.parametrize("command", ["export", "report", "claims"])
def test_an_output_path_that_cannot_be_written_is_one_line(command, export, read_only, tmp_path, capsys):
    store = ["--store", str(tmp_path / "s.sqlite")]
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    folder_out = command == "report"
    _one_line_exit_2([command, *store, "--out", f"{read_only}/out"], capsys, "cannot write into")
    _one_line_exit_2([command, *store, "--out", str(a_file / "out")], capsys, "a-file is a file, not a folder")
    if folder_out:
        _one_line_exit_2([command, *store, "--out", str(a_file)], capsys, "not a folder")
    else:
        _one_line_exit_2([command, *store, "--out", str(tmp_path)], capsys, "is a folder")
    assert a_file.read_text() == "x"
    if command == "claims":  # (claims of a store without bench runs is not this test's)
        return
    missing = tmp_path / "new" / "deeper" / ("tables" if folder_out else "out.file")
    status, err = _main([command, *store, "--out", str(missing)], capsys)
    assert status == 0, err  # a missing folder is made
    assert missing.is_dir() if folder_out else missing.is_file()
