"""Comparing a generated text with a committed one, numbers within a stated tolerance.

The full `gtspbench rebuild --check` regenerates every table on the machine it runs on; the same
runs give last-digit differences between CPU models (summation order, SIMD width), e.g.
``32.97866471928799`` on one and ``32.978664719288`` on another.  :func:`first_difference`
splits each line of both texts into numbers and the text between them:

* the text between numbers must be equal (a word, a column, a separator that changed fails);
* two numbers agree when ``|a - b| <= max(REL_TOL * max(|a|, |b|), ABS_TOL)`` (``ABS_TOL``: the
  floor for values that are floating-point noise around zero, e.g. a gap of ``5e-15`` %);
* a rounded number (a Markdown or LaTeX cell such as ``12.34``: both printed with the same
  number of decimals, at least one) may also differ by exactly one unit of its last printed
  digit (``12.34`` / ``12.35``): a value within ``REL_TOL`` of a rounding boundary (``12.345``)
  rounds either way on another CPU.  Every rounded cell has the same value at full precision
  in the table's CSV (or the figure's JSON), which the first rule holds to ``REL_TOL``, so a
  real change cannot hide in that one unit.  Integers (counts, ``30/30``, years) and any larger
  difference (``32.97`` / ``33.01``) fail.

A number is a decimal literal (optional sign, optional fraction, optional exponent) standing
alone: digits inside a word (``n20-m4``, a hex digest, ``0.1.0``) are text and compared exactly.
Line endings are not compared (the texts are read with universal newlines).
"""

from __future__ import annotations

import re
from decimal import Decimal
from itertools import zip_longest

REL_TOL = 1e-9  # relative tolerance between two numbers (CPU last-digit differences: ~1e-15)
ABS_TOL = 1e-12  # absolute floor, for values that are noise around zero
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+(?:\.\d+)?|\.\d+)(?:[eE][-+]?\d+)?(?!\w|\.\d)")


def tokens(line: str) -> list[str]:
    """``line`` as alternating text and number parts: even indices text (maybe empty), odd
    indices numbers."""
    out, at = [], 0
    for m in NUMBER.finditer(line):
        out += [line[at : m.start()], m.group()]
        at = m.end()
    return out + [line[at:]]


def _decimals(number: str) -> int:
    """Printed decimals of a number's mantissa (0: an integer, e.g. ``30`` or ``3e5``)."""
    mantissa = re.split("[eE]", number)[0]
    return len(mantissa.split(".")[1]) if "." in mantissa else 0


def numbers_agree(expected: str, committed: str) -> bool:
    """Whether two printed numbers agree under the module's rule."""
    a, b = Decimal(expected), Decimal(committed)
    if a == b:
        return True
    if abs(float(a) - float(b)) <= max(REL_TOL * max(abs(float(a)), abs(float(b))), ABS_TOL):
        return True
    decimals = _decimals(expected)
    if decimals == 0 or decimals != _decimals(committed):
        return False
    exp_a, exp_b = a.as_tuple().exponent, b.as_tuple().exponent
    assert isinstance(exp_a, int) and isinstance(exp_b, int)  # NaN and infinities have no decimals
    unit = Decimal(1).scaleb(exp_a)  # one unit of the last printed digit
    return unit == Decimal(1).scaleb(exp_b) and abs(a - b) == unit


def first_difference(expected: str, committed: str) -> tuple[int, str, str, int] | None:
    """None when the texts agree; else (line number from 1, the expected part, the committed
    part, how many lines differ).  A part is the first differing number, or the differing text
    between numbers, or the whole line when the lines split differently."""
    first, count = None, 0
    for n, (e, c) in enumerate(zip_longest(expected.splitlines(), committed.splitlines()), 1):
        if e == c:
            continue
        part = _line_difference(e, c)
        if part is None:
            continue
        count += 1
        if first is None:
            first = (n, *part)
    return None if first is None else (*first, count)


def _line_difference(expected: str | None, committed: str | None) -> tuple[str, str] | None:
    if expected is None or committed is None:
        return (
            expected if expected is not None else "(end of file)",
            committed if committed is not None else "(end of file)",
        )
    te, tc = tokens(expected), tokens(committed)
    if len(te) != len(tc):
        return expected, committed
    for i, (e, c) in enumerate(zip(te, tc)):
        if e != c and (i % 2 == 0 or not numbers_agree(e, c)):
            return e, c
    return None


def describe(path: str, expected: str, committed: str) -> str | None:
    """A problem line for ``path`` (its rebuild's text ``expected``, the committed file's text
    ``committed``), or None when they agree within the tolerance."""
    diff = first_difference(expected, committed)
    if diff is None:
        return None
    line, e, c, count = diff
    more = f"; {count - 1} more line{'s differ' if count > 2 else ' differs'}" if count > 1 else ""
    return f"{path}: differs from its rebuild (line {line}: expected {_short(e)}, committed {_short(c)}{more})"


def _short(part: str, width: int = 60) -> str:
    part = part.strip() or part
    return repr(part if len(part) <= width else part[: width - 3] + "...")
