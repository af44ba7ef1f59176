"""The figures of gtspbench/publish/figures.py on a small hand-made store: each draws only what its
sidecar holds, route maps show each distinct tour once, profiles are per budget, gap
against time is on one instance set, and gap against n and the gap distributions hold every
mean and every instance's gap, stale runs hollow."""

import json

import matplotlib.axes
import pytest
from identities import current_hash

from gtspbench.analysis.references import references, with_gaps
from gtspbench.analysis.selection import current_runs
from gtspbench.instances.datasets import load
from gtspbench.paper.layout import family_title
from gtspbench.publish import figures
from gtspbench.publish.reports import reports_of
from gtspbench.publish.studies import load_study
from gtspbench.store import RunRecord, Store

INST = load("n20-m4", 0)
TOUR_A = [0, 9, 7, 13, 3]
TOUR_A_TURNED = [7, 9, 0, 3, 13]  # the same closed tour, rotated and walked backwards
TOUR_B = [0, 5, 4, 1, 2]


def record(solver, tour, budget="tpc=0.05s", instance="n20-m4-000", status="ok", meta=None, limit=None):
    name = solver.split(":")[0]
    return RunRecord(
        family="n20-m4",
        instance=instance,
        n=21,
        m=5,
        solver=solver,
        solver_name=name,
        solver_version="1",
        options={},
        seed=0,
        budget=budget,
        time_limit=limit,
        work_limit=None,
        config_hash=current_hash(name),
        tour=tour,
        cost=None if tour is None else INST.tour_cost(tour),
        lower_bound=None,
        status=status,
        message="",
        wall_s=0.01,
        cpu_s=0.01,
        metadata=meta or {},
        machine={"cpu": "TestCPU", "host": "h"},
    )


@pytest.fixture
def runs(tmp_path):
    with Store(tmp_path / "figs.sqlite") as s:
        s.add(record("alns", TOUR_A))
        s.add(record("exact", TOUR_A_TURNED, budget="t=60s", status="optimal"))
        s.add(record("lkh", TOUR_B, meta={"method": "insertion only: LKH would not fit"}))
        s.add(record("insertion", None, status="timeout"))
        s.add(record("mmfl", TOUR_B, budget="default"))
        s.add(record("pomo", TOUR_A, budget="default"))
        yield s.runs()


@pytest.fixture
def drawn(monkeypatch):
    """What the Axes were asked to draw: (kind, xs, ys) per call."""
    calls = []
    for kind in ("plot", "scatter", "errorbar"):
        original = getattr(matplotlib.axes.Axes, kind)

        def spy(self, *args, _kind=kind, _original=original, **kwargs):
            if len(args) >= 2:
                calls.append((_kind, [float(x) for x in args[0]], [float(y) for y in args[1]]))
            return _original(self, *args, **kwargs)

        monkeypatch.setattr(matplotlib.axes.Axes, kind, spy)
    return calls


def test_route_maps_show_each_distinct_tour_once_with_its_gap(runs, tmp_path, drawn):
    (fig,) = [f for f in figures.route_maps(runs) if f.name == "routes-n20-m4"]
    data = json.loads(fig.sidecar())
    panels = {tuple(p["solvers"]): p for p in data["panels"]}
    assert set(panels) == {("alns", "exact", "pomo"), ("lkh", "mmfl")}
    best, other = panels[("alns", "exact", "pomo")], panels[("lkh", "mmfl")]
    assert best["gap"] == pytest.approx(0.0)
    assert other["gap"] == pytest.approx(100 * (INST.tour_cost(TOUR_B) / INST.tour_cost(TOUR_A) - 1))
    assert other["construction"] and not best["construction"]  # lkh's was only its insertion
    fig.draw(tmp_path / "routes.png")
    assert (tmp_path / "routes.png").stat().st_size > 0
    visited = [(xs, ys) for kind, xs, ys in drawn if kind == "scatter" and len(xs) == 5]
    lines = [(xs, ys) for kind, xs, ys in drawn if kind == "plot"]
    for panel in data["panels"]:  # every drawn tour and visited vertex is the sidecar's
        tour = panel["tour"]
        xy = ([float(INST.coords[v, 0]) for v in tour], [float(INST.coords[v, 1]) for v in tour])
        assert xy in visited
        closed = (xy[0] + xy[0][:1], xy[1] + xy[1][:1])
        assert closed in lines
    assert len(lines) == len(data["panels"])


