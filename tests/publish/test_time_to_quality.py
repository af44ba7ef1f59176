"""The time-to-quality report on a small hand-made store: values are known."""

import pytest
from identities import current_hash

from gtspbench.analysis.time_to_quality import best_at_limit, curve, points, primal_integral, time_to_target
from gtspbench.publish.time_to_quality import study_runs, write_report
from gtspbench.run.runner import BudgetSpec, SolverSpec, Sweep
from gtspbench.store import RunRecord, Store

INSTANCES = ["n20-m4-000", "n20-m4-001"]
REF = 10.0


def record(solver, instance, cost, limit, trajectory=None, status="ok", wall=None, options=None, meta=None):
    meta = {**({} if trajectory is None else {"trajectory": trajectory}), **(meta or {})}
    meta.update(harness_wall_s=(wall or limit or 0.1) + 0.001, run_queue_wait_s=0.0)
    return RunRecord(
        family="n20-m4",
        instance=instance,
        n=21,
        m=5,
        solver=solver,
        solver_name=solver.split(":")[0],
        solver_version="1",
        options=options or {},
        seed=0,
        budget="default" if limit is None else f"t={limit:g}s",
        time_limit=limit,
        work_limit=None,
        config_hash=current_hash(solver.split(":")[0], options=options),
        tour=None if cost is None else [0, 1, 2, 3, 4],
        cost=cost,
        lower_bound=None,
        status=status,
        message="",
        wall_s=wall if wall is not None else limit,
        cpu_s=0.0,
        metadata=meta,
        machine={"cpu": "TestCPU", "host": "h", "calibration_s": "0.006", "speed_score": "1.000"},
    )


@pytest.fixture
def store(tmp_path):
    with Store(tmp_path / "ttq.sqlite") as s:
        for inst in INSTANCES:
            s.add(record("exact", inst, REF, 60.0, status="optimal", wall=3.0))
            # alns: 20% over at 0.1 s; at 1 s it finds 5% at 0.1 s and the reference at 0.4 s
            s.add(record("alns", inst, 1.2 * REF, 0.1, [[0.05, 1.2 * REF]]))
            s.add(record("alns", inst, REF, 1.0, [[0.1, 1.05 * REF], [0.4, REF]]))
            # memetic: no tour at 0.1 s, 1% at 1 s
            s.add(record("memetic", inst, None, 0.1, [], status="timeout"))
            s.add(record("memetic", inst, 1.01 * REF, 1.0, [[0.5, 1.01 * REF]]))
            s.add(record("mmfl", inst, 1.1 * REF, None, wall=0.05))
        yield s


@pytest.fixture
def sweep():
    from gtspbench.instances.families import generate

    return Sweep(
        [generate("n20-m4", i) for i in range(2)],
        [SolverSpec("alns"), SolverSpec("memetic"), SolverSpec("mmfl")],
        budgets=[BudgetSpec(time_limit=0.1), BudgetSpec(time_limit=1.0)],
    )


def test_primal_integral_is_the_area_under_the_primal_gap():
    # no tour for 0.5 s (p = 1), then a tour twice the reference (p = 1/2) until 1 s
    assert primal_integral([[0.5, 2 * REF]], REF, 1.0) == pytest.approx(0.75)
    assert primal_integral([], REF, 1.0) == pytest.approx(1.0)
    assert primal_integral([[0.0, REF]], REF, 2.0) == pytest.approx(0.0)


