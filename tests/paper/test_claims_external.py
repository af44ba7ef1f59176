"""Tours made elsewhere in CLAIMS.md: a row of a study's instances scored by `gtspbench
evaluate` gets a section of its own beside the paper's MMFL cells, its times marked declared,
even where no cell of the paper has runs."""

import numpy as np
import pytest
from external_rows import LABEL, declared_run
from identities import current_hash

from gtspbench.analysis.selection import current_runs
from gtspbench.paper.cells import PAPER_SOURCE, paper_tables
from gtspbench.paper.claims import claims_text, nothing_to_judge
from gtspbench.store import RunRecord, Store

pytestmark = pytest.mark.skipif(not PAPER_SOURCE.exists(), reason="the paper's source is in ../shared")
FAMILIES = ("n20-m4", "n50-m10")


@pytest.fixture
def store(tmp_path):
    rng = np.random.default_rng(5)
    config_hash = current_hash("exact", "exact")
    with Store(tmp_path / "claims.sqlite") as s:
        for fam in FAMILIES:
            for i, opt in enumerate(rng.normal(2.5, 0.3, 6)):
                s.add(
                    RunRecord(
                        family=fam,
                        instance=f"{fam}-{i:03d}",
                        n=21,
                        m=5,
                        solver="exact",
                        solver_name="exact",
                        solver_version="1",
                        options={},
                        seed=0,
                        budget="t=1s",
                        time_limit=1.0,
                        work_limit=None,
                        config_hash=config_hash,
                        tour=[0, 1, 2],
                        cost=opt,
                        lower_bound=opt,
                        status="optimal",
                        message="",
                        wall_s=0.1,
                        cpu_s=0.1,
                        metadata={},
                        machine={"cpu": "TestCPU", "host": "h"},
                    )
                )
        yield s


def test_an_evaluated_row_appears_beside_the_papers_mmfl_marked_declared(store):
    chosen = current_runs(store.runs())  # the study's runs: the exact solver's only
    assert "none of the paper's 117 cells has runs" in nothing_to_judge(store.runs(), chosen)
    for i in range(6):
        store.add(declared_run("n20-m4", f"n20-m4-{i:03d}", 3.0 + 0.1 * i, 0.02))
    store.add(declared_run("n200-m40", "n200-m40-000", 9.0, 0.02))  # not on the study's instances
    text = claims_text(store.runs(), chosen)
    assert "## Tours made elsewhere ‡ (declared times)" in text
    (row,) = [line for line in text.splitlines() if line.startswith(f"| n20-m4 | {LABEL} ‡ |")]
    cells = row.split(" | ")
    mmfl = paper_tables().set_index(["family", "solver"]).loc[("n20-m4", "mmfl")]
    assert cells[2] == f"{mmfl['obj']:.2f}"  # beside the paper's MMFL cell of the family
    assert cells[3].startswith("3.250")  # our Obj: the mean of the six declared tours' costs
    assert cells[8] == "6/6" and cells[10] == "0.12 ‡"  # declared seconds per dataset, marked
    assert "n200-m40" not in text.split("## Tours made elsewhere")[1].split("##")[0]
    assert "‡ Declared: tours made elsewhere (`gtspbench evaluate`)" in text
    assert "declared per instance, not measured" in text
    assert "not recorded: tours made elsewhere" not in text  # no machine of ours in the hardware