def test_the_performance_profile_is_per_budget_and_leaves_out_a_lone_solver(runs, tmp_path):
    (fig,) = figures.performance_profile(runs)
    data = json.loads(fig.sidecar())
    assert set(data["budgets"]) == {"default", "tpc=0.05s"}
    assert data["left_out"] == ["t=60s: only exact"]
    tpc = data["budgets"]["tpc=0.05s"]
    assert tpc["solvers"] == ["alns", "insertion", "lkh"]
    (row,) = tpc["costs"]
    assert row[0] == pytest.approx(INST.tour_cost(TOUR_A)) and row[1] is None  # no tour: none
    panels = figures._profile_panels(data)
    assert list(panels["budget default"].columns) == ["mmfl", "pomo"]
    fig.draw(tmp_path / "profile.png")
    assert (tmp_path / "profile.png").stat().st_size > 0


def test_gap_vs_time_is_on_the_instances_every_solver_ran_at_every_limit(tmp_path, drawn):
    with Store(tmp_path / "anytime.sqlite") as s:
        for inst in ("n20-m4-000", "n20-m4-001"):
            for solver, tour in (("alns", TOUR_A), ("memetic", TOUR_B)):
                for limit in (0.1, 1.0):
                    if (solver, limit, inst) != ("memetic", 1.0, "n20-m4-001"):  # not stored
                        s.add(record(solver, tour, budget=f"t={limit:g}s", instance=inst, limit=limit))
        runs = s.runs()
    (fig,) = figures.gap_vs_time(runs)
    data = json.loads(fig.sidecar())
    assert data["instances"] == ["n20-m4-000"]
    assert "1 instances, the same for every solver and limit" in data["notes"][0]
    fig.draw(tmp_path / "gap.png")
    curve = [line.split(",") for line in data["curve"].splitlines()[1:]]
    points = {(float(c[1]), float(c[4])) for c in curve}  # (limit_s, mean_gap)
    drawn_points = {(x, y) for kind, xs, ys in drawn if kind == "plot" for x, y in zip(xs, ys)}
    assert drawn_points and drawn_points <= points


# (family, instance, solver, seed, cost or None: no tour, CPU s); memetic's runs are stale
SCALE_RUNS = (
    ("n20-m4", "n20-m4-000", "alns", 0, 10.0, 1.0),
    ("n20-m4", "n20-m4-000", "alns", 1, 12.0, 3.0),
    ("n20-m4", "n20-m4-001", "alns", 0, 20.0, 4.0),
    ("n50-m10", "n50-m10-000", "alns", 0, 30.0, 6.0),
    ("n50-m10", "n50-m10-001", "alns", 0, 40.0, 8.0),
    ("n20-m4", "n20-m4-000", "memetic", 0, 11.0, 0.5),
    ("n20-m4", "n20-m4-001", "memetic", 0, 25.0, 1.5),
    ("n50-m10", "n50-m10-000", "memetic", 0, 33.0, 2.0),
    ("n50-m10", "n50-m10-001", "memetic", 0, None, 4.0),
)


@pytest.fixture
def scale_runs(tmp_path):
    """The SCALE_RUNS as the bench study's reports get them: current runs with gaps."""
    with Store(tmp_path / "scale.sqlite") as s:
        for family, instance, solver, seed, cost, cpu in SCALE_RUNS:
            n, m = (21, 5) if family == "n20-m4" else (51, 11)
            s.add(
                RunRecord(
                    family=family,
                    instance=instance,
                    n=n,
                    m=m,
                    solver=solver,
                    solver_name=solver,
                    solver_version="1",
                    options={},
                    seed=seed,
                    budget="tpc=0.05s",
                    time_limit=None,
                    work_limit=None,
                    tour=None if cost is None else [0, 1],
                    cost=cost,
                    lower_bound=None,
                    config_hash="older" if solver == "memetic" else current_hash(solver),
                    status="ok" if cost is not None else "timeout",
                    message="",
                    wall_s=cpu,
                    cpu_s=cpu,
                    metadata={},
                    machine={"cpu": "TestCPU", "host": "h"},
                )
            )
        runs = s.runs()
    return current_runs(with_gaps(runs, references(runs)))