def test_curve_best_at_limit_and_time_to_target(store, sweep):
    runs = study_runs(store.runs(), sweep)
    assert set(runs["solver"]) == {"alns", "memetic", "mmfl", "exact"}
    cur = curve(runs)
    alns = cur[(cur["solver"] == "alns")].set_index("limit_s")
    assert alns.loc[0.1, "mean_gap"] == pytest.approx(20.0)
    assert alns.loc[1.0, "mean_gap"] == pytest.approx(0.0)
    assert alns.loc[1.0, "ratio_median"] == pytest.approx(1.0)
    assert alns.loc[1.0, "over_bound"] == 0  # at the limit, within t + max(1 ms, 5% t)
    late = runs.assign(wall_s=runs["wall_s"] * 1.06)  # 6% over: past the bound
    assert curve(late).set_index(["solver", "limit_s"]).loc[("alns", 1.0), "over_bound"] == 2
    memetic = cur[(cur["solver"] == "memetic")].set_index("limit_s")
    assert memetic.loc[0.1, "tours"] == 0
    pts = points(runs)
    assert pts["wall_s_median"].tolist() == [pytest.approx(0.05)]
    best = best_at_limit(cur, pts).set_index("limit_s")
    # at 0.1 s memetic has no tour, mmfl (10%, 0.05 s) beats alns (20%)
    assert best.loc[0.1, "best"] == "mmfl" and best.loc[0.1, "gap"] == pytest.approx(10.0)
    assert best.loc[1.0, "best"] == "alns"
    ttt = time_to_target(runs).set_index("solver")
    assert ttt.loc["alns", "t_1pct_s"] == pytest.approx(0.4)
    assert ttt.loc["alns", "t_0pct_s"] == pytest.approx(0.4)
    assert ttt.loc["memetic", "t_1pct_s"] == pytest.approx(0.5)
    assert ttt.loc["memetic", "t_0pct_s"] == float("inf")
    assert ttt.loc["exact", "time_to_proof_s"] == pytest.approx(3.0)


def test_the_report_writes_its_tables_figures_and_answer(store, sweep, tmp_path):
    files = write_report(store.runs(), sweep, tmp_path / "out")
    names = {f.name for f in files}
    assert {
        "curve.csv",
        "best_at_limit.csv",
        "time_to_target.csv",
        "primal_integral.csv",
        "machines.csv",
        "ANSWER.md",
        "gap_vs_time_n20-m4.png",
        "profile.png",
    } <= names
    text = (tmp_path / "out" / "ANSWER.md").read_text()
    assert "n20-m4" in text and "| n20-m4 |" in text


def test_progress_says_how_much_is_stored_and_which_limits_are_complete(store, sweep):
    from gtspbench.publish.time_to_quality import progress

    runs = study_runs(store.runs(), sweep)
    # 2 instances x (alns, memetic at 0.1 s and 1 s + mmfl once) = 10 planned, all stored
    assert progress(runs, sweep).startswith(
        "Study progress: 10 of 10 runs stored and current; every timed run up to 1 s is current."
    )
    partial = runs[~((runs["solver"] == "memetic") & (runs["time_limit"] == 1.0))]
    assert progress(partial, sweep) == (
        "Study progress: 8 of 10 runs stored and current; every timed run up to 100 ms is current; "
        "rerunning the study's `gtspbench run` resumes it, limit by limit."
    )


def test_progress_counts_a_stale_run_as_still_to_run(store, sweep):
    """A stale run is stored but not the current code's: the line must not call the study done."""
    from gtspbench.publish.time_to_quality import progress

    runs = study_runs(store.runs(), sweep).copy()
    runs["stale"] = (runs["solver"] == "memetic") & (runs["time_limit"] == 1.0)
    assert progress(runs, sweep) == (
        "Study progress: 8 of 10 runs stored and current (2 stale); every timed run up to 100 ms is current; "
        "rerunning the study's `gtspbench run` resumes it, limit by limit."
    )


def test_the_answer_sets_the_papers_mmfl_beside_our_references(store, sweep):
    import pandas as pd

    from gtspbench.analysis.time_to_quality import reference_means
    from gtspbench.paper.mmfl_sentences import answer

    runs = study_runs(store.runs(), sweep)
    paper = pd.DataFrame({"family": ["n20-m4"], "paper_obj": [11.0], "paper_gap": [0.0], "paper_s": [0.004]})
    (line,) = answer(curve(runs), points(runs), paper, reference_means(runs))
    assert "our MMFL" not in line  # the store has mmfl's default label, not the x8 setting
    assert (
        "the paper's MMFL mean Obj, 11 on its own 30 draws (different draws from ours), is "
        "10.0% above our mean reference 10 on the 2 instances the gaps here are over "
        "(n20-m4-000 to n20-m4-001, 2 certified optimal)" in line
    )
    assert (
        "is the total per test dataset of 30 instances (RTX 4080 Laptop GPU), so Time / 30 "
        "is a throughput over the dataset, not the latency of solving one instance" in line
    )
    paper["paper_obj"] = [9.0]
    (line,) = answer(curve(runs), points(runs), paper, reference_means(runs))
    assert "is 10.0% below our mean reference 10" in line


