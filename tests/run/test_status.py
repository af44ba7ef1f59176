"""`gtspbench status`'s time estimates: a stale run's own stored time first, else the family's
runs scaled to the instance's size, never above the limit."""

import pytest

from gtspbench.run.status import estimate_seconds

STORED = [("a", 100, 2.0), ("a", 100, 4.0), ("b", 200, 8.0)]


def test_a_stale_run_is_estimated_by_its_own_stored_time():
    assert estimate_seconds("a", 100, None, STORED) == 3.0
    assert estimate_seconds("b", 200, None, STORED) == 8.0


def test_a_missing_run_scales_the_familys_times_by_size_squared():
    # at 400 vertices: 2 x 16, 4 x 16, 8 x 4 -> median 32
    assert estimate_seconds("c", 400, None, STORED) == pytest.approx(32.0)
    assert estimate_seconds("c", 400, 10.0, STORED) == 10.0  # never above the limit


def test_without_stored_runs_the_limit_or_nothing():
    assert estimate_seconds("c", 400, 5.0, []) == 5.0
    assert estimate_seconds("c", 400, None, []) is None
