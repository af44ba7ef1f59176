"""Code fingerprints: a hash of every file that decides a solver's behaviour.

A run's identity includes its solver's fingerprint, so a changed solver never reuses old
results.  The files are the solver's module (its whole package when it lives in one, data
such as model weights included) and, transitively, every module of the same project that
those files import (``import x.y`` and ``from x import y`` anywhere in a file, found by
parsing, not by running it).  "The same project" is the solver's top-level package plus
``gtspbench`` and ``solvers``, so a shared helper such as ``solvers/costs.py`` or the core's
tour validation cannot change unnoticed, while numpy or torch are left to the recorded
package versions.  Imports by computed name (``importlib.import_module(name)``) are not seen.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import inspect
from pathlib import Path

PROJECT_PACKAGES = ("gtspbench", "solvers")


def _module_file(name: str) -> Path | None:
    """The source file of module ``name`` without importing it, or None."""
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError, AttributeError):
        return None
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        return None
    return Path(spec.origin).resolve()


def _imported_names(path: Path, module: str) -> set[str]:
    """Every module name that ``path`` (the file of ``module``) may import."""
    try:
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except (SyntaxError, ValueError):
        return set()
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parent = ".".join(parts[: len(parts) - node.level + 1])
                base = f"{parent}.{base}" if base else parent
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)  # submodules
    return {n for n in names if n}


def _module_name(path: Path) -> str | None:
    """The dotted name of a file inside a package tree (walks up the ``__init__.py`` files)."""
    parts = [path.stem] if path.name != "__init__.py" else []
    folder = path.parent
    while (folder / "__init__.py").exists():
        parts.insert(0, folder.name)
        folder = folder.parent
    return ".".join(parts) or None


def project_files(module: str, root_file: Path) -> list[Path]:
    """The files behind ``module`` (at ``root_file``): its package's files when it is a
    submodule of a package that is not a project root, then everything imported, transitively,
    from the project packages."""
    top = module.partition(".")[0]
    packages = set(PROJECT_PACKAGES) | {top}
    files: set[Path] = set()
    owner = root_file.parent
    if (owner / "__init__.py").exists() and _module_name(owner / "__init__.py") not in packages:
        files.update(p.resolve() for p in owner.rglob("*")
                     if p.is_file() and "__pycache__" not in p.parts)
    else:
        files.add(root_file)
    todo = [(p, _module_name(p) or module) for p in files if p.suffix == ".py"]
    seen = {p for p, _ in todo}
    while todo:
        path, name = todo.pop()
        for imported in _imported_names(path, name):
            if imported.partition(".")[0] not in packages:
                continue
            found = _module_file(imported)
            if found is None or found in seen:
                continue
            seen.add(found)
            files.add(found)
            todo.append((found, imported))
    return sorted(files)


@functools.lru_cache(maxsize=None)
def _digest(files: tuple[Path, ...], base: Path | None) -> str:
    digest = hashlib.sha256()
    for path in files:
        name = path.name
        if base is not None:
            try:
                name = path.relative_to(base).as_posix()
            except ValueError:
                pass
        digest.update(name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def code_fingerprint(cls: type) -> str:
    """A 12-hex-digit hash of the files behind ``cls`` (see the module docstring)."""
    try:
        root_file = Path(inspect.getfile(cls)).resolve()
    except (TypeError, OSError):  # defined interactively: nothing to hash but its name
        return hashlib.sha256(cls.__qualname__.encode()).hexdigest()[:12]
    files = tuple(project_files(cls.__module__, root_file))
    base = Path(__file__).resolve().parents[1]
    return _digest(files, base)
