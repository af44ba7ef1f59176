import pandas as pd

from gtspbench.publish.regress import compare

BASE = pd.DataFrame(
    {
        "solver": ["lkh", "lkh", "alns"],
        "family": ["n20-m4", "hybrid", "n20-m4"],
        "obj": [1.0, 2.0, 1.0],
        "solved": [2, 2, 2],
        "runs": [2, 2, 2],
    }
)


def test_identical_tables_pass():
    assert compare(BASE, BASE) == []


def test_a_worse_cell_beyond_tolerance_fails_and_says_how_much():
    cur = BASE.copy()
    cur.loc[1, "obj"] = 2.02
    (diff,) = compare(cur, BASE)
    assert (diff.solver, diff.family) == ("lkh", "hybrid") and "+1.00%" in diff.problem


def test_within_tolerance_or_better_passes():
    cur = BASE.copy()
    cur.loc[0, "obj"] = 1.004
    cur.loc[2, "obj"] = 0.9
    assert compare(cur, BASE) == []


def test_missing_solver_or_family_or_instances_fail():
    problems = [d.problem for d in compare(BASE.iloc[:2].assign(solved=[2, 1]), BASE)]
    assert any("solved 1 instances" in p for p in problems)
    assert any(p.startswith("missing") for p in problems)
