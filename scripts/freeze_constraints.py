"""Write constraints.txt: `pip freeze --exclude-editable` of this environment, kept to
gtspbench's dependency closure (its requirements with the extras ``all`` and ``test``, and
theirs, as installed here), so `make` installs the versions the committed results were made
with, not whatever the registry serves that day.

    python scripts/freeze_constraints.py [--pin torch==2.15.0 ...] > constraints.txt

``--pin NAME==VERSION`` replaces one package's frozen version (the results' torch, where the
environment has a newer one).  Its release's requirements are then followed: a frozen version
it rejects is replaced by the release pip picks for that requirement (torch pins its CUDA
libraries exactly), and so on; each look-up is a ``pip install --dry-run --no-deps --report``
(nothing installed).  The pins are checked to resolve together before they are printed.
Needs Python >= 3.11 (tomllib).
"""

from __future__ import annotations

import argparse
import importlib.metadata as metadata
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import tomllib
from packaging.requirements import Requirement

DISTRIBUTION = "gtspbench"
EXTRAS = ("all", "test")
ROOT = Path(__file__).resolve().parents[1]


def canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def project_requirements(pyproject: Path = ROOT / "pyproject.toml") -> list[str]:
    """gtspbench's requirements as its metadata would list them, read from ``pyproject.toml``
    (not from the installed metadata, which lags behind an edit until the next install)."""
    project = tomllib.loads(pyproject.read_text())["project"]
    lines = list(project.get("dependencies", []))
    for extra, deps in project.get("optional-dependencies", {}).items():
        for dep in deps:
            spec, _, marker = dep.partition(";")
            marker = f"({marker.strip()}) and " if marker.strip() else ""
            lines.append(f'{spec.strip()}; {marker}extra == "{extra}"')
    return lines


def closure(root: str, extras: tuple[str, ...] = ()) -> set[str]:
    """Canonical names of every installed distribution ``root[extras]`` needs, transitively."""
    seen: set[str] = set()
    done: set[tuple[str, frozenset[str]]] = set()
    todo = [(root, frozenset(extras))]
    while todo:
        name, wanted = todo.pop()
        if (canonical(name), wanted) in done:
            continue
        done.add((canonical(name), wanted))
        try:
            requires = project_requirements() if canonical(name) == DISTRIBUTION else metadata.requires(name) or []
        except metadata.PackageNotFoundError:
            continue
        for line in requires:
            req = Requirement(line)
            envs = [{"extra": e} for e in wanted] or [{"extra": ""}]
            if req.marker is not None and not any(req.marker.evaluate(env) for env in envs):
                continue
            if canonical(req.name) != DISTRIBUTION:  # gtspbench[all] names gtspbench[lkh, ...]
                seen.add(canonical(req.name))
            todo.append((req.name, frozenset(req.extras)))
    return seen


def _pip_dry_run(args: list[str]) -> list[dict]:
    """The items pip would install (``--dry-run --report``: nothing is installed)."""
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "report.json"
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "pip",
                "install",
                "--dry-run",
                "--quiet",
                "--ignore-installed",
                *args,
                "--report",
                str(report),
            ],
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            sys.exit(f"freeze_constraints: pip {' '.join(args)}: {done.stderr.strip()}")
        return json.loads(report.read_text())["install"]


def release(spec: str) -> tuple[str, str, list[str]]:
    """(name, version, requirements) of the release pip picks for ``spec`` alone."""
    (item,) = _pip_dry_run(["--no-deps", spec])
    meta = item["metadata"]
    return meta["name"], meta["version"], meta.get("requires_dist") or []


def apply_pins(chosen: dict[str, tuple[str, str]], pinned: list[str]) -> None:
    """Follow the requirements of each pinned (or re-chosen) release: a frozen version it
    rejects is replaced by the release pip picks for the requirement (torch pins its CUDA
    libraries exactly), whose own requirements are then followed in turn."""
    todo = [(key, frozenset()) for key in pinned]
    while todo:
        key, extras = todo.pop()
        name, version = chosen[key]
        for line in release(f"{name}=={version}")[2]:
            req = Requirement(line)
            envs = [{"extra": e} for e in extras] or [{"extra": ""}]
            if req.marker is not None and not any(req.marker.evaluate(env) for env in envs):
                continue
            dep = canonical(req.name)
            if dep in chosen and req.specifier.contains(chosen[dep][1], prereleases=True):
                if req.extras:
                    todo.append((dep, frozenset(req.extras)))
                continue
            dep_name, dep_version, _ = release(f"{req.name}{req.specifier}")
            chosen[dep] = (dep_name, dep_version)
            todo.append((dep, frozenset(req.extras)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--pin", action="append", default=[], metavar="NAME==VERSION", help="replace the frozen version of one package"
    )
    args = parser.parse_args(argv)
    pins = {}
    for pin in args.pin:
        name, eq, version = pin.partition("==")
        if not eq or not name or not version:
            parser.error(f"--pin {pin!r}: expected NAME==VERSION")
        pins[canonical(name)] = (name, version)
    needed = closure(DISTRIBUTION, EXTRAS)
    if set(pins) - needed:
        parser.error(f"--pin of packages outside the closure: {', '.join(set(pins) - needed)}")
    frozen = {}
    for line in subprocess.run(
        [sys.executable, "-m", "pip", "freeze", "--exclude-editable"], capture_output=True, text=True, check=True
    ).stdout.splitlines():
        name, eq, version = line.partition("==")
        if eq and canonical(name) in needed:
            frozen[canonical(name)] = (name, version)
    chosen = {**frozen, **pins}
    apply_pins(chosen, list(pins))
    with tempfile.TemporaryDirectory() as tmp:  # the pins resolve together
        path = Path(tmp) / "constraints.txt"
        path.write_text("".join(f"{n}=={v}\n" for n, v in chosen.values()))
        _pip_dry_run(["-c", str(path), "-e", f"{ROOT}[{','.join(EXTRAS)}]"])
    print(
        f"# pip freeze --exclude-editable kept to gtspbench[{','.join(EXTRAS)}]'s dependency "
        "closure (scripts/freeze_constraints.py; README: Reproducing the environment)"
    )
    print("\n".join(f"{n}=={v}" for _, (n, v) in sorted(chosen.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
