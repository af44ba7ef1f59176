"""Code identity: a hash of the source a solve executes, blind to what cannot change a tour.

A run's identity (:mod:`gtspbench.identity.run_key`) includes its solver's *code hash*.  It covers the
module that defines the solver class, its parent packages, and, transitively, every module of
the project that those import (``import x.y`` and ``from x import y`` anywhere in a file,
found by parsing, not by running it), plus the data files the solver declares
(:attr:`gtspbench.solver_api.Solver.data_files`: model weights).  "The project" is
``gtspbench``, ``solvers`` and the solver's own top-level package; numpy or torch are left to
the recorded package versions.

What is left out, because it cannot change a tour:

- comments, docstrings, bare strings, type annotations and formatting: each module is hashed
  as its syntax tree without them (:func:`normalized_source`), so a reworded docstring or a
  new type hint retires no stored run;
- imports made inside a ``warm_up`` function (warm-up is never timed nor stored, and warms on
  generated instances: the generators are not on the solve path) and under
  ``if TYPE_CHECKING:``;
- this module, which only computes the hash.

Everything works on a :class:`SourceTree`, a mapping from top-level package to the folder
holding it, so the same hash can be computed for an old checkout (:mod:`gtspbench.identity.run_key`
re-keys stored runs of older commits this way) without importing it.  The full bytes of the
same files are hashed too (:func:`files_hash`), as provenance.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib.util
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

PROJECT_PACKAGES = ("gtspbench", "solvers")
# computes hashes; on no solve path (solver_api imports it for Solver.code_fingerprint)
EXCLUDED_MODULES = frozenset({"gtspbench.fingerprint"})
# functions whose imports are not followed: warm-up is never timed nor stored
UNFOLLOWED_FUNCTIONS = frozenset({"warm_up"})
# annotations that change behaviour (dataclasses read them): kept
_BEHAVIOURAL_ANNOTATION = re.compile(r"\b(ClassVar|InitVar)\b")


@dataclass(frozen=True)
class SourceTree:
    """Where each top-level package's source lives: ``{"gtspbench": Path("/repo"), ...}``."""

    roots: Mapping[str, Path]

    @classmethod
    def at(cls, root: Path, packages: Iterable[str] = PROJECT_PACKAGES) -> SourceTree:
        """A checkout at ``root`` (the folder that holds ``gtspbench/`` and ``solvers/``)."""
        return cls({name: Path(root) for name in packages})

    @classmethod
    def current(cls, module: str = "") -> SourceTree:
        """The running interpreter's project packages, and ``module``'s top-level package."""
        roots: dict[str, Path] = {}
        for name in {*PROJECT_PACKAGES, module.partition(".")[0]} - {""}:
            try:
                spec = importlib.util.find_spec(name)
            except (ImportError, ValueError):
                continue
            if spec is None:
                continue
            if spec.submodule_search_locations:
                roots[name] = Path(next(iter(spec.submodule_search_locations))).resolve().parent
            elif spec.origin and spec.origin.endswith(".py"):
                roots[name] = Path(spec.origin).resolve().parent
        return cls(roots)

    def file_of(self, module: str) -> Path | None:
        """The source file of ``module`` in this tree (a package's ``__init__.py``), or None."""
        top = module.partition(".")[0]
        root = self.roots.get(top)
        if root is None:
            return None
        base = root.joinpath(*module.split("."))
        for candidate in (base.with_suffix(".py"), base / "__init__.py"):
            if candidate.is_file():
                return candidate
        return None

    def is_package(self, module: str) -> bool:
        found = self.file_of(module)
        return found is not None and found.name == "__init__.py"


