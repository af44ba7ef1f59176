"""The figures of gtspbench/publish/figures.py on a small hand-made store: each draws only what its
sidecar holds, route maps show each distinct tour once, profiles are per budget, and gap
against time is on one instance set."""

import json

import matplotlib.axes
import pytest
from identities import current_hash

from gtspbench.instances.datasets import load
from gtspbench.publish import figures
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
