"""The embedded studies with a one-line description each (`gtspbench configs`): the line is
the opening of the config's own leading comment, so the list never drifts from the files."""

from __future__ import annotations

import re
from pathlib import Path

from gtspbench.run.config import CONFIGS_DIR, embedded_names

_DETAILS = re.compile(r"(?<=\S)(:|\.)\s")  # where a comment's first phrase ends
MAX_WIDTH = 100


def summary(path: Path) -> str:
    """The first phrase of the comment that opens ``path`` (up to its first ': ' or '. ')."""
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    text = " ".join(lines).strip()
    found = _DETAILS.search(text)
    text = text[: found.start()] if found else text.rstrip(".")
    return text if len(text) <= MAX_WIDTH else text[: MAX_WIDTH - 3].rstrip() + "..."


def catalog() -> list[tuple[str, str]]:
    """(name, description) of every embedded config, by name."""
    return [(name, summary(CONFIGS_DIR / f"{name}.yaml")) for name in embedded_names()]
