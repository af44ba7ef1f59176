"""Named collections of instances: each of the 18 families, and ``gtsplib`` (read in place)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from gtspbench.errors import ConfigError, FormatError
from gtspbench.instance import Instance
from gtspbench.instances import datasets
from gtspbench.instances.families import ALL_FAMILIES, FAMILIES
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.paths import gtsplib_dir

GTSPLIB = "gtsplib"


def parse_selection(text: str | None, count: int) -> list[int]:
    """``"0-9"``, ``"0,3,5-7"`` or None (all) -> sorted indices below ``count``."""
    if text is None or text == "all":
        return list(range(count))
    out: set[int] = set()
    for part in str(text).split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m:
            raise ConfigError(f"instance selection {text!r}: expected ranges like 0-9,12")
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) else lo
        if hi < lo or hi >= count:
            raise ConfigError(f"instance selection {part!r}: indices must lie in 0..{count - 1}")
        out.update(range(lo, hi + 1))
    return sorted(out)


def gtsplib_files(
    max_vertices: int | None = None,
    min_vertices: int | None = None,
    symmetric: bool | None = None,
    root: Path | None = None,
) -> list[Path]:
    """The GTSPLIB files, ordered by (vertices, name), filtered without parsing costs."""
    root = root or gtsplib_dir()
    if not root.is_dir():
        raise ConfigError(f"{root}: GTSPLIB directory not found (set GTSPBENCH_GTSPLIB)")
    entries = []
    for path in root.glob("*.gtsp"):
        if not path.is_file():  # a folder, a FIFO (reading it would hang), a broken link
            raise ConfigError(
                f"{path}: not a regular file (the GTSPLIB folder {root} must "
                "hold only GTSPLIB files under *.gtsp names)"
            )
        try:
            with path.open("rb") as fh:
                head = fh.read(2000).decode("utf-8", errors="replace")
        except OSError as exc:
            raise FormatError(str(path), None, f"cannot read: {exc.strerror}") from None
        dim = re.search(r"DIMENSION\s*:?\s*(\d+)", head)
        n = int(dim.group(1)) if dim else 0
        asym = re.search(r"^TYPE\s*:?\s*AGTSP", head, re.M) is not None
        if max_vertices is not None and n > max_vertices:
            continue
        if min_vertices is not None and n < min_vertices:
            continue
        if symmetric is not None and symmetric == asym:
            continue
        entries.append((n, path.stem, path))
    return [p for _, _, p in sorted(entries)]


def load_collection(name: str, selection: str | None = None, **gtsplib_filters: Any) -> list[Instance]:
    """The instances of one family (from the committed datasets) or of GTSPLIB.

    For GTSPLIB, ``selection`` is a range over the filtered, size-ordered files or a comma
    list of instance names.
    """
    if name == GTSPLIB:
        files = gtsplib_files(**gtsplib_filters)
        if selection and re.search(r"[A-Za-z]", selection):
            wanted = [s.strip() for s in selection.split(",")]
            by_name = {p.stem: p for p in files}
            if any(w not in by_name for w in wanted):
                # A name the filters leave out narrows the list (``--config glns --min-vertices
                # 1000`` runs the study's large files); a name no file has is a typo.
                known = {p.stem for p in gtsplib_files(root=gtsplib_filters.get("root"))}
                unknown = [w for w in wanted if w not in known]
                if unknown:
                    raise ConfigError(f"unknown GTSPLIB instance {unknown[0]!r}")
                wanted = [w for w in wanted if w in by_name]
                if not wanted:
                    raise ConfigError("no GTSPLIB instance of the selection passes the vertex and symmetry filters")
            files = [by_name[w] for w in wanted]
        else:
            files = [files[i] for i in parse_selection(selection, len(files))]
        return [read_gtsplib(p) for p in files]
    if name not in ALL_FAMILIES:
        raise ConfigError(f"unknown family {name!r}; known: {', '.join(ALL_FAMILIES)}, {GTSPLIB}, all, paper")
    idx = parse_selection(selection, datasets.INSTANCES_PER_FAMILY)
    return [datasets.load(name, i) for i in idx]


def expand_families(names: list[str]) -> list[str]:
    """``all`` -> the 18 families, ``paper`` -> the paper's 13; other names kept in order,
    duplicates dropped."""
    groups = {"all": ALL_FAMILIES, "paper": FAMILIES}
    out: list[str] = []
    for name in names:
        for item in groups.get(name, [name]):
            if item not in out:
                out.append(item)
    return out