def test_the_papers_reference_is_on_the_instances_of_the_gaps(store, sweep):
    """An instance outside the sweep (here with a reference of 40) must not enter the mean the
    paper's Obj is set beside: the gaps are over the sweep's instances only."""
    import pandas as pd

    from gtspbench.analysis.time_to_quality import reference_means
    from gtspbench.paper.mmfl_sentences import paper_points

    store.add(record("exact", "n20-m4-007", 4 * REF, 60.0, status="optimal", wall=3.0))
    runs = study_runs(store.runs(), sweep)
    refs = reference_means(runs)
    assert refs.loc["n20-m4", "mean_ref"] == pytest.approx(REF)
    assert refs.loc["n20-m4", "instances"] == 2
    paper = pd.DataFrame({"family": ["n20-m4"], "paper_obj": [12.0], "paper_gap": [0.0], "paper_s": [0.004]})
    (point,) = paper_points(paper, refs).itertuples()
    assert point.obj_vs_ref_pct == pytest.approx(20.0)  # not 12 / 25 - 1 over all 3 instances


def test_the_answer_states_normalised_times_and_intervals(store, sweep):
    import json

    import pandas as pd

    from gtspbench.paper.mmfl_sentences import answer

    slow = store.runs()
    slow["machine"] = slow["machine"].map(lambda t: json.dumps({**json.loads(t), "speed_score": "0.5"}))
    runs = study_runs(slow, sweep)
    runs.loc[runs["solver"] == "mmfl", "solver"] = "mmfl:greedy-x8"
    pts = points(runs)
    assert pts["net_ref_s_median"].tolist() == [pytest.approx(0.025)]  # 50 ms x speed score 0.5
    no_paper = pd.DataFrame(columns=["family", "paper_obj", "paper_gap", "paper_s"])
    (line,) = answer(curve(runs), pts, no_paper)
    assert (
        "is a latency: one instance at a time, 50 ms per instance (median, net of waiting "
        "for a core, 25 ms normalised" in line
    )
    # alns at 0.1 s is past mmfl's time: nothing classical fits 50 ms in this store
    assert "no classical solver has a tour on every instance" in line
    assert "10.00% [10.00, 10.00]" in line  # both gaps are 10%: a zero-width interval


def test_best_at_limit_cells_carry_an_interval_and_mark_construction_tours(store, sweep):
    import json

    from gtspbench.analysis.time_to_quality import CONSTRUCTION_MARK
    from gtspbench.publish.time_to_quality import best_table_markdown

    stored = store.runs()

    def mark(solver, extra):
        at = (stored["solver"] == solver) & (stored["time_limit"] == 1.0) & (stored["instance"] == INSTANCES[0])
        stored.loc[at, "metadata"] = stored.loc[at, "metadata"].map(lambda t: json.dumps({**json.loads(t), **extra}))

    # memetic's one tour before its first generation ended; alns said it only inserted
    mark("memetic", {"generations": 0})
    mark("alns", {"method": "insertion only: the search would not fit"})
    runs = study_runs(stored, sweep)
    cur = curve(runs).set_index(["solver", "limit_s"])
    assert cur.loc[("memetic", 1.0), "construction_tours"] == 1
    assert cur.loc[("alns", 1.0), "construction_tours"] == 1
    assert cur.loc[("alns", 0.1), "construction_tours"] == 0
    assert cur.loc[("alns", 0.1), "gap_low"] == pytest.approx(20.0) == cur.loc[("alns", 0.1), "gap_high"]
    best = best_at_limit(cur.reset_index(), points(runs))
    table = best_table_markdown(best)
    assert f"| alns 0.00% [0.00, 0.00]{CONSTRUCTION_MARK} |" in table  # 1 s: the winner, marked
    assert "| mmfl 10.00% [10.00, 10.00] |" in table  # 0.1 s: no construction tour, no mark


def test_a_limit_not_yet_run_by_every_solver_names_no_winner(store, sweep):
    from gtspbench.publish.time_to_quality import planned_runs

    runs = study_runs(store.runs(), sweep)
    partial = runs[~((runs["solver"] == "memetic") & (runs["time_limit"] == 1.0))]
    best = best_at_limit(curve(partial), points(partial), planned_runs(sweep)).set_index("limit_s")
    assert best.loc[1.0, "best"] == "(incomplete: 1 of 2 solvers)"
    assert best.loc[0.1, "best"] == "mmfl"  # both anytime solvers ran at 0.1 s


