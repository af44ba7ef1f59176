"""Dubins shortest paths: the six words LSL, RSR, LSR, RSL, RLR, LRL (Dubins 1957; the closed
forms of Shkel and Lumelsky 2001), vectorised over arrays of pose pairs.

A pose is (x, y, heading in radians); L turns left (counter-clockwise) on a circle of radius
``rho``, R turns right, S goes straight.  Every word's candidate is checked by driving it
(:func:`drive`) to the goal, so a formula slip shows up as a missing word, never as a
wrong length.
"""

from __future__ import annotations

import numpy as np

WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
TWO_PI = 2.0 * np.pi


def _mod(a: np.ndarray) -> np.ndarray:
    """An angle in [0, 2 pi), with rounding noise just below 2 pi taken as 0 (no turn)."""
    m = np.mod(a, TWO_PI)
    return np.where(m > TWO_PI - 1e-7, 0.0, m)


def _sqrt(p2: np.ndarray) -> np.ndarray:
    """sqrt that takes rounding noise below zero as zero (a straight of length 0: pure arcs)."""
    return np.sqrt(np.where((p2 < 0) & (p2 > -1e-9), 0.0, p2))


def _acos(c: np.ndarray) -> np.ndarray:
    return np.arccos(np.where(np.abs(c) - 1 < 1e-12, np.clip(c, -1.0, 1.0), c))


def _segments(
    alpha: np.ndarray, beta: np.ndarray, d: np.ndarray, word: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, p, q) of ``word`` in units of rho (NaN where the word does not exist)."""
    sa, sb, ca, cb = np.sin(alpha), np.sin(beta), np.cos(alpha), np.cos(beta)
    cab = np.cos(alpha - beta)
    with np.errstate(invalid="ignore"):
        if word == "LSL":
            p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
            th = np.arctan2(cb - ca, d + sa - sb)
            t, p, q = _mod(-alpha + th), _sqrt(p2), _mod(beta - th)
        elif word == "RSR":
            p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
            th = np.arctan2(ca - cb, d - sa + sb)
            t, p, q = _mod(alpha - th), _sqrt(p2), _mod(-beta + th)
        elif word == "LSR":
            p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
            p = _sqrt(p2)
            th = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
            t, q = _mod(-alpha + th), _mod(-beta + th)
        elif word == "RSL":
            p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)
            p = _sqrt(p2)
            th = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
            t, q = _mod(alpha - th), _mod(beta - th)
        elif word == "RLR":
            c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8
            p = _mod(TWO_PI - _acos(c))
            t = _mod(alpha - np.arctan2(ca - cb, d - sa + sb) + p / 2)
            q = _mod(alpha - beta - t + p)
        elif word == "LRL":
            c = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8
            p = _mod(TWO_PI - _acos(c))
            t = _mod(-alpha - np.arctan2(ca - cb, d + sa - sb) + p / 2)
            q = _mod(beta - alpha - t + p)
        else:
            raise ValueError(f"unknown Dubins word {word!r}")
    if word in ("LSL", "RSR"):  # no straight: one arc, its angle taken mod 2 pi
        arc = p < 1e-7
        t, q = np.where(arc, _mod(t + q), t), np.where(arc, 0.0, q)
    return t, p, q


def drive(start: np.ndarray, word: str, lengths: np.ndarray, rho: float) -> np.ndarray:
    """The pose reached from ``start`` (..., 3) by ``word`` with segment ``lengths`` (..., 3),
    lengths in units of rho for arcs (angles) and straights alike."""
    x, y, th = (np.array(start[..., i], dtype=np.float64) for i in range(3))
    for letter, seg in zip(word, np.moveaxis(np.asarray(lengths, dtype=np.float64), -1, 0)):
        if letter == "S":
            x, y = x + rho * seg * np.cos(th), y + rho * seg * np.sin(th)
        elif letter == "L":
            x, y = x + rho * (np.sin(th + seg) - np.sin(th)), y + rho * (np.cos(th) - np.cos(th + seg))
            th = th + seg
        elif letter == "R":
            x, y = x + rho * (np.sin(th) - np.sin(th - seg)), y + rho * (np.cos(th - seg) - np.cos(th))
            th = th - seg
        else:
            raise ValueError(f"unknown Dubins letter {letter!r}")
    return np.stack([x, y, th], axis=-1)


def _reaches(end: np.ndarray, goal: np.ndarray, tol: float) -> np.ndarray:
    dh = np.abs(np.angle(np.exp(1j * (end[..., 2] - goal[..., 2]))))
    return (np.hypot(end[..., 0] - goal[..., 0], end[..., 1] - goal[..., 1]) <= tol) & (dh <= 1e-6)


def shortest(start: np.ndarray, goal: np.ndarray, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """(length, word index into WORDS) of the shortest Dubins path from each ``start`` pose
    to each ``goal`` pose (arrays of shape (..., 3), broadcast against each other)."""
    start, goal = np.broadcast_arrays(np.asarray(start, float), np.asarray(goal, float))
    dx, dy = goal[..., 0] - start[..., 0], goal[..., 1] - start[..., 1]
    d = np.hypot(dx, dy) / rho
    phi = np.arctan2(dy, dx)
    alpha, beta = _mod(start[..., 2] - phi), _mod(goal[..., 2] - phi)
    best = np.full(d.shape, np.inf)
    which = np.full(d.shape, -1, dtype=np.int64)
    tol = 1e-6 * max(rho, 1.0) + 1e-9 * np.hypot(dx, dy)
    for k, word in enumerate(WORDS):
        t, p, q = _segments(alpha, beta, d, word)
        segs = np.stack([t, p, q], axis=-1)
        ok = np.all(np.isfinite(segs), axis=-1)
        segs = np.where(ok[..., None], segs, 0.0)
        ok &= _reaches(drive(start, word, segs, rho), goal, tol)
        length = rho * segs.sum(axis=-1)
        better = ok & (length < best)
        best = np.where(better, length, best)
        which = np.where(better, k, which)
    if np.any(which < 0):
        raise ArithmeticError("no Dubins word reaches the goal (a formula is wrong)")
    return best, which


def pairwise(poses: np.ndarray, rho: float) -> np.ndarray:
    """The (n, n) matrix of shortest Dubins path lengths between ``poses`` (n, 3); row = from."""
    poses = np.asarray(poses, dtype=np.float64)
    length, _ = shortest(poses[:, None, :], poses[None, :, :], rho)
    np.fill_diagonal(length, 0.0)
    return length
