""""Did you mean" hints for names typed by hand (configs, families, solvers): a typo then
costs one glance at the error line, not a look-up in the documentation."""
from __future__ import annotations

import difflib
from typing import Iterable


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'bench'?"`` for the closest of ``choices`` (at most three), or ``""``."""
    close = difflib.get_close_matches(str(word), list(choices), n=3, cutoff=0.6)
    return f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
