"""TSPLIB's number grammar and character rules (gtspbench.instances.tsplib_text): what Python's float()
and int() would accept beyond them is refused, and every number in the grammar reads as
float() reads it."""

import sys
import unicodedata

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gtspbench.instances.tsplib_text import first_forbidden, is_integer, is_real, is_real_line

PYTHON_ONLY = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "1_000",
    "1e1_0",
    "0x10",
    "0b1",
    "0o7",
    "\u0664",
    "\uff11\uff12",
    "\u0661.5",
    "1\u00a0",
    " 1",
    "1 ",
    "١٢٣",
    "²",
    "1j",
    "",
    "+",
    "-",
    ".",
    "e5",
    "1e",
    "1e+",
    "--1",
    "+-1",
    "1..2",
    "1.2.3",
    "1,5",
]


@pytest.mark.parametrize("token", PYTHON_ONLY)
def test_what_only_python_accepts_is_not_a_real(token):
    assert not is_real(token) and not is_integer(token)


@pytest.mark.parametrize(
    "token", ["0", "-0", "+7", "12", "1.5", "-1.5", ".5", "5.", "1e5", "1E-05", "-2.5e+10", "007", "1.7e308", "1e999"]
)
def test_reals_in_the_grammar(token):
    assert is_real(token)


@pytest.mark.parametrize(
    "token, expected",
    [
        ("0", True),
        ("-1", True),
        ("+12", True),
        ("1" * 19, True),
        ("1" * 20, False),
        ("1.0", False),
        ("1e3", False),
        ("١", False),
    ],
)
def test_integers(token, expected):
    assert is_integer(token) is expected


@settings(max_examples=500, derandomize=True, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
def test_every_finite_float_written_by_repr_is_in_the_grammar_and_reads_back(x):
    assert is_real(repr(x)) and float(repr(x)) == x


@settings(max_examples=1000, derandomize=True, deadline=None)
@given(st.text(alphabet=st.characters(), max_size=8) | st.text(alphabet="0123456789+-.eE_x ", max_size=8))
def test_the_grammar_takes_only_ascii_digits_signs_points_and_exponents(token):
    if is_real(token):
        assert set(token) <= set("0123456789+-.eE")
        float(token)  # and float() reads it
    if is_integer(token):
        assert set(token) <= set("0123456789+-") and int(token) == float(token)


@settings(max_examples=300, derandomize=True, deadline=None)
@given(
    st.lists(st.floats(allow_nan=False, allow_infinity=False).map(repr), min_size=1, max_size=20),
    st.sampled_from([" ", "\t", "  ", " \t "]),
)
def test_a_line_of_reals(words, sep):
    line = sep.join(words)
    assert is_real_line(line)
    assert not is_real_line(line + sep + "nan") and not is_real_line(line + "\u00a01")


def test_only_space_tab_and_newline_separate():
    """Every character Python's str.split() or splitlines() would take as a separator, other
    than space, tab and \\n, and every other control character, is refused."""
    allowed = {" ", "\t", "\n"}
    for code in range(sys.maxunicode + 1):
        char = chr(code)
        if char in allowed:
            assert first_forbidden(f"a{char}b") is None
        elif char.isspace() or unicodedata.category(char) == "Cc" or len(f"a{char}b".splitlines()) > 1:
            found = first_forbidden(f"NAME : x\nab{char}")
            assert found is not None and found[0] == 2, hex(code)


def test_a_forbidden_character_is_named_by_line_and_code():
    assert first_forbidden("a\nb\nc\rd") == (3, "a carriage return (\\r): only \\n may end a line")
    line, what = first_forbidden("x\n\x1b")
    assert line == 2 and "U+001B" in what and "\x1b" not in what