# --- one module --------------------------------------------------------------------------------
class _Normalizer(ast.NodeTransformer):
    """Drops bare strings (docstrings) and annotations that cannot change behaviour."""

    def generic_visit(self, node: ast.AST) -> ast.AST:
        super().generic_visit(node)
        body = getattr(node, "body", None)
        if isinstance(body, list):
            kept = [
                s
                for s in body
                if not (
                    isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant) and isinstance(s.value.value, str)
                )
            ]
            node.body = kept or [ast.Pass()]  # type: ignore[attr-defined]
        return node

    def visit_arg(self, node: ast.arg) -> ast.AST:
        node.annotation = None
        node.type_comment = None
        return node

    def _function(self, node: ast.FunctionDef | ast.AsyncFunctionDef) -> ast.AST:
        node.returns = None
        node.type_comment = None
        return self.generic_visit(node)

    visit_FunctionDef = _function
    visit_AsyncFunctionDef = _function

    def visit_AnnAssign(self, node: ast.AnnAssign) -> ast.AST:
        if not _BEHAVIOURAL_ANNOTATION.search(ast.unparse(node.annotation)):
            node.annotation = ast.Constant(value=None)
        return self.generic_visit(node)


def _parse(path: Path) -> ast.Module | None:
    try:
        return ast.parse(path.read_bytes(), filename=str(path))
    except (SyntaxError, ValueError):
        return None


@functools.lru_cache(maxsize=4096)
def _normalized(path: Path, stamp: tuple[int, int]) -> str:
    tree = _parse(path)
    if tree is None:  # not Python we can parse: its bytes decide
        return "bytes:" + hashlib.sha256(path.read_bytes()).hexdigest()
    return ast.dump(_Normalizer().visit(tree), annotate_fields=False, include_attributes=False)


def normalized_source(path: Path) -> str:
    """``path``'s syntax tree without comments, docstrings, annotations or layout."""
    stat = path.stat()
    return _normalized(path, (stat.st_mtime_ns, stat.st_size))


# --- the import closure --------------------------------------------------------------------------
def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _import_nodes(node: ast.AST) -> Iterable[ast.Import | ast.ImportFrom]:
    """Import statements under ``node``, skipping warm-up bodies and TYPE_CHECKING blocks."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            yield child
        elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) and child.name in UNFOLLOWED_FUNCTIONS:
            continue
        elif isinstance(child, ast.If) and _is_type_checking(child.test):
            yield from (n for s in child.orelse for n in _import_nodes_of(s))
        else:
            yield from _import_nodes(child)


def _import_nodes_of(statement: ast.stmt) -> Iterable[ast.Import | ast.ImportFrom]:
    if isinstance(statement, (ast.Import, ast.ImportFrom)):
        yield statement
    else:
        yield from _import_nodes(statement)


def _from_base(node: ast.ImportFrom, package: str) -> str:
    """The absolute module of ``from ... import``, relative levels resolved in ``package``."""
    base = node.module or ""
    if node.level:
        parts = package.split(".")
        parent = ".".join(parts[: len(parts) - node.level + 1])
        base = f"{parent}.{base}" if base else parent
    return base


def imported_names(tree: ast.Module, module: str, is_package: bool) -> set[str]:
    """Every module name that the file of ``module`` may import (submodules included)."""
    package = module if is_package else module.rpartition(".")[0]
    names: set[str] = set()
    for node in _import_nodes(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
            continue
        base = _from_base(node, package)
        names.add(base)
        names.update(f"{base}.{alias.name}" for alias in node.names)
    return {n for n in names if n}


def _with_parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts) + 1)]


def solve_path(tree: SourceTree, module: str) -> dict[str, Path]:
    """Module name -> file of everything ``module`` runs on import and, transitively, imports
    from the project (parent packages included: importing ``a.b`` runs ``a/__init__.py``)."""
    found: dict[str, Path] = {}
    todo = list(_with_parents(module))
    while todo:
        name = todo.pop()
        if name in found or name in EXCLUDED_MODULES:
            continue
        path = tree.file_of(name)
        if path is None:
            continue
        found[name] = path
        parsed = _parse(path)
        if parsed is None:
            continue
        for imported in imported_names(parsed, name, path.name == "__init__.py"):
            if imported.partition(".")[0] in tree.roots:
                todo.extend(_with_parents(imported))
    return dict(sorted(found.items()))


def data_files(tree: SourceTree, module: str, patterns: Iterable[str]) -> dict[str, Path]:
    """Relative name -> file of each file beside ``module`` whose path (relative to the module's
    folder, ``/``-separated) fully matches one of the regular expressions ``patterns``."""
    path = tree.file_of(module)
    compiled = [re.compile(p) for p in patterns]
    if path is None or not compiled:
        return {}
    folder = path.parent
    out = {}
    for file in sorted(folder.rglob("*")):
        rel = file.relative_to(folder).as_posix()
        if file.is_file() and "__pycache__" not in file.parts and any(p.fullmatch(rel) for p in compiled):
            out[f"{module.rpartition('.')[0] or module}/{rel}"] = file
    return out


# --- the hashes ---------------------------------------------------------------------------------
def code_hash(tree: SourceTree, module: str, patterns: Iterable[str] = ()) -> str:
    """A 12-hex-digit hash of the normalized solve path of ``module`` and its data files."""
    digest = hashlib.sha256()
    for name, path in solve_path(tree, module).items():
        digest.update(f"module {name}\0".encode())
        digest.update(normalized_source(path).encode() + b"\0")
    for name, path in data_files(tree, module, patterns).items():
        digest.update(f"data {name}\0".encode())
        digest.update(_file_digest(path) + b"\0")
    return digest.hexdigest()[:12]


def files_hash(tree: SourceTree, module: str, patterns: Iterable[str] = ()) -> str:
    """Provenance: the same files' full bytes (comments and docstrings included)."""
    digest = hashlib.sha256()
    files = {**solve_path(tree, module), **data_files(tree, module, patterns)}
    for name, path in sorted(files.items()):
        digest.update(name.encode() + b"\0" + _file_digest(path) + b"\0")
    return digest.hexdigest()[:12]


