"""Issue 21's hostile-input probes through the real command: per class, how many end in one
line on stderr, exit status 2, no traceback and nothing on stdout.

    PYTHONPATH=$PWD python benchmarks/hostile_probes.py            # this checkout
    PYTHONPATH=/path/to/other/checkout python benchmarks/hostile_probes.py   # another one

The probes' files are made in a temporary folder; the malformed corpus files named here
are in tests/malformed.  Each probe has a 120 s limit (a hang counts as a failure).

Class "command escapes/floods" (issue 31) is judged otherwise: ``gtspbench solve`` runs
tests/hostile_program.py as a ``command`` solver, and passes when the run ends as it should
(ok, timeout or failed, never killed at the hard limit), its escaped grandchild is gone and
its CPU counted, its scratch folder removed, a tour path that is a link, FIFO, folder or
flood fails in one line, and 1 MiB of stderr is a message of at most 4 KB and a note.
Class "override applies or is refused" (issue 31) too: a dry run's plan shows the flag applied.
Issue 31's foreign-store, bad-export, bad-output-path, NA re-import and stopped-sweep classes
are in hostile_store_probes.py (its docstring says how each is judged)."""

from __future__ import annotations

import json
import os
import resource
import signal
import sqlite3
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import hostile_store_probes as store_probes  # beside this script

REPO = Path(__file__).resolve().parent.parent
CORPUS = REPO / "tests" / "malformed"
GTSP = REPO / "tests" / "data" / "gtsplib"
RUN = ["run", "--family", "n20-m4", "--instances", "0", "--solvers", "insertion", "--no-progress"]


def _stores(tmp: Path) -> dict[str, Path]:
    (tmp / "a-file").write_text("x")
    (tmp / "zero.sqlite").write_bytes(b"")
    (tmp / "text.sqlite").write_text("not a database\n")
    (tmp / "noise.sqlite").write_bytes(os.urandom(8192))
    (tmp / "header-only.sqlite").write_bytes(b"SQLite format 3\x00" + b"\x00" * 84)
    for name, sql in (("foreign", "CREATE TABLE people (name TEXT)"), ("other-runs", "CREATE TABLE runs (x INTEGER)")):
        conn = sqlite3.connect(tmp / f"{name}.sqlite")
        conn.execute(sql)
        conn.commit()
        conn.close()
    conn = sqlite3.connect(tmp / "good.sqlite")
    conn.execute("CREATE TABLE runs (id INTEGER PRIMARY KEY, family TEXT)")
    conn.commit()
    conn.close()
    data = bytearray((tmp / "good.sqlite").read_bytes())
    data[100 : len(data)] = os.urandom(len(data) - 100)
    (tmp / "damaged.sqlite").write_bytes(bytes(data))
    (tmp / "truncated.sqlite").write_bytes(bytes(data[:50]))
    names = ("zero", "text", "noise", "header-only", "foreign", "other-runs", "damaged", "truncated")
    return {
        "directory": tmp,
        "parent is a file": tmp / "a-file" / "s.sqlite",
        **{n: tmp / f"{n}.sqlite" for n in names},
    }


