"""The reports a study names (its config's ``reports``), each a registered builder
``build(inputs, study) -> Built`` (:mod:`gtspbench.publish.artifacts`): the study's tables,
CLAIMS.md, the figures with their JSON sidecars, the time-to-quality folder, and the artifacts
of installed packages (entry point group :data:`ARTIFACT_GROUP`, such as mmfl's learning
curve, so the core never imports a solver).

:func:`build_study` is the one loop: `gtspbench rebuild` runs it over every committed study,
`report`, `claims`, `figures` and `time-to-quality` over one study and the reports they write.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from gtspbench.analysis.tables import GAP_REFERENCE
from gtspbench.errors import ConfigError, FormatError
from gtspbench.paper.layout import table_files
from gtspbench.publish import figures
from gtspbench.publish.artifacts import Artifact, Built, Inputs, write_into
from gtspbench.publish.manifest import time_to_quality_dir
from gtspbench.publish.studies import Study

ARTIFACT_GROUP = "gtspbench.artifacts"
FIGURES_DIR = "results/figures"


@dataclass(frozen=True)
class Report:
    build: Callable[[Inputs, Study], Built]
    command: str  # the gtspbench command that writes this report alone


def _tables(inputs: Inputs, study: Study) -> Built:
    chosen = inputs.chosen(study)
    files = table_files(chosen, inputs.references, study.tables, inputs.gap)
    command, folder = f"gtspbench report --config {study.name}", f"results/tables/{study.name}"
    return Built([Artifact(f"{folder}/{f}", text, study.name, command, chosen) for f, text in files.items()])


def _claims(inputs: Inputs, study: Study) -> Built:
    from gtspbench.paper.cells import PAPER_SOURCE
    from gtspbench.paper.claims import claims_text

    if not PAPER_SOURCE.exists():
        return Built(skipped=[f"results/CLAIMS.md: the paper's source {PAPER_SOURCE} is not here"])
    chosen = inputs.chosen(study)
    text = claims_text(inputs.runs, chosen)
    return Built([Artifact("results/CLAIMS.md", text, study.name, f"gtspbench claims --config {study.name}", chosen)])


def _figures(figs: list[figures.Figure], study: str, runs: pd.DataFrame | None, folder: str = FIGURES_DIR) -> Built:
    command = "gtspbench figures"
    return Built([Artifact(f"{folder}/{f.name}.json", f.sidecar(), study, command, runs, f) for f in figs])


def _family_figures(inputs: Inputs, study: Study) -> Built:
    """Drawn from the generators' committed datasets, not from runs."""
    return _figures(figures.family_figures(), "generators", None)


def _route_maps(inputs: Inputs, study: Study) -> Built:
    return _figures(figures.route_maps(inputs.chosen(study)), study.name, inputs.chosen(study))


def _performance_profile(inputs: Inputs, study: Study) -> Built:
    return _figures(figures.performance_profile(inputs.chosen(study)), study.name, inputs.chosen(study))


def _gap_vs_n(inputs: Inputs, study: Study) -> Built:
    return _figures(figures.gap_vs_n(inputs.chosen(study)), study.name, inputs.chosen(study))


def _gap_distributions(inputs: Inputs, study: Study) -> Built:
    return _figures(figures.gap_distributions(inputs.chosen(study)), study.name, inputs.chosen(study))


def _gap_vs_time(inputs: Inputs, study: Study) -> Built:
    return _figures(figures.gap_vs_time(inputs.chosen(study)), study.name, inputs.chosen(study))


def _time_to_quality(inputs: Inputs, study: Study) -> Built:
    """results/time-to-quality/ (another study's: a folder of its own in it): its tables,
    answer and figures (its own report module).  Its
    sweep is resolved here: a study that selects GTSPLIB files by their headers cannot be
    built without the files, and its folder is left as committed."""
    from gtspbench.instances.collections import GTSPLIB
    from gtspbench.paths import gtsplib_dir
    from gtspbench.publish.time_to_quality import report, study_runs
    from gtspbench.run.config import build_config, load_yaml

    folder = time_to_quality_dir(study.name)
    if GTSPLIB in (study.families or ()) and not gtsplib_dir().is_dir():
        return Built(
            skipped=[
                f"{folder}/: its study selects GTSPLIB files, and {gtsplib_dir()} is not here (set GTSPBENCH_GTSPLIB)"
            ],
            kept=[folder],
        )
    sweep = build_config(load_yaml(study.path)).sweep
    behind = study_runs(inputs.runs, sweep)
    texts, figs = report(inputs.runs, sweep, folder)
    command = f"gtspbench time-to-quality --config {study.name}"
    built = Built([Artifact(f"{folder}/{n}", t, study.name, command, behind) for n, t in texts.items()])
    built.artifacts += [Artifact(f"{folder}/{f.name}.json", f.sidecar(), study.name, command, behind, f) for f in figs]
    return built