@pytest.fixture
def marks(monkeypatch):
    """What plot and scatter were asked to draw, with their fill: (kind, xs, ys, hollow) per call."""
    calls = []
    plot, scatter = matplotlib.axes.Axes.plot, matplotlib.axes.Axes.scatter

    def spy_plot(self, *args, **kw):
        calls.append(("plot", [float(x) for x in args[0]], [float(y) for y in args[1]], kw.get("mfc") == "white"))
        return plot(self, *args, **kw)

    def spy_scatter(self, xs, ys, **kw):
        calls.append(("scatter", [float(x) for x in xs], [float(y) for y in ys], kw.get("facecolors") == "none"))
        return scatter(self, xs, ys, **kw)

    monkeypatch.setattr(matplotlib.axes.Axes, "plot", spy_plot)
    monkeypatch.setattr(matplotlib.axes.Axes, "scatter", spy_scatter)
    return calls


def test_gap_vs_n_holds_each_rows_mean_gap_and_time_per_n(scale_runs, tmp_path, marks):
    (fig,) = figures.gap_vs_n(scale_runs)
    data = json.loads(fig.sidecar())
    assert data["families"] == ["n20-m4", "n50-m10"]
    points = {(r["row"], p["n"]): p for r in data["rows"] for p in r["points"]}
    alns20, alns50 = points[("alns", 20)], points[("alns", 50)]
    # alns on n20-m4: 000's gap is the mean over its seeds (0 %, 20 %), 001's is 0 %
    assert alns20["mean_gap"] == pytest.approx((10 + 0) / 2)
    assert alns20["mean_cpu_s"] == pytest.approx(((1 + 3) / 2 + 4) / 2)
    assert alns50["mean_gap"] == 0 and alns50["gap_low"] == 0 and alns50["mean_cpu_s"] == pytest.approx(7)
    stale20, stale50 = points[("memetic †", 20)], points[("memetic †", 50)]
    assert stale20["mean_gap"] == pytest.approx((10 + 25) / 2) and stale20["stale"] == 2
    # no tour on n50-m10-001: the gap is over the other instance, the time over both runs
    assert (stale50["tours"], stale50["mean_gap"], stale50["mean_cpu_s"]) == (1, pytest.approx(10), 3.0)
    assert stale50["gap_low"] is None  # one instance: no interval
    assert alns20["stale"] == alns50["stale"] == 0
    assert any("memetic † at n=50: a tour on 1 of 2 instances" in note for note in data["notes"])
    fig.draw(tmp_path / "gap-vs-n.png")
    dots = {(x, y, hollow) for _, xs, ys, hollow in marks for x, y in zip(xs, ys)}
    for (_, n), p in points.items():  # every mark is the sidecar's, hollow where runs are stale
        assert (n, p["mean_cpu_s"], p["stale"] > 0) in dots
        assert (n, p["mean_gap"], p["stale"] > 0) in dots
    assert {(x, y) for x, y, _ in dots} <= {
        (n, p[k]) for (_, n), p in points.items() for k in ("mean_gap", "mean_cpu_s")
    }


def test_gap_distributions_hold_every_instances_gap_per_family_and_row(scale_runs, tmp_path, marks):
    (fig,) = figures.gap_distributions(scale_runs)
    data = json.loads(fig.sidecar())
    assert data["rows"] == ["alns", "memetic †"]
    panels = {p["family"]: p for p in data["families"]}
    assert list(panels) == ["n20-m4", "n50-m10"] and panels["n20-m4"]["title"] == family_title("n20-m4")
    assert panels["n50-m10"]["instances"] == ["n50-m10-000", "n50-m10-001"]
    cells = {(f, c["row"]): c for f, p in panels.items() for c in p["rows"]}
    assert cells[("n20-m4", "alns")]["gaps"] == pytest.approx([10, 0])  # 000: the mean over seeds
    assert cells[("n20-m4", "memetic †")]["gaps"] == pytest.approx([10, 25])
    assert cells[("n50-m10", "memetic †")]["gaps"] == [pytest.approx(10), None]  # 001: no tour
    assert cells[("n50-m10", "memetic †")]["stale"] == 2 and cells[("n20-m4", "alns")]["stale"] == 0
    fig.draw(tmp_path / "gap-distributions.png")
    # every instance's dot, hollow where the row's runs are stale (the boxes are drawn from these)
    dots = sorted((tuple(xs), hollow) for kind, xs, _, hollow in marks if kind == "scatter")
    assert dots == sorted((tuple(g for g in c["gaps"] if g is not None), c["stale"] > 0) for c in cells.values())


def test_the_bench_study_registers_both_figures():
    bench = load_study("bench")
    for name in ("gap-vs-n", "gap-distributions"):
        assert name in bench.reports and name in reports_of(bench, "figures")
