"""Read and write GTSPLIB files (TSPLIB plus ``GTSP_SETS`` and ``GTSP_SET_SECTION``).

The reader accepts the header spellings found in the wild (``KEY : V``, ``KEY: V``,
``KEY  V``), every EDGE_WEIGHT_FORMAT of TSPLIB, and ``EXACT_2D`` coordinates.  Every error
names the file, the line and what was expected.  The writer writes costs as a FULL_MATRIX (or
coordinates at full precision), so write-then-read gives the same instance.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from gtspbench.distances import COORDINATE_TYPES, cost_matrix
from gtspbench.errors import FormatError, InvalidInstanceError
from gtspbench.instance import Instance

_HEADER = re.compile(r"^([A-Za-z_]+)\s*(?::\s*(.*?)|\s+(.*?))?\s*$")
_KEYS = {"NAME", "TYPE", "COMMENT", "DIMENSION", "GTSP_SETS", "EDGE_WEIGHT_TYPE",
         "EDGE_WEIGHT_FORMAT", "NODE_COORD_TYPE", "DISPLAY_DATA_TYPE"}
_SECTIONS = {"NODE_COORD_SECTION", "EDGE_WEIGHT_SECTION", "GTSP_SET_SECTION",
             "DISPLAY_DATA_SECTION", "DEPOT_SECTION"}
_FORMATS = {"FULL_MATRIX", "UPPER_ROW", "LOWER_ROW", "UPPER_DIAG_ROW", "LOWER_DIAG_ROW",
            "UPPER_COL", "LOWER_COL", "UPPER_DIAG_COL", "LOWER_DIAG_COL"}
MAX_VERTICES = 20_000  # a 20,000-vertex float64 cost matrix takes 3.2 GB; GTSPLIB's largest has 1,084
_PROVENANCE = re.compile(r"gtspbench family=(\S+) index=(\d+) seed=(\d+)")


class _Lines:
    """The file's lines with 1-based numbers, read forward by the parser."""

    def __init__(self, text: str, path: str):
        self.lines = text.splitlines()
        self.path = path
        self.pos = 0

    def error(self, problem: str, line: int | None = None) -> FormatError:
        return FormatError(self.path, self.pos if line is None else line, problem)

    def next_line(self) -> str | None:
        while self.pos < len(self.lines):
            self.pos += 1
            s = self.lines[self.pos - 1].strip()
            if s:
                return s
        return None

    def tokens(self, count: int, section: str) -> tuple[list[str], list[int]]:
        """The next ``count`` whitespace-separated tokens and the line of each."""
        toks: list[str] = []
        where: list[int] = []
        while len(toks) < count:
            s = self.next_line()
            if s is None or s == "EOF":
                raise self.error(f"file ends inside {section}: expected {count} values, found {len(toks)}")
            if _HEADER.match(s) and s.split()[0].rstrip(":") in _SECTIONS | _KEYS:
                raise self.error(f"{section} has {len(toks)} values, expected {count}; "
                                 f"found {s.split()[0]!r}")
            parts = s.split()
            toks.extend(parts)
            where.extend([self.pos] * len(parts))
        if len(toks) > count:
            raise self.error(f"{section} has more than {count} values on its last line")
        return toks, where


