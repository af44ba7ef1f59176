"""The text LKH reads and writes: TSPLIB problems, parameter files and tour files."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np


def problem_text(matrix: np.ndarray, symmetric: bool, name: str = "gtspbench") -> str:
    """A TSPLIB ``TSP`` or ``ATSP`` problem with an explicit FULL_MATRIX of integer costs."""
    n = matrix.shape[0]
    return (
        f"NAME : {name}\nTYPE : {'TSP' if symmetric else 'ATSP'}\nDIMENSION : {n}\n"
        "EDGE_WEIGHT_TYPE : EXPLICIT\nEDGE_WEIGHT_FORMAT : FULL_MATRIX\n"
        f"EDGE_WEIGHT_SECTION\n{matrix_rows(matrix)}EOF\n"
    )


def matrix_rows(matrix: np.ndarray) -> str:
    """The rows of a non-negative integer matrix, one line each, every number right-aligned in
    the width of the largest.

    Written digit by digit in numpy: the Noon-Bean matrix of 1,000 vertices is a million
    numbers (8 MB of text), which ``" ".join(map(str, row))`` took 0.13-0.29 s to write, too
    long for a limit of 1 s; LKH reads numbers separated by any white space, so the padding
    changes nothing it reads."""
    values = np.asarray(matrix, dtype=np.int64)
    if values.size and values.min() < 0:
        raise ValueError("problem_text: negative costs (the transformation makes none)")
    n_rows, n_cols = values.shape
    width = len(str(int(values.max()))) if values.size else 1
    text = np.full((n_rows, n_cols, width + 1), ord(" "), dtype=np.uint8)
    rest = values.copy()
    for k in range(width - 1, -1, -1):  # the units first; a leading zero stays a space
        digit = (rest % 10).astype(np.uint8) + ord("0")
        text[:, :, k] = digit if k == width - 1 else np.where(rest > 0, digit, ord(" "))
        rest //= 10
    text[:, -1, width] = ord("\n")
    return text.tobytes().decode("ascii")


def parameter_text(params: Mapping[str, object]) -> str:
    """``KEY = value`` lines, in the given order; a key or value that could end its line (or
    begin another) is refused, whatever checked it before."""
    for key, value in params.items():
        if not str(key).isidentifier() or any(ch in str(value) for ch in "\r\n\0"):
            raise ValueError(f"LKH parameter {key!r} = {str(value)[:40]!r}: a line break or NUL")
    return "".join(f"{key} = {value}\n" for key, value in params.items())


def tour_text(nodes: list[int] | np.ndarray) -> str:
    """A TSPLIB ``TOUR`` file of 0-based ``nodes`` (written 1-based), e.g. LKH's INITIAL_TOUR_FILE."""
    body = "\n".join(str(int(v) + 1) for v in nodes)
    return f"TYPE : TOUR\nDIMENSION : {len(nodes)}\nTOUR_SECTION\n{body}\n-1\nEOF\n"


def read_tour_section(text: str, dimension: int) -> list[int]:
    """The 0-based node order of a TSPLIB tour file's TOUR_SECTION (ended by -1 or EOF)."""
    lines = iter(text.splitlines())
    for line in lines:
        if line.strip().upper().startswith("TOUR_SECTION"):
            break
    else:
        raise ValueError("tour file has no TOUR_SECTION")
    nodes: list[int] = []
    for line in lines:
        for tok in line.split():
            if tok == "-1" or tok.upper() == "EOF":
                return _checked(nodes, dimension)
            nodes.append(int(tok) - 1)
    return _checked(nodes, dimension)


def _checked(nodes: list[int], dimension: int) -> list[int]:
    if sorted(nodes) != list(range(dimension)):
        raise ValueError(f"tour file lists {len(nodes)} nodes, not a permutation of 1..{dimension}")
    return nodes
