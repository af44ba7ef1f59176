"""Which edits change which solvers' identity: the sensitivity table of the run identity.

``python benchmarks/identity_sensitivity.py`` copies the source (gtspbench/, solvers/, the
README) to a temporary folder, applies each edit below alone, and prints the built-in solvers
whose config hash (name, declared version, code hash) changes -- computed without importing
the copy, as :mod:`gtspbench.identity.rekey` does for old commits.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import tomllib

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gtspbench import registry  # noqa: E402
from gtspbench.fingerprint import SourceTree, code_hash, declared_version, defining_module  # noqa: E402
from gtspbench.identity.run_key import config_hash  # noqa: E402

EDITS = [  # (what, file, old, new): the first occurrence of old becomes new
    ("a comment in the solver API", "gtspbench/solver_api.py", "import math\n", "import math  # why\n"),
    (
        "a reworded docstring in the instance model",
        "gtspbench/instance.py",
        '"""A GTSP instance.',
        '"""A GTSP instance (reworded).',
    ),
    (
        "a type annotation in insertion",
        "solvers/insertion.py",
        "def _solve(self, instance: Instance,",
        "def _solve(self, instance: 'Instance | None',",
    ),
    ("code in the generators (warm-up only)", "gtspbench/instances/families.py", "\n", "\nX = 1\n"),
    ("code in MMFL's training", "solvers/mmfl/train.py", "import argparse\n", "import argparse\nX = 1\n"),
    ("a line of a training log", "solvers/mmfl/checkpoints/mmfl-n20-m4.log.csv", "\n", "\n1,2,3\n"),
    ("the README", "README.md", "# gtspbench", "# gtspbench (edited)"),
    ("the fingerprinting code", "gtspbench/fingerprint.py", "\n", "\nX = 1\n"),
    ("one token in the shared cluster-optimisation kernel", "solvers/kernels/cluster_opt.py", "+ 1", "+ 2"),
    (
        "one token in the shared insertion kernel",
        "solvers/kernels/insertion.py",
        "range(k, p + 1, -1)",
        "range(k, p + 2, -1)",
    ),
    ("one token in the core's tour cost", "gtspbench/instance.py", "np.roll(arr, -1)", "np.roll(arr, 1)"),
    ("a byte of POMO's n20-m4 weights", "solvers/mmfl/checkpoints/pomo-n20-m4.pt", None, None),
    ("alns's declared version", "solvers/alns/solver.py", 'version = "1"', 'version = "2"'),
]


def identities(root: Path, entry: dict[str, str]) -> dict[str, str]:
    tree = SourceTree.at(root)
    out = {}
    for name, target in sorted(entry.items()):
        if name == "command":
            continue
        module, _, cls = target.partition(":")
        where = defining_module(tree, module, cls)
        patterns = (rf"checkpoints/{name}-n\d+-m\d+\.(pt|json)",) if name in ("mmfl", "mmfl-nofusion", "pomo") else ()
        out[name] = config_hash(name, declared_version(tree, where, cls), code_hash(tree, where, patterns), {})
    return out


def main() -> int:
    entry = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["entry-points"][registry.GROUP]
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        for part in ("gtspbench", "solvers"):
            shutil.copytree(REPO / part, root / part, ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copy(REPO / "README.md", root / "README.md")
        base = identities(root, entry)
        print("| edit | solvers whose identity changes |\n|---|---|")
        for what, rel, old, new in EDITS:
            path = root / rel
            original = path.read_bytes()
            if old is None:
                path.write_bytes(original + b"\0")
            else:
                text = original.decode()
                assert old in text, (rel, old)
                path.write_text(text.replace(old, new, 1))
            changed = [n for n, h in identities(root, entry).items() if h != base[n]]
            path.write_bytes(original)
            print(f"| {what} (`{rel}`) | {', '.join(changed) or 'none'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
