"""Hand-made runs of tours made elsewhere, as `gtspbench evaluate` stores them (solver name and
budget ``external``, declared times recorded in the environment), for the tests of the reports
that must show them as rows of their own, marked declared."""

from gtspbench.run.declared_times import PER_INSTANCE, TIMING_KEY
from gtspbench.run.external_tours import BUDGET, EXTERNAL, MACHINE, VERSION
from gtspbench.store import RunRecord

LABEL = "nn-elsewhere"


def declared_run(family: str, instance: str, cost: float, seconds: float, label: str = LABEL) -> RunRecord:
    """One evaluated tour of ``instance`` with cost ``cost`` and ``seconds`` declared per instance."""
    return RunRecord(
        family=family,
        instance=instance,
        n=21,
        m=5,
        solver=label,
        solver_name=EXTERNAL,
        solver_version=VERSION,
        options={"tours_sha256": "ab" * 32, "times_sha256": "cd" * 32},
        seed=0,
        budget=BUDGET,
        time_limit=None,
        work_limit=None,
        config_hash=f"external-{label}",
        tour=[0, 1, 2, 3, 4],
        cost=cost,
        lower_bound=None,
        status="ok",
        message="",
        wall_s=seconds,
        cpu_s=seconds,
        metadata={"tours_file": "tours.jsonl", "times_file": "times.jsonl", "line": 1},
        machine=MACHINE,
        environment={TIMING_KEY: PER_INSTANCE},
        backend=EXTERNAL,
        solver_kind=EXTERNAL,
    )
