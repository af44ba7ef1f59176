"""Issue 21's hostile-input probes through the real command: per class, how many end in one
line on stderr, exit status 2, no traceback and nothing on stdout.

    PYTHONPATH=$PWD python benchmarks/hostile_probes.py            # this checkout
    PYTHONPATH=/path/to/other/checkout python benchmarks/hostile_probes.py   # another one

The probes' files are made in a temporary folder; the malformed corpus files named here
are in tests/malformed.  Each probe has a 120 s limit (a hang counts as a failure)."""
from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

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
    for name, sql in (("foreign", "CREATE TABLE people (name TEXT)"),
                      ("other-runs", "CREATE TABLE runs (x INTEGER)")):
        conn = sqlite3.connect(tmp / f"{name}.sqlite")
        conn.execute(sql)
        conn.commit()
        conn.close()
    conn = sqlite3.connect(tmp / "good.sqlite")
    conn.execute("CREATE TABLE runs (id INTEGER PRIMARY KEY, family TEXT)")
    conn.commit()
    conn.close()
    data = bytearray((tmp / "good.sqlite").read_bytes())
    data[100:len(data)] = os.urandom(len(data) - 100)
    (tmp / "damaged.sqlite").write_bytes(bytes(data))
    (tmp / "truncated.sqlite").write_bytes(bytes(data[:50]))
    names = ("zero", "text", "noise", "header-only", "foreign", "other-runs", "damaged",
             "truncated")
    return {"directory": tmp, "parent is a file": tmp / "a-file" / "s.sqlite",
            **{n: tmp / f"{n}.sqlite" for n in names}}


