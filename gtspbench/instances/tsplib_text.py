"""The characters and numbers a TSPLIB file may hold, checked before Python converts anything.

Python's ``float()`` and ``int()`` accept far more than TSPLIB's C grammar: ``nan``, ``inf``,
``1_000``, Unicode digits (``'\\u0661'``), surrounding Unicode spaces; ``str.splitlines()``
breaks lines at ``\\r``, ``\\x1c`` and ``\\u2028``.  A file is therefore checked here first:
``\\n`` is the only line break, spaces and tabs the only separators, and a number is ASCII
digits with an optional sign, fraction and exponent.  Only then do ``float()``/``int()`` run.
"""

from __future__ import annotations

import re

_INTEGER = r"[+-]?[0-9]+"
_REAL = r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_INTEGER_RE = re.compile(_INTEGER)
_REAL_RE = re.compile(_REAL)
_REAL_LINE_RE = re.compile(rf"{_REAL}(?:[ \t]+{_REAL})*")
MAX_INTEGER_CHARS = 19  # a sign and 18 digits: int64 holds it, and int() stays cheap

# every character that Python's str.split()/splitlines() treat as a separator or line break,
# other than space, tab and \n, and every other control character
_FORBIDDEN = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\xa0\u1680\u2000-\u200a\u2028\u2029\u202f\u205f\u3000\ufeff]")
_LINE_BREAKS = {
    "\r": "a carriage return (\\r)",
    "\x0b": "a vertical tab (\\v)",
    "\x0c": "a form feed (\\f)",
    "\x1c": "a file separator (U+001C)",
    "\x1d": "a group separator (U+001D)",
    "\x1e": "a record separator (U+001E)",
    "\x85": "a next-line character (U+0085)",
    "\u2028": "a line separator (U+2028)",
    "\u2029": "a paragraph separator (U+2029)",
}


def is_integer(token: str) -> bool:
    """An optional sign and ASCII digits, :data:`MAX_INTEGER_CHARS` characters at most."""
    return len(token) <= MAX_INTEGER_CHARS and _INTEGER_RE.fullmatch(token) is not None


def is_real(token: str) -> bool:
    """TSPLIB's real number: ``[+-]digits[.digits][(e|E)[+-]digits]``, ASCII only."""
    return _REAL_RE.fullmatch(token) is not None


def is_real_line(line: str) -> bool:
    """A stripped line of reals separated by spaces or tabs (one regex call for a whole row)."""
    return _REAL_LINE_RE.fullmatch(line) is not None


def first_forbidden(text: str) -> tuple[int, str] | None:
    """(line number, what) of the first character a TSPLIB file may not hold, or None."""
    found = _FORBIDDEN.search(text)
    if found is None:
        return None
    char = found.group()
    line = text.count("\n", 0, found.start()) + 1
    if char in _LINE_BREAKS:
        return line, f"{_LINE_BREAKS[char]}: only \\n may end a line"
    return line, (
        f"character U+{ord(char):04X} is not allowed (words are separated by spaces or tabs, lines end with \\n)"
    )