def test_every_point_the_gap_figure_draws_is_in_its_sidecar(store, sweep, tmp_path, monkeypatch):
    """Drawn from the sidecar read back, the figure plots only the sidecar's numbers, and the
    paper's MMFL at its Obj relative to our reference on these instances, not at its own gap."""
    import io
    import json

    import matplotlib.axes
    import pandas as pd

    from gtspbench.publish import time_to_quality_plots
    from gtspbench.publish.time_to_quality import report

    _, figs = report(store.runs(), sweep)
    (fig,) = [f for f in figs if f.name == "gap_vs_time_n20-m4"]
    data = json.loads(fig.sidecar())
    calls = []
    for kind in ("plot", "errorbar"):
        original = getattr(matplotlib.axes.Axes, kind)

        def spy(self, *args, _original=original, **kwargs):
            calls.extend(zip(map(float, args[0]), map(float, args[1])))
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(matplotlib.axes.Axes, kind, spy)
    time_to_quality_plots.gap_vs_time(data, tmp_path / "gap.png")
    cur, pts, paper = (pd.read_csv(io.StringIO(data[k])) for k in ("curve", "points", "paper"))
    held = set(zip(cur["limit_s"], cur["mean_gap"])) | set(zip(pts["net_s_median"], pts["mean_gap"]))
    (star,) = paper.itertuples()
    held.add((star.paper_s, star.obj_vs_ref_pct))
    assert calls and set(calls) <= held
    assert star.obj_vs_ref_pct == pytest.approx(100 * (star.paper_obj / REF - 1))
    assert (star.paper_s, star.obj_vs_ref_pct) in set(calls)
    assert (star.paper_s, star.paper_gap) not in set(calls)  # its own gap is to its own table


def test_the_sidecars_and_tables_are_byte_stable(store, sweep):
    """Seeded bootstrap and sorted data: the same runs give the same bytes (rebuild --check)."""
    from gtspbench.publish.time_to_quality import report

    texts_a, figs_a = report(store.runs(), sweep)
    texts_b, figs_b = report(store.runs().sample(frac=1.0, random_state=1), sweep)
    assert texts_a["curve.csv"] == texts_b["curve.csv"]
    assert texts_a["best_at_limit.csv"] == texts_b["best_at_limit.csv"]
    assert [f.sidecar() for f in figs_a] == [f.sidecar() for f in figs_b]


def test_tours_made_elsewhere_are_rows_of_their_own_marked_declared(store, sweep):
    """An evaluated row on the sweep's instances gets its own table and section, its times
    marked declared; it competes at no limit and enters no measured table."""
    import io

    import pandas as pd
    from external_rows import LABEL, declared_run

    from gtspbench.publish.time_to_quality import report

    texts, _ = report(store.runs(), sweep)
    assert "external.csv" not in texts and "Tours made elsewhere" not in texts["ANSWER.md"]
    for inst in INSTANCES:
        store.add(declared_run("n20-m4", inst, 1.05 * REF, 0.004))
    store.add(declared_run("n20-m4", "n20-m4-009", REF, 0.004))  # not the sweep's instance
    texts, _ = report(store.runs(), sweep)
    (row,) = pd.read_csv(io.StringIO(texts["external.csv"])).itertuples()
    assert (row.solver, row.runs, row.tours) == (LABEL, 2, 2)
    assert row.mean_gap == pytest.approx(5.0) and row.declared_s_median == pytest.approx(0.004)
    assert row.timing == "declared per instance, not measured"
    answer_md = texts["ANSWER.md"]
    assert "## Tours made elsewhere (declared times)" in answer_md
    assert (
        f"| n20-m4 | {LABEL} | 2/2 | 5.00 [5.00, 5.00] | 0.004 (declared) | declared per instance, not measured |"
        in answer_md
    )
    for name in ("best_at_limit.csv", "time_to_target.csv", "curve.csv", "points.csv", "machines.csv"):
        assert LABEL not in texts[name] and "external" not in texts[name], name


