"""Sweep configurations from YAML (or from CLI flags, which build the same structure).

Keys: ``families`` (names, ``all``, ``gtsplib``), ``instances`` (``0-29``), ``gtsplib``
(``max_vertices``, ``min_vertices``, ``symmetric``, ``instances``), ``solvers`` (names,
``name:key=value`` specs, mappings with ``name``/``options``/``label``/``budget``, or
``available`` for every loadable solver), ``seeds``, ``budget`` (``time_limit``,
``time_per_cluster``, ``work_limit``; or a list of such), ``solver_budgets`` (solver name ->
budget, overriding ``budget`` for that solver, e.g. the exact solver), ``order`` (``solver``,
the default, ``limit`` or ``instance``: see :attr:`gtspbench.runner.Sweep.order`), ``workers``, ``store``,
``tables`` (the report's tables, keys of :data:`gtspbench.paper_layout.TABLES`; the sweep ignores it).
Unknown keys, duplicate keys and bad values are errors that name the file and line.
"""
from __future__ import annotations

import math
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import yaml

from gtspbench import registry
from gtspbench.collections import GTSPLIB, expand_families, load_collection
from gtspbench.errors import ConfigError, FormatError, GtspbenchError, UnavailableError
from gtspbench.families import ALL_FAMILIES
from gtspbench.paths import default_store
from gtspbench.runner import MAX_COUNT, ORDERS, BudgetSpec, SolverSpec, Sweep

MAX_WORKERS = 1024

CONFIG_KEYS = {"families", "instances", "gtsplib", "solvers", "solver_budgets", "seeds", "budget",
               "order", "workers", "store", "tables"}
BUDGET_KEYS = {"time_limit", "time_per_cluster", "work_limit"}
GTSPLIB_KEYS = {"max_vertices", "min_vertices", "symmetric", "instances"}


class _UniqueKeyLoader(yaml.SafeLoader):
    """A YAML loader that refuses duplicate mapping keys (PyYAML keeps the last silently)."""

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (first on line {seen[key] + 1})",
                    key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep)


@dataclass
class RunConfig:
    sweep: Sweep
    workers: int
    store: Path
    # (spec, why) of the external programs this machine lacks: not run here, but their stored
    # runs are still rows of the study's tables (a clone without the C++ GLNS reports its
    # committed runs)
    unavailable: tuple[tuple[SolverSpec, str], ...] = ()

    @property
    def unavailable_specs(self) -> list[SolverSpec]:
        return [spec for spec, _ in self.unavailable]

    def skip_notices(self) -> list[str]:
        """What a sweep of this config tells the user about the solvers it cannot run."""
        return [f"gtspbench: notice: skipping {spec.label}: {why}" for spec, why in self.unavailable]


MAX_CONFIG_BYTES = 1 << 20  # a sweep file is a page of settings, not data
MAX_YAML_NODES = 100_000  # nodes after alias expansion ("billion laughs" stop here)


def _read_text(path: Path) -> str:
    """The file as UTF-8 text, or a FormatError naming the line of the first bad byte."""
    try:
        if not path.is_file():
            raise FormatError(str(path), None, "not a regular file" if path.exists()
                              else "no such file")
        with path.open("rb") as fh:
            data = fh.read(MAX_CONFIG_BYTES + 1)
    except OSError as exc:
        raise FormatError(str(path), None, f"cannot read: {exc.strerror}") from None
    if len(data) > MAX_CONFIG_BYTES:
        raise FormatError(str(path), None, f"larger than {MAX_CONFIG_BYTES >> 10} KiB: not a sweep file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(str(path), data[:exc.start].count(b"\n") + 1,
                          f"not UTF-8 text: byte 0x{data[exc.start]:02x} (a binary file?)") from None


