"""Every committed artifact regenerated from ``results/runs.csv.gz`` alone: one loop over the
committed studies and the reports each names (:mod:`gtspbench.publish.reports`: the study tables
under ``results/tables/<study>/``, ``results/CLAIMS.md``, the figures as PNG with a JSON sidecar
of the data each plots, the time-to-quality folder, the learning curve), then the generated
sections of the README and docs pages those artifacts fill, and ``results/README.md``, which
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

import posixpath
import re
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from gtspbench.errors import FormatError
from gtspbench.paths import REPO_ROOT, results_dir
from gtspbench.publish import manifest, numeric_diff
from gtspbench.publish.artifacts import Artifact, Built, Inputs
from gtspbench.publish.export import read_export
from gtspbench.publish.reports import build_study
from gtspbench.publish.studies import committed_studies
from gtspbench.store import decoded_mapping


def _literal(text: str) -> Callable[[re.Match[str]], str]:
    """A ``re.sub`` replacement that inserts ``text`` as it is (its backslashes are no escapes)."""
    return lambda _: text


def read_runs(path: Path | None = None) -> pd.DataFrame:
    """The run export as :meth:`gtspbench.store.Store.runs` returns the store, every row
    checked (:func:`gtspbench.publish.export.read_export`: a forged row cannot reach a table).  Its
    ``id`` column is required: the tables order runs by it and name the newest."""
    path = path or results_dir() / "runs.csv.gz"
    runs = read_export(path)
    if "id" not in runs:
        raise FormatError(str(path), 1, "no id column: not a file `gtspbench export` wrote")
    return runs


def build(runs: pd.DataFrame, root: Path = REPO_ROOT) -> Built:
    """Every artifact's content (and, for figures, its drawing) from ``runs``: each report of
    each committed study (:func:`gtspbench.publish.studies.committed_studies`), then the pages
    their sections fill and results/README.md; paths are relative to ``root`` (whose README.md
    and docs pages get the generated sections)."""
    inputs = Inputs(runs, root)
    out = Built()
    for study in committed_studies():
        out.add(build_study(inputs, study))
    out.artifacts += _pages(out, root)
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


def with_manifest(built: Built, root: Path, runs_path: Path, paper: Path | None = None) -> Built:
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


def _pages(out: Built, root: Path) -> list[Artifact]:
    """Each page of ``manifest.PAGES`` that holds generated sections, each section replaced by
    the text of the artifact that fills it (a study's ``sections``: :attr:`Artifact.section`)."""
    made = {a.section: a for a in out.artifacts if a.section is not None}
    arts = []
    for page in manifest.pages(root):
        rel = page.relative_to(root).as_posix()
        text = page.read_text()
        markers = [m for m in made if f"<!-- {m}:start -->" in text]
        if not markers:
            continue
        runs, studies = [], []
        for marker in markers:
            source = made[marker]
            start, end = f"<!-- {marker}:start -->", f"<!-- {marker}:end -->"
            section = f"{start}\n{_relative_links(source.text, rel)}\n{end}"
            text = re.sub(re.escape(start) + ".*?" + re.escape(end), _literal(section), text, flags=re.S)
            runs.append(source.runs)
            studies.append(source.study)
        behind = pd.concat(runs).drop_duplicates("id") if runs else None
        study = ", ".join(dict.fromkeys(studies)) or "-"
        arts.append(Artifact(rel, text, study, "gtspbench rebuild (generated sections)", behind))
    return arts


_LINK = re.compile(r"(\]\()([^)#:\s]+)(\))")  # a Markdown link's target that is a path, not a URL


def _relative_links(text: str, page: str) -> str:
    """A generated text's links (relative to the repository root) made relative to ``page``,
    so that a section spliced into docs/ still finds its figures."""
    folder = posixpath.dirname(page)
    if not folder:
        return text
    return _LINK.sub(lambda m: m.group(1) + posixpath.relpath(m.group(2), folder) + m.group(3), text)


def _newest(runs: pd.DataFrame | None) -> tuple[int, str, str]:
    if runs is None or runs.empty:
        return 0, "-", "-"
    last = runs.sort_values(["created_at", "id"]).iloc[-1]
    commit = (decoded_mapping(last["environment"]).get("versions") or {}).get("gtspbench") or "not recorded"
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


def differences(built: Built, root: Path = REPO_ROOT) -> list[str]:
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


def manifest_is_stale(built: Built, root: Path = REPO_ROOT) -> bool:
    """Whether the committed manifest no longer matches the inputs (the next check is slow)."""
    path = root / manifest.MANIFEST
    text = next((a.text for a in built.artifacts if a.path == manifest.MANIFEST), None)
    return text is not None and (not path.exists() or path.read_text() != text)


def write(built: Built, root: Path = REPO_ROOT, draw: bool = True) -> list[Path]:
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