REPORTS = {
    "tables": Report(_tables, "report"),
    "claims": Report(_claims, "claims"),
    "family-figures": Report(_family_figures, "figures"),
    "route-maps": Report(_route_maps, "figures"),
    "performance-profile": Report(_performance_profile, "figures"),
    "gap-vs-n": Report(_gap_vs_n, "figures"),
    "gap-distributions": Report(_gap_distributions, "figures"),
    "gap-vs-time": Report(_gap_vs_time, "figures"),
    "time-to-quality": Report(_time_to_quality, "time-to-quality"),
}


def _plugin(entry: importlib.metadata.EntryPoint) -> Report:
    """An installed package's report: a function ``(root) -> (artifacts, notes)`` writing under
    results/<its name>/; one that cannot be loaded here (its extra is not installed) leaves
    that folder as committed."""

    def build(inputs: Inputs, study: Study) -> Built:
        folder = f"results/{entry.name}"
        try:
            builder = entry.load()
        except ImportError as exc:
            return Built(skipped=[f"{folder}/: built by {entry.value}, which needs {exc.name} here"], kept=[folder])
        except AttributeError:  # the package is here but its entry point names nothing it defines
            raise ConfigError(
                f"report {entry.name!r}: the entry point {entry.value} (group {ARTIFACT_GROUP}) names no "
                "function its module defines"
            ) from None
        arts, notes = builder(inputs.root)
        return Built(list(arts), list(notes))

    return Report(build, "rebuild")


def _plugins() -> dict[str, Report]:
    return {e.name: _plugin(e) for e in importlib.metadata.entry_points(group=ARTIFACT_GROUP)}


def _unknown(name: str, path: str, line: int | None) -> FormatError:
    known = ", ".join(sorted([*REPORTS, *_plugins()]))
    return FormatError(path, line, f"unknown report {name!r}; known: {known}")


def check_reports(data: dict[str, Any]) -> None:
    """A config's ``reports`` (read by :func:`~gtspbench.run.config.load_yaml`) names known
    reports: checked by ``run`` before any solve, as the tables are."""
    for name in data.get("reports", []):
        if name not in REPORTS and name not in _plugins():
            raise _unknown(name, data["__path__"], data["__lines__"].get("reports"))


def report(name: str, study: Study) -> Report:
    """The report ``name`` that ``study`` names; an unknown name is an error at its config's line."""
    found = REPORTS.get(name) or _plugins().get(name)
    if found is None:
        raise _unknown(name, str(study.path), study.reports_line)
    return found


def build_study(inputs: Inputs, study: Study, names: Sequence[str] | None = None) -> Built:
    """The artifacts of the reports ``names`` (default: those the study names); those that
    fill a generated page section marked so (the study's ``sections``)."""
    built = Built()
    for name in study.reports if names is None else names:
        built.add(report(name, study).build(inputs, study))
    for marker, file in study.sections:
        for a in built.artifacts:
            if Path(a.path).name == file:
                a.section = marker
    return built


def reports_of(study: Study, command: str) -> list[str]:
    """The reports of ``study`` that the command ``command`` writes (``figures``: its figures)."""
    return [name for name in study.reports if report(name, study).command == command]


def write_report(runs: pd.DataFrame, out_dir: Path, study: Study | None = None, gap: str = GAP_REFERENCE) -> list[Path]:
    """Write the study's tables (every table with data of every row, without a study) into
    ``out_dir``, as `gtspbench report` does."""
    built = build_study(Inputs(runs, gap=gap), study or Study.every_row(), ["tables"])
    return write_into(built, out_dir)