def _check_expansion(text: str, path: Path) -> None:
    """Refuse YAML whose aliases expand to more than MAX_YAML_NODES nodes: SafeLoader shares
    aliased objects, but everything that walks the settings would expand them."""
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    sizes: dict[int, int] = {}

    def size(node) -> int:
        key = id(node)
        if key not in sizes:
            sizes[key] = 0  # a recursive alias counts once (SafeLoader builds it as a cycle)
            children = (node.value if isinstance(node, yaml.SequenceNode) else
                        [n for pair in node.value for n in pair]
                        if isinstance(node, yaml.MappingNode) else [])
            sizes[key] = min(1 + sum(size(c) for c in children), MAX_YAML_NODES + 1)
        return sizes[key]

    if root is not None and size(root) > MAX_YAML_NODES:
        pairs = root.value if isinstance(root, yaml.MappingNode) else []
        line = next((k.start_mark.line + 1 for k, v in pairs if size(v) > MAX_YAML_NODES // 2),
                    None)
        raise FormatError(str(path), line, f"aliases expand to more than {MAX_YAML_NODES} "
                          "values: not a sweep file")


def load_yaml(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    text = _read_text(path)
    try:
        _check_expansion(text, path)
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise FormatError(str(path), mark.line + 1 if mark else None,
                          ", ".join(filter(None, (exc.context, exc.problem)))) from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow
        raise FormatError(str(path), text[:exc.position].count("\n") + 1,
                          f"character {chr(exc.character)!r} is not allowed in YAML") from None
    except yaml.YAMLError as exc:
        raise FormatError(str(path), None, " ".join(str(exc).split())) from None
    except RecursionError:
        raise FormatError(str(path), 1, "nested too deeply: not a sweep file") from None
    if not isinstance(data, dict):
        raise FormatError(str(path), 1, "expected a mapping of sweep settings")
    lines = _key_lines(text)
    for key in data:
        if key not in CONFIG_KEYS:
            raise FormatError(str(path), lines.get(key),
                              f"unknown key {key!r}; expected one of {', '.join(sorted(CONFIG_KEYS))}")
    data["__lines__"] = lines
    data["__path__"] = str(path)
    return data


def _key_lines(text: str) -> dict[str, int]:
    """Line of each top-level key, and of each item (``key[i]``) or sub-key (``key.sub``)."""
    node = yaml.compose(text, Loader=yaml.SafeLoader)
    if not isinstance(node, yaml.MappingNode):
        return {}
    lines = {}
    for k, v in node.value:
        lines[str(k.value)] = k.start_mark.line + 1
        if isinstance(v, yaml.SequenceNode):
            lines.update({f"{k.value}[{i}]": item.start_mark.line + 1 for i, item in enumerate(v.value)})
        elif isinstance(v, yaml.MappingNode):
            lines.update({f"{k.value}.{sub.value}": sub.start_mark.line + 1 for sub, _ in v.value})
    return lines


class _Located(ConfigError):
    """A configuration error that already names its file and line."""


@contextmanager
def _at(where: str) -> Iterator[None]:
    """Errors raised inside name ``where`` (``file:line``) unless they already name a place."""
    try:
        yield
    except _Located:
        raise
    except FormatError as exc:  # an instance file: it names its own file and line
        raise _Located(str(exc)) from None
    except (GtspbenchError, TypeError, ValueError) as exc:
        raise _Located(f"{where}: {exc}") from None


def _budget(value: Any) -> BudgetSpec:
    if not isinstance(value, dict) or not set(value) <= BUDGET_KEYS:
        raise ConfigError(f"a budget is a mapping of {', '.join(sorted(BUDGET_KEYS))}")
    try:
        values = {k: (_whole(v) if k == "work_limit" else float(v)) for k, v in value.items()}
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(f"budget values must be numbers, got {value}") from None
    return BudgetSpec(**values)


def _whole(value: Any) -> int:
    """A count: an integer, or a float (``1e30``, ``.inf``) that is a finite whole number."""
    if isinstance(value, bool):
        raise TypeError
    if isinstance(value, int):
        return value
    number = float(value)
    if not math.isfinite(number) or number != int(number):
        raise ConfigError(f"work_limit must be a whole number, got {value!r}")
    return int(number)


def _solver(item: Any, unavailable: list[tuple[SolverSpec, str]]) -> list[SolverSpec]:
    """One entry of ``solvers``: a name or spec string, ``available``, or a mapping; a spec
    whose external program is missing goes to ``unavailable`` instead, with the reason."""
    if item == "available":
        return available_solvers()
    if isinstance(item, str):
        spec = SolverSpec.parse(item)
    elif isinstance(item, dict) and "name" in item and set(item) <= {"name", "options", "label", "budget"}:
        opts = item.get("options") or {}
        if not isinstance(opts, dict):
            raise ConfigError(f"options of solver {item['name']!r} must be a mapping")
        label = item.get("label") or ":".join([item["name"]] + [f"{k}={v}" for k, v in opts.items()])
        budget = _budget(item["budget"]) if "budget" in item else None
        spec = SolverSpec(item["name"], tuple(opts.items()), label, budget)
    else:
        raise ConfigError(f"bad solver entry {item!r}; expected a name or a mapping "
                          "with name, options, label, budget")
    try:
        spec.build()  # unknown / unavailable solvers and bad options fail here, with the reason
    except UnavailableError as exc:  # an external program this machine lacks: not a failure
        unavailable.append((spec, str(exc)))
        return []
    return [spec]


def available_solvers() -> list[SolverSpec]:
    """``available``: every registered solver that loads and needs no option; a notice on
    stderr names each one left out because its optional dependency is missing."""
    specs = []
    for name, why in registry.available().items():
        if why is not None:
            print(f"gtspbench: notice: {why}; left out of `available`", file=sys.stderr)
            continue
        try:
            SolverSpec(name).build()
        except ConfigError:  # needs options (the command solver): not a default row
            continue
        specs.append(SolverSpec(name))
    return specs


def _items(value: Any, key: str) -> list[tuple[str, Any]]:
    """(location key, item) for a list setting; a comma string or a scalar is one line."""
    if isinstance(value, list):
        return [(f"{key}[{i}]", item) for i, item in enumerate(value)]
    if isinstance(value, str):
        return [(key, item.strip()) for item in value.split(",") if item.strip()]
    return [(key, value)]


def build_config(data: dict[str, Any]) -> RunConfig:
    """A RunConfig from a settings mapping (from YAML or CLI flags)."""
    path = data.get("__path__", "command line")
    lines = data.get("__lines__", {})

    def where(key: str) -> str:
        for k in (key, key.split("[")[0].split(".")[0]):
            if k in lines:
                return f"{path}:{lines[k]}"
        return str(path)

    try:
        families: list[tuple[str, str]] = []  # (family, where it was named)
        for loc, item in _items(data.get("families", ["all"]), "families"):
            with _at(where(loc)):
                for fam in expand_families([str(item)]):
                    if fam != GTSPLIB and fam not in ALL_FAMILIES:
                        raise ConfigError(f"unknown family {fam!r}; known: "
                                          f"{', '.join(ALL_FAMILIES)}, {GTSPLIB}, all, paper")
                    if fam not in [f for f, _ in families]:
                        families.append((fam, loc))
        instances = []
        for fam, _ in families:
            if fam == GTSPLIB:
                with _at(where("gtsplib")):
                    filt = dict(data.get("gtsplib") or {})
                    if not set(filt) <= GTSPLIB_KEYS:
                        raise ConfigError(f"gtsplib keys are {', '.join(sorted(GTSPLIB_KEYS))}")
                    sel = filt.pop("instances", None)
                    instances += load_collection(GTSPLIB, None if sel is None else str(sel), **filt)
            else:
                with _at(where("instances")):
                    sel = data.get("instances")
                    instances += load_collection(fam, None if sel is None else str(sel))
        with _at(where("families")):
            if not instances:
                raise ConfigError("no instances selected (check families, instances and the "
                                  "gtsplib filters)")
        seeds = []
        for loc, item in _items(data.get("seeds", [0]), "seeds"):
            with _at(where(loc)):
                if isinstance(item, bool) or not str(item).isdigit() or int(item) > MAX_COUNT:
                    raise ConfigError(f"seeds must be integers in 0..{MAX_COUNT}, got {item!r}")
                seeds.append(int(item))
        with _at(where("seeds")):
            if not seeds:
                raise ConfigError("seeds: the list is empty")
        budgets = []
        raw = data.get("budget") or {}
        for loc, item in (_items(raw, "budget") if isinstance(raw, list) else [("budget", raw)]):
            with _at(where(loc)):
                budgets.append(_budget(item))
        solvers: list[SolverSpec] = []
        skipped: list[tuple[SolverSpec, str]] = []
        raw = data.get("solvers", ["insertion"])
        with _at(where("solvers")):
            if not raw or not isinstance(raw, (list, str)):
                raise ConfigError("solvers must be a non-empty list")
        for loc, item in _items(raw, "solvers"):
            with _at(where(loc)):
                solvers += _solver(item, skipped)
        with _at(where("solvers")):
            if not solvers and not skipped:
                raise ConfigError("solvers: the list is empty")
        overrides = data.get("solver_budgets") or {}
        with _at(where("solver_budgets")):
            if not isinstance(overrides, dict):
                raise ConfigError("expected a mapping solver -> budget")
        solver_budgets = {}
        for name, value in overrides.items():
            with _at(where(f"solver_budgets.{name}")):
                if name not in registry.names() and name not in {
                        s.name for s in solvers + [spec for spec, _ in skipped]}:
                    raise ConfigError(f"solver_budgets: unknown solver {name!r}")
                solver_budgets[name] = _budget(value)
        solvers = [_with_budget(s, solver_budgets) for s in solvers]
        skipped = [(_with_budget(s, solver_budgets), why) for s, why in skipped]
        with _at(where("workers")):
            workers = data.get("workers", 1)
            if (isinstance(workers, bool) or not str(workers).isdigit()
                    or not 1 <= int(workers) <= MAX_WORKERS):
                raise ConfigError(f"workers must be an integer in 1..{MAX_WORKERS}, got {workers!r}")
            workers = int(workers)
        with _at(where("order")):
            order = data.get("order", "solver")
            if order not in ORDERS:
                raise ConfigError(f"order must be one of {', '.join(ORDERS)}, got {order!r}")
    except _Located:
        raise
    except GtspbenchError as exc:
        raise ConfigError(str(exc) if str(path) in str(exc) else f"{path}: {exc}") from None
    store = Path(data.get("store") or default_store())
    return RunConfig(Sweep(instances, solvers, seeds, budgets or [BudgetSpec()], order),
                     workers, store, tuple(skipped))


def _with_budget(spec: SolverSpec, solver_budgets: dict[str, BudgetSpec]) -> SolverSpec:
    """``spec`` with its ``solver_budgets`` entry, unless the spec names a budget itself."""
    if spec.name not in solver_budgets or spec.budget is not None:
        return spec
    return SolverSpec(spec.name, spec.options, spec.label, solver_budgets[spec.name])


def embedded_config(name: str) -> Path:
    """A configuration shipped with the package (``bench``, ``bench-quick``)."""
    path = Path(__file__).parent / "configs" / f"{name}.yaml"
    if not path.exists():
        raise ConfigError(f"no embedded config {name!r}")
    return path
