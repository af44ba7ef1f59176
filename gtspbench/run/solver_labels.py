"""A solver spec typed on the command line, with the label that names its row.

The label comes from a ``label=NAME`` option inside the spec
(``command:run=python3 examples/first_vertex.py {instance} {tour}:label=first-vertex``), else,
for a ``module.path:ClassName`` spec, from the class's ``name`` (with the spec's options:
``nearest-neighbour:k=3``), else it is the spec as written (``lkh:preset=fast``: the label of
the committed rows).  ``label`` is taken out of the options: it names a row and is no part of
the run's configuration, so relabelling never makes a run stale.
"""

from __future__ import annotations

from gtspbench import registry
from gtspbench.errors import ConfigError
from gtspbench.run.runner import SolverSpec

LABEL_OPTION = "label"


def parse_spec(text: str) -> SolverSpec:
    """The :class:`SolverSpec` of ``text``, labelled as the module docstring says."""
    text = text.strip()
    if text.startswith(f"{LABEL_OPTION}="):
        raise ConfigError(
            f"solver spec {text!r}: a label goes inside its solver's spec, after "
            f"a colon (e.g. command:run=./my_solver {{instance}} {{tour}}:label=mine)"
        )
    spec = SolverSpec.parse(text)
    labels = [value for key, value in spec.options if key == LABEL_OPTION]
    if labels:
        options = tuple((k, v) for k, v in spec.options if k != LABEL_OPTION)
        return SolverSpec(spec.name, options, _checked_label(str(labels[-1]).strip(), spec.name, text))
    if registry.is_class_spec(spec.name) and spec.name not in registry.names():
        name = getattr(spec.solver_class(), "name", None)
        if isinstance(name, str) and name.strip() and name not in registry.names():
            return SolverSpec(spec.name, spec.options, name.strip() + text[len(spec.name) :])
    return spec


def _checked_label(label: str, solver: str, text: str) -> str:
    """A label that names a row of its own: not empty, not another solver's name (its runs
    would be read as that solver's)."""
    if not label:
        raise ConfigError(f"solver spec {text!r}: {LABEL_OPTION}= is empty")
    if label != solver and label in registry.names():
        raise ConfigError(
            f"solver spec {text!r}: {LABEL_OPTION}={label} is the name of another solver; choose a label of its own"
        )
    return label