def test_the_readme_section_links_its_own_folder_and_shows_only_limits_run(store, sweep):
    from gtspbench.publish.time_to_quality import report

    texts, _ = report(store.runs(), sweep, "results/time-to-quality/other")
    readme = texts["readme.md"]
    # no n100-m20 in this study: its first family's figure, in the folder it is committed to
    assert "](results/time-to-quality/other/gap_vs_time_n20-m4.png)" in readme
    header = next(line for line in readme.splitlines() if line.startswith("| family |"))
    assert "100 ms" in header and "1 s" in header and "5 ms" not in header and "10 s" not in header


def test_every_time_to_quality_study_has_a_folder_of_its_own():
    from gtspbench.publish.manifest import TIME_TO_QUALITY_DIR, time_to_quality_dir
    from gtspbench.publish.studies import committed_studies

    studies = [s.name for s in committed_studies() if "time-to-quality" in s.reports]
    folders = [time_to_quality_dir(name) for name in studies]
    assert "time-to-quality-robots" in studies and len(set(folders)) == len(folders)
    assert time_to_quality_dir("time-to-quality") == TIME_TO_QUALITY_DIR
    assert all(f.startswith(TIME_TO_QUALITY_DIR) for f in folders)  # one generated folder holds them


def test_a_neural_setting_that_toured_nothing_is_said_so_and_times_read_as_people_write_them(tmp_path):
    import pandas as pd

    from gtspbench.analysis.time_to_quality import reference_means
    from gtspbench.instances.families import generate
    from gtspbench.paper.mmfl_sentences import answer

    with Store(tmp_path / "refused.sqlite") as s:
        for inst in INSTANCES:
            s.add(record("exact", inst, REF, 60.0, status="optimal", wall=3.0))
            s.add(record("alns", inst, 1.01 * REF, 2.0, [[1.5, 1.01 * REF]]))
            s.add(record("mmfl:greedy-x8", inst, None, None, status="unsupported", wall=0.0))
        runs = s.runs()
    sweep = Sweep(
        [generate("n20-m4", i) for i in range(2)],
        [SolverSpec("alns"), SolverSpec("mmfl", label="mmfl:greedy-x8")],
        budgets=[BudgetSpec(time_limit=2.0)],
    )
    ours = study_runs(runs, sweep)
    empty = pd.DataFrame(columns=["family", "paper_obj", "paper_gap", "paper_s"])
    (line,) = answer(curve(ours), points(ours), empty, reference_means(ours))
    assert "our MMFL (mmfl:greedy-x8) has no tour: each of its 2 runs ended without one" in line
    assert "nan" not in line
    paper = pd.DataFrame({"family": ["n20-m4"], "paper_obj": [11.0], "paper_gap": [0.0], "paper_s": [2.5]})
    (line,) = answer(curve(ours), points(ours), paper, reference_means(ours))
    assert "at its 2.5 s per instance the best classical solver, alns at a 2 s limit" in line


def test_the_figures_mark_a_solver_whose_runs_are_stale_and_say_what_the_mark_stands_for(store, sweep, monkeypatch):
    import matplotlib.pyplot as plt

    from gtspbench.analysis.tables import STALE_MARK
    from gtspbench.publish import plots, time_to_quality_plots
    from gtspbench.publish.time_to_quality import _figures

    runs = study_runs(store.runs(), sweep).copy()
    runs["stale"] = runs["solver"] == "memetic"
    cur = curve(runs)
    assert cur.set_index("solver")["stale"].groupby(level=0).sum().to_dict() == {"alns": 0, "memetic": 4}
    legends = []

    def keep_legend(fig, path):
        boxes = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
        legends.extend(t.get_text() for box in boxes for t in box.get_texts())
        plt.close(fig)
        return path

    monkeypatch.setattr(time_to_quality_plots, "save_figure", keep_legend)
    monkeypatch.setattr(plots, "save_figure", keep_legend)  # the profiles'
    for fig in _figures(runs, cur, points(runs), runs.iloc[0:0].assign(paper_s=[], obj_vs_ref_pct=[])):
        fig.draw(fig.name)
        assert any("Stale:" in note and "memetic" in note for note in fig.data["notes"]), fig.name
    assert f"memetic{STALE_MARK}" in legends and "alns" in legends and f"alns{STALE_MARK}" not in legends
