"""`gtspbench site`: built from a small subset of the committed export, then loaded in a real
browser (Debian's headless Chromium, driven by Playwright): every page type loads without a
console error, the budget picker changes the answer, a table sorts, the nearest-family form
picks a family, and each tour drawing has one marker per cluster.

Without /usr/bin/chromium the browser tests skip with the reason, unless
GTSPBENCH_REQUIRE_BROWSER=1 (CI), where they fail, as without Playwright; without plotly (the
site extra: the core-only CI job) the module skips like any extra's tests."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

from gtspbench.analysis.statistics import mean_interval
from gtspbench.cli import main
from gtspbench.errors import ConfigError
from gtspbench.instances.collections import GTSPLIB
from gtspbench.instances.datasets import load
from gtspbench.instances.gtsplib import read_gtsplib
from gtspbench.paths import gtsplib_dir, results_dir
from gtspbench.publish.export import first_bad_row, read_export

pytest.importorskip("plotly", reason="gtspbench[site] (plotly) is not installed")
from gtspbench.publish.site.answers import cell
from gtspbench.publish.site.build import Site, build_pages, write_site

CHROMIUM = Path("/usr/bin/chromium")
REQUIRE = os.environ.get("GTSPBENCH_REQUIRE_BROWSER") == "1"
FAMILY_INSTANCES = {"n20-m4": ("n20-m4-000", "n20-m4-001", "n20-m4-002"), "n50-m10": ("n50-m10-000",)}
GTSPLIB_FILE = "11berlin52"


def _subset():
    runs = read_export(results_dir() / "runs.csv.gz", validate=False)
    keep = runs["instance"].isin([i for names in FAMILY_INSTANCES.values() for i in names])
    if (gtsplib_dir() / f"{GTSPLIB_FILE}.gtsp").is_file():
        keep |= (runs["family"] == GTSPLIB) & (runs["instance"] == GTSPLIB_FILE)
    subset = runs[keep].reset_index(drop=True)
    assert first_bad_row(subset) is None  # the rows the site reads are checked like any import
    return subset


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    runs = _subset()
    out = tmp_path_factory.mktemp("site") / "site"
    write_site(build_pages(runs), out)
    return runs, out


def test_site_is_deterministic_and_self_contained(built, tmp_path):
    runs, out = built
    again = tmp_path / "again"
    write_site(build_pages(runs), again)
    first = {p.relative_to(out): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    second = {p.relative_to(again): p.read_bytes() for p in sorted(again.rglob("*")) if p.is_file()}
    assert first.keys() == second.keys()
    assert [k for k in first if first[k] != second[k]] == []
    assert (out / "assets" / "plotly.min.js").stat().st_size > 1_000_000
    for rel, data in first.items():
        if rel.suffix == ".html":  # nothing is fetched from the network
            text = data.decode()
            assert "http://" not in text.replace("http://www.w3.org", "") and "https://" not in text, rel
    assert {
        "index.html",
        "claims.html",
        "provenance.html",
        "studies/bench.html",
        "instances/index.html",
        "instances/n20-m4/n20-m4-000.html",
    } <= {str(k) for k in first}


def _cell_runs(gaps: dict[str, list[float]]) -> pd.DataFrame:
    rows = [
        {
            "solver": s,
            "instance": f"i{i:02d}",
            "gap": g,
            "cost": 1 + g / 100,
            "status": "ok",
            "wall_s": 0.5,
            "stale": False,
            "time_limit": 1.0,
            "work_limit": float("nan"),
            "budget": "t=1s",
        }
        for s, gs in gaps.items()
        for i, g in enumerate(gs)
    ]
    return pd.DataFrame(rows)


def test_a_cell_compares_its_solvers_on_the_instances_they_all_ran():
    wide = [float(i % 7) for i in range(30)]
    got = cell(_cell_runs({"a": [1.0] * 10, "b": [2.0, 0.0] * 5, "c": wide}))
    assert got["instances"] == 10  # 10 instances x 3 solvers beat 30 x 1
    rows = {r["solver"]: r for r in got["rows"]}
    assert rows["c"]["gap"] == pytest.approx(sum(wide[:10]) / 10) and not rows["c"]["partial"]
    assert rows["a"]["gap"] == rows["b"]["gap"] == 1.0
    assert got["best"] == ["a", "b"]  # tied means: both named
    ci = mean_interval(wide[:10])
    assert (rows["c"]["low"], rows["c"]["high"]) == (round(ci.low, 6), round(ci.high, 6))
    got = cell(_cell_runs({"a": [0.0] * 3, "c": wide}))
    assert got["instances"] == 30 and got["best"] == ["c"]  # 30 x 1 beat 3 x 2
    assert {r["solver"]: r["partial"] for r in got["rows"]} == {"a": True, "c": False}


def test_site_refuses_to_empty_a_folder_it_did_not_write(tmp_path):
    (tmp_path / "mine.txt").write_text("keep me")
    with pytest.raises(ConfigError, match="not a gtspbench site"):
        write_site(Site({"index.html": "<!DOCTYPE html>"}, {}), tmp_path)
    assert (tmp_path / "mine.txt").read_text() == "keep me"


def test_cli_bad_export_is_one_line_and_status_2(tmp_path, capsys):
    bad = tmp_path / "runs.csv"
    bad.write_text("family,instance\nx,y\n")
    assert main(["site", "--out", str(tmp_path / "site"), "--runs", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(bad) in err and "Traceback" not in err
    assert not (tmp_path / "site").exists()


# ---- in the browser ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        reason = f"{CHROMIUM} is not installed (apt-get install chromium)"
        if REQUIRE:
            pytest.fail(f"GTSPBENCH_REQUIRE_BROWSER=1 but {reason}")
        pytest.skip(reason)
    try:
        from playwright import sync_api
    except ImportError:
        reason = "gtspbench[site] (playwright) is not installed"
        if REQUIRE:
            pytest.fail(f"GTSPBENCH_REQUIRE_BROWSER=1 but {reason}")
        pytest.skip(reason)
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM))
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser):
    """A page that records every console error and uncaught exception."""
    pg = browser.new_page(viewport={"width": 1280, "height": 900})
    pg.errors = []
    pg.on("console", lambda m: pg.errors.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: pg.errors.append(str(e)))
    yield pg
    pg.close()


def _open(page, out: Path, rel: str):
    page.goto((out / rel).as_uri())
    page.wait_for_load_state("load")
    return page


@pytest.mark.parametrize(
    "rel",
    [
        "studies/index.html",
        "studies/bench.html",
        "studies/time-to-quality.html",
        "claims.html",
        "instances/index.html",
        "instances/n20-m4/n20-m4-000.html",
        "provenance.html",
    ],
)
def test_every_page_type_loads_without_console_errors(built, page, rel):
    _, out = built
    _open(page, out, rel)
    assert page.errors == []
    assert page.locator("h1").inner_text().strip()
    assert page.locator("header nav a").count() == 5


def test_home_page_answers_by_budget_and_by_instance_size(built, page):
    """One visit (Plotly is slow to load): no console error, the budget picker changes the
    answer and the chart is drawn, the size form picks the nearest family by vertex count."""
    _, out = built
    _open(page, out, "index.html")
    page.select_option("#family", label=page.locator("#family option", has_text="n20-m4").inner_text())
    options = page.locator("#budget option").all_inner_texts()
    assert len(options) > 2
    answers = {}
    for label in (options[0], next(o for o in options if "per cluster" in o)):
        page.select_option("#budget", label=label)
        answers[label] = (page.locator("#answer-line").inner_text(), page.locator("#answer-table tbody").inner_text())
        assert page.locator("#answer-table tbody tr").count() >= 2
        assert page.locator("#chart .main-svg").count() >= 1  # Plotly drew the chart
    first, bench = answers.values()
    assert first[0] != bench[0] and first[1] != bench[1]
    page.fill("#my-n", "48")
    page.click("#nearest button")
    assert "n50-m10" in page.locator("#nearest-note").inner_text()
    assert "n50-m10" in page.locator("#family option:checked").inner_text()
    assert "n50-m10" in page.locator("#answer-line").inner_text()
    page.fill("#my-n", "18")
    page.click("#nearest button")
    assert "n20-m4" in page.locator("#family option:checked").inner_text()
    assert page.errors == []


def _column(page, table: str, index: int) -> list[float]:
    cells = page.locator(f"{table} tbody tr td:nth-child({index + 1})")
    return [
        float(v) if v is not None else float("inf")
        for v in (cells.nth(i).get_attribute("data-v") for i in range(cells.count()))
    ]


def test_a_table_sorts_by_value_both_ways(built, page):
    _, out = built
    _open(page, out, "instances/n20-m4/n20-m4-000.html")
    headers = page.locator("#instance-runs thead th").all_inner_texts()
    wall = headers.index("wall_s")
    before = _column(page, "#instance-runs", wall)
    assert before != sorted(before)  # stored order: the test would pass vacuously otherwise
    page.locator("#instance-runs thead th").nth(wall).click()
    assert _column(page, "#instance-runs", wall) == sorted(before)
    page.locator("#instance-runs thead th").nth(wall).click()
    assert _column(page, "#instance-runs", wall) == sorted(before, reverse=True)


def test_a_table_filters_rows(built, page):
    _, out = built
    _open(page, out, "instances/n20-m4/n20-m4-000.html")
    total = page.locator("#instance-runs tbody tr").count()
    page.fill('input.filter[data-table="instance-runs"]', "insertion")
    shown = page.locator("#instance-runs tbody tr:not([hidden])")
    assert 0 < shown.count() < total
    assert all(t.startswith("insertion") for t in shown.all_inner_texts())


def _instance(family: str, name: str):
    if family == GTSPLIB:
        return read_gtsplib(gtsplib_dir() / f"{name}.gtsp")
    return load(family, int(name.rsplit("-", 1)[1]))


def test_each_tour_drawing_has_one_marker_per_cluster(built, page):
    runs, out = built
    pages = sorted((out / "instances").glob("*/*.html"))
    assert len(pages) >= 4
    for path in pages:
        family, name = path.parent.name, path.stem
        inst = _instance(family, name)
        _open(page, out, str(path.relative_to(out)))
        drawings = page.locator("figure.drawn svg.tour")
        solvers = runs[(runs["instance"] == name) & runs["cost"].notna()]["solver"].nunique()
        assert drawings.count() == solvers > 0
        for i in range(drawings.count()):
            clusters = (
                drawings.nth(i)
                .locator("circle.visit")
                .evaluate_all("cs => cs.map(c => parseInt(c.dataset.cluster, 10))")
            )
            assert sorted(clusters) == list(range(inst.m)), (name, i)
        assert page.errors == []
