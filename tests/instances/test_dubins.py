"""The Dubins shortest paths against brute force: random curves of arcs and straights never
beat them, they reach their goal, and they equal the sampled curve where that one is a
shortest path (CSC words with short arcs)."""

import numpy as np
import pytest

from gtspbench.instances.generators.dubins_paths import WORDS, drive, pairwise, shortest

RHO = 2.0


def _poses(rng, n):
    return np.column_stack([rng.uniform(-15, 15, (n, 2)), rng.uniform(-4, 4, n)])


def test_random_multi_segment_curves_are_never_shorter():
    rng = np.random.default_rng(0)
    for k in (1, 2, 3, 4, 5):
        for _ in range(40):
            word = "".join(rng.choice(list("LRS"), k))
            start = _poses(rng, 500)
            segs = np.column_stack([rng.uniform(0, 2 * np.pi if c != "S" else 12, 500) for c in word])
            end = drive(start, word, segs, RHO)
            length, _ = shortest(start, end, RHO)
            assert np.all(length <= RHO * segs.sum(axis=1) * (1 + 1e-8) + 1e-7), word
            assert np.all(length >= np.hypot(*(end - start)[:, :2].T) - 1e-9)


@pytest.mark.parametrize("word", [w for w in WORDS if "S" in w])
def test_short_arc_csc_curves_are_shortest(word):
    rng = np.random.default_rng(1)
    start = _poses(rng, 2000)
    segs = np.column_stack([rng.uniform(0, np.pi / 3, 2000), rng.uniform(2, 10, 2000), rng.uniform(0, np.pi / 3, 2000)])
    length, _which = shortest(start, drive(start, word, segs, RHO), RHO)
    np.testing.assert_allclose(length, RHO * segs.sum(axis=1), rtol=1e-9, atol=1e-7)


@pytest.mark.parametrize("word", ["RLR", "LRL"])
def test_ccc_curves_are_matched_or_beaten_by_another_word(word):
    rng = np.random.default_rng(2)
    start = _poses(rng, 2000)
    segs = np.column_stack(
        [rng.uniform(0, np.pi / 3, 2000), rng.uniform(np.pi, 1.5 * np.pi, 2000), rng.uniform(0, np.pi / 3, 2000)]
    )
    length, which = shortest(start, drive(start, word, segs, RHO), RHO)
    sampled = RHO * segs.sum(axis=1)
    same = which == WORDS.index(word)
    assert same.mean() > 0.3
    np.testing.assert_allclose(length[same], sampled[same], rtol=1e-9, atol=1e-7)
    assert np.all(length[~same] < sampled[~same] + 1e-7)


def test_straight_ahead_and_turning_in_place_cases():
    start = np.array([0.0, 0.0, 0.3])
    ahead = np.array([5 * np.cos(0.3), 5 * np.sin(0.3), 0.3])
    assert shortest(start, ahead, RHO)[0] == pytest.approx(5.0)
    # the same point facing the other way: a U-turn needs more than half a circle
    back = np.array([0.0, 0.0, 0.3 + np.pi])
    assert shortest(start, back, RHO)[0] > np.pi * RHO


def test_pairwise_is_a_quasi_metric():
    rng = np.random.default_rng(3)
    d = pairwise(_poses(rng, 40), RHO)
    assert np.all(np.diag(d) == 0) and not np.allclose(d, d.T)
    # concatenating two Dubins paths is a curve too: the triangle inequality holds
    assert np.all(d[:, None, :] <= d[:, :, None] + d[None, :, :] + 1e-7)
