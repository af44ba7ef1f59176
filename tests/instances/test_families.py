import numpy as np
import pytest

from gtspbench.instances import datasets
from gtspbench.instances.families import ALL_FAMILIES, FAMILIES, ROBOTICS, SCALE_UP, family_seed, generate

SIZE_RULES = {  # family: (n, allowed cluster counts, min size, max size)
    "n20-m4": (20, {4}, 1, 20),
    "n50-m10": (50, {10}, 1, 50),
    "n100-m20": (100, {20}, 1, 100),
    "n150-m30": (150, {30}, 1, 150),
    "n200-m40": (200, {40}, 1, 200),
    "random": (100, {20}, 1, 100),
    "proximity": (100, {20}, 1, 100),
    "density": (100, {20}, 1, 100),
    "hybrid": (100, {20}, 1, 100),
    "uniform": (100, {20}, 5, 5),
    "small": (100, {40}, 2, 3),
    "large": (100, {10, 11, 12}, 8, 10),
    "mixed": (100, set(range(15, 21)), 1, 15),
}


def test_thirteen_families_named_as_the_paper():
    assert set(FAMILIES) == set(SIZE_RULES)


@pytest.mark.parametrize("family", FAMILIES)
def test_family_structure(family):
    n, counts, lo, hi = SIZE_RULES[family]
    for index in range(30):
        inst = generate(family, index)
        assert inst.n == n + 1 and inst.depot == 0 and inst.cluster_of[0] == 0
        sizes = inst.cluster_sizes
        assert sizes[0] == 1, "the depot is a cluster of its own"
        assert inst.m - 1 in counts
        assert lo <= sizes[1:].min() and sizes[1:].max() <= hi
        assert np.all((inst.coords >= 0) & (inst.coords <= 1))
        assert inst.source == {"family": family, "index": index, "seed": family_seed(family, index)}


def test_generation_is_deterministic():
    a, b = generate("hybrid", 7), generate("hybrid", 7)
    assert np.array_equal(a.coords, b.coords) and np.array_equal(a.cluster_of, b.cluster_of)
    assert not np.array_equal(a.coords, generate("hybrid", 8).coords)


def test_proximity_clusters_are_compact_and_size_clusters_are_not():
    def spread(family):
        inst = generate(family, 0)
        return np.mean([inst.coords[c].std(axis=0).sum() for c in inst.clusters[1:] if len(c) > 1])

    assert spread("proximity") < 0.5 * spread("uniform")


def test_committed_datasets_regenerate_to_their_checksums():
    rows = datasets.manifest()
    assert len(rows) == 18 * 30
    assert [r["family"] for r in rows[::30]] == list(ALL_FAMILIES)
    assert datasets.verify() == []


def test_committed_file_reads_back_as_the_generated_instance():
    inst, stored = generate("mixed", 3), datasets.load("mixed", 3)
    assert np.array_equal(inst.costs, stored.costs)
    assert stored.source["family"] == "mixed" and stored.source["index"] == 3


@pytest.mark.parametrize("family, n, m", [("n500-m100", 500, 100), ("n1000-m200", 1000, 200)])
def test_scale_up_families_follow_the_scale_rule(family, n, m):
    assert family in SCALE_UP
    inst = generate(family, 0)
    assert inst.n == n + 1 and inst.m == m + 1 and inst.cluster_sizes[0] == 1
    assert inst.edge_weight_type == "EXACT_2D" and np.all((inst.coords >= 0) & (inst.coords <= 1))


# family: (vertices other than the depot, cluster counts, min size, max size, symmetric)
ROBOT_RULES = {
    "warehouse": (range(20, 201), {20}, 1, 10, True),
    "indoor": (range(40, 161), {20}, 2, 8, True),
    "dubins": (range(160, 321), set(range(20, 41)), 8, 8, False),
}


@pytest.mark.parametrize("family", ROBOTICS)
def test_robot_family_structure(family):
    vertices, counts, lo, hi, symmetric = ROBOT_RULES[family]
    for index in range(3):
        inst = generate(family, index)
        assert inst.n - 1 in vertices and inst.m - 1 in counts and inst.depot == 0
        sizes = inst.cluster_sizes
        assert sizes[0] == 1 and lo <= sizes[1:].min() and sizes[1:].max() <= hi
        assert inst.edge_weight_type == "EXPLICIT" and inst.is_symmetric == symmetric
        assert np.array_equal(inst.costs, np.rint(inst.costs)), "integer millimetres"
        assert inst.coords is not None and np.array_equal(inst.coords, np.rint(inst.coords))
        # shortest paths: the triangle inequality holds up to the rounding to millimetres
        c = inst.costs
        assert np.all(c[:, None, :] <= c[:, :, None] + c[None, :, :] + 1.0)
        assert inst.source == {"family": family, "index": index, "seed": family_seed(family, index)}
