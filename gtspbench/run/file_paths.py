"""Paths given on the command line, checked before any work is done on their behalf.

A missing input, an output folder that cannot be written or an output path that is a file
where a folder is meant (or the reverse) is one line naming the path and the problem,
raised before a store is read or a table is computed: never a traceback from deep inside
the writer, and never after minutes of work.  Nothing is created here: an output's missing
folders are made by its writer, so a command refused later leaves no empty folder behind.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from gtspbench.errors import FormatError, GtspbenchError


def input_file(path: Path) -> Path:
    """``path``, a regular file that can be read."""
    if not path.exists():
        raise FormatError(str(path), None, "no such file")
    if not path.is_file():
        raise FormatError(str(path), None, "not a regular file")
    try:
        with path.open("rb") as fh:
            fh.read(1)
    except OSError as exc:
        raise FormatError(str(path), None, f"cannot read: {exc.strerror}") from None
    return path


def output_folder(path: Path) -> Path:
    """``path``, a folder that exists and can be written into, or that can be created."""
    if path.exists() and not path.is_dir():
        raise GtspbenchError(f"{path}: exists and is not a folder; give a folder for the output")
    _writable_ancestor(path, path)
    return path


def output_file(path: Path) -> Path:
    """``path``, a file that can be written (its folder exists and is writable, or can be
    created), and not a folder."""
    if path.is_dir():
        raise GtspbenchError(f"{path}: is a folder; give the output's file name")
    if path.exists() and not path.is_file():
        raise GtspbenchError(f"{path}: exists and is not a regular file")
    _writable_ancestor(path.parent, path)
    return path


def _writable_ancestor(folder: Path, given: Path) -> None:
    """The nearest existing folder of ``folder`` (itself, or the one its missing folders
    would be made in) must be a folder this process can create files in: tried, since
    permission bits do not tell (root, read-only file systems).  Errors name ``given``."""
    existing = folder.absolute()
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise GtspbenchError(f"{given}: cannot be written: {existing} is a file, not a folder")
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise GtspbenchError(f"{given}: cannot write into {existing}: {exc.strerror}") from None
