"""``command``: any executable, in any language, as a solver.

The option ``run`` is a command line with placeholders: ``{instance}`` (a GTSPLIB file the
harness writes), ``{tour}`` (where the program writes its tour: a TSPLIB ``TOUR_SECTION``, or
one vertex id per line, or GLNS's output file with its line ``Tour : [3, 1, 2]``; 1-based ids as
in GTSPLIB), ``{time_limit}`` (seconds) and ``{seed}``.  The program may be named by an
environment variable (``$GLNS_CPP {instance} ...``): unset, or naming no program, the solver is
unavailable (:class:`UnavailableError`; a study skips the row with a notice).
The line is split like a shell would (``shlex``) but never run by one, so no placeholder value
can inject anything.  The program runs in its own process group, dies with its worker, and
is killed, group and all, at ``time_limit * (1 + tolerance) + startup`` (options, default
5% and 0.1 s): it then records ``timeout`` without a tour, because the harness cannot read a
best-so-far tour out of a killed process.  Without a time limit, ``{time_limit}`` is
``default_time_limit`` (default 10 s).  Processes that left its group are killed with it, at
its end however it ends (:mod:`gtspbench.run.child_process`).  Its tour is validated like any other
solver's; a missing or malformed tour file is a ``failed`` run that says what was wrong, and so
is one that is not a regular file (a symbolic link is not followed, a FIFO not waited on) or is
larger than :func:`tour_file_cap`.  Its files live in a scratch folder named after the worker
(:mod:`gtspbench.run.scratch`), removed after the run, or by the sweep if the worker is killed.

The program runs in the sweep's working directory, so relative paths in ``run`` work.
Identity: the command line is an option (part of the run's configuration), and every file it
names (the program, found on PATH when it is a bare name, and a script given to an
interpreter) is hashed into the fingerprint, so a rebuilt binary or an edited script never
reuses old results.
"""

from __future__ import annotations

import errno
import hashlib
import os
import re
import shlex
import shutil
import stat
from pathlib import Path
from typing import Any

from gtspbench.errors import ConfigError, UnavailableError
from gtspbench.instance import Instance
from gtspbench.instances.gtsplib import write_gtsplib
from gtspbench.run.child_process import run_child
from gtspbench.run.scratch import scratch_dir
from gtspbench.solver_api import Budget, Capabilities, Range, Solver, SolverKind, SolverOutput, Status

PLACEHOLDERS = ("instance", "tour", "time_limit", "seed")
_PLACEHOLDER = re.compile(r"\{(\w*)\}")
_ENV_PROGRAM = re.compile(r"\$\{?(\w+)\}?")
_GLNS_TOUR = re.compile(r"^\s*Tour\s*:\s*\[([^\]]*)\]")


class TourFileError(ValueError):
    """The program's tour file is missing or does not hold a tour."""


def tour_file_cap(n: int) -> int:
    """The most bytes a tour file of an ``n``-vertex instance may hold: a tour names at most
    ``n`` ids and a TSPLIB header is a few lines, so 1 MiB and 64 bytes a vertex is far more
    than any tour needs, and far less than a flood."""
    return (1 << 20) + 64 * n


