"""Read and write GTSPLIB files (TSPLIB plus ``GTSP_SETS`` and ``GTSP_SET_SECTION``).

The reader accepts the header spellings found in the wild (``KEY : V``, ``KEY: V``,
``KEY  V``), every EDGE_WEIGHT_FORMAT of TSPLIB, and ``EXACT_2D`` coordinates.  It is strict
about everything else, because nothing read from a file is trusted: ``\\n`` is the only line
break and numbers follow TSPLIB's grammar (:mod:`gtspbench.instances.tsplib_text`), keywords come once
and before the data, each section once, sizes are checked against memory before anything is
allocated (:mod:`gtspbench.instances.input_limits`), and costs must keep every tour's cost finite
(:data:`gtspbench.instance.MAX_TOUR_COST`).  Every error names the file, the line and what was
expected, and never quotes the file's text (a file may be a link to one that is private).
The writer writes costs as a FULL_MATRIX (or coordinates at full precision), so write-then-read
gives the same instance.
"""

from __future__ import annotations

import itertools
import re
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gtspbench.errors import FormatError, InvalidInstanceError
from gtspbench.instance import MAX_COORDINATE, MAX_TOUR_COST, Instance
from gtspbench.instances.distances import COORDINATE_TYPES, cost_matrix
from gtspbench.instances.input_limits import COST_MATRIX_COPIES, matrix_memory, read_instance_bytes, require_memory
from gtspbench.instances.tsplib_text import first_forbidden, is_integer, is_real, is_real_line

# KEY, then a colon or blanks (or the end), then the value; linear in the line's length (the
# lines are stripped, so nothing trails the value)
_HEADER = re.compile(r"([A-Za-z_]+)(?:[ \t]*:|[ \t]+|\Z)[ \t]*(.*)\Z")
_FORMATS = {
    "FULL_MATRIX",
    "UPPER_ROW",
    "LOWER_ROW",
    "UPPER_DIAG_ROW",
    "LOWER_DIAG_ROW",
    "UPPER_COL",
    "LOWER_COL",
    "UPPER_DIAG_COL",
    "LOWER_DIAG_COL",
}
MAX_VERTICES = 20_000  # a 20,000-vertex float64 cost matrix takes 3.2 GB; GTSPLIB's largest has 1,084
_PROVENANCE = re.compile(r"gtspbench family=(\S+) index=(\d+) seed=(\d+)")
_WORD = re.compile(r"[^ \t]+")
_LONG_LINE = 1 << 20  # longer lines of numbers are converted in chunks, never split whole
_CHUNK = 1 << 16
_INTEGER_GRAMMAR = "ASCII digits with an optional sign"
_REAL_GRAMMAR = "ASCII digits with an optional sign, decimal point and exponent"


