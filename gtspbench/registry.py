"""Solvers by name: the one place where the core finds a solver.

Three ways in, one lookup:

- Python entry points of the group ``gtspbench.solvers`` (the built-in solvers are declared
  in gtspbench's own ``pyproject.toml``; any installed package can add names of its own);
- a ``module.path:ClassName`` spec, imported from the working directory or the environment;
- classes registered at run time with :func:`register` (test solvers).

A solver's module is imported only when it is used, so a missing optional dependency hides
that solver (with the extra that installs it), never the harness.
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import os
import re
import sys
from collections.abc import Callable
from typing import Any

from gtspbench.errors import ConfigError, MissingDependencyError, did_you_mean
from gtspbench.solver_api import Solver, SolverKind

GROUP = "gtspbench.solvers"
COMMAND_GROUP = "gtspbench.commands"  # subcommands a solver package brings (the MMFL trainer)
DISTRIBUTION = "gtspbench"
_CLASS_SPEC = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")

_registered: dict[str, type[Solver]] = {}


def register(cls: type[Solver]) -> type[Solver]:
    """Register a solver class at run time (test solvers, notebooks); usable as a decorator."""
    _registered[cls.name] = cls
    return cls


@functools.lru_cache(maxsize=1)
def _entry_points() -> dict[str, importlib.metadata.EntryPoint]:
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=GROUP)}


@functools.lru_cache(maxsize=1)
def _extras_by_module() -> dict[str, str]:
    """Top-level module -> the gtspbench extra that installs it, read from our own metadata
    (``Requires-Dist: elkai>=2; extra == "lkh"``), so the hint never drifts from pyproject."""
    try:
        requires = importlib.metadata.requires(DISTRIBUTION) or []
    except importlib.metadata.PackageNotFoundError:
        return {}
    extras: dict[str, str] = {}
    for line in requires:
        found = re.match(r"^([A-Za-z0-9_.-]+).*extra\s*==\s*['\"]([\w-]+)['\"]", line)
        if found and found.group(2) not in ("all", "test"):
            extras.setdefault(found.group(1).lower().replace("-", "_"), found.group(2))
    return extras


def is_class_spec(name: str) -> bool:
    """``module.path:ClassName`` rather than a registered name."""
    return bool(_CLASS_SPEC.match(name))


def missing_dependency(solver: str, module: str) -> MissingDependencyError:
    """The error for a solver whose library ``module`` is not installed, naming its extra."""
    return MissingDependencyError(solver, module, _extras_by_module().get(module.lower()))


def _unavailable(name: str, exc: ImportError) -> ConfigError:
    missing = (getattr(exc, "name", None) or "").partition(".")[0]
    if missing:
        return missing_dependency(name, missing)
    return ConfigError(f"solver {name!r} is not available: {exc}")


def _import_class(name: str, target: str) -> type[Solver]:
    module_name, _, class_name = target.partition(":")
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.append(os.getcwd())  # specs name modules of the user's working directory
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        missing = getattr(exc, "name", None) or ""
        if name == target and (module_name + ".").startswith(missing + "."):
            raise ConfigError(f"solver {name!r}: no module {missing!r}") from None
        raise _unavailable(name, exc) from exc
    cls = getattr(module, class_name, None)
    if not (isinstance(cls, type) and issubclass(cls, Solver)):
        raise ConfigError(f"solver {name!r}: {target} is not a gtspbench Solver subclass")
    return cls


def solver_class(name: str) -> type[Solver]:
    """The class behind ``name``; a :class:`ConfigError` says why it is not available."""
    if name in _registered:
        return _registered[name]
    entry = _entry_points().get(name)
    if entry is not None:
        return _import_class(name, entry.value)
    if is_class_spec(name):
        return _import_class(name, name)
    raise ConfigError(
        f"unknown solver {name!r}; known: {', '.join(names())} (or module.path:ClassName){did_you_mean(name, names())}"
    )


def kind_of(name: str) -> SolverKind | None:
    """The kind of the runs stored under solver name ``name``: its class's; ``external`` for
    tours scored from files (``gtspbench evaluate`` stores them under that very name, which no
    solver has); None when the class cannot be loaded here (not installed)."""
    if name == SolverKind.EXTERNAL.value and name not in names():
        return SolverKind.EXTERNAL
    try:
        return SolverKind(solver_class(name).kind)
    except (ConfigError, ValueError):
        return None


def command_names() -> list[str]:
    """Subcommands declared by installed packages (``gtspbench train``)."""
    return [ep.name for ep in importlib.metadata.entry_points(group=COMMAND_GROUP)]


def command(name: str) -> Callable[[list[str]], int]:
    """The ``main(argv) -> exit status`` of the subcommand ``name``."""
    (entry,) = [ep for ep in importlib.metadata.entry_points(group=COMMAND_GROUP) if ep.name == name]
    try:
        return entry.load()
    except ImportError as exc:
        raise _unavailable(f"gtspbench {name}", exc) from exc


def get(name: str, **options: Any) -> Solver:
    """An instance of the solver ``name`` with ``options`` (checked by its constructor)."""
    return solver_class(name)(**options)


def names() -> list[str]:
    """Every registered name, available or not."""
    return list(_entry_points()) + [n for n in _registered if n not in _entry_points()]


def available() -> dict[str, str | None]:
    """name -> None if the solver can be used, else the reason it cannot.  Each solver is
    built once without options (constructors are cheap), so a library that is imported only
    when needed is found missing too; one that needs options (``command``) is available."""
    status: dict[str, str | None] = {}
    for name in names():
        try:
            solver_class(name)()
            status[name] = None
        except MissingDependencyError as exc:
            status[name] = str(exc)
        except ConfigError as exc:
            status[name] = None if _loads(name) else str(exc)
    return status


def _loads(name: str) -> bool:
    try:
        solver_class(name)
    except ConfigError:
        return False
    return True
