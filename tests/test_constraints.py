"""constraints.txt (what `make` installs with) pins gtspbench's whole dependency closure, and
the refresh script reads the project's own requirements from pyproject.toml."""

import importlib.util
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SPEC = importlib.util.spec_from_file_location("freeze_constraints", REPO / "scripts" / "freeze_constraints.py")
freeze = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(freeze)


def _pinned() -> dict[str, str]:
    pins = {}
    for line in (REPO / "constraints.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            name, eq, version = line.partition("==")
            assert eq and re.fullmatch(r"[\w.+!-]+", version), line  # exact pins only
            pins[freeze.canonical(name)] = version
    return pins


def test_every_package_of_the_installed_closure_is_pinned():
    needed = freeze.closure(freeze.DISTRIBUTION, freeze.EXTRAS)
    assert {"numpy", "numba", "pandas", "pytest"} <= needed and "gtspbench" not in needed
    missing = needed - set(_pinned())
    assert not missing, f"constraints.txt lacks {sorted(missing)}: run `make constraints`"


def test_torch_is_pinned_to_the_results_version():
    assert _pinned()["torch"] == "2.15.0"


def test_the_projects_requirements_come_from_pyproject(tmp_path):
    pyproject = tmp_path / "pyproject.toml"
    pyproject.write_text(
        '[project]\nname = "x"\ndependencies = ["numpy>=1"]\n'
        "[project.optional-dependencies]\nfast = [\"numba; python_version >= '3'\"]\n"
    )
    assert freeze.project_requirements(pyproject) == [
        "numpy>=1",
        "numba; (python_version >= '3') and extra == \"fast\"",
    ]
