"""What a report makes: :class:`Artifact` (a file's text, or a figure's JSON sidecar from which
its PNG is drawn) and :class:`Built` (a report's artifacts, with what it could not build here),
and :class:`Inputs`, what every report is built from (every run, their references, the tree).

A report (:mod:`gtspbench.publish.reports`) is ``build(inputs, study) -> Built``; `gtspbench
rebuild` collects every committed study's reports and writes or checks them in place, the
single-report commands write one study's into a folder of their own (:func:`write_into`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from gtspbench.analysis.references import references, with_gaps
from gtspbench.analysis.tables import GAP_REFERENCE
from gtspbench.paths import REPO_ROOT

if TYPE_CHECKING:
    from gtspbench.publish.figures import Figure
    from gtspbench.publish.studies import Study


@dataclass
class Artifact:
    path: str  # relative to the repository root
    text: str
    study: str
    command: str
    runs: pd.DataFrame | None = None  # the runs behind it (None: none, e.g. generator figures)
    figure: Figure | None = None  # a figure's sidecar: the PNG is drawn from this
    section: str | None = None  # the marker of the generated page section it fills (Study.sections)

    @property
    def png(self) -> str:
        """A figure's PNG: the sidecar's path with the suffix .png."""
        return str(Path(self.path).with_suffix(".png"))


@dataclass
class Built:
    artifacts: list[Artifact] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)  # what could not be built here, and why
    kept: list[str] = field(default_factory=list)  # folders not built here: left as committed

    def add(self, other: Built) -> None:
        self.artifacts += other.artifacts
        self.skipped += other.skipped
        self.kept += other.kept


@dataclass
class Inputs:
    """Every run (each checked), their references and gaps computed once for all reports, and
    the tree whose files some reports read (training logs, the README)."""

    runs: pd.DataFrame
    root: Path = REPO_ROOT
    gap: str = GAP_REFERENCE  # the tables' gap: to the reference, or the paper's
    references: pd.DataFrame = field(init=False)
    gapped: pd.DataFrame = field(init=False)
    _chosen: dict[Path, pd.DataFrame] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        self.references = references(self.runs)
        self.gapped = with_gaps(self.runs, self.references)

    def chosen(self, study: Study) -> pd.DataFrame:
        """The study's current runs with gaps (:meth:`Study.select`), selected once."""
        if study.path not in self._chosen:
            self._chosen[study.path] = study.select(self.gapped)
        return self._chosen[study.path]


def write_into(built: Built, folder: Path) -> list[Path]:
    """Write each artifact into ``folder`` under its file name, drawing each figure's PNG
    beside its sidecar; returns the files written (a command's output outside the tree)."""
    folder.mkdir(parents=True, exist_ok=True)
    files = []
    for a in built.artifacts:
        path = folder / Path(a.path).name
        path.write_text(a.text)
        files.append(path)
        if a.figure is not None:
            files.append(a.figure.draw(path.with_suffix(".png")))
    return files
