"""The project's modules import one another without a cycle (function-local imports included,
since they only hide a cycle), and only downwards: benchmarks -> solvers -> gtspbench, and
within gtspbench by its layers (docs/layout.md)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("gtspbench", "solvers", "benchmarks")
# gtspbench's layers, lowest first: a module imports only its own layer and earlier ones
LAYERS = ("core", "instances", "identity", "run", "analysis", "paper", "publish", "api/cli")
CORE = {"errors", "instance", "paths", "fingerprint", "solver_api", "registry", "store"}
TOP = {"api", "cli"}  # with the package itself


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}


def _imports(path: Path, name: str, known: set[str]) -> set[str]:
    """Project modules that ``path`` imports anywhere in its body (``from a import b`` names
    module ``a.b`` when that is a module, else ``a``)."""
    out: set[str] = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        for target in targets:
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target != name:
                out.add(target)
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules)
    return {name: _imports(path, name, known) for name, path in modules.items()}


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of imports, ignoring a module's import of its own parent package (a package's
    __init__ re-exporting its modules is not a cycle a reader has to untangle)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def edges(name: str) -> list[str]:
        return sorted(t for t in graph[name] if not name.startswith(t + ".") and not t.startswith(name + "."))

    def visit(name: str) -> list[str] | None:
        state[name] = 1
        stack.append(name)
        for target in edges(name):
            if state.get(target) == 1:
                return stack[stack.index(target) :] + [target]
            if target not in state:
                found = visit(target)
                if found:
                    return found
        stack.pop()
        state[name] = 2
        return None

    for name in sorted(graph):
        if name not in state:
            found = visit(name)
            if found:
                return found
    return None


def test_no_import_cycle():
    cycle = _find_cycle(_graph())
    assert cycle is None, " -> ".join(cycle or [])


@pytest.mark.parametrize(
    "lower, upper", [("gtspbench", "solvers"), ("gtspbench", "benchmarks"), ("solvers", "benchmarks")]
)
def test_imports_point_one_way(lower, upper):
    wrong = sorted(
        f"{name} imports {target}"
        for name, targets in _graph().items()
        if name.split(".")[0] == lower
        for target in targets
        if target.split(".")[0] == upper
    )
    assert not wrong, wrong


def test_the_cycle_finder_finds_a_cycle():
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set()}) is None


def _layer(module: str) -> str:
    """A gtspbench module's layer: core (a top-level module of CORE), api/cli (the package
    itself, api, cli), else its subpackage's name (which must be one of LAYERS)."""
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in TOP:
        return "api/cli"
    return "core" if parts[1] in CORE else parts[1]


def _layer_violations(graph: dict[str, set[str]]) -> list[str]:
    rank = {layer: i for i, layer in enumerate(LAYERS)}
    return sorted(
        f"{name} ({_layer(name)}) imports {target} ({_layer(target)})"
        for name, targets in graph.items()
        if name.split(".")[0] == "gtspbench"
        for target in targets
        if target.split(".")[0] == "gtspbench" and rank[_layer(target)] > rank[_layer(name)]
    )


def test_every_gtspbench_module_is_in_a_layer():
    unplaced = sorted(m for m in _graph() if m.split(".")[0] == "gtspbench" and _layer(m) not in LAYERS)
    assert not unplaced, f"add each to LAYERS or CORE (and docs/layout.md): {unplaced}"


def test_gtspbench_imports_only_its_own_layer_or_earlier_ones():
    wrong = _layer_violations(_graph())
    assert not wrong, wrong


def test_the_layer_check_finds_an_upward_import():
    graph = {
        "gtspbench.store": {"gtspbench.errors"},
        "gtspbench.instances.gtsplib": {"gtspbench.run.runner", "gtspbench.instance"},
        "gtspbench.run.runner": {"gtspbench.identity.run_key"},
        "gtspbench.cli": {"gtspbench.publish.rebuild"},
    }
    assert _layer_violations(graph) == ["gtspbench.instances.gtsplib (instances) imports gtspbench.run.runner (run)"]