def probes(tmp: Path) -> list[tuple[str, str, list[str], dict]]:
    """(class, probe, argv, environment)."""
    out = []
    for name, store in _stores(tmp).items():
        if name != "zero":  # a sweep takes a 0-byte file as the new store another one just made
            out.append(("store path", f"run: {name}", RUN + ["--store", str(store)], {}))
        out.append(("store path", f"report: {name}", ["report", "--store", str(store), "--out", str(tmp / "t")], {}))
    for flag, value in (
        ("--time-limit", "1e400"),
        ("--time-limit", "nan"),
        ("--time-limit", "-1"),
        ("--time-per-cluster", "inf"),
        ("--work-limit", "1" + "0" * 20),
        ("--workers", "1" + "0" * 12),
        ("--seeds", "1" + "0" * 20),
        ("--max-vertices", "1" + "0" * 30),
    ):
        out.append(
            ("huge CLI number", f"run {flag} {value}", RUN + ["--store", str(tmp / "never.sqlite"), flag, value], {})
        )
    for flag, value in (("--time-limit", "1e400"), ("--seed", "1" + "0" * 20), ("--work-limit", "1" + "0" * 20)):
        out.append(
            (
                "huge CLI number",
                f"solve {flag} {value}",
                ["solve", str(GTSP / "11berlin52.gtsp"), "--solver", "insertion", flag, value],
                {},
            )
        )
    for name in ("time-limit-huge", "work-limit-huge", "seed-huge", "workers-huge"):
        out.append(("huge CLI number", f"{name}.yaml", _config(name, tmp), {}))
    (tmp / "utf16.yaml").write_text("families: [n20-m4]\n", encoding="utf-16")
    (tmp / "png.yaml").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + os.urandom(200))
    for name in ("binary", "nested-too-deep"):
        out.append(("binary YAML", f"{name}.yaml", _config(name, tmp), {}))
    for name in ("utf16", "png"):
        out.append(
            (
                "binary YAML",
                f"{name}.yaml",
                ["run", "--config", str(tmp / f"{name}.yaml"), "--store", str(tmp / "never.sqlite")],
                {},
            )
        )
    for spec in (
        "lkh:runs=abc",
        "lkh:backtracking=maybe",
        "lkh:max_candidates=x",
        "lkh:excess=lots",
        "insertion:starts=abc",
    ):
        out.append(("non-numeric option", spec, ["solve", str(GTSP / "11berlin52.gtsp"), "--solver", spec], {}))
    for kind in ("directory", "fifo", "broken link"):
        lib = tmp / f"lib-{kind.replace(' ', '-')}"
        lib.mkdir()
        (lib / "3burma14.gtsp").write_bytes((GTSP / "3burma14.gtsp").read_bytes())
        odd = lib / "odd.gtsp"
        if kind == "directory":
            odd.mkdir()
        elif kind == "fifo":
            os.mkfifo(odd)
        else:
            odd.symlink_to(tmp / "nowhere")
        out.append(
            (
                "non-file in GTSPLIB",
                kind,
                [
                    "run",
                    "--family",
                    "gtsplib",
                    "--solvers",
                    "insertion",
                    "--no-progress",
                    "--store",
                    str(tmp / "never.sqlite"),
                ],
                {"GTSPBENCH_GTSPLIB": str(lib)},
            )
        )
    big = tmp / "big-coordinates.gtsp"
    big.write_text(
        "NAME : big\nTYPE : GTSP\nDIMENSION : 30000\nGTSP_SETS : 2\n"
        "EDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n"
        + "".join(f"{i} {i} {i}\n" for i in range(1, 30001))
        + "GTSP_SET_SECTION\n1 1 -1\n2 "
        + " ".join(map(str, range(2, 30001)))
        + " -1\nEOF\n"
    )
    for path in (CORPUS / "dimension-huge.gtsp", CORPUS / "sets-over-the-vertex-cap.gtsp", big):
        out.append(("instance too large", path.name, ["solve", str(path), "--solver", "insertion"], {}))
    out += _instance_file_probes(tmp)
    out += _option_and_config_probes(tmp)
    for path in (CORPUS / "type-symmetric-matrix-asymmetric.gtsp",):
        out.append(("symmetric TYPE, asymmetric matrix", path.name, ["solve", str(path), "--solver", "insertion"], {}))
    asym = tmp / "asym-3.gtsp"
    asym.write_text(
        "NAME : a\nTYPE : GTSP\nDIMENSION : 3\nGTSP_SETS : 3\nEDGE_WEIGHT_TYPE : "
        "EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n"
        "0 1 1\n2 0 1\n1 1 0\nGTSP_SET_SECTION\n1 1 -1\n2 2 -1\n3 3 -1\nEOF\n"
    )
    out.append(("symmetric TYPE, asymmetric matrix", asym.name, ["solve", str(asym), "--solver", "insertion"], {}))
    for args in (["--solvers", ","], ["--seeds", ","]):
        out.append(
            (
                "empty solver/seed list",
                " ".join(args),
                [
                    "run",
                    "--family",
                    "n20-m4",
                    "--instances",
                    "0",
                    "--no-progress",
                    "--store",
                    str(tmp / "never.sqlite"),
                    *args,
                ]
                + ([] if "--solvers" in args else ["--solvers", "insertion"]),
                {},
            )
        )
    for name in ("seeds-empty", "seeds-empty-string", "solvers-empty-string", "families-empty"):
        out.append(("empty solver/seed list", f"{name}.yaml", _config(name, tmp), {}))
    out.append(("YAML alias bomb", "alias-bomb.yaml", _config("alias-bomb", tmp), {}))
    laughs = tmp / "laughs.yaml"  # nine levels of nine, under a key the sweep reads
    laughs.write_text(
        "families: [n20-m4]\nsolvers:\n  - - &a [x, x, x, x, x, x, x, x, x]\n"
        + "".join(f"    - &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))
    )
    out.append(
        (
            "YAML alias bomb",
            "nine levels of nine",
            ["run", "--config", str(laughs), "--store", str(tmp / "never.sqlite")],
            {},
        )
    )
    return out


INSTANCE_FILE_CLASSES = {  # issue 31: each class's corpus files in tests/malformed
    "line break other than \\n": (
        "carriage-return",
        "line-separator",
        "form-feed",
        "vertical-tab-between-words",
        "no-break-space",
    ),
    "number outside TSPLIB's grammar": (
        "weight-underscore",
        "weight-hexadecimal",
        "weight-unicode-digits",
        "coordinate-fullwidth-digits",
        "dimension-unicode-digit",
        "coordinate-nan",
    ),
    "repeated section or keyword": (
        "node-coord-section-twice",
        "depot-section-twice",
        "edge-weight-section-twice",
        "dimension-twice",
        "keyword-after-data",
    ),
    "unsupported format or type": (
        "explicit-format-function",
        "node-coord-type-3d",
        "display-data-type-unknown",
        "unknown-edge-weight-format",
    ),
    "cost a tour cannot hold": (
        "weight-near-float-max",
        "weight-overflows-to-infinity",
        "weights-tour-over-2-53",
        "distance-over-tour-bound",
        "weights-all-tiny",
    ),
}


def _instance_file_probes(tmp: Path) -> list[tuple[str, str, list[str], dict]]:
    """Issue 31's instance-file classes: the corpus files above, a 2 GB sparse file, a
    DIMENSION at the vertex cap, a link to /etc/passwd, and file names with a newline or |."""

    def solve(path: Path) -> list[str]:
        return ["solve", str(path), "--solver", "insertion"]

    out = [
        (cls, name, solve(CORPUS / f"{name}.gtsp"), {})
        for cls, names in INSTANCE_FILE_CLASSES.items()
        for name in names
    ]
    sparse = tmp / "sparse-2GB.gtsp"
    with sparse.open("wb") as fh:
        fh.truncate(2 * 10**9)
    at_cap = tmp / "dimension-20000.gtsp"  # refused for memory, or ends in its first row
    at_cap.write_text(
        "NAME : c\nTYPE : AGTSP\nDIMENSION : 20000\nGTSP_SETS : 2\nEDGE_WEIGHT_TYPE : "
        "EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1\nEOF\n"
    )
    out += [("instance too large", p.name, solve(p), {}) for p in (sparse, at_cap)]
    if Path("/etc/passwd").is_file():
        (tmp / "passwd.gtsp").symlink_to("/etc/passwd")
        out.append(("link to a private file", "passwd.gtsp", solve(tmp / "passwd.gtsp"), {}))
    for name in ("new\nline", "pipe|bar"):
        odd = tmp / f"{name}.gtsp"
        odd.write_bytes((CORPUS / "weight-near-float-max.gtsp").read_bytes())
        out.append(("newline or | in a file name", repr(name), solve(odd), {}))
    return out


OUT_OF_RANGE_SPECS = (
    "lkh:max_swaps=2147483647",
    "lkh:precision=2147483647",
    "lkh:initial_period=2147483647",
    "lkh:population_size=2147483647",
    "alns:num_iterations=0",
    "alns:cold_trials=0",
    "ortools:cost_scale=0",
    "exact:heuristic_starts=0",
)
BAD_CONFIGS = {  # issue 31: YAML fields of the wrong type, labels that repeat another's
    "YAML field of the wrong type": {
        "complex key": "families: [n20-m4]\n? [1, 2]\n: x\n",
        "store is a list": "families: [n20-m4]\ninstances: 0\nstore: [a, b]\n",
        "time_limit: true": "families: [n20-m4]\ninstances: 0\nbudget: {time_limit: true}\n",
        "unknown table": "families: [n20-m4]\ninstances: 0\ntables: [nope]\n",
        "label is a list": "families: [n20-m4]\ninstances: 0\nsolvers: [{name: insertion, label: [a]}]\n",
    },
    "label repeats another": {
        "another solver's name": "families: [n20-m4]\ninstances: 0\nsolvers: [{name: insertion, label: lkh}]\n",
        "another spec's label": "families: [n20-m4]\ninstances: 0\nsolvers: [{name: alns, label: x},"
        " {name: alns, label: x, options: {cold_trials: 1}}]\n",
    },
}


def _option_and_config_probes(tmp: Path) -> list[tuple[str, str, list[str], dict]]:
    """Issue 31, parts 5 and 6: options and seeds outside a solver's range, more workers
    than any machine has, bad config fields and labels, a GTSPLIB filter without GTSPLIB."""
    never = ["--store", str(tmp / "never.sqlite"), "--no-progress"]
    berlin = str(GTSP / "11berlin52.gtsp")
    out = [("option out of range", spec, ["solve", berlin, "--solver", spec], {}) for spec in OUT_OF_RANGE_SPECS]
    out.append(
        (
            "seed out of a solver's range",
            "solve pyvrp --seed 2**32",
            ["solve", berlin, "--solver", "pyvrp", "--seed", str(2**32)],
            {},
        )
    )
    out.append(
        (
            "seed out of a solver's range",
            "run pyvrp --seeds 2**32",
            [*RUN[:5], "--solvers", "pyvrp", "--seeds", str(2**32), *never],
            {},
        )
    )
    for cls, configs in BAD_CONFIGS.items():
        for i, (name, text) in enumerate(configs.items()):
            path = tmp / f"config-{len(out)}-{i}.yaml"
            path.write_text(text)
            if "store:" in text:  # no --store, which would replace it: a default of its own
                out.append(
                    (
                        cls,
                        name,
                        ["run", "--config", str(path), "--no-progress"],
                        {"GTSPBENCH_RESULTS": str(tmp / "results")},
                    )
                )
            else:
                out.append((cls, name, ["run", "--config", str(path), *never], {}))
    out.append(
        (
            "selection flag that cannot apply",
            "--max-vertices without gtsplib",
            [*RUN, "--max-vertices", "50", *never],
            {},
        )
    )
    return out


def _config(name: str, tmp: Path) -> list[str]:
    return ["run", "--config", str(CORPUS / f"{name}.yaml"), "--store", str(tmp / "never.sqlite"), "--no-progress"]


def _one_line_exit_2(argv: list[str], env: dict) -> tuple[bool, str]:
    try:
        res = subprocess.run(
            [sys.executable, "-m", "gtspbench.cli", *argv],
            capture_output=True,
            text=True,
            env={**os.environ, **env},
            timeout=120,
            cwd=tempfile.gettempdir(),
        )  # not REPO: -m would import from it
    except subprocess.TimeoutExpired:
        return False, "hung (120 s)"
    err = res.stderr.strip()
    ok = res.returncode == 2 and len(err.splitlines()) == 1 and "Traceback" not in err and res.stdout == ""
    return ok, f"exit {res.returncode}: {err.splitlines()[-1][:150] if err else '(no stderr)'}"


COMMAND_MODES = ("escape", "escape-hang", "symlink", "fifo", "directory", "big", "stderr")
_COMMAND_FAILURES = {
    "symlink": "symbolic link",
    "fifo": "FIFO",
    "directory": "directory",
    "big": "larger than",
    "stderr": "exited with status 1",
}


def _running(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie does not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0] not in "ZX"
    except OSError:
        return False


def _command_probe(tmp: Path, mode: str) -> tuple[bool, str]:
    """One hostile program (tests/hostile_program.py MODE) as a ``command`` solver, its
    scratch folders under a TMPDIR of its own, its memory capped (an unguarded checkout reads
    a link to /dev/zero until memory runs out)."""
    three = tmp / "three.gtsp"
    three.write_text(
        "NAME : three\nTYPE : GTSP\nDIMENSION : 3\nGTSP_SETS : 3\nEDGE_WEIGHT_TYPE : "
        "EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 0 1\n3 1 0\n"
        "GTSP_SET_SECTION\n1 1 -1\n2 2 -1\n3 3 -1\nEOF\n"
    )
    scratch, info = tmp / f"tmp-{mode}", tmp / f"grandchild-{mode}"
    scratch.mkdir()
    program = f"{sys.executable} {REPO / 'tests' / 'hostile_program.py'} {mode} {{tour}} {info}"
    cap = 3 << 30  # input_limits reads with read(1 GB + 1), which reserves that much

    def limit_memory() -> None:
        resource.setrlimit(resource.RLIMIT_DATA, (cap, cap))

    try:
        res = subprocess.run(
            [
                sys.executable,
                "-m",
                "gtspbench.cli",
                "solve",
                str(three),
                "--solver",
                f"command:run={program}",
                "--time-limit",
                "3",
                "--json",
            ],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=tempfile.gettempdir(),
            env={**os.environ, "TMPDIR": str(scratch)},
            preexec_fn=limit_memory,
        )
        doc = json.loads(res.stdout)
    except subprocess.TimeoutExpired:
        return False, "hung (120 s)"
    except ValueError:
        return False, f"exit {res.returncode}: no JSON; {res.stderr.strip()[-150:]}"
    status, message = doc["status"], doc["message"]
    problems = [f"left in TMPDIR: {p.name}" for p in scratch.iterdir()]
    if mode.startswith("escape"):
        if status != ("ok" if mode == "escape" else "timeout"):
            problems.append(f"status {status}")
        pid = int(info.read_text().split()[0]) if info.exists() else 0
        if pid and _running(pid):
            problems.append(f"grandchild {pid} still running")
            os.kill(pid, signal.SIGKILL)
        if mode == "escape" and doc["cpu_s"] < 0.29:
            problems.append(f"cpu {doc['cpu_s']:.2f} s: the grandchild's 0.3 s is not counted")
    else:
        if status != "failed" or _COMMAND_FAILURES[mode] not in message:
            problems.append(f"{status}: {message[:80]}")
        if len(message.splitlines()) > 1 or len(message.encode()) > 4096 + 64:
            problems.append(f"message of {len(message.encode())} bytes, {len(message.splitlines())} lines")
        if doc["wall_s"] > 10:
            problems.append(f"took {doc['wall_s']:.1f} s")
    detail = f"{status} in {doc['wall_s']:.2f} s: {message[:80]}"
    return not problems, "; ".join(problems) or detail


def _applied_override_probes(tmp: Path) -> list[tuple[str, str, bool, str]]:
    """Issue 31: flags that must apply, judged by a dry run's plan: ``--workers 1024`` runs
    with one warning line, and glns-compare's 12 GTSPLIB files give way to ``--instances``."""

    def dry(argv: list[str], env: dict) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", "gtspbench.cli", *argv, "--dry-run", "--store", str(tmp / "plan.sqlite")],
            capture_output=True,
            text=True,
            env={**os.environ, **env},
            timeout=120,
            cwd=tempfile.gettempdir(),
        )

    res = dry([*RUN, "--workers", "1024"], {})
    err = res.stderr.strip()
    workers = res.returncode == 0 and len(err.splitlines()) == 1 and err.startswith("gtspbench: warning: 1024 workers")
    workers_detail = f"exit {res.returncode}: {err[:150]}"
    res = dry(
        ["run", "--config", "glns-compare", "--instances", "11berlin52", "--solvers", "insertion", "--seeds", "1"],
        {"GTSPBENCH_GTSPLIB": str(GTSP)},
    )
    planned = [line.split()[2] for line in res.stdout.splitlines() if " (all) " in line]
    return [
        ("override applies or is refused", "--workers 1024 warns", workers, workers_detail),
        (
            "override applies or is refused",
            "glns-compare --instances",
            planned == ["1"],
            f"exit {res.returncode}: planned {planned} (want 1): {res.stderr.strip()[-150:]}",
        ),
    ]


