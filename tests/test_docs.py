"""The README and docs/ stay true to the tree: docs/layout.md names every module and only
modules that exist, every relative link and anchor resolves, the README's test command is the
one CI runs, and docs/store.md lists the store's columns."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *sorted(DOCS.glob("*.md"))]
_ROW_PATH = re.compile(r"^\| `([^`]+)` \|", re.M)  # a table row's first cell, one path in backticks
_LINK = re.compile(r"\]\(([^)\s]+)\)")


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix() + ("/" if path.is_dir() else "")


def _modules() -> set[str]:
    """Every module of gtspbench/ (packages by their folder), and every entry of solvers/."""
    found = set()
    for path in (ROOT / "gtspbench").rglob("*.py"):
        if "__pycache__" in path.parts:
            continue
        if path.name != "__init__.py":
            found.add(_rel(path))
        elif path.parent != ROOT / "gtspbench":
            found.add(_rel(path.parent))
    found.add("gtspbench/__init__.py")  # the package itself: it re-exports the API
    for path in (ROOT / "solvers").iterdir():
        if (path.suffix == ".py" and path.name != "__init__.py") or (path / "__init__.py").is_file():
            found.add(_rel(path))
    return found


def _listed(text: str) -> set[str]:
    return set(_ROW_PATH.findall(text))


def test_the_layout_page_lists_every_module_and_only_existing_paths():
    listed = _listed((DOCS / "layout.md").read_text())
    missing = sorted(_modules() - listed)
    gone = sorted(p for p in listed if "{" not in p and not (ROOT / p).exists())
    assert not missing, f"docs/layout.md lacks {missing}"
    assert not gone, f"docs/layout.md lists paths that do not exist: {gone}"


def test_the_layout_check_sees_a_missing_and_a_stale_row():
    assert _listed("| `gtspbench/errors.py` | x |\n| `gtspbench/gone.py` | y |\n") == {
        "gtspbench/errors.py",
        "gtspbench/gone.py",
    }
    assert "gtspbench/run/runner.py" in _modules() and "gtspbench/run/" in _modules()
    assert "solvers/lkh/" in _modules() and "solvers/lkh/solver.py" not in _modules()


def test_the_layout_page_states_the_layer_order():
    text = (DOCS / "layout.md").read_text()
    assert "core < instances < identity < run < analysis < paper < publish < api/cli" in text


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    return {_slug(h) for h in re.findall(r"^#+ (.+)$", page.read_text(), re.M)}


@pytest.mark.parametrize("page", PAGES, ids=lambda p: _rel(p))
def test_every_relative_link_and_anchor_resolves(page):
    broken = []
    for target in _LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target):  # a URL
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists() or (anchor and dest.suffix == ".md" and anchor not in _anchors(dest)):
            broken.append(target)
    assert not broken, f"{_rel(page)}: broken links {broken}"


def test_the_readme_test_command_is_what_ci_runs():
    setup = re.search(r"## Set-up.*?```\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert setup, "README.md has no Set-up code block"
    commands = [line.split("#")[0].strip() for line in setup.group(1).splitlines()]
    test_command = next(c for c in commands if c.startswith("make test"))
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test_command in ci
    assert re.search(rf"^{test_command.split()[1]}:", (ROOT / "Makefile").read_text(), re.M)


def test_the_store_page_lists_every_column():
    from gtspbench.store import ROW_COLUMNS

    rows = re.findall(r"^\| (`[^|]+`) \|", (DOCS / "store.md").read_text(), re.M)
    documented = {name for cell in rows for name in re.findall(r"`(\w+)`", cell)}
    assert documented == {"id", *ROW_COLUMNS}


def test_the_readme_links_every_docs_page():
    linked = set(_LINK.findall((ROOT / "README.md").read_text()))
    unlinked = sorted(_rel(page) for page in DOCS.glob("*.md") if _rel(page) not in linked)
    assert not unlinked, f"README.md's docs table lacks {unlinked}"