def probes(tmp: Path) -> list[tuple[str, str, list[str], dict]]:
    """(class, probe, argv, environment)."""
    out = []
    for name, store in _stores(tmp).items():
        if name != "zero":  # a sweep takes a 0-byte file as the new store another one just made
            out.append(("store path", f"run: {name}", RUN + ["--store", str(store)], {}))
        out.append(("store path", f"report: {name}",
                    ["report", "--store", str(store), "--out", str(tmp / "t")], {}))
    for flag, value in (("--time-limit", "1e400"), ("--time-limit", "nan"), ("--time-limit", "-1"),
                        ("--time-per-cluster", "inf"), ("--work-limit", "1" + "0" * 20),
                        ("--workers", "1" + "0" * 12), ("--seeds", "1" + "0" * 20),
                        ("--max-vertices", "1" + "0" * 30)):
        out.append(("huge CLI number", f"run {flag} {value}",
                    RUN + ["--store", str(tmp / "never.sqlite"), flag, value], {}))
    for flag, value in (("--time-limit", "1e400"), ("--seed", "1" + "0" * 20),
                        ("--work-limit", "1" + "0" * 20)):
        out.append(("huge CLI number", f"solve {flag} {value}",
                    ["solve", str(GTSP / "11berlin52.gtsp"), "--solver", "insertion", flag, value], {}))
    for name in ("time-limit-huge", "work-limit-huge", "seed-huge", "workers-huge"):
        out.append(("huge CLI number", f"{name}.yaml", _config(name, tmp), {}))
    (tmp / "utf16.yaml").write_text("families: [n20-m4]\n", encoding="utf-16")
    (tmp / "png.yaml").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + os.urandom(200))
    for name in ("binary", "nested-too-deep"):
        out.append(("binary YAML", f"{name}.yaml", _config(name, tmp), {}))
    for name in ("utf16", "png"):
        out.append(("binary YAML", f"{name}.yaml", ["run", "--config", str(tmp / f"{name}.yaml"),
                                                    "--store", str(tmp / "never.sqlite")], {}))
    for spec in ("lkh:runs=abc", "lkh:backtracking=maybe", "lkh:max_candidates=x",
                 "lkh:excess=lots", "insertion:starts=abc"):
        out.append(("non-numeric option", spec,
                    ["solve", str(GTSP / "11berlin52.gtsp"), "--solver", spec], {}))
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
        out.append(("non-file in GTSPLIB", kind,
                    ["run", "--family", "gtsplib", "--solvers", "insertion", "--no-progress",
                     "--store", str(tmp / "never.sqlite")], {"GTSPBENCH_GTSPLIB": str(lib)}))
    big = tmp / "big-coordinates.gtsp"
    big.write_text("NAME : big\nTYPE : GTSP\nDIMENSION : 30000\nGTSP_SETS : 2\n"
                   "EDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n"
                   + "".join(f"{i} {i} {i}\n" for i in range(1, 30001))
                   + "GTSP_SET_SECTION\n1 1 -1\n2 " + " ".join(map(str, range(2, 30001)))
                   + " -1\nEOF\n")
    for path in (CORPUS / "dimension-huge.gtsp", CORPUS / "sets-over-the-vertex-cap.gtsp", big):
        out.append(("instance too large", path.name,
                    ["solve", str(path), "--solver", "insertion"], {}))
    for path in (CORPUS / "type-symmetric-matrix-asymmetric.gtsp",):
        out.append(("symmetric TYPE, asymmetric matrix", path.name,
                    ["solve", str(path), "--solver", "insertion"], {}))
    asym = tmp / "asym-3.gtsp"
    asym.write_text("NAME : a\nTYPE : GTSP\nDIMENSION : 3\nGTSP_SETS : 3\nEDGE_WEIGHT_TYPE : "
                    "EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n"
                    "0 1 1\n2 0 1\n1 1 0\nGTSP_SET_SECTION\n1 1 -1\n2 2 -1\n3 3 -1\nEOF\n")
    out.append(("symmetric TYPE, asymmetric matrix", asym.name,
                ["solve", str(asym), "--solver", "insertion"], {}))
    for args in (["--solvers", ","], ["--seeds", ","]):
        out.append(("empty solver/seed list", " ".join(args),
                    ["run", "--family", "n20-m4", "--instances", "0", "--no-progress",
                     "--store", str(tmp / "never.sqlite"), *args]
                    + ([] if "--solvers" in args else ["--solvers", "insertion"]), {}))
    for name in ("seeds-empty", "seeds-empty-string", "solvers-empty-string", "families-empty"):
        out.append(("empty solver/seed list", f"{name}.yaml", _config(name, tmp), {}))
    out.append(("YAML alias bomb", "alias-bomb.yaml", _config("alias-bomb", tmp), {}))
    laughs = tmp / "laughs.yaml"  # nine levels of nine, under a key the sweep reads
    laughs.write_text("families: [n20-m4]\nsolvers:\n  - - &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"    - &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi")))
    out.append(("YAML alias bomb", "nine levels of nine",
                ["run", "--config", str(laughs), "--store", str(tmp / "never.sqlite")], {}))
    return out


def _config(name: str, tmp: Path) -> list[str]:
    return ["run", "--config", str(CORPUS / f"{name}.yaml"), "--store", str(tmp / "never.sqlite"),
            "--no-progress"]


def _one_line_exit_2(argv: list[str], env: dict) -> tuple[bool, str]:
    try:
        res = subprocess.run([sys.executable, "-m", "gtspbench.cli", *argv], capture_output=True,
                             text=True, env={**os.environ, **env}, timeout=120,
                             cwd=tempfile.gettempdir())  # not REPO: -m would import from it
    except subprocess.TimeoutExpired:
        return False, "hung (120 s)"
    err = res.stderr.strip()
    ok = (res.returncode == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
          and res.stdout == "")
    return ok, f"exit {res.returncode}: {err.splitlines()[-1][:150] if err else '(no stderr)'}"


def _broken_pipe() -> tuple[bool, str]:
    read, write = os.pipe()
    os.close(read)
    res = subprocess.run([sys.executable, "-m", "gtspbench.cli", "solvers"], stdout=write,
                         stderr=subprocess.PIPE, text=True, timeout=120, cwd=tempfile.gettempdir())
    os.close(write)
    err = res.stderr.strip()
    return (res.returncode == 2 and len(err.splitlines()) == 1,
            f"exit {res.returncode}: {err.splitlines()[-1][:150] if err else ''}")


def main() -> None:
    tally: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    with tempfile.TemporaryDirectory(prefix="hostile-") as tmp:
        results = [(cls, name, *_one_line_exit_2(argv, env)) for cls, name, argv, env in probes(Path(tmp))]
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
