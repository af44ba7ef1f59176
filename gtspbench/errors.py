"""Errors a user can act on: each renders as one line that names where the problem is."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def one_line(text: str) -> str:
    """``text`` with each non-printable character (newline, ``\\r``, escape, U+2028...) written
    as its Python escape, so that a file name cannot break a one-line message."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'bench'?"`` for the closest of ``choices`` (at most three), or ``""``."""
    close = difflib.get_close_matches(str(word), list(choices), n=3, cutoff=0.6)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""


class GtspbenchError(Exception):
    """Base class: the CLI prints these as one line and exits with status 2."""

    def __str__(self) -> str:
        return one_line(super().__str__())


class FormatError(GtspbenchError):
    """Malformed input file: names the file, the line and what was expected."""

    def __init__(self, path: str, line: int | None, problem: str):
        self.path, self.line, self.problem = str(path), line, problem
        where = f"{self.path}:{line}" if line is not None else self.path
        super().__init__(f"{where}: {problem}")


class InvalidInstanceError(GtspbenchError):
    """An instance violates the model (empty cluster, vertex in two clusters, bad costs)."""


class InvalidTourError(GtspbenchError):
    """A tour is not a closed tour with exactly one vertex of each cluster."""


class ConfigError(GtspbenchError):
    """A sweep configuration or CLI argument that cannot be honoured."""


class MissingDependencyError(ConfigError):
    """A solver's optional library is not installed; the message names the extra."""

    def __init__(self, solver: str, module: str, extra: str | None):
        self.solver, self.module, self.extra = solver, module, extra
        hint = f"pip install 'gtspbench[{extra}]'" if extra else f"install {module}"
        super().__init__(f"solver {solver!r} is missing {module}: {hint}")


class UnavailableError(ConfigError):
    """A solver that cannot run on this machine (its external program is absent): a study
    config skips its row with a notice; a single solve fails with this message."""