def _looks_numeric(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def _shorten(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[:limit] + "..."


def _number(tok: str, line: int, lines: _Lines, what: str) -> float:
    try:
        value = float(tok)
    except ValueError:
        raise lines.error(f"{what}: {tok!r} is not a number", line) from None
    if not math.isfinite(value):
        raise lines.error(f"{what}: {tok!r} is not finite", line)
    return value


def _integer(tok: str, line: int, lines: _Lines, what: str) -> int:
    try:
        return int(tok)
    except ValueError:
        raise lines.error(f"{what}: {tok!r} is not an integer", line) from None


def _matrix(values: np.ndarray, n: int, fmt: str) -> np.ndarray:
    """The full matrix from TSPLIB's EDGE_WEIGHT_FORMAT layout of ``values``."""
    if fmt == "FULL_MATRIX":
        return values.reshape(n, n).copy()
    # *_COL formats are the transposes of the *_ROW ones
    fmt = {"UPPER_COL": "LOWER_ROW", "LOWER_COL": "UPPER_ROW",
           "UPPER_DIAG_COL": "LOWER_DIAG_ROW", "LOWER_DIAG_COL": "UPPER_DIAG_ROW"}.get(fmt, fmt)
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


def parse_gtsplib(text: str, path: str = "<string>", name: str | None = None) -> Instance:
    """Parse GTSPLIB text; ``path`` is only used in error messages and the instance's source.
    ``name`` replaces the NAME field as the instance's name (NAME is kept in ``source``)."""
    lines = _Lines(text, str(path))
    header: dict[str, str] = {}
    header_line: dict[str, int] = {}
    comments: list[str] = []
    coords = weights = None
    sets: dict[int, list[int]] = {}
    depots: list[int] = []
    weight_line = depot_line = 0
    coord_lines: np.ndarray | None = None  # the line of each vertex's coordinates
    if not text.strip():
        raise FormatError(str(path), 1, "the file is empty")

    def need(key: str) -> str:
        if key not in header:
            raise lines.error(f"{key} must be given before this section")
        return header[key]

    def dimension() -> int:
        return int(need("DIMENSION"))

    while True:
        s = lines.next_line()
        if s is None:
            raise lines.error("file ends without EOF" if sets else "file ends before GTSP_SET_SECTION")
        if s == "EOF":
            break
        match = _HEADER.match(s)
        key = (match.group(1) if match else s.split()[0]).upper()
        if key in _SECTIONS:
            if match and (match.group(2) or match.group(3)):
                raise lines.error(f"{key} takes no value on its line")
            if key == "NODE_COORD_SECTION" or key == "DISPLAY_DATA_SECTION":
                n = dimension()
                toks, where = lines.tokens(3 * n, key)
                ids = [_integer(t, w, lines, f"{key} node id") for t, w in zip(toks[0::3], where[0::3])]
                xy = np.array([[_number(toks[i], where[i], lines, f"{key} coordinate"),
                                _number(toks[i + 1], where[i + 1], lines, f"{key} coordinate")]
                               for i in range(1, 3 * n, 3)])
                if sorted(ids) != list(range(1, n + 1)):
                    bad = next(i for i in ids if not 1 <= i <= n or ids.count(i) > 1)
                    raise lines.error(f"{key}: node ids must be 1..{n} once each; found {bad}",
                                      where[3 * ids.index(bad)])
                if key == "NODE_COORD_SECTION":
                    coords = np.empty((n, 2))
                    coords[np.array(ids) - 1] = xy
                    coord_lines = np.empty(n, dtype=np.int64)
                    coord_lines[np.array(ids) - 1] = where[0::3]
            elif key == "EDGE_WEIGHT_SECTION":
                n = dimension()
                fmt = header.get("EDGE_WEIGHT_FORMAT", "FULL_MATRIX")
                weight_line = lines.pos
                toks, where = lines.tokens(_weight_count(n, fmt), key)
                try:
                    values = np.array(toks, dtype=np.float64)
                except ValueError:
                    values = np.array([_number(t, w, lines, "edge weight") for t, w in zip(toks, where)])
                bad = np.flatnonzero(~np.isfinite(values) | (values < 0))
                if bad.size:
                    i = int(bad[0])
                    raise lines.error(f"edge weight {toks[i]!r} must be a finite number >= 0", where[i])
                weights = _matrix(values, n, fmt)
            elif key == "GTSP_SET_SECTION":
                n = dimension()
                m = int(need("GTSP_SETS"))
                seen: dict[int, int] = {}
                for _ in range(m):
                    s = lines.next_line()
                    if s is None or s == "EOF":
                        raise lines.error(f"file ends inside GTSP_SET_SECTION: expected {m} sets, found {len(sets)}")
                    toks = s.split()
                    start = lines.pos
                    if toks[0].upper().rstrip(":") in _SECTIONS | _KEYS:
                        raise lines.error(f"GTSP_SET_SECTION has {len(sets)} sets, expected {m}; "
                                          f"found {toks[0]!r}")
                    while toks[-1] != "-1":
                        more = lines.next_line()
                        if more is None or more == "EOF":
                            raise lines.error("set not terminated by -1", start)
                        toks.extend(more.split())
                    sid = _integer(toks[0], start, lines, "set id")
                    if not 1 <= sid <= m or sid in sets:
                        raise lines.error(f"set id {sid} must be in 1..{m} and appear once", start)
                    members = [_integer(t, lines.pos, lines, f"set {sid} vertex") for t in toks[1:-1]]
                    if not members:
                        raise lines.error(f"set {sid} is empty", start)
                    for v in members:
                        if not 1 <= v <= n:
                            raise lines.error(f"set {sid}: vertex {v} is not in 1..{n}", lines.pos)
                        if v in seen:
                            raise lines.error(f"vertex {v} is in set {seen[v]} and set {sid}", lines.pos)
                        seen[v] = sid
                    sets[sid] = members
                if len(seen) < n:  # (DIMENSION may be huge: never enumerate 1..n)
                    first = next(v for v in range(1, n + 1) if v not in seen)
                    raise lines.error(f"vertex {first} is in no set ({n - len(seen)} of {n} "
                                      "vertices in none; do DIMENSION and GTSP_SETS match the sets?)")
            elif key == "DEPOT_SECTION":
                depot_line = lines.pos
                while True:
                    s = lines.next_line()
                    if s is None:
                        raise lines.error("DEPOT_SECTION not terminated by -1")
                    vals = [_integer(t, lines.pos, lines, "depot") for t in s.split()]
                    depots.extend(v for v in vals if v != -1)
                    if -1 in vals:
                        break
            continue
        if not match or key not in _KEYS:
            if _looks_numeric(s.split()[0]):
                raise lines.error(f"unexpected data {_shorten(s)!r} outside a section: more values "
                                  "than DIMENSION / GTSP_SETS announce?")
            raise lines.error(f"unknown keyword {_shorten(s.split()[0])!r}; expected a TSPLIB/GTSPLIB keyword")
        value = (match.group(2) if match.group(2) is not None else match.group(3)) or ""
        if key == "COMMENT":
            comments.append(value)
            continue
        if key in header:
            raise lines.error(f"duplicate {key} (first given on line {header_line[key]})")
        header_line[key] = lines.pos
        word = value.split()[0] if value.split() else ""
        if key in ("DIMENSION", "GTSP_SETS"):
            number = _integer(word, lines.pos, lines, key)
            if number < 1:
                raise lines.error(f"{key} must be a positive integer, got {number}")
            if number > MAX_VERTICES:
                raise lines.error(f"{key} {number} exceeds gtspbench's cap of {MAX_VERTICES} "
                                  f"vertices (a cost matrix of {MAX_VERTICES} vertices takes "
                                  f"{8 * MAX_VERTICES**2 / 1e9:.1f} GB)")
            header[key] = str(number)
        elif key == "TYPE":
            if word.upper() not in ("GTSP", "AGTSP"):
                raise lines.error(f"TYPE {word!r}: expected GTSP or AGTSP")
            header[key] = word.upper()
        elif key == "EDGE_WEIGHT_TYPE":
            if word.upper() not in COORDINATE_TYPES + ("EXPLICIT",):
                raise lines.error(f"unknown EDGE_WEIGHT_TYPE {word!r}; expected one of "
                                  f"{', '.join(COORDINATE_TYPES + ('EXPLICIT',))}")
            header[key] = word.upper()
        elif key == "EDGE_WEIGHT_FORMAT":
            if word.upper() not in _FORMATS | {"FUNCTION"}:
                raise lines.error(f"unknown EDGE_WEIGHT_FORMAT {word!r}")
            header[key] = word.upper()
        else:
            header[key] = value

    for key in ("DIMENSION", "GTSP_SETS", "EDGE_WEIGHT_TYPE"):
        if key not in header:
            raise lines.error(f"missing {key}")
    if not sets:
        raise lines.error("missing GTSP_SET_SECTION")
    n = int(header["DIMENSION"])
    ewt = header["EDGE_WEIGHT_TYPE"]
    if ewt == "EXPLICIT":
        if weights is None:
            raise lines.error("EDGE_WEIGHT_TYPE EXPLICIT needs an EDGE_WEIGHT_SECTION")
        costs = weights
    else:
        if coords is None:
            raise lines.error(f"EDGE_WEIGHT_TYPE {ewt} needs a NODE_COORD_SECTION")
        with np.errstate(all="ignore"):  # overflow is reported below, as a line of the file
            costs = cost_matrix(coords, ewt)
        bad = np.argwhere(~np.isfinite(costs))
        if bad.size:
            i, j = sorted((int(v) for v in bad[0]), key=lambda v: -np.abs(coords[v]).max())
            raise lines.error(f"{ewt} distance between nodes {i + 1} and {j + 1} is not finite "
                              f"(coordinates of node {i + 1} too large?)", int(coord_lines[i]))
    if header.get("TYPE") == "GTSP" and weights is not None and ewt == "EXPLICIT":
        asym = np.argwhere(weights != weights.T)
        if asym.size:
            i, j = (int(v) for v in asym[0])
            raise lines.error(f"TYPE GTSP is symmetric but the matrix is not: weight {i + 1}->{j + 1} "
                              f"is {weights[i, j]:g}, {j + 1}->{i + 1} is {weights[j, i]:g} "
                              "(use TYPE : AGTSP)", header_line["TYPE"])
    cluster_of = np.empty(n, dtype=np.int64)
    for sid, members in sets.items():
        cluster_of[np.array(members) - 1] = sid - 1
    source: dict = {"file": str(path)}
    for c in comments:
        prov = _PROVENANCE.search(c)
        if prov:
            source.update(family=prov.group(1), index=int(prov.group(2)), seed=int(prov.group(3)))
    if len(depots) > 1:
        raise lines.error(f"DEPOT_SECTION lists {len(depots)} depots; gtspbench takes at most one",
                          depot_line)
    if depots and not 1 <= depots[0] <= n:
        raise lines.error(f"depot {depots[0]} is not in 1..{n}", depot_line)
    depot_set = int(cluster_of[depots[0] - 1]) + 1 if depots else None
    if depots and len(sets[depot_set]) != 1:
        raise lines.error(f"depot {depots[0]} must be alone in its set; set {depot_set} has "
                          f"{len(sets[depot_set])} vertices", depot_line)
    header_name = header.get("NAME", "").split()[0] if header.get("NAME", "").split() else Path(path).stem
    if name is not None:
        source["header_name"] = header_name
    try:
        return Instance(name=header_name if name is None else name, cluster_of=cluster_of, costs=costs, coords=coords,
                        depot=depots[0] - 1 if depots else None, edge_weight_type=ewt,
                        source=source)
    except InvalidInstanceError as exc:
        raise FormatError(str(path), weight_line or None, str(exc)) from None


def read_gtsplib(path: str | Path) -> Instance:
    """Read one GTSPLIB file.  The instance is named after the file, not its NAME field:
    some shared files carry a wrong one (21lin105 says ``GTSP``, 4ulysses16 ``ulysses16.tsp``),
    and the store identifies runs by instance name.  NAME is kept in ``source``."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise FormatError(str(path), None, f"cannot read: {exc}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(str(path), data[:exc.start].count(b"\n") + 1,
                          f"not UTF-8 text: byte 0x{data[exc.start]:02x}") from None
    return parse_gtsplib(text, str(path), name=path.stem)


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 2**53 else repr(float(x))


def format_gtsplib(instance: Instance, comment: str | None = None) -> str:
    """GTSPLIB text for ``instance``: coordinates at full precision, else a FULL_MATRIX."""
    explicit = instance.coords is None or instance.edge_weight_type == "EXPLICIT"
    out = [f"NAME : {instance.name}",
           f"TYPE : {'GTSP' if instance.is_symmetric else 'AGTSP'}"]
    if comment:
        out.append(f"COMMENT : {comment}")
    out += [f"DIMENSION : {instance.n}", f"GTSP_SETS : {instance.m}",
            f"EDGE_WEIGHT_TYPE : {'EXPLICIT' if explicit else instance.edge_weight_type}"]
    if explicit:
        out += ["EDGE_WEIGHT_FORMAT : FULL_MATRIX", "EDGE_WEIGHT_SECTION"]
        out += [" ".join(_fmt(x) for x in row) for row in instance.costs]
    else:
        out.append("NODE_COORD_SECTION")
        out += [f"{i + 1} {_fmt(x)} {_fmt(y)}" for i, (x, y) in enumerate(instance.coords)]
    out.append("GTSP_SET_SECTION")
    for c, members in enumerate(instance.clusters):
        out.append(" ".join([str(c + 1)] + [str(v + 1) for v in members] + ["-1"]))
    if instance.depot is not None:
        out += ["DEPOT_SECTION", str(instance.depot + 1), "-1"]
    out.append("EOF")
    return "\n".join(out) + "\n"


def write_gtsplib(instance: Instance, path: str | Path, comment: str | None = None) -> None:
    Path(path).write_text(format_gtsplib(instance, comment))
