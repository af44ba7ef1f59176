# %% [markdown]
# # gtspbench from Python
#
# Load a family, solve one instance with two solvers, check the tours with the core, and put
# them beside the committed runs.  Run it as a script (`python examples/walkthrough.py`) or
# cell by cell in an editor that reads `# %%` cells (VS Code, Jupytext, Spyder).

# %%
import gtspbench as gb
from gtspbench.errors import InvalidTourError

FAMILY, INDEX = "n20-m4", 0
SOLVERS = ("insertion", "alns")
TIME_LIMIT = 0.5  # seconds per solve: small, so the walkthrough runs in seconds

instances = gb.load_family(FAMILY, "0-4")
print(f"{FAMILY}: {len(instances)} instances, n = {instances[0].n}, m = {instances[0].m}")
instance = instances[INDEX]

# %% [markdown]
# Each solve runs in an isolated worker process under the harness's hard limit, exactly as
# `gtspbench solve` does; the cost is the core's, recomputed from the validated tour.

# %%
results = {name: gb.solve(instance, name, time_limit=TIME_LIMIT, seed=0) for name in SOLVERS}
for name, result in results.items():
    cost = "-" if result.cost is None else f"{result.cost:.4f}"
    print(f"{name}: {result.status} cost {cost} wall {result.wall_s:.3f}s {result.message}".rstrip())

# %% [markdown]
# `evaluate` checks a tour (0-based vertices, one per cluster) and returns its cost; a tour
# that misses a cluster raises `InvalidTourError`.

# %%
for name, result in results.items():
    if result.tour is not None:
        print(f"{name}: evaluated {gb.evaluate(instance, result.tour):.4f}")
try:
    gb.evaluate(instance, results["insertion"].tour[:-1])
except InvalidTourError as exc:
    print(f"a shortened tour is refused: {exc}")

# %% [markdown]
# The reference is the best cost any committed run found, certified where `exact` proved it.

# %%
ref = gb.reference(instance)
print(f"reference {ref.cost:.4f} ({'certified optimal' if ref.certified else 'best known'}, by {ref.solver})")
for name, result in results.items():
    if result.cost is not None:
        print(f"{name}: gap {100 * (result.cost - ref.cost) / ref.cost:.2f}% to the reference")

# %% [markdown]
# `runs(study=...)` gives the committed runs a study's tables count (one DataFrame row per
# run, with its gap); a small table of the study's rows on this family:

# %%
bench = gb.runs(study="bench")
mine = bench[bench["family"] == FAMILY]
table = mine.groupby("solver").agg(runs=("instance", "size"), mean_gap=("gap", "mean"), mean_cpu_s=("cpu_s", "mean"))
print(table.sort_values("mean_gap").round(3).to_string())