def _broken_pipe() -> tuple[bool, str]:
    read, write = os.pipe()
    os.close(read)
    res = subprocess.run(
        [sys.executable, "-m", "gtspbench.cli", "solvers"],
        stdout=write,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
        cwd=tempfile.gettempdir(),
    )
    os.close(write)
    err = res.stderr.strip()
    return (
        res.returncode == 2 and len(err.splitlines()) == 1,
        f"exit {res.returncode}: {err.splitlines()[-1][:150] if err else ''}",
    )


def main() -> None:
    tally: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    with tempfile.TemporaryDirectory(prefix="hostile-") as tmp:
        results = [(cls, name, *_one_line_exit_2(argv, env)) for cls, name, argv, env in probes(Path(tmp))]
        results += [("command escapes/floods", mode, *_command_probe(Path(tmp), mode)) for mode in COMMAND_MODES]
        results += _applied_override_probes(Path(tmp))
        results += [
            (cls, name, *_one_line_exit_2(argv, env))  # issue 31: stores, exports,
            for cls, name, argv, env in store_probes.probes(Path(tmp))
        ]  # paths
        results += store_probes.judged_probes(Path(tmp))  # NA re-import, stopped sweeps
    results.append(("broken stdout pipe", "gtspbench solvers", *_broken_pipe()))
    for cls, name, ok, detail in results:
        tally[cls][0] += 1
        tally[cls][1] += ok
        print(f"{'ok  ' if ok else 'FAIL'} {cls:34s} {name:28s} {detail}", file=sys.stderr)
    print("| class | probes | one line, exit 2 |\n|---|---|---|")
    for cls, (n, good) in tally.items():
        print(f"| {cls} | {n} | {good} |")
    print(f"| all | {sum(n for n, _ in tally.values())} | {sum(g for _, g in tally.values())} |")


if __name__ == "__main__":
    main()
