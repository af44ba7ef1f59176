"""Cost matrices from coordinates by TSPLIB's rules for each EDGE_WEIGHT_TYPE.

TSPLIB instances use integer distances (nint for EUC_2D, ceiling for CEIL_2D, the pseudo-
Euclidean ATT rule, the GEO and GEOM great-circle formulas); published GTSPLIB optima are in
those integers.  ``EXACT_2D`` (LKH-3's name) is the unrounded Euclidean distance that
gtspbench's own datasets in [0, 1]^2 need.
"""

from __future__ import annotations

import numpy as np

COORDINATE_TYPES = ("EUC_2D", "CEIL_2D", "ATT", "GEO", "GEOM", "EXACT_2D")


def _pairwise(coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x, y = coords[:, 0], coords[:, 1]
    return x[:, None] - x[None, :], y[:, None] - y[None, :]


def _geo_radians(v: np.ndarray) -> np.ndarray:
    """TSPLIB GEO: DDD.MM (degrees and minutes) to radians, with TSPLIB's PI = 3.141592."""
    deg = np.trunc(v)
    minutes = v - deg
    return 3.141592 * (deg + 5.0 * minutes / 3.0) / 180.0


def cost_matrix(coords: np.ndarray, edge_weight_type: str) -> np.ndarray:
    """The float64 (n, n) cost matrix for ``coords`` under TSPLIB's rule ``edge_weight_type``."""
    coords = np.asarray(coords, dtype=np.float64)
    if edge_weight_type in ("EUC_2D", "CEIL_2D", "EXACT_2D", "ATT"):
        dx, dy = _pairwise(coords)
        sq = dx * dx + dy * dy
        if edge_weight_type == "EUC_2D":
            d = np.floor(np.sqrt(sq) + 0.5)
        elif edge_weight_type == "CEIL_2D":
            d = np.ceil(np.sqrt(sq))
        elif edge_weight_type == "EXACT_2D":
            d = np.sqrt(sq)
        else:  # ATT: pseudo-Euclidean, rounded up
            r = np.sqrt(sq / 10.0)
            t = np.trunc(r)
            d = np.where(t < r, t + 1.0, t)
    elif edge_weight_type == "GEO":
        lat, lon = _geo_radians(coords[:, 0]), _geo_radians(coords[:, 1])
        q1 = np.cos(lon[:, None] - lon[None, :])
        q2 = np.cos(lat[:, None] - lat[None, :])
        q3 = np.cos(lat[:, None] + lat[None, :])
        arg = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
        d = np.trunc(6378.388 * np.arccos(arg) + 1.0)
    elif edge_weight_type == "GEOM":
        lat, lon = np.pi * coords[:, 0] / 180.0, np.pi * coords[:, 1] / 180.0
        li, lj = lat[:, None], lat[None, :]
        dlon = lon[:, None] - lon[None, :]
        q1 = np.cos(lj) * np.sin(dlon)
        q3, q4 = np.sin(dlon / 2.0), np.cos(dlon / 2.0)
        q2 = np.sin(li + lj) * q3 * q3 - np.sin(li - lj) * q4 * q4
        q5 = np.cos(li - lj) * q4 * q4 - np.cos(li + lj) * q3 * q3
        d = np.trunc(6378388.0 * np.arctan2(np.sqrt(q1 * q1 + q2 * q2), q5) + 1.0)
    else:
        raise ValueError(
            f"unknown coordinate EDGE_WEIGHT_TYPE {edge_weight_type!r}; expected one of {', '.join(COORDINATE_TYPES)}"
        )
    np.fill_diagonal(d, 0.0)
    return d
