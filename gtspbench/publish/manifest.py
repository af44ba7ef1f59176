"""The rebuild manifest: a digest of everything the committed artifacts are computed from, and
the digest of each artifact, so `gtspbench rebuild --check` can answer in a second when no
input changed (it verifies each committed file against its recorded digest), and recomputes
everything (`rebuild.build`) when one did.

Inputs: the run export, the code and configs of gtspbench and solvers (a solver's capabilities
decide its rows), the model cards and training logs (the learning curve), the dataset manifest,
the recorded outputs (below), the README and docs pages outside their generated sections, the paper's source
(CLAIMS.md), and the versions of the libraries that format the numbers.  Only the standard
library is imported here: the quick path must stay quick.

Recorded outputs (:data:`RECORDED`): files of results/mmfl/ that their own command writes from
inputs other than the runs (the exact solver's certified optima of the validation sets, the
FLOP count of the training cost, MMFL's latency against throughput on the machine that ran
it), too slow to recompute in a check.  The manifest keeps each
one's digest and the digest of the code that writes it; the full check fails when a file
changed while that code did not (:func:`recorded_problems`).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import re
from fnmatch import fnmatch
from pathlib import Path

MANIFEST = "results/rebuild-manifest.json"
TIME_TO_QUALITY_DIR = "results/time-to-quality"
TIME_TO_QUALITY_STUDY = "time-to-quality"
MMFL_DIR = "results/mmfl"
MMFL_CHECKPOINTS = "solvers/mmfl/checkpoints"


def time_to_quality_dir(study: str) -> str:
    """Where a time-to-quality study's report is committed: the main study's folder, and a
    folder named after the study inside it for every other (one generated folder for all)."""
    return TIME_TO_QUALITY_DIR if study == TIME_TO_QUALITY_STUDY else f"{TIME_TO_QUALITY_DIR}/{study}"


GENERATED_DIRS = ("results/tables", "results/figures", TIME_TO_QUALITY_DIR, MMFL_DIR)
# recorded output (a glob under the root) -> (its command, "{size}" from the name; its inputs)
RECORDED = {
    f"{MMFL_DIR}/validation-optima-n*-m*.csv": (
        "python -m solvers.mmfl.learning_curve certify --size {size}",
        ("solvers/mmfl/learning_curve.py", "solvers/mmfl/train.py", "solvers/mmfl/problem.py", "solvers/exact/*.py"),
    ),
    f"{MMFL_DIR}/training_cost.csv": (
        f"python -m solvers.mmfl.cost > {MMFL_DIR}/training_cost.csv",
        ("solvers/mmfl/*.py",),
    ),
    f"{MMFL_DIR}/latency_throughput.csv": (
        f"python -m solvers.mmfl.latency --out {MMFL_DIR}/latency_throughput.csv",
        ("solvers/mmfl/*.py",),
    ),
}
PAGES = ("README.md", "docs/*.md")  # the pages that may hold generated sections (globs)
_SECTION = re.compile(r"(<!-- ([\w-]+):start -->).*?(<!-- \2:end -->)", re.S)
_LIBRARIES = ("pandas", "numpy", "scipy")


def text_digest(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def _input_files(root: Path) -> list[Path]:
    files = [
        *root.glob("gtspbench/**/*.py"),
        *root.glob("gtspbench/configs/*.yaml"),
        *root.glob("solvers/**/*.py"),
        *root.glob(f"{MMFL_CHECKPOINTS}/**/*.json"),
        *root.glob(f"{MMFL_CHECKPOINTS}/**/*.log.csv"),
        *root.glob(f"{MMFL_CHECKPOINTS}/*.pt"),
        root / "results" / "identity" / "equivalences.csv",  # which runs are current
        *(root / r for r in recorded_files(root)),
        root / "pyproject.toml",
        root / "datasets" / "manifest.csv",
    ]
    return sorted(p for p in files if p.is_file() and "__pycache__" not in p.parts)


def inputs_digest(root: Path, runs: Path, paper: Path) -> str:
    h = hashlib.sha256()
    for path in [runs, *_input_files(root)]:
        h.update(str(path.relative_to(root) if path.is_relative_to(root) else path.name).encode())
        h.update(hashlib.sha256(path.read_bytes()).digest())
    for page in pages(root):
        h.update(str(page.relative_to(root)).encode())
        h.update(_SECTION.sub(r"\1\3", page.read_text()).encode())
    h.update(hashlib.sha256(paper.read_bytes()).digest() if paper.exists() else b"no paper")
    for lib in _LIBRARIES:
        try:
            h.update(f"{lib} {importlib.metadata.version(lib)}".encode())
        except importlib.metadata.PackageNotFoundError:
            h.update(f"{lib} absent".encode())
    return h.hexdigest()


def pages(root: Path) -> list[Path]:
    """The README and docs pages under ``root`` (:data:`PAGES`), in a fixed order."""
    return sorted(p for pattern in PAGES for p in root.glob(pattern) if p.is_file())


def manifest_text(
    inputs: str, artifacts: dict[str, str], figures: list[str], recorded: dict[str, dict[str, str]] | None = None
) -> str:
    """``artifacts``: path -> text; ``figures``: the PNG paths that must exist; ``recorded``:
    :func:`recorded_digests`."""
    return (
        json.dumps(
            {
                "inputs": inputs,
                "artifacts": {p: text_digest(t) for p, t in sorted(artifacts.items())},
                "figures": sorted(figures),
                "recorded": dict(sorted((recorded or {}).items())),
            },
            indent=1,
        )
        + "\n"
    )


def _recorded_entry(rel: str) -> tuple[str, tuple[str, ...]] | None:
    """(command, inputs) of a recorded output's path, None for any other path."""
    for pattern, (command, inputs) in RECORDED.items():
        if fnmatch(rel, pattern):
            size = re.search(r"n\d+-m\d+", Path(rel).name)
            return command.format(size=size.group() if size else "?"), inputs
    return None


