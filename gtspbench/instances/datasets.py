"""The committed family datasets: 30 GTSPLIB-format files per family plus a manifest.

Files are written with full-precision coordinates and ``EDGE_WEIGHT_TYPE : EXACT_2D`` (never
TSPLIB's integer rounding, which would destroy distances in [0, 1]).  ``verify`` regenerates
every instance from its seed and compares checksums, so a change to a generator cannot go
unnoticed.
"""

from __future__ import annotations

import csv
import functools
import hashlib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gtspbench.errors import ConfigError, FormatError
from gtspbench.instance import Instance
from gtspbench.instances.families import ALL_FAMILIES, generate
from gtspbench.instances.gtsplib import decode_instance, format_gtsplib, parse_gtsplib
from gtspbench.instances.input_limits import read_instance_bytes
from gtspbench.paths import datasets_dir

INSTANCES_PER_FAMILY = 30
MANIFEST_FIELDS = ["family", "index", "seed", "n", "m", "size_min", "size_mean", "size_max", "file", "sha256"]


def _text(instance: Instance) -> str:
    src = instance.source
    return format_gtsplib(
        instance, comment=(f"gtspbench family={src['family']} index={src['index']} seed={src['seed']}")
    )


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def instance_path(family: str, index: int, root: Path | None = None) -> Path:
    return (root or datasets_dir()) / family / f"{family}-{index:03d}.gtsp"


def build(root: Path | None = None, families: Iterable[str] = ALL_FAMILIES, count: int = INSTANCES_PER_FAMILY) -> Path:
    """Write every family's instances and the manifest; returns the manifest's path."""
    root = root or datasets_dir()
    rows = []
    for family in families:
        (root / family).mkdir(parents=True, exist_ok=True)
        for index in range(count):
            inst = generate(family, index)
            text = _text(inst)
            path = instance_path(family, index, root)
            path.write_text(text)
            sizes = inst.cluster_sizes[1:]
            rows.append(
                {
                    "family": family,
                    "index": index,
                    "seed": inst.source["seed"],
                    "n": inst.n - 1,
                    "m": inst.m - 1,
                    "size_min": int(sizes.min()),
                    "size_mean": f"{sizes.mean():.3f}",
                    "size_max": int(sizes.max()),
                    "file": str(path.relative_to(root)),
                    "sha256": _sha256(text),
                }
            )
    manifest = root / "manifest.csv"
    with manifest.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, MANIFEST_FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    return manifest


def manifest(root: Path | None = None) -> list[dict[str, Any]]:
    path = (root or datasets_dir()) / "manifest.csv"
    if not path.exists():
        raise ConfigError(f"{path}: no dataset manifest; run `gtspbench datasets build`")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    for line, row in enumerate(rows, start=2):
        if set(row) != set(MANIFEST_FIELDS) or None in row.values():
            raise FormatError(str(path), line, f"expected the columns {', '.join(MANIFEST_FIELDS)}")
    return rows


@dataclass
class Mismatch:
    family: str
    index: int
    problem: str


def verify(root: Path | None = None) -> list[Mismatch]:
    """Regenerate every manifest entry; report files or checksums that differ."""
    root = root or datasets_dir()
    problems = []
    for row in manifest(root):
        family, index = row["family"], int(row["index"])
        text = _text(generate(family, index))
        path = root / row["file"]
        if _sha256(text) != row["sha256"]:
            problems.append(Mismatch(family, index, "regenerated instance differs from the manifest"))
        elif not path.exists() or _sha256(path.read_text()) != row["sha256"]:
            problems.append(Mismatch(family, index, f"{path} differs from the manifest"))
    return problems


@functools.lru_cache(maxsize=8)
def _checksums(root: Path, stamp: tuple[int, int]) -> dict[str, str]:
    return {row["file"]: row["sha256"] for row in manifest(root)}


def load(family: str, index: int, root: Path | None = None) -> Instance:
    """Instance ``index`` of ``family`` from its committed file, refused when the file is not
    the one its manifest records (an edited dataset must not pass for the committed one)."""
    if family not in ALL_FAMILIES:
        raise ConfigError(f"unknown family {family!r}; known: {', '.join(ALL_FAMILIES)}")
    root = (root or datasets_dir()).resolve()
    path = instance_path(family, index, root)
    if not path.exists():
        raise ConfigError(f"{path}: missing; run `gtspbench datasets build`")
    listed = root / "manifest.csv"
    stat = listed.stat() if listed.exists() else None
    expected = (
        _checksums(root, (stat.st_mtime_ns, stat.st_size)).get(path.relative_to(root).as_posix()) if stat else None
    )
    if expected is None:
        raise FormatError(str(path), None, f"not listed in {listed}; run `gtspbench datasets build`")
    data = read_instance_bytes(path)  # read once: hashed, then parsed
    if hashlib.sha256(data).hexdigest() != expected:
        raise FormatError(
            str(path),
            None,
            f"its sha256 is not the one {listed} records: the "
            "file was edited (restore it, or rebuild with `gtspbench datasets build`)",
        )
    # verified: its COMMENT's family, index and seed are the generator's
    return parse_gtsplib(decode_instance(data, path), str(path), name=path.stem, provenance=True)