class _Lines:
    """The file's ``\\n``-separated lines with 1-based numbers, read forward one at a time (a
    list of all of them would cost about 57 bytes a line on top of the text)."""

    def __init__(self, text: str, path: str):
        self.text = text
        self.path = path
        self.pos = 0  # the number of the line last read
        self._offset = 0  # where the next line starts

    def error(self, problem: str, line: int | None = None) -> FormatError:
        return FormatError(self.path, self.pos if line is None else line, problem)

    def next_line(self) -> str | None:
        """The next non-blank line, stripped (only spaces and tabs are left to strip)."""
        text = self.text
        while self._offset < len(text):
            end = text.find("\n", self._offset)
            end = len(text) if end < 0 else end
            line = text[self._offset : end].strip()
            self._offset = end + 1
            self.pos += 1
            if line:
                return line
        return None

    def _data_line(self, section: str, found: int, count: int) -> str:
        """The next line of ``section``'s data: neither the end of the file nor a keyword."""
        s = self.next_line()
        if s is None or s == "EOF":
            raise self.error(f"file ends inside {section}: expected {count} values, found {found}")
        key = _keyword_of(s)
        if key is not None:
            raise self.error(f"{section} has {found} values, expected {count}; found {key}")
        return s

    def tokens(self, count: int, section: str) -> tuple[list[str], list[int]]:
        """The next ``count`` whitespace-separated tokens and the line of each."""
        toks: list[str] = []
        where: list[int] = []
        while len(toks) < count:
            s = self._data_line(section, len(toks), count)
            parts = s.split(None, count - len(toks))  # never more words than asked for, plus the rest
            if len(toks) + len(parts) > count:
                raise self.error(f"{section} has more than {count} values on its last line")
            toks.extend(parts)
            where.extend([self.pos] * len(parts))
        return toks, where

    def reals(self, count: int, section: str, what: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The next ``count`` reals, converted a line at a time (``count`` token strings would
        take about 60 bytes each), with the line number and the first value's index of each
        line read."""
        rows: list[np.ndarray] = []
        lines: list[int] = []
        starts: list[int] = []
        found = 0
        while found < count:
            s = self._data_line(section, found, count)
            starts.append(found)
            lines.append(self.pos)
            for row in self._line_reals(s, count - found, what):
                rows.append(row)
                found += row.size
            if found > count:
                raise self.error(f"{section} has more than {count} values on its last line")
        values = np.concatenate(rows) if rows else np.empty(0)
        return values, np.array(lines, dtype=np.int64), np.array(starts, dtype=np.int64)

    def _line_reals(self, s: str, most: int, what: str) -> Iterator[np.ndarray]:
        """The reals of one line as arrays; stops once it has more than ``most``."""
        if len(s) <= _LONG_LINE:
            if not is_real_line(s):
                raise self.error(
                    f"{what}: word {_first_bad_real(s.split())} of the line is not a number ({_REAL_GRAMMAR})"
                )
            yield np.array(s.split(), dtype=np.float64)
            return
        words = (m.group() for m in _WORD.finditer(s))
        done = 0
        while done <= most:
            chunk = list(itertools.islice(words, _CHUNK))
            if not chunk:
                return
            if not all(is_real(w) for w in chunk):
                raise self.error(
                    f"{what}: word {done + _first_bad_real(chunk)} of the line is not a number ({_REAL_GRAMMAR})"
                )
            done += len(chunk)
            yield np.array(chunk, dtype=np.float64)


def _first_bad_real(words: list[str]) -> int:
    """The 1-based position of the first word that is not a real."""
    return next(i for i, w in enumerate(words, start=1) if not is_real(w))


def _first_word(text: str) -> str:
    """The first word of ``text`` ("" if none), without splitting all of a long line."""
    found = _WORD.search(text)
    return found.group() if found else ""


def _keyword_of(line: str) -> str | None:
    """The keyword or section name that ``line`` starts with, or None for data."""
    match = _HEADER.match(line)
    return match.group(1).upper() if match and match.group(1).upper() in _SECTIONS | _KEYS else None


def _real(tok: str, line: int, lines: _Lines, what: str) -> float:
    if not is_real(tok):
        raise lines.error(f"{what}: not a number ({_REAL_GRAMMAR})", line)
    value = float(tok)
    if not abs(value) <= MAX_COORDINATE:
        raise lines.error(f"{what}: beyond 2^53 = {MAX_COORDINATE:.0f} in magnitude", line)
    return value


def _integer(tok: str, line: int, lines: _Lines, what: str) -> int:
    if not is_integer(tok):
        raise lines.error(f"{what}: not an integer ({_INTEGER_GRAMMAR}, at most 19 characters)", line)
    return int(tok)


def _matrix(values: np.ndarray, n: int, fmt: str) -> np.ndarray:
    """The full matrix from TSPLIB's EDGE_WEIGHT_FORMAT layout of ``values``."""
    if fmt == "FULL_MATRIX":
        return values.reshape(n, n).copy()
    # *_COL formats are the transposes of the *_ROW ones
    fmt = {
        "UPPER_COL": "LOWER_ROW",
        "LOWER_COL": "UPPER_ROW",
        "UPPER_DIAG_COL": "LOWER_DIAG_ROW",
        "LOWER_DIAG_COL": "UPPER_DIAG_ROW",
    }.get(fmt, fmt)
    rows, cols = {
        "UPPER_ROW": np.triu_indices(n, 1),
        "LOWER_ROW": np.tril_indices(n, -1),
        "UPPER_DIAG_ROW": np.triu_indices(n),
        "LOWER_DIAG_ROW": np.tril_indices(n),
    }[fmt]
    full = np.zeros((n, n))
    full[rows, cols] = values
    full[cols, rows] = values
    return full


def _weight_count(n: int, fmt: str) -> int:
    if fmt == "FULL_MATRIX":
        return n * n
    if "DIAG" in fmt:
        return n * (n + 1) // 2
    return n * (n - 1) // 2


@dataclass
class _Parse:
    """What the reader has seen so far; each keyword and section handler fills its part."""

    lines: _Lines
    header: dict[str, str] = field(default_factory=dict)
    header_line: dict[str, int] = field(default_factory=dict)
    section_line: dict[str, int] = field(default_factory=dict)
    comments: list[str] = field(default_factory=list)
    coords: np.ndarray | None = None
    coord_lines: np.ndarray | None = None  # the line of each vertex's coordinates
    display: np.ndarray | None = None  # DISPLAY_DATA_SECTION, in vertex order
    weights: np.ndarray | None = None
    weight_line: int = 0
    sets: dict[int, list[int]] = field(default_factory=dict)
    depots: list[int] = field(default_factory=list)
    depot_line: int = 0

    def need(self, key: str) -> str:
        if key not in self.header:
            raise self.lines.error(f"{key} must be given before this section")
        return self.header[key]

    def dimension(self) -> int:
        return int(self.need("DIMENSION"))

    def clusters(self) -> int:
        """GTSP_SETS when given so far, else 1 (a weight is then checked against 2^53 alone)."""
        return int(self.header.get("GTSP_SETS", "1"))


# --- keywords: KEY : value ------------------------------------------------------------------


def _count(p: _Parse, key: str, value: str) -> str:
    number = _integer(_first_word(value), p.lines.pos, p.lines, key)
    if number < 1:
        raise p.lines.error(f"{key} must be a positive integer, got {number}")
    if number > MAX_VERTICES:
        raise p.lines.error(
            f"{key} {number} exceeds gtspbench's cap of {MAX_VERTICES} "
            f"vertices (a cost matrix of {MAX_VERTICES} vertices takes "
            f"{8 * MAX_VERTICES**2 / 1e9:.1f} GB)"
        )
    if key == "DIMENSION":  # before any matrix exists: the most a solve keeps at once
        require_memory(
            matrix_memory(number),
            p.lines.path,
            p.lines.pos,
            f"DIMENSION {number} ({COST_MATRIX_COPIES} cost matrices of {number} x {number} float64 during a solve)",
        )
    return str(number)


def _one_of(choices: tuple[str, ...]) -> Callable[[_Parse, str, str], str]:
    """A keyword whose first word is one of ``choices`` (any case); the error lists them and
    does not quote the file."""

    def handle(p: _Parse, key: str, value: str) -> str:
        word = _first_word(value).upper()
        if word not in choices:
            raise p.lines.error(f"{key}: unsupported value; supported: {', '.join(choices)}")
        return word

    return handle


def _text(p: _Parse, key: str, value: str) -> str:
    return value


KEYWORDS = {
    "NAME": _text,
    "TYPE": _one_of(("GTSP", "AGTSP")),
    "DIMENSION": _count,
    "GTSP_SETS": _count,
    "EDGE_WEIGHT_TYPE": _one_of(COORDINATE_TYPES + ("EXPLICIT",)),
    # FUNCTION: the weights come from EDGE_WEIGHT_TYPE's rule (checked in _matrix_format)
    "EDGE_WEIGHT_FORMAT": _one_of(tuple(sorted(_FORMATS)) + ("FUNCTION",)),
    "NODE_COORD_TYPE": _one_of(("TWOD_COORDS", "NO_COORDS")),
    "DISPLAY_DATA_TYPE": _one_of(("TWOD_DISPLAY", "COORD_DISPLAY", "NO_DISPLAY")),
}  # COMMENT may repeat (one shared file has four): handled in _keyword


def _keyword(p: _Parse, key: str, value: str) -> None:
    if p.section_line:
        first = min(p.section_line.values())
        raise p.lines.error(f"{key} after the data: keywords must come before the first section (line {first})")
    if key == "COMMENT":
        p.comments.append(value)
        return
    if key in p.header:
        raise p.lines.error(f"duplicate {key} (first given on line {p.header_line[key]})")
    p.header_line[key] = p.lines.pos
    p.header[key] = KEYWORDS[key](p, key, value)


# --- sections: a line with the section's name, then its data ----------------------------------


def _node_list(p: _Parse, key: str) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """``id x y`` for each of the DIMENSION nodes: (0-based ids, coordinates, token lines)."""
    n = p.dimension()
    toks, where = p.lines.tokens(3 * n, key)
    ids = [_integer(t, w, p.lines, f"{key} node id") for t, w in zip(toks[0::3], where[0::3])]
    xy = np.array(
        [
            [
                _real(toks[i], where[i], p.lines, f"{key} coordinate"),
                _real(toks[i + 1], where[i + 1], p.lines, f"{key} coordinate"),
            ]
            for i in range(1, 3 * n, 3)
        ]
    )
    if sorted(ids) != list(range(1, n + 1)):
        counts = Counter(ids)
        bad = next(i for i in ids if not 1 <= i <= n or counts[i] > 1)
        raise p.lines.error(f"{key}: node ids must be 1..{n} once each; found {bad}", where[3 * ids.index(bad)])
    return np.array(ids) - 1, xy, where


def _node_coord_section(p: _Parse, key: str) -> None:
    ids, xy, where = _node_list(p, key)
    n = p.dimension()
    p.coords = np.empty((n, 2))
    p.coords[ids] = xy
    p.coord_lines = np.empty(n, dtype=np.int64)
    p.coord_lines[ids] = where[0::3]


def _display_data_section(p: _Parse, key: str) -> None:
    """Display positions are not costs; an EXPLICIT instance keeps them as its coordinates
    (drawing, and the neural solvers, which are scored on the matrix anyway)."""
    ids, xy, _ = _node_list(p, key)
    p.display = np.empty_like(xy)
    p.display[ids] = xy


def _matrix_format(p: _Parse) -> str:
    """The EDGE_WEIGHT_FORMAT an explicit matrix is laid out in (FULL_MATRIX if not given)."""
    fmt = p.header.get("EDGE_WEIGHT_FORMAT", "FULL_MATRIX")
    if fmt not in _FORMATS:
        raise p.lines.error(
            f"EDGE_WEIGHT_FORMAT {fmt} cannot lay out an explicit matrix; "
            f"supported with EDGE_WEIGHT_TYPE EXPLICIT: {', '.join(sorted(_FORMATS))}",
            p.header_line["EDGE_WEIGHT_FORMAT"],
        )
    return fmt


def _edge_weight_section(p: _Parse, key: str) -> None:
    n = p.dimension()
    ewt = p.need("EDGE_WEIGHT_TYPE")
    if ewt != "EXPLICIT":
        raise p.lines.error(
            f"EDGE_WEIGHT_SECTION needs EDGE_WEIGHT_TYPE EXPLICIT; line {p.header_line['EDGE_WEIGHT_TYPE']} gives {ewt}"
        )
    fmt = _matrix_format(p)
    p.weight_line = p.lines.pos
    values, lines, starts = p.lines.reals(_weight_count(n, fmt), key, "edge weight")
    m = p.clusters()
    bad = np.flatnonzero(~((values >= 0) & (values <= MAX_TOUR_COST / m)))
    if bad.size:
        i = int(bad[0])
        row = int(np.searchsorted(starts, i, side="right")) - 1
        where = f"edge weight (word {i - int(starts[row]) + 1} of the line)"
        if values[i] < 0:
            raise p.lines.error(f"{where} is negative; costs must be >= 0", int(lines[row]))
        raise p.lines.error(
            f"{where} is too large: with {m} clusters a tour could cost more "
            f"than 2^53 (a weight may be at most 2^53 / {m})",
            int(lines[row]),
        )
    p.weights = _matrix(values, n, fmt)


def _set_tokens(p: _Parse, m: int, n: int) -> tuple[list[str], int]:
    """The tokens of the next set (``id v1 v2 ... -1``, over one or more lines), and its line;
    never more than ``n + 2`` of them (no set can hold more than every vertex)."""
    s = p.lines.next_line()
    if s is None or s == "EOF":
        raise p.lines.error(f"file ends inside GTSP_SET_SECTION: expected {m} sets, found {len(p.sets)}")
    start = p.lines.pos
    key = _keyword_of(s)
    if key is not None:
        raise p.lines.error(f"GTSP_SET_SECTION has {len(p.sets)} sets, expected {m}; found {key}")
    most = n + 2
    toks = s.split(None, most)
    while toks[-1] != "-1" and len(toks) <= most:
        more = p.lines.next_line()
        if more is None or more == "EOF":
            raise p.lines.error("set not terminated by -1", start)
        toks.extend(more.split(None, most - len(toks) + 1))
    if len(toks) > most:
        raise p.lines.error(f"a set lists more than the {n} vertices of DIMENSION", start)
    return toks, start


def _gtsp_set_section(p: _Parse, key: str) -> None:
    n, m = p.dimension(), int(p.need("GTSP_SETS"))
    seen: dict[int, int] = {}
    for _ in range(m):
        toks, start = _set_tokens(p, m, n)
        sid = _integer(toks[0], start, p.lines, "set id")
        if not 1 <= sid <= m or sid in p.sets:
            raise p.lines.error(f"set id {sid} must be in 1..{m} and appear once", start)
        members = [_integer(t, p.lines.pos, p.lines, f"set {sid} vertex") for t in toks[1:-1]]
        if not members:
            raise p.lines.error(f"set {sid} is empty", start)
        for v in members:
            if not 1 <= v <= n:
                raise p.lines.error(f"set {sid}: vertex {v} is not in 1..{n}", p.lines.pos)
            if v in seen:
                raise p.lines.error(f"vertex {v} is in set {seen[v]} and set {sid}", p.lines.pos)
            seen[v] = sid
        p.sets[sid] = members
    if len(seen) < n:  # (never enumerate 1..n beyond the first gap)
        first = next(v for v in range(1, n + 1) if v not in seen)
        raise p.lines.error(
            f"vertex {first} is in no set ({n - len(seen)} of {n} "
            "vertices in none; do DIMENSION and GTSP_SETS match the sets?)"
        )


def _depot_section(p: _Parse, key: str) -> None:
    p.depot_line = p.lines.pos
    while True:
        s = p.lines.next_line()
        if s is None:
            raise p.lines.error("DEPOT_SECTION not terminated by -1")
        words = s.split(None, 2)
        if len(words) > 2:
            raise p.lines.error(
                "DEPOT_SECTION: a line holds one depot and -1 at most (gtspbench takes at most one depot)"
            )
        vals = [_integer(t, p.lines.pos, p.lines, "depot") for t in words]
        p.depots.extend(v for v in vals if v != -1)
        if -1 in vals:
            return
        if len(p.depots) > 1:
            raise p.lines.error(
                f"DEPOT_SECTION lists {len(p.depots)} depots; gtspbench takes at most one", p.depot_line
            )


SECTIONS = {
    "NODE_COORD_SECTION": _node_coord_section,
    "DISPLAY_DATA_SECTION": _display_data_section,
    "EDGE_WEIGHT_SECTION": _edge_weight_section,
    "GTSP_SET_SECTION": _gtsp_set_section,
    "DEPOT_SECTION": _depot_section,
}
# the words that end a section's data or a set list early (a missing value, a missing -1)
_KEYS = frozenset(KEYWORDS) | {"COMMENT"}
_SECTIONS = frozenset(SECTIONS)


# --- the file as a whole -------------------------------------------------------------------


def _section(p: _Parse, key: str, has_value: bool) -> None:
    if has_value:
        raise p.lines.error(f"{key} takes no value on its line")
    if key in p.section_line:
        raise p.lines.error(f"duplicate {key} (first on line {p.section_line[key]})")
    p.section_line[key] = p.lines.pos
    SECTIONS[key](p, key)


def _read_parts(p: _Parse) -> None:
    """Every keyword and section up to EOF, each to its handler."""
    while True:
        s = p.lines.next_line()
        if s is None:
            raise p.lines.error("file ends without EOF" if p.sets else "file ends before GTSP_SET_SECTION")
        if s == "EOF":
            return
        match = _HEADER.match(s)
        key = match.group(1).upper() if match else ""
        if match and key in SECTIONS:
            _section(p, key, bool(match.group(2)))
        elif match and key in _KEYS:
            _keyword(p, key, match.group(2))
        elif is_real(_first_word(s)):
            raise p.lines.error("unexpected data outside a section: more values than DIMENSION / GTSP_SETS announce?")
        else:
            raise p.lines.error("unknown keyword; expected a TSPLIB/GTSPLIB keyword, a section name or EOF")


def _costs(p: _Parse) -> np.ndarray:
    """The cost matrix: the EDGE_WEIGHT_SECTION, or distances of the coordinates."""
    ewt = p.header["EDGE_WEIGHT_TYPE"]
    if ewt == "EXPLICIT":
        if p.weights is None:
            raise p.lines.error("EDGE_WEIGHT_TYPE EXPLICIT needs an EDGE_WEIGHT_SECTION")
        if p.header.get("TYPE") == "GTSP":
            asym = np.argwhere(p.weights != p.weights.T)
            if asym.size:
                i, j = (int(v) for v in asym[0])
                raise p.lines.error(
                    f"TYPE GTSP is symmetric but the matrix is not: weights {i + 1}->{j + 1} and "
                    f"{j + 1}->{i + 1} differ (use TYPE : AGTSP)",
                    p.header_line["TYPE"],
                )
        if p.coords is None:
            p.coords = p.display
        return p.weights
    if p.coords is None:
        raise p.lines.error(f"EDGE_WEIGHT_TYPE {ewt} needs a NODE_COORD_SECTION")
    with np.errstate(all="ignore"):  # overflow is reported below, as a line of the file
        costs = cost_matrix(p.coords, ewt)
    bad = np.argwhere(~(costs <= MAX_TOUR_COST / p.clusters()))
    if bad.size:
        coords, coord_lines = p.coords, p.coord_lines
        assert coord_lines is not None  # NODE_COORD_SECTION sets both
        i, j = sorted((int(v) for v in bad[0]), key=lambda v: -np.abs(coords[v]).max())
        raise p.lines.error(
            f"{ewt} distance between nodes {i + 1} and {j + 1} is too large: a tour "
            "could cost more than 2^53 (coordinates of node "
            f"{i + 1} too large?)",
            int(coord_lines[i]),
        )
    return costs


def _depot(p: _Parse, cluster_of: np.ndarray) -> int | None:
    """The 0-based depot, alone in its set, or None."""
    if not p.depots:
        return None
    n = p.dimension()
    if len(p.depots) > 1:
        raise p.lines.error(f"DEPOT_SECTION lists {len(p.depots)} depots; gtspbench takes at most one", p.depot_line)
    if not 1 <= p.depots[0] <= n:
        raise p.lines.error(f"depot {p.depots[0]} is not in 1..{n}", p.depot_line)
    depot_set = int(cluster_of[p.depots[0] - 1]) + 1
    if len(p.sets[depot_set]) != 1:
        raise p.lines.error(
            f"depot {p.depots[0]} must be alone in its set; set {depot_set} has {len(p.sets[depot_set])} vertices",
            p.depot_line,
        )
    return p.depots[0] - 1


def _source(p: _Parse, path: str, provenance: bool) -> dict[str, Any]:
    source: dict[str, Any] = {"file": str(path)}
    for c in p.comments if provenance else ():
        prov = _PROVENANCE.search(c)
        if prov:
            source.update(family=prov.group(1), index=int(prov.group(2)), seed=int(prov.group(3)))
    return source


def parse_gtsplib(text: str, path: str = "<string>", name: str | None = None, provenance: bool = False) -> Instance:
    """Parse GTSPLIB text; ``path`` is only used in error messages and the instance's source.
    ``name`` replaces the NAME field as the instance's name (NAME is kept in ``source``).
    ``provenance``: take family, index and seed from a gtspbench COMMENT, for the committed
    datasets only (their checksums are verified first); any other file's COMMENT is only text.

    Each keyword has a handler in :data:`KEYWORDS`, each section one in :data:`SECTIONS`; a
    new check goes into its keyword's or section's handler, or into :func:`_costs`,
    :func:`_depot` for checks across parts."""
    forbidden = first_forbidden(text)
    if forbidden is not None:
        raise FormatError(str(path), *forbidden)
    if not text or text.isspace():  # (strip() would copy the text)
        raise FormatError(str(path), 1, "the file is empty")
    p = _Parse(_Lines(text, str(path)))
    _read_parts(p)
    for key in ("DIMENSION", "GTSP_SETS", "EDGE_WEIGHT_TYPE"):
        if key not in p.header:
            raise p.lines.error(f"missing {key}")
    if not p.sets:
        raise p.lines.error("missing GTSP_SET_SECTION")
    costs = _costs(p)
    cluster_of = np.empty(p.dimension(), dtype=np.int64)
    for sid, members in p.sets.items():
        cluster_of[np.array(members) - 1] = sid - 1
    source = _source(p, path, provenance)
    depot = _depot(p, cluster_of)
    header_name = _first_word(p.header.get("NAME", "")) or Path(path).stem
    if name is not None:
        source["header_name"] = header_name
    try:
        return Instance(
            name=header_name if name is None else name,
            cluster_of=cluster_of,
            costs=costs,
            coords=p.coords,
            depot=depot,
            edge_weight_type=p.header["EDGE_WEIGHT_TYPE"],
            source=source,
        )
    except InvalidInstanceError as exc:
        line = p.weight_line or p.section_line.get("NODE_COORD_SECTION")
        raise FormatError(str(path), line, str(exc)) from None


def decode_instance(data: bytes, path: str | Path) -> str:
    """``data`` as UTF-8 text, or a FormatError naming the line of the first bad byte."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(
            str(path), data[: exc.start].count(b"\n") + 1, f"not UTF-8 text: byte 0x{data[exc.start]:02x}"
        ) from None


def read_gtsplib(path: str | Path) -> Instance:
    """Read one GTSPLIB file.  The instance is named after the file, not its NAME field:
    some shared files carry a wrong one (21lin105 says ``GTSP``, 4ulysses16 ``ulysses16.tsp``),
    and the store identifies runs by instance name.  NAME is kept in ``source``."""
    path = Path(path)
    text = decode_instance(read_instance_bytes(path), path)  # the bytes are freed before parsing
    return parse_gtsplib(text, str(path), name=path.stem)


def _display_section(instance: Instance) -> list[str]:
    """DISPLAY_DATA_SECTION lines for an explicit instance with coordinates (else none)."""
    if instance.coords is None:
        return []
    return ["DISPLAY_DATA_SECTION"] + [f"{i + 1} {_fmt(x)} {_fmt(y)}" for i, (x, y) in enumerate(instance.coords)]


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 2**53 else repr(float(x))


def format_gtsplib(instance: Instance, comment: str | None = None) -> str:
    """GTSPLIB text for ``instance``: coordinates at full precision, else a FULL_MATRIX."""
    explicit = instance.coords is None or instance.edge_weight_type == "EXPLICIT"
    out = [f"NAME : {instance.name}", f"TYPE : {'GTSP' if instance.is_symmetric else 'AGTSP'}"]
    if comment:
        out.append(f"COMMENT : {comment}")
    out += [
        f"DIMENSION : {instance.n}",
        f"GTSP_SETS : {instance.m}",
        f"EDGE_WEIGHT_TYPE : {'EXPLICIT' if explicit else instance.edge_weight_type}",
    ]
    if explicit:
        out += ["EDGE_WEIGHT_FORMAT : FULL_MATRIX"]
        out += ["DISPLAY_DATA_TYPE : TWOD_DISPLAY"] if instance.coords is not None else []
        out += ["EDGE_WEIGHT_SECTION"] + [" ".join(_fmt(x) for x in row) for row in instance.costs]
        out += _display_section(instance)
    else:
        assert instance.coords is not None  # not explicit
        out.append("NODE_COORD_SECTION")
        out += [f"{i + 1} {_fmt(x)} {_fmt(y)}" for i, (x, y) in enumerate(instance.coords)]
    # the depot before the sets: GLNS.jl reads every line with a digit after GTSP_SET_SECTION,
    # up to EOF, as set data (a DEPOT_SECTION after it became a set of its own)
    if instance.depot is not None:
        out += ["DEPOT_SECTION", str(instance.depot + 1), "-1"]
    out.append("GTSP_SET_SECTION")
    for c, members in enumerate(instance.clusters):
        out.append(" ".join([str(c + 1)] + [str(v + 1) for v in members] + ["-1"]))
    out.append("EOF")
    return "\n".join(out) + "\n"


def write_gtsplib(instance: Instance, path: str | Path, comment: str | None = None) -> None:
    Path(path).write_text(format_gtsplib(instance, comment))