@functools.lru_cache(maxsize=4096)
def _file_digest_cached(path: Path, stamp: tuple[int, int]) -> bytes:
    digest = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.digest()


def _file_digest(path: Path) -> bytes:
    stat = path.stat()
    return _file_digest_cached(path, (stat.st_mtime_ns, stat.st_size))


# --- a solver class in a tree, without importing it ----------------------------------------------
def _class_def(tree: SourceTree, module: str, name: str, depth: int = 0) -> tuple[str, ast.ClassDef] | None:
    """Where class ``name`` (importable from ``module``) is defined, following re-exports."""
    path = tree.file_of(module)
    parsed = _parse(path) if path is not None and depth < 8 else None
    if parsed is None:
        return None
    for node in parsed.body:
        if isinstance(node, ast.ClassDef) and node.name == name:
            return module, node
    for node in parsed.body:
        if isinstance(node, ast.ImportFrom) and any((a.asname or a.name) == name for a in node.names):
            (alias,) = [a for a in node.names if (a.asname or a.name) == name]
            is_package = path is not None and path.name == "__init__.py"
            base = _from_base(node, module if is_package else module.rpartition(".")[0])
            if tree.file_of(f"{base}.{alias.name}") is not None:  # a module, not a class
                return None
            return _class_def(tree, base, alias.name, depth + 1)
    return None


def defining_module(tree: SourceTree, module: str, name: str) -> str | None:
    """The module that defines class ``name``, which ``module`` defines or re-exports."""
    found = _class_def(tree, module, name)
    return None if found is None else found[0]


def declared_version(tree: SourceTree, module: str, name: str) -> str:
    """The ``version = "..."`` a class declares in its body, or one of its bases defined in the
    same tree does; ``"1"`` (the base class's) if none."""
    seen = 0
    todo = [(module, name)]
    while todo and seen < 16:
        seen += 1
        found = _class_def(tree, *todo.pop(0))
        if found is None:
            continue
        where, node = found
        for statement in node.body:
            targets = (
                statement.targets
                if isinstance(statement, ast.Assign)
                else [statement.target]
                if isinstance(statement, ast.AnnAssign)
                else []
            )
            value = getattr(statement, "value", None)
            if any(isinstance(t, ast.Name) and t.id == "version" for t in targets) and isinstance(value, ast.Constant):
                return str(value.value)
        todo.extend((where, base.id) for base in node.bases if isinstance(base, ast.Name))
    return "1"
