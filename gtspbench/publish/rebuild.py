"""Every committed artifact regenerated from ``results/runs.csv.gz`` alone: the study tables
(``results/tables/<study>/``), ``results/CLAIMS.md``, the README's generated sections, the
figures (PNG, with a JSON sidecar of the data each plots) and ``results/README.md``, which
lists each artifact with the study and command that wrote it, the runs behind it, and the
newest of those runs (its date and the code commit it recorded).

`gtspbench rebuild --check` regenerates everything but the PNGs in memory and names each file
that differs from the committed one (figures are compared through their sidecars, not pixels),
and each file in a generated folder that nothing generates.  Numbers are compared within a
relative tolerance, so last-digit differences between CPU models pass while a changed value
fails (:mod:`gtspbench.publish.numeric_diff` states the rule).  ``results/mmfl/``: the learning curve is
rebuilt from the committed training logs and certified optima; the optima and the training
cost are recorded outputs of their own commands (``manifest.RECORDED``), whose digests the
manifest keeps, so the check fails when one changes while its inputs did not.  When no input
changed since the last rebuild (:mod:`gtspbench.publish.manifest`), it checks the committed files
against their recorded digests instead, in about a second.  Nothing here reads the clock or
the working tree's commit, so the check passes until the runs or the code change.
"""

from __future__ import annotations

import importlib.metadata
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from gtspbench.analysis.references import references, with_gaps
from gtspbench.errors import FormatError
from gtspbench.paper.layout import table_files
from gtspbench.paths import REPO_ROOT, results_dir
from gtspbench.publish import figures, manifest, numeric_diff
from gtspbench.publish.export import read_export
from gtspbench.publish.studies import COMMITTED, load_study

README_SECTIONS = {
    "table1": "results/tables/bench/table1_scale.md",  # marker -> generated file
    "gtsplib": "results/tables/gtsplib/summary.md",
    "time-to-quality": f"{manifest.TIME_TO_QUALITY_DIR}/readme.md",
}
TIME_TO_QUALITY_STUDY = "time-to-quality"
CLAIMS_STUDY = "bench"
ROUTES_STUDY = "bench"
ANYTIME_STUDY = "anytime"
ARTIFACT_GROUP = "gtspbench.artifacts"


@dataclass
class Artifact:
    path: str  # relative to the repository root
    text: str
    study: str
    command: str
    runs: pd.DataFrame | None = None  # the runs behind it (None: none, e.g. generator figures)
    figure: figures.Figure | None = None  # a figure's sidecar: the PNG is drawn from this

    @property
    def png(self) -> str:
        """A figure's PNG: the sidecar's path with the suffix .png."""
        return str(Path(self.path).with_suffix(".png"))


@dataclass
class Rebuild:
    artifacts: list[Artifact] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)  # what could not be built here, and why
    kept: list[str] = field(default_factory=list)  # folders not built here: left as committed


def read_runs(path: Path | None = None) -> pd.DataFrame:
    """The run export as :meth:`gtspbench.store.Store.runs` returns the store, every row
    checked (:func:`gtspbench.publish.export.read_export`: a forged row cannot reach a table).  Its
    ``id`` column is required: the tables order runs by it and name the newest."""
    path = path or results_dir() / "runs.csv.gz"
    runs = read_export(path)
    if "id" not in runs:
        raise FormatError(str(path), 1, "no id column: not a file `gtspbench export` wrote")
    return runs


def build(runs: pd.DataFrame, root: Path = REPO_ROOT) -> Rebuild:
    """Every artifact's content (and, for figures, its drawing) from ``runs``; paths are
    relative to ``root`` (whose README.md gets the generated sections)."""
    out = Rebuild()
    refs = references(runs)
    gapped = with_gaps(runs, refs)
    chosen = {}
    for name in COMMITTED:
        study = load_study(name)
        sel = study.select(gapped)  # as studies.study_runs, with the references computed once
        chosen[name] = sel
        for fname, text in table_files(sel, refs, study.tables).items():
            out.artifacts.append(
                Artifact(f"results/tables/{name}/{fname}", text, name, f"gtspbench report --config {name}", sel)
            )
    out.artifacts += _claims(runs, chosen[CLAIMS_STUDY], out)
    out.artifacts += _time_to_quality(runs, out)
    out.artifacts += _plugin_artifacts(out, root)
    out.artifacts += _readme(out, root)
    figs = (
        [(f, "generators") for f in figures.family_figures()]
        + [(f, ROUTES_STUDY) for f in figures.route_maps(chosen[ROUTES_STUDY])]
        + [(f, ROUTES_STUDY) for f in figures.performance_profile(chosen[ROUTES_STUDY])]
        + [(f, ANYTIME_STUDY) for f in figures.gap_vs_time(chosen[ANYTIME_STUDY])]
    )
    for fig, study in figs:
        behind = None if study == "generators" else chosen[study]
        out.artifacts.append(
            Artifact(f"results/figures/{fig.name}.json", fig.sidecar(), study, "gtspbench figures", behind, fig)
        )
    out.artifacts.append(
        Artifact(
            "results/README.md",
            provenance(out.artifacts, runs, manifest.recorded_files(root)),
            "all",
            "gtspbench rebuild",
            runs,
        )
    )
    return out


