"""Re-keying runs stored under the old identity (a hash of whole files) to the current one.

Until schema 2 a run's config hash covered the full bytes of every file its solver imported,
the warm-up's generators and the training code included, and the instance was identified by
name only.  Such a row (``files_hash`` empty) can be given the current identity exactly when
the code that made it is known: the row names a clean commit of this repository.  For each
such commit the source is read from git (``git archive``: nothing of it is imported or run),
and the current algorithm is applied to it (:mod:`gtspbench.fingerprint`): the solver's
declared version, its code hash, and the instance hash of the instance file at that commit.
A row whose commit is unknown, dirty or absent keeps its old key, and so is stale; so is a row
of an external solver (``command``, kind ``external``), whose program's bytes at the time are
not known.

When several old rows get the same new identity (code that differed only in comments), the
one stored last takes it and the others keep their old keys: they stay in the store, so their
tours still bound the references, but no table shows them.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tarfile
import tempfile
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser, as a package
    import tomli as tomllib

from gtspbench import registry
from gtspbench.fingerprint import SourceTree, code_hash, declared_version, defining_module, files_hash
from gtspbench.identity.run_key import config_hash, instance_hash
from gtspbench.instances.gtsplib import parse_gtsplib, read_gtsplib
from gtspbench.paths import REPO_ROOT, gtsplib_dir
from gtspbench.solver_api import SolverKind
from gtspbench.store import KEY_COLUMNS, Store, decoded_mapping, with_kinds

IDENTITY_COLUMNS = ("config_hash", "instance_hash", "files_hash")

_TREE_PATHS = ("gtspbench", "solvers", "pyproject.toml")


@dataclass
class RekeyReport:
    """What a re-keying did, by reason."""

    rekeyed: int = 0
    kept: dict[str, int] = field(default_factory=lambda: defaultdict(int))

    def keep(self, why: str, count: int = 1) -> None:
        self.kept[why] += count


def _git(*args: str, repo: Path = REPO_ROOT, binary: bool = False) -> bytes | str:
    out = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, check=True)
    return out.stdout if binary else out.stdout.decode().strip()


def commit_of(environment: object) -> str | None:
    """The clean commit a row names, or None (none, unknown to git, or ``+dirty``)."""
    try:
        commit = decoded_mapping(environment).get("versions", {}).get("gtspbench")
    except AttributeError:
        return None
    if not isinstance(commit, str) or "+" in commit or not commit.isalnum():
        return None
    try:
        return str(_git("rev-parse", "--verify", "--quiet", f"{commit}^{{commit}}"))
    except subprocess.CalledProcessError:
        return None


class CommitSource:
    """The source tree of one commit, unpacked from git into a temporary folder."""

    def __init__(self, commit: str, folder: Path):
        self.commit = commit
        self.root = folder / commit
        self.root.mkdir()
        archive = _git("archive", "--format=tar", commit, "--", *_TREE_PATHS, binary=True)
        archive_path = folder / f"{commit}.tar"
        archive_path.write_bytes(archive)  # type: ignore[arg-type]
        with tarfile.open(archive_path) as tar:
            tar.extractall(self.root, filter="data")
        archive_path.unlink()
        self.tree = SourceTree.at(self.root)
        with (self.root / "pyproject.toml").open("rb") as fh:
            project = tomllib.load(fh)
        self.entry_points: dict[str, str] = project.get("project", {}).get("entry-points", {}).get(registry.GROUP, {})

    def identity(self, name: str, patterns: tuple[str, ...]) -> tuple[str, str, str] | None:
        """(version, code hash, files hash) of solver ``name`` at this commit, or None."""
        target = self.entry_points.get(name)
        if target is None:
            return None
        module, _, cls = target.partition(":")
        where = defining_module(self.tree, module, cls)
        if where is None:
            return None
        return (
            declared_version(self.tree, where, cls),
            code_hash(self.tree, where, patterns),
            files_hash(self.tree, where, patterns),
        )


def rekey_store(store: Store, progress: Callable[[str], None] = lambda _: None) -> RekeyReport:
    """Re-key ``store`` in place (one transaction); see :func:`rekey`."""
    runs = store.runs()
    out, report = rekey(runs, progress)
    before = runs.set_index("id")[list(IDENTITY_COLUMNS)].fillna("")
    after = out.set_index("id")[list(IDENTITY_COLUMNS)].fillna("")
    changed = after[(before != after).any(axis=1)]
    store.set_identities((str(c), str(i), str(f), int(row_id)) for row_id, (c, i, f) in changed.iterrows())
    return report


def _data_patterns(name: str) -> tuple[str, ...]:
    try:
        return tuple(registry.solver_class(name).data_files)
    except Exception:  # a solver not installed here: its data (if any) cannot be told
        return ()


class InstanceHashes:
    """The instance hash of each (commit, family, instance) from the file at that commit."""

    def __init__(self) -> None:
        self._by_blob: dict[str, str] = {}
        self._gtsplib: dict[str, str] = {}
        self._blobs: dict[str, dict[str, str]] = {}  # commit -> dataset path -> blob

    def _blob(self, commit: str, rel: str) -> str | None:
        if commit not in self._blobs:
            listing = str(_git("ls-tree", "-r", commit, "--", "datasets"))
            self._blobs = {
                commit: {line.split("\t", 1)[1]: line.split()[2] for line in listing.splitlines() if "\t" in line}
            }
        return self._blobs[commit].get(rel)

    def get(self, commit: str, family: str, name: str) -> str | None:
        if family == "gtsplib":  # the shared files are read in place and never change
            if name not in self._gtsplib:
                path = gtsplib_dir() / f"{name}.gtsp"
                self._gtsplib[name] = instance_hash(read_gtsplib(path)) if path.is_file() else ""
            return self._gtsplib[name] or None
        rel = f"datasets/{family}/{name}.gtsp"
        blob = self._blob(commit, rel)
        if blob is None:
            return None
        if blob not in self._by_blob:
            text = _git("cat-file", "blob", blob, binary=True)
            self._by_blob[blob] = instance_hash(parse_gtsplib(text.decode(), rel, name=name))  # type: ignore[union-attr]
        return self._by_blob[blob]


def rekey(runs: pd.DataFrame, progress: Callable[[str], None] = lambda _: None) -> tuple[pd.DataFrame, RekeyReport]:
    """``runs`` with every old-identity row that can be re-keyed given its current identity
    (config hash, instance hash, files hash); see the module docstring."""
    report = RekeyReport()
    out = with_kinds(runs.copy())
    if "files_hash" not in out:
        out["files_hash"] = None
    if "instance_hash" not in out:
        out["instance_hash"] = ""
    old = out["files_hash"].isna() | (out["files_hash"] == "")
    commits = out.loc[old, "environment"].map(commit_of)
    instances = InstanceHashes()
    found: dict[tuple[Any, ...], tuple[int, list[str] | None]] = {  # new identity -> (row id, values)
        tuple(r): (int(i), None) for i, *r in out.loc[~old, ["id", *KEY_COLUMNS]].itertuples(index=False)
    }
    with tempfile.TemporaryDirectory(prefix="gtspbench-rekey-") as folder:
        for commit, rows in out.loc[old].groupby(commits.fillna("")):
            if not commit:
                report.keep("no clean commit of this repository", len(rows))
                continue
            progress(f"{str(commit)[:12]}: {len(rows)} runs")
            source = CommitSource(str(commit), Path(folder))
            idents: dict[str, tuple[str, str, str] | None] = {}
            for _, row in rows.iterrows():
                name = row["solver_name"]
                if row["solver_kind"] == SolverKind.EXTERNAL.value:  # its behaviour: a program's bytes
                    report.keep(f"{name}: an external program")
                    continue
                if name not in idents:
                    idents[name] = source.identity(name, _data_patterns(name))
                ident = idents[name]
                inst = instances.get(str(commit), row["family"], row["instance"])
                if ident is None or inst is None:
                    report.keep("solver or instance not found at its commit")
                    continue
                version, code, files = ident
                options = decoded_mapping(row["options"])
                new = config_hash(name, version, code, options)
                key = (row["family"], row["instance"], row["solver"], int(row["seed"]), row["budget"], new, inst)
                if key in found and found[key][0] > int(row["id"]):
                    report.keep("an older run of the same identity")
                    continue
                if key in found:
                    report.keep("an older run of the same identity")
                found[key] = (int(row["id"]), [new, inst, files])
            shutil.rmtree(source.root, ignore_errors=True)
    chosen = {row_id: values for row_id, values in found.values() if values is not None}
    ids = out["id"].astype(int)
    for position, column in enumerate(IDENTITY_COLUMNS):
        new_values = ids.map({row_id: v[position] for row_id, v in chosen.items()})
        out[column] = new_values.where(new_values.notna(), out[column])
    report.rekeyed = sum(values is not None for _, values in found.values())
    return out, report