def recorded_files(root: Path) -> dict[str, tuple[str, tuple[str, ...]]]:
    """Each recorded output under ``root``: path -> (its command, its inputs' globs)."""
    found = {}
    for pattern in RECORDED:
        for file in sorted(root.glob(pattern)):
            rel = str(file.relative_to(root))
            entry = _recorded_entry(rel)
            assert entry is not None  # globbed by one of its patterns, so it matches one
            found[rel] = entry
    return found


def _recorded_inputs_digest(root: Path, inputs: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for file in sorted({f for g in inputs for f in root.glob(g) if f.is_file()}):
        h.update(str(file.relative_to(root)).encode())
        h.update(hashlib.sha256(file.read_bytes()).digest())
    return h.hexdigest()


def recorded_digests(root: Path) -> dict[str, dict[str, str]]:
    """Each recorded output: the digest of its text and of its inputs (for the manifest)."""
    return {
        rel: {"digest": text_digest((root / rel).read_text()), "inputs": _recorded_inputs_digest(root, inputs)}
        for rel, (_, inputs) in recorded_files(root).items()
    }


def recorded_problems(root: Path) -> list[str]:
    """A problem line for each recorded output of the committed manifest that is missing, or
    that changed while its inputs did not.  (One whose inputs changed too was rerun, or should
    be: the manifest is stale, and ``gtspbench rebuild`` records it again.)"""
    try:
        recorded = json.loads((root / MANIFEST).read_text()).get("recorded", {})
    except (OSError, ValueError):
        return []
    problems = []
    for rel, was in sorted(recorded.items()):
        entry = _recorded_entry(rel)
        if entry is None:
            continue
        command, inputs = entry
        file = root / rel
        if not file.exists():
            problems.append(f"{rel}: missing (a recorded output of `{command}`)")
        elif text_digest(file.read_text()) != was.get("digest") and _recorded_inputs_digest(root, inputs) == was.get(
            "inputs"
        ):
            problems.append(
                f"{rel}: changed without its inputs ({', '.join(inputs)}); rerun `{command}`, then `gtspbench rebuild`"
            )
    return problems


def quick_check(root: Path, runs: Path, paper: Path) -> list[str] | None:
    """The problems with the committed artifacts, when the recorded inputs digest still holds;
    None when it does not (or there is no manifest): then only a full rebuild can tell."""
    path = root / MANIFEST
    try:
        recorded = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if recorded.get("inputs") != inputs_digest(root, runs, paper):
        return None
    problems = []
    for rel, digest in recorded["artifacts"].items():
        file = root / rel
        if not file.exists():
            problems.append(f"{rel}: missing")
        elif text_digest(file.read_text()) != digest:
            problems.append(f"{rel}: differs from its rebuild")
    for rel in recorded["figures"]:
        if not (root / rel).exists():
            problems.append(f"{rel}: missing")
    expected = set(recorded["artifacts"]) | set(recorded["figures"]) | {MANIFEST} | set(recorded.get("recorded", {}))
    return problems + recorded_problems(root) + stale_files(root, expected)


def ungenerated_files(root: Path, expected: set[str], kept: list[str] | tuple[str, ...] = ()) -> list[str]:
    """The files of the generated folders that nothing generates (``kept``: folders not built
    in this rebuild, left as committed)."""
    return [
        rel
        for folder in GENERATED_DIRS
        if folder not in kept
        for file in sorted((root / folder).rglob("*"))
        if file.is_file() and (rel := str(file.relative_to(root))) not in expected
    ]


def stale_files(root: Path, expected: set[str], kept: list[str] | tuple[str, ...] = ()) -> list[str]:
    """A problem line for each file of a generated folder that nothing generates."""
    return [f"{rel}: not generated by any study (stale)" for rel in ungenerated_files(root, expected, kept)]