def with_manifest(built: Rebuild, root: Path, runs_path: Path, paper: Path | None = None) -> Rebuild:
    """``built`` plus results/rebuild-manifest.json (the quick check's record)."""
    from gtspbench.paper.cells import PAPER_SOURCE

    if built.kept:  # a partial build: no manifest, so the next check rebuilds in full
        return built
    texts = {a.path: a.text for a in built.artifacts}
    pngs = [a.png for a in built.artifacts if a.figure is not None]
    text = manifest.manifest_text(
        manifest.inputs_digest(root, runs_path, paper or PAPER_SOURCE), texts, pngs, manifest.recorded_digests(root)
    )
    built.artifacts.append(Artifact(manifest.MANIFEST, text, "all", "gtspbench rebuild"))
    return built


def _claims(runs: pd.DataFrame, chosen: pd.DataFrame, out: Rebuild) -> list[Artifact]:
    from gtspbench.paper.cells import PAPER_SOURCE
    from gtspbench.paper.claims import claims_text

    if not PAPER_SOURCE.exists():
        out.skipped.append(f"results/CLAIMS.md: the paper's source {PAPER_SOURCE} is not here")
        return []
    return [
        Artifact(
            "results/CLAIMS.md",
            claims_text(runs, chosen),
            CLAIMS_STUDY,
            f"gtspbench claims --config {CLAIMS_STUDY}",
            chosen,
        )
    ]


def _time_to_quality(runs: pd.DataFrame, out: Rebuild) -> list[Artifact]:
    """results/time-to-quality/: its tables, answer and figures (its own report module).  The
    study's instance list includes GTSPLIB files chosen by their headers: without the files
    the folder cannot be rebuilt, and is left as committed."""
    from gtspbench.paths import gtsplib_dir
    from gtspbench.publish.studies import config_path
    from gtspbench.publish.time_to_quality import report, study_runs
    from gtspbench.run.config import build_config, load_yaml

    if not gtsplib_dir().is_dir():
        out.skipped.append(
            f"{manifest.TIME_TO_QUALITY_DIR}/: its study selects GTSPLIB files, and "
            f"{gtsplib_dir()} is not here (set GTSPBENCH_GTSPLIB)"
        )
        out.kept.append(manifest.TIME_TO_QUALITY_DIR)
        return []
    sweep = build_config(load_yaml(config_path(TIME_TO_QUALITY_STUDY))).sweep
    behind = study_runs(runs, sweep)
    texts, figs = report(runs, sweep)
    command = f"gtspbench time-to-quality --config {TIME_TO_QUALITY_STUDY}"
    arts = [
        Artifact(f"{manifest.TIME_TO_QUALITY_DIR}/{name}", text, TIME_TO_QUALITY_STUDY, command, behind)
        for name, text in texts.items()
    ]
    arts += [
        Artifact(
            f"{manifest.TIME_TO_QUALITY_DIR}/{fig.name}.json",
            fig.sidecar(),
            TIME_TO_QUALITY_STUDY,
            command,
            behind,
            fig,
        )
        for fig in figs
    ]
    return arts


def _plugin_artifacts(out: Rebuild, root: Path) -> list[Artifact]:
    """Artifacts that installed packages build (entry point group :data:`ARTIFACT_GROUP`: a
    name X and a function ``(root) -> (artifacts, notes)`` writing under results/X/, such as
    mmfl's learning curve), so the core never imports a solver.  A builder that cannot be
    loaded here (its extra is not installed) leaves its folder as committed."""
    arts: list[Artifact] = []
    for entry in sorted(importlib.metadata.entry_points(group=ARTIFACT_GROUP), key=lambda e: e.name):
        folder = f"results/{entry.name}"
        try:
            builder = entry.load()
        except ImportError as exc:
            out.skipped.append(f"{folder}/: built by {entry.value}, which needs {exc.name} here")
            out.kept.append(folder)
            continue
        built, notes = builder(root)
        arts += built
        out.skipped += notes
    return arts


def _readme(out: Rebuild, root: Path) -> list[Artifact]:
    """README.md with each generated section replaced by its source artifact's text."""
    readme = root / "README.md"
    text = readme.read_text()
    made = {a.path: a for a in out.artifacts}
    runs, studies = [], []
    for marker, source in README_SECTIONS.items():
        start, end = f"<!-- {marker}:start -->", f"<!-- {marker}:end -->"
        if source not in made or start not in text:
            continue
        section = f"{start}\n{made[source].text}\n{end}"
        text = re.sub(re.escape(start) + ".*?" + re.escape(end), lambda _, s=section: s, text, flags=re.S)
        runs.append(made[source].runs)
        studies.append(made[source].study)
    behind = pd.concat(runs).drop_duplicates("id") if runs else None
    return [
        Artifact(
            "README.md",
            text,
            ", ".join(dict.fromkeys(studies)) or "-",
            "gtspbench rebuild (generated sections)",
            behind,
        )
    ]


