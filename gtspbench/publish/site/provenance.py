"""The provenance page's facts: what the site was built from (the export's digest, the rebuild
manifest's digests, the code's commit and library versions) and where the runs were measured
(machines, software recorded per run).  No clock is read: the page changes only with its inputs."""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
from pathlib import Path
from typing import Any

import pandas as pd

from gtspbench.run.environment import PACKAGES, THREAD_VARIABLES, code_version, software_versions
from gtspbench.store import decoded, decoded_mapping

SITE_PACKAGES = ("pandas", "scipy", "plotly")  # what formats and draws the site's numbers


def file_digest(path: Path) -> str | None:
    if not path.is_file():
        return None
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def build_facts(runs_path: Path | None, manifest_path: Path, root: Path) -> list[tuple[str, str]]:
    """(what, value) rows: the inputs (paths relative to ``root``: the page does not depend on
    where the checkout lies) and the software of this build."""
    manifest = {}
    if manifest_path.is_file():
        try:
            manifest = json.loads(manifest_path.read_text())
        except ValueError:
            manifest = {}
    versions = {**software_versions(), **{p: _version(p) for p in SITE_PACKAGES}}
    rows = [
        ("gtspbench commit", code_version()),
        ("run export", _shown(runs_path, root) if runs_path else "runs given in memory"),
        ("run export sha256", (file_digest(runs_path) if runs_path else None) or "-"),
        ("rebuild manifest sha256", file_digest(manifest_path) or "no manifest"),
        ("rebuild manifest inputs digest", str(manifest.get("inputs", "-"))),
    ]
    rows += [(f"version: {k}", str(v)) for k, v in sorted(versions.items()) if v is not None and k != "gtspbench"]
    return rows


def _shown(path: Path, root: Path) -> str:
    try:
        return str(path.resolve().relative_to(root.resolve()))
    except ValueError:
        return path.name


def environments(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per recorded software setting: package versions, the gtspbench commit, thread
    variables, and how many runs recorded it (runs from before the column: "not recorded")."""

    def row(text: object) -> dict[str, str]:
        try:
            env = decoded(text)
        except ValueError:
            env = None
        if not isinstance(env, dict):
            return {"gtspbench": "not recorded"}
        versions, threads = env.get("versions") or {}, env.get("threads") or {}
        out = {k: str(versions.get(k) or "-") for k in ("gtspbench", "python", *PACKAGES)}
        out["threads"] = ", ".join(f"{k}={threads[k]}" for k in THREAD_VARIABLES if threads.get(k)) or "none set"
        return out

    frame = pd.DataFrame([row(t) for t in runs["environment"]]).fillna("-")
    columns = list(frame.columns)
    return frame.groupby(columns).size().rename("runs").reset_index().sort_values(columns, kind="stable")


def machines(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per recorded machine: CPU, cores, host, platform, runs, first and last run."""

    def field(text: object, key: str) -> str:
        try:
            value = decoded(text)
        except ValueError:
            value = None
        return str(value.get(key, "?")) if isinstance(value, dict) else "not recorded"

    frame = pd.DataFrame(
        {k: runs["machine"].map(lambda t, k=k: field(t, k)) for k in ("cpu", "cores", "host", "platform")}
    )
    frame["created_at"] = runs["created_at"]
    out = frame.groupby(["cpu", "cores", "host", "platform"]).agg(
        runs=("created_at", "size"), first_run=("created_at", "min"), last_run=("created_at", "max")
    )
    return out.reset_index().sort_values(["cpu", "host", "platform"], kind="stable")


def _versions(environment: object) -> dict[str, Any]:
    return decoded_mapping(environment).get("versions") or {}


def run_summary(runs: pd.DataFrame) -> list[tuple[str, str]]:
    commits = runs["environment"].dropna().map(lambda e: str(_versions(e).get("gtspbench", "?")))
    return [
        ("runs", str(len(runs))),
        ("families", str(runs["family"].nunique())),
        ("instances", str(runs[["family", "instance"]].drop_duplicates().shape[0])),
        ("solver labels", str(runs["solver"].nunique())),
        ("newest run", str(runs["created_at"].max())),
        ("code commits recorded by runs", str(commits.nunique())),
    ]
