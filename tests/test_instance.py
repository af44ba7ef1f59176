import numpy as np
import pytest

from gtspbench.errors import InvalidInstanceError, InvalidTourError
from gtspbench.instance import Instance


def square() -> Instance:
    """Four corners of a unit square in clusters {0}, {1, 2}, {3}."""
    coords = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    costs = np.linalg.norm(coords[:, None] - coords[None], axis=2)
    return Instance("square", np.array([0, 1, 1, 2]), costs, coords=coords, depot=0)


def test_tour_cost_closes_the_tour():
    inst = square()
    assert inst.tour_cost([0, 1, 3]) == pytest.approx(1 + np.sqrt(2) + 1)
    assert inst.tour_cost([0, 2, 3]) == pytest.approx(np.sqrt(2) + 1 + 1)


def test_validate_accepts_one_vertex_per_cluster():
    assert list(square().validate([3, 0, 2])) == [3, 0, 2]


def test_validate_names_a_missing_cluster():
    with pytest.raises(InvalidTourError, match="cluster 2 is missing"):
        square().validate([0, 1])


def test_validate_names_a_doubled_cluster():
    with pytest.raises(InvalidTourError, match=r"cluster 1 is visited 2 times \(vertices \[1, 2\]\)"):
        square().validate([0, 1, 2, 3])


def test_validate_rejects_unknown_vertices():
    with pytest.raises(InvalidTourError, match=r"vertex 7 is not in 0..3"):
        square().validate([0, 7, 3])


def test_canonical_starts_at_the_depot():
    assert list(square().canonical([1, 3, 0])) == [0, 1, 3]


@pytest.mark.parametrize(
    "labels, costs, depot, message",
    [
        ([0, 2, 2], np.ones((3, 3)), None, "cluster 1 is empty"),
        ([0, 1, 1], -np.ones((3, 3)), None, "negative"),
        ([0, 1, 1], np.full((3, 3), np.nan), None, "not finite"),
        ([0, 1, 1], np.ones((3, 3)), 1, "not alone"),
        ([0, 1, 1], np.ones((2, 2)), None, "expected \\(3, 3\\)"),
    ],
)
def test_invalid_instances_are_rejected(labels, costs, depot, message):
    with pytest.raises(InvalidInstanceError, match=message):
        Instance("bad", np.array(labels), costs, depot=depot)


def test_asymmetry_is_detected():
    costs = np.array([[0, 1, 2], [3, 0, 1], [2, 1, 0]], dtype=float)
    inst = Instance("asym", np.array([0, 1, 2]), costs)
    assert not inst.is_symmetric
    assert inst.tour_cost([0, 1, 2]) == 1 + 1 + 2
    assert inst.tour_cost([0, 2, 1]) == 2 + 1 + 3


def test_an_instance_is_immutable_and_reading_it_changes_no_state():
    """Issue 21, defect 1: a cache filled while a pool thread pickled the instance broke the
    pickle ("dictionary changed size during iteration")."""
    import dataclasses
    import pickle

    from gtspbench.instances.families import generate

    inst = generate("n20-m4", 0)
    before = pickle.dumps(inst)
    state = dict(vars(inst))
    for name in ("n", "m", "cluster_sizes", "cluster_csr", "clusters", "is_symmetric", "family"):
        getattr(inst, name)
    assert vars(inst).keys() == state.keys() and pickle.dumps(inst) == before
    with pytest.raises(dataclasses.FrozenInstanceError):
        inst.name = "other"
    for arr in (inst.costs, inst.cluster_of, inst.cluster_sizes, *inst.cluster_csr):
        with pytest.raises(ValueError):
            arr[0] = 1


@pytest.mark.parametrize(
    "largest, clusters, message",
    [
        (1.7e308, 2, "cost 1->2 is too large: with 2 clusters a tour could cost more than 2\\^53"),
        (2.0**52 + 2, 2, "the largest cost may be 2\\^53 / 2"),
        (1e-200, 2, "every cost is below 1e-100"),
    ],
)
def test_costs_that_would_make_a_tour_or_a_scaling_not_finite_are_rejected(largest, clusters, message):
    costs = np.full((3, 3), largest)
    with pytest.raises(InvalidInstanceError, match=message):
        Instance("big", np.array([0, 1, 1]), costs)


def test_at_the_cost_bound_every_tour_cost_is_finite_and_exact():
    from gtspbench.instance import MAX_TOUR_COST

    costs = np.full((4, 4), MAX_TOUR_COST / 4)
    inst = Instance("edge", np.array([0, 1, 2, 3]), costs)
    assert inst.tour_cost([0, 1, 2, 3]) == MAX_TOUR_COST
    assert Instance("zero", np.array([0, 1]), np.zeros((2, 2))).tour_cost([0, 1]) == 0.0


@pytest.mark.parametrize("value", [np.inf, np.nan, 1e16])
def test_coordinates_must_be_finite_and_bounded(value):
    coords = np.array([[0, 0], [1, value], [2, 2]], dtype=float)
    with pytest.raises(InvalidInstanceError, match="coordinates must be finite and at most 2\\^53"):
        Instance("c", np.array([0, 1, 1]), np.ones((3, 3)), coords=coords)