def _newest(runs: pd.DataFrame | None) -> tuple[int, str, str]:
    if runs is None or runs.empty:
        return 0, "-", "-"
    last = runs.sort_values(["created_at", "id"]).iloc[-1]
    env = json.loads(last["environment"]) if isinstance(last["environment"], str) else {}
    commit = (env.get("versions") or {}).get("gtspbench") or "not recorded"
    return len(runs), str(last["created_at"]), commit


def provenance(
    artifacts: list[Artifact], runs: pd.DataFrame, recorded: dict[str, tuple[str, tuple[str, ...]]] | None = None
) -> str:
    """results/README.md: each artifact, who wrote it, from how many runs, how recent; then the
    recorded outputs (``manifest.recorded_files``: path -> (command, its inputs))."""
    lines = [
        "# Provenance of the committed results",
        "",
        "Generated by `gtspbench rebuild` from `results/runs.csv.gz` "
        f"({len(runs)} runs); `gtspbench rebuild --check` fails when a file below differs "
        "from what the runs give. Nothing in `results/` is edited by hand.",
        "",
        "Newest run: the most recent run behind the artifact (`created_at`) and the "
        "gtspbench commit that run recorded. Figures: the PNG is drawn from the data in "
        "its `.json` sidecar, which the check compares.",
        "",
        "| artifact | study | command | runs | newest run | its commit |",
        "|---|---|---|---|---|---|",
    ]
    for a in sorted(artifacts, key=lambda a: a.path):
        n, date, commit = _newest(a.runs)
        path = a.path if a.figure is None else f"{a.png} (+ {Path(a.path).suffix})"
        lines.append(f"| `{path}` | {a.study} | `{a.command}` | {n} | {date} | {commit} |")
    if recorded:
        lines += [
            "",
            "## Recorded outputs (not rebuilt)",
            "",
            "Written by their own command from inputs other than the runs (an exact solver's "
            "certificates, FLOP counts); the check cannot recompute them in reasonable time. "
            "`results/rebuild-manifest.json` keeps each file's digest and the digest of its "
            "inputs: `gtspbench rebuild --check` fails when a file changes while its inputs "
            "did not (rerun its command, then `gtspbench rebuild`).",
            "",
            "| file | command | its inputs |",
            "|---|---|---|",
        ]
        for rel, (command, inputs) in sorted(recorded.items()):
            lines.append(f"| `{rel}` | `{command}` | {', '.join(f'`{i}`' for i in inputs)} |")
    return "\n".join(lines) + "\n"


def differences(built: Rebuild, root: Path = REPO_ROOT) -> list[str]:
    """One line per committed file that differs from its rebuild (numbers within the tolerance
    of :mod:`gtspbench.publish.numeric_diff`; the line names the first differing line and the two
    values), is missing, or is in a generated folder without being generated, and per recorded
    output changed without its inputs (the manifest aside: :func:`manifest_is_stale`)."""
    problems = []
    expected = set()
    for a in built.artifacts:
        expected.add(a.path)
        if a.path == manifest.MANIFEST:  # a cache of this check, not a result: never a problem
            continue
        if a.figure is not None:
            expected.add(a.png)
            if not (root / a.png).exists():
                problems.append(f"{a.png}: missing")
        path = root / a.path
        if not path.exists():
            problems.append(f"{a.path}: missing")
        elif (committed := path.read_text()) != a.text and (
            problem := numeric_diff.describe(a.path, a.text, committed)
        ) is not None:
            problems.append(problem)
    expected |= set(manifest.recorded_files(root))
    return problems + manifest.recorded_problems(root) + manifest.stale_files(root, expected, built.kept)


def manifest_is_stale(built: Rebuild, root: Path = REPO_ROOT) -> bool:
    """Whether the committed manifest no longer matches the inputs (the next check is slow)."""
    path = root / manifest.MANIFEST
    text = next((a.text for a in built.artifacts if a.path == manifest.MANIFEST), None)
    return text is not None and (not path.exists() or path.read_text() != text)


def write(built: Rebuild, root: Path = REPO_ROOT, draw: bool = True) -> list[Path]:
    """Write every artifact that changed, draw each figure whose data changed or whose PNG is
    missing (none if ``draw`` is False), and remove the stale files of the generated folders;
    returns the files written."""
    written = []
    expected = set()
    for a in built.artifacts:
        path = root / a.path
        unchanged = path.exists() and path.read_text() == a.text
        expected.add(a.path)
        if not unchanged:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(a.text)
            written.append(path)
        if a.figure is not None:
            png = root / a.png
            expected.add(a.png)
            if draw and not (unchanged and png.exists()):  # a figure is redrawn when its data changes
                written.append(a.figure.draw(png))
    expected |= set(manifest.recorded_files(root))
    for rel in manifest.ungenerated_files(root, expected, built.kept):
        (root / rel).unlink()
    return written
