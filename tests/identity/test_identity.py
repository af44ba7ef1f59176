"""The run identity follows behaviour: edits that cannot change a tour change no identity, a
one-token change in a shared kernel changes exactly the solvers that run it, an edited
instance is refused or gets a new identity, and proven equivalences keep old runs current."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import tomllib

from gtspbench import registry
from gtspbench.errors import FormatError
from gtspbench.fingerprint import (
    SourceTree,
    code_hash,
    declared_version,
    defining_module,
    normalized_source,
    solve_path,
)
from gtspbench.identity.run_key import Equivalence, append_equivalences, config_hash, equivalent_codes, instance_hash
from gtspbench.instance import Instance
from gtspbench.instances import datasets
from gtspbench.paths import REPO_ROOT
from gtspbench.run.runner import BudgetSpec, SolverSpec, Sweep, plan_sweep
from gtspbench.store import Store

ENTRY_POINTS = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]["entry-points"][registry.GROUP]
BUILT_IN = sorted(n for n in ENTRY_POINTS if n != "command")


@pytest.fixture(scope="module")
def tree_copy(tmp_path_factory) -> Path:
    """A copy of the project's source (model weights included) to edit."""
    root = tmp_path_factory.mktemp("tree")
    for package in ("gtspbench", "solvers"):
        shutil.copytree(REPO_ROOT / package, root / package, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _hashes(root: Path) -> dict[str, str]:
    """Every built-in solver's code hash in the tree at ``root``, without importing it."""
    tree = SourceTree.at(root)
    out = {}
    for name in BUILT_IN:
        module, _, cls = ENTRY_POINTS[name].partition(":")
        where = defining_module(tree, module, cls)
        assert where is not None, name
        patterns = (rf"checkpoints/{name}-n\d+-m\d+\.(pt|json)",) if name in ("mmfl", "mmfl-nofusion", "pomo") else ()
        out[name] = code_hash(tree, where, patterns)
    return out


def _edit(path: Path, old: str, new: str) -> str:
    text = path.read_text()
    assert old in text, (path, old)
    path.write_text(text.replace(old, new, 1))
    return text


def test_comments_docstrings_annotations_and_training_files_change_no_identity(tree_copy):
    before = _hashes(tree_copy)
    edits = [
        (
            tree_copy / "gtspbench/solver_api.py",
            "from __future__ import annotations\n",
            "from __future__ import annotations  # a comment\n\n\n",
        ),
        (tree_copy / "gtspbench/instance.py", '"""A GTSP instance.', '"""A GTSP instance, reworded.'),
        (tree_copy / "solvers/kernels/cluster_opt.py", "\n", "\n# comment\n"),
        (
            tree_copy / "solvers/insertion.py",
            "def _solve(self, instance: Instance,",
            "def _solve(self, instance: 'Instance | None',",
        ),
        (tree_copy / "solvers/mmfl/train.py", "import argparse\n", "import argparse\nX = 1\n"),
        (tree_copy / "gtspbench/instances/families.py", "\n", "\nX = 1\n"),  # warm-up only
        (tree_copy / "gtspbench/fingerprint.py", "\n", "\nX = 1\n"),  # computes hashes
    ]
    originals = [(path, _edit(path, old, new)) for path, old, new in edits]
    log = next((tree_copy / "solvers/mmfl/checkpoints").glob("mmfl-n*.log.csv"))
    log_text = log.read_text()
    log.write_text(log_text + "1,2,3\n")
    try:
        assert _hashes(tree_copy) == before
    finally:
        for path, text in originals:
            path.write_text(text)
        log.write_text(log_text)


def test_a_token_in_a_shared_kernel_changes_exactly_the_solvers_that_run_it(tree_copy):
    tree = SourceTree.at(tree_copy)
    kernel = "solvers.kernels.cluster_opt"
    runs_it = set()
    for name in BUILT_IN:
        module, _, cls = ENTRY_POINTS[name].partition(":")
        if kernel in solve_path(tree, defining_module(tree, module, cls)):
            runs_it.add(name)
    assert {"insertion", "alns"} <= runs_it and "mmfl" not in runs_it
    before = _hashes(tree_copy)
    path = tree_copy / "solvers/kernels/cluster_opt.py"
    text = path.read_text()
    index = text.index("+ 1") if "+ 1" in text else text.index("< ")
    token = "+ 2" if text[index : index + 3] == "+ 1" else "<="
    path.write_text(text[:index] + token + text[index + len(token) :])
    try:
        after = _hashes(tree_copy)
    finally:
        path.write_text(text)
    assert {n for n in BUILT_IN if after[n] != before[n]} == runs_it


def test_model_weights_are_in_the_identity_of_their_variant_only(tree_copy):
    before = _hashes(tree_copy)
    weights = tree_copy / "solvers/mmfl/checkpoints/pomo-n20-m4.pt"
    data = weights.read_bytes()
    weights.write_bytes(data + b"\0")
    try:
        after = _hashes(tree_copy)
    finally:
        weights.write_bytes(data)
    assert {n for n in BUILT_IN if after[n] != before[n]} == {"pomo"}


def test_warm_up_imports_are_not_on_the_solve_path():
    tree = SourceTree.current()
    insertion = solve_path(tree, "solvers.insertion")
    assert "gtspbench.instances.families" not in insertion and "gtspbench.instances.generators" not in insertion
    assert "gtspbench.fingerprint" not in insertion
    assert {"gtspbench.instance", "gtspbench.solver_api", "solvers.kernels.insertion"} <= set(insertion)


def test_normalization_keeps_behaviour():
    """Code that differs in behaviour never normalizes equal, even where only a string or a
    ClassVar annotation differs."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        a, b = Path(folder) / "a.py", Path(folder) / "b.py"
        pairs = [
            ("x = 'a'\n", "x = 'b'\n"),
            ("def f():\n    return 1\n", "def f():\n    return 2\n"),
            ("class A:\n    n: ClassVar[int] = 1\n", "class A:\n    n: int = 1\n"),
        ]
        for left, right in pairs:
            a.write_text(left)
            b.write_text(right)
            assert normalized_source(a) != normalized_source(b), (left, right)
        a.write_text("def f(x: int) -> int:\n    '''Doc.'''\n    return x  # why\n")
        b.write_text("def f(x):\n    return x\n")
        assert normalized_source(a) == normalized_source(b)


@pytest.mark.parametrize("name", BUILT_IN)
def test_static_identity_equals_the_running_solvers(name):
    """What re-keying computes for an old commit without importing it is what a sweep
    computes for the running code."""
    try:
        cls = registry.solver_class(name)
    except Exception as exc:  # an extra not installed here
        pytest.skip(str(exc))
    tree = SourceTree.current(cls.__module__)
    module, _, class_name = ENTRY_POINTS[name].partition(":")
    where = defining_module(tree, module, class_name)
    assert where == cls.__module__
    assert declared_version(tree, where, class_name) == str(cls.version)
    assert code_hash(tree, where, cls.data_files) == cls.code_fingerprint()


def _instance(scale: float = 1.0) -> Instance:
    rng = np.random.default_rng(0)
    xy = rng.random((8, 2)) * scale
    costs = np.sqrt(((xy[:, None] - xy[None]) ** 2).sum(-1))
    return Instance("t", np.array([0, 1, 1, 2, 2, 3, 3, 3]), costs, coords=xy, depot=0)


def test_instance_hash_follows_content_not_name():
    a, b = _instance(), _instance()
    assert instance_hash(a) == instance_hash(b)
    assert instance_hash(_instance(0.5)) != instance_hash(a)
    renamed = Instance("other", a.cluster_of, a.costs, coords=a.coords, depot=0)
    assert instance_hash(renamed) == instance_hash(a)


def test_an_edited_dataset_file_is_refused(tmp_path):
    root = tmp_path / "datasets"
    shutil.copytree(REPO_ROOT / "datasets" / "n20-m4", root / "n20-m4")
    rows = [r for r in datasets.manifest(REPO_ROOT / "datasets") if r["family"] == "n20-m4"]
    with (root / "manifest.csv").open("w") as fh:
        fh.write(",".join(datasets.MANIFEST_FIELDS) + "\n")
        for r in rows:
            fh.write(",".join(r[f] for f in datasets.MANIFEST_FIELDS) + "\n")
    assert datasets.load("n20-m4", 0, root).name == "n20-m4-000"
    path = root / "n20-m4" / "n20-m4-000.gtsp"
    lines = path.read_text().splitlines()
    at = lines.index("NODE_COORD_SECTION") + 1
    number, x, y = lines[at].split()
    lines[at] = f"{number} {float(x) / 2!r} {y}"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match="sha256"):
        datasets.load("n20-m4", 0, root)


def test_an_export_with_a_foreign_column_is_refused(tmp_path):
    import pandas as pd

    from gtspbench.store import StoreError

    frame = pd.DataFrame([{"family": "f", "worker) VALUES (1) --": 1}])
    with Store(tmp_path / "s.sqlite") as store, pytest.raises(StoreError, match="not the store's"):
        store.import_runs(frame)


def test_equivalences_are_transitive_and_keep_runs_current(tmp_path, monkeypatch):
    monkeypatch.setenv("GTSPBENCH_RESULTS", str(tmp_path))
    spec = SolverSpec("insertion")
    ident = spec.identity()
    older, oldest = "0" * 12, "1" * 12
    assert equivalent_codes("insertion", ident.code) == {ident.code}
    append_equivalences(
        [
            Equivalence("insertion", oldest, older, 1, "d", "a", "b", "test"),
            Equivalence("insertion", older, ident.code, 1, "d", "b", "c", "test"),
        ]
    )
    assert equivalent_codes("insertion", ident.code) == {ident.code, older, oldest}
    old_hash = config_hash("insertion", ident.version, oldest, {})
    assert old_hash in ident.accepted()
    inst = _instance()
    sweep = Sweep([inst], [spec], budgets=[BudgetSpec(work_limit=1)])
    with Store(tmp_path / "s.sqlite") as store:
        assert len(plan_sweep(sweep, store).missing) == 1
        store._conn.execute(
            "INSERT INTO runs (family, instance, solver, solver_name, solver_version, options, seed,"
            " budget, config_hash, instance_hash, status, created_at) VALUES (?, ?, 'insertion',"
            " 'insertion', '1', '{}', 0, 'w=1', ?, ?, 'ok', 'now')",
            (inst.family, inst.name, old_hash, instance_hash(inst)),
        )
        plan = plan_sweep(sweep, store)
        assert (len(plan.stored), len(plan.missing)) == (1, 0)
        edited = _instance(0.5)
        assert len(plan_sweep(Sweep([edited], [spec], budgets=[BudgetSpec(work_limit=1)]), store).missing) == 1


def test_identity_changes_with_version_and_options():
    base = config_hash("alns", "1", "c" * 12, {})
    assert config_hash("alns", "2", "c" * 12, {}) != base
    assert config_hash("alns", "1", "c" * 12, {"mode": "fast"}) != base
    assert json.dumps  # the hash is of JSON: key order does not matter
    assert config_hash("x", "1", "c", {"a": 1, "b": 2}) == config_hash("x", "1", "c", {"b": 2, "a": 1})


def test_dry_run_and_status_show_the_plan(tmp_path, capsys):
    from gtspbench.cli import main

    store = tmp_path / "s.sqlite"
    sweep = [
        "--family",
        "n20-m4",
        "--instances",
        "0-1",
        "--solvers",
        "insertion",
        "--work-limit",
        "1",
        "--store",
        str(store),
        "--no-progress",
    ]
    assert main(["run", *sweep, "--dry-run"]) == 0
    plan = capsys.readouterr().out.splitlines()
    row = next(line for line in plan if " insertion " in line).split()
    assert row[2:6] == ["2", "0", "0", "2"]  # planned, current, stale, missing
    assert not store.exists() or Store(store, readonly=True).keys() == set()
    assert main(["run", *sweep]) == 0
    capsys.readouterr()
    assert main(["run", *sweep, "--dry-run"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if " insertion " in line).split()
    assert row[2:6] == ["2", "2", "0", "0"]
    assert main(["status", "--store", str(store), "--config", "bench-quick", "--json"]) == 0
    (study,) = json.loads(capsys.readouterr().out)
    assert study["study"] == "bench-quick" and all(s["current"] == 0 for s in study["solvers"])