def _tour_bytes(path: Path, cap: int) -> bytes:
    """The bytes of ``path`` if it is a regular file of at most ``cap`` bytes: a symbolic
    link is not followed (it may name /dev/zero), nor a FIFO waited on (it may never close)."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise TourFileError("the program wrote no tour file") from None
    except OSError as exc:
        why = "is a symbolic link" if exc.errno == errno.ELOOP else f"cannot be read ({exc.strerror})"
        raise TourFileError(f"{path.name} {why}, not a tour file") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = "a FIFO" if stat.S_ISFIFO(mode) else "a directory" if stat.S_ISDIR(mode) else "not a regular file"
            raise TourFileError(f"{path.name} is {kind}, not a tour file")
        data = bytearray()
        while len(data) <= cap:
            chunk = os.read(fd, min(1 << 20, cap + 1 - len(data)))
            if not chunk:
                break
            data += chunk
    finally:
        os.close(fd)
    if len(data) > cap:
        raise TourFileError(f"{path.name} is larger than {cap} bytes, the most a tour file of this instance may hold")
    return bytes(data)


def read_tour_file(path: Path, n: int) -> list[int]:
    """0-based vertices from a TSPLIB TOUR_SECTION or a file of one 1-based id per line."""
    lines = _tour_bytes(path, tour_file_cap(n)).decode(errors="replace").splitlines()
    for line in lines:  # GLNS (Julia and C++) output files
        found = _GLNS_TOUR.match(line)
        if found:
            lines = [found.group(1).replace(",", " ")]
            break
    if any(line.strip().upper().startswith("TOUR_SECTION") for line in lines):
        start = next(i for i, line in enumerate(lines) if line.strip().upper().startswith("TOUR_SECTION"))
        body = list(enumerate(lines[start + 1 :], start + 2))
    else:
        body = list(enumerate(lines, 1))
    tour: list[int] = []
    for lineno, line in body:
        for token in line.split():
            if token == "-1" or token.upper() == "EOF":
                return _checked(tour, n, path)
            try:
                vertex = int(token)
            except ValueError:
                raise TourFileError(f"{path.name} line {lineno}: {token!r} is not a vertex id") from None
            if not 1 <= vertex <= n:
                raise TourFileError(f"{path.name} line {lineno}: vertex {vertex} is not in 1..{n}")
            tour.append(vertex - 1)
    return _checked(tour, n, path)


def _checked(tour: list[int], n: int, path: Path) -> list[int]:
    if not tour:
        raise TourFileError(f"{path.name} holds no vertex")
    return tour


def _program(token: str) -> str:
    """The program of the command line: ``$NAME``/``${NAME}`` is read from the environment;
    an unset variable, or a name that is neither a file nor on PATH, is unavailable."""
    env = _ENV_PROGRAM.fullmatch(token)
    if env:
        value = os.environ.get(env.group(1), "").strip()
        if not value:
            raise UnavailableError(f"command: ${env.group(1)} is not set (it names the program)")
        token = value
    found = token if os.sep in token else shutil.which(token)
    if not found or not os.access(found, os.X_OK) or os.path.isdir(found):
        raise UnavailableError(f"command: program {token!r} not found or not executable")
    return token


class CommandSolver(Solver):
    """An external program run once per solve; see the module docstring."""

    name = "command"
    version = "1"
    capabilities = Capabilities(asymmetric=True, deterministic=False)
    kind = SolverKind.EXTERNAL
    option_types = {"run": str, "default_time_limit": float, "tolerance": float, "startup": float}
    option_ranges = {
        "default_time_limit": Range(0.001, 1e6),
        "tolerance": Range(0.0, 100.0),
        "startup": Range(0.0, 3600.0),
    }

    def __init__(self, **options: Any):
        super().__init__(**options)
        if "run" not in options:
            raise ConfigError(
                'command: give the command line as option run (e.g. run="./my_solver {instance} {tour} {time_limit}")'
            )
        try:
            self.argv = shlex.split(options["run"])
        except ValueError as exc:
            raise ConfigError(f"command: run={options['run']!r}: {exc}") from None
        if not self.argv:
            raise ConfigError("command: run is empty")
        self.argv[0] = _program(self.argv[0])
        for token in self.argv:
            for found in _PLACEHOLDER.findall(token):
                if found not in PLACEHOLDERS:
                    raise ConfigError(
                        f"command: unknown placeholder {{{found}}}; "
                        f"use {', '.join('{' + p + '}' for p in PLACEHOLDERS)}"
                    )
        if not any("{tour}" in token for token in self.argv):
            raise ConfigError("command: run must name {tour}, where the program writes its tour")

    def warm_up(self) -> None:
        """Nothing to warm: every solve starts the program afresh (and may take its whole
        default time limit on any instance)."""

    def named_files(self) -> list[Path]:
        """The files the command line names: the program (a path, or a name on PATH) and any
        other token that is an existing file (a script, a parameter file)."""
        program = self.argv[0]
        found = program if os.sep in program else shutil.which(program)
        candidates = [found] + [t for t in self.argv[1:] if not _PLACEHOLDER.search(t)]
        return [Path(c).resolve() for c in candidates if c and Path(c).is_file()]

    def fingerprint(self) -> str:
        digest = hashlib.sha256(self.code_fingerprint().encode())
        for path in self.named_files():
            digest.update(path.read_bytes())
        return digest.hexdigest()[:12]

    def _solve(self, instance: Instance, budget: Budget, seed: int) -> SolverOutput:
        limit = budget.time_limit
        if limit is None:
            limit = float(self.options.get("default_time_limit", 10.0))
        kill_after = limit * (1 + float(self.options.get("tolerance", 0.05))) + float(self.options.get("startup", 0.1))
        with scratch_dir("command") as folder:
            instance_file = folder / f"{instance.name or 'instance'}.gtsp"
            tour_file = folder / "solution.tour"
            write_gtsplib(instance, instance_file)
            values = {
                "instance": str(instance_file),
                "tour": str(tour_file),
                "time_limit": f"{limit:g}",
                "seed": str(seed),
            }
            argv = [_PLACEHOLDER.sub(lambda m: values[m.group(1)], token) for token in self.argv]
            result = run_child(argv, timeout=kill_after)
            meta = {"argv0": self.argv[0], "exit": result.returncode, "killed_after_s": round(kill_after, 6)}
            if result.timed_out:
                return SolverOutput(
                    None, Status.TIMEOUT, metadata=meta, message=f"killed at {kill_after:.3g} s (limit {limit:g} s)"
                )
            if result.returncode != 0:
                tail = " | ".join(result.stderr.strip().splitlines()[-3:])
                raise RuntimeError(
                    f"{self.argv[0]} exited with status {result.returncode}" + (f": {tail}" if tail else "")
                )
            tour = read_tour_file(tour_file, instance.n)
        return SolverOutput(tour, Status.OK, metadata=meta)
