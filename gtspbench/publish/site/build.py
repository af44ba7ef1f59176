"""The site's pages and files: :func:`build_pages` computes every page from the runs (text by
relative path), :func:`write_site` writes them with the assets and the committed figures.

Pages: the answer (home), one per study, the claims, one per instance of a bounded set, and
the provenance.  Nothing here reads the clock, and every collection is sorted before it is
written, so the same runs and figures give the same bytes.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import dataclass
from html import escape
from importlib import resources
from pathlib import Path
from typing import Any, cast

import pandas as pd

from gtspbench.analysis.selection import current_runs
from gtspbench.analysis.statistics import CONFIDENCE
from gtspbench.analysis.tables import STALE_MARK
from gtspbench.errors import ConfigError, GtspbenchError
from gtspbench.instance import Instance
from gtspbench.paper.cells import PAPER_SOURCE, paper_tables, paper_test_instances
from gtspbench.paths import REPO_ROOT
from gtspbench.publish import manifest
from gtspbench.publish.artifacts import Inputs
from gtspbench.publish.site import answers, markup, provenance, tables, tours
from gtspbench.publish.studies import Study, committed_studies

MARKER = ".gtspbench-site"  # a folder holding it is a site: a rebuild may empty it
PLOTLY = "plotly.min.js"
# report -> its committed figures (globs under the repository root; {time_to_quality}: the
# study's time-to-quality folder), shown on the page of the study that names it
FIGURES = {
    "performance-profile": ("results/figures/performance-profile.png",),
    "route-maps": ("results/figures/routes-*.png",),
    "family-figures": ("results/figures/family-*.png",),
    "gap-vs-time": ("results/figures/gap-vs-time.png",),
    "gap-vs-n": ("results/figures/gap-vs-n.png",),
    "gap-distributions": ("results/figures/gap-distributions.png",),
    "mmfl": (f"{manifest.MMFL_DIR}/learning_curve.png",),
    "time-to-quality": ("{time_to_quality}/gap_vs_time_*.png", "{time_to_quality}/profile.png"),
}
_SAFE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")


@dataclass
class Site:
    pages: dict[str, str]  # relative path -> HTML
    figures: dict[str, Path]  # relative path in the site -> committed PNG


def _safe(name: str) -> str:
    """A file name from the runs: refused unless plainly safe (no folders, no odd characters)."""
    if not _SAFE.fullmatch(name):
        raise GtspbenchError(f"cannot name a site page after {name[:40]!r}: unexpected characters")
    return name


# ---- the answer --------------------------------------------------------------------------------


def home_page(data: dict[str, Any]) -> str:
    body = f"""
<p class="lead">Which solver should I use? Pick an instance family (or give your instance's size: the
nearest family by vertex count is chosen) and a time budget; the table lists every solver measured
there with its mean gap to the reference and its {CONFIDENCE:.0%} bootstrap interval over instances,
best first. The chart places every budget of the family, with MMFL's point: ours, and the paper's
where the paper has a cell.</p>
<div class="picker">
<label>Family <select id="family"></select></label>
<form id="nearest"><label>My instance: vertices <input id="my-n" type="number" min="1" step="1"></label>
<label>clusters (optional) <input id="my-m" type="number" min="1" step="1"></label>
<button type="submit">nearest family</button></form>
<label>Time budget <select id="budget"></select></label>
</div>
<p id="nearest-note"></p>
<p id="answer-line"></p>
<div class="scroll"><table class="sortable" id="answer-table"><thead><tr><th>solver</th><th>mean gap %</th>
<th>{CONFIDENCE:.0%} low</th><th>{CONFIDENCE:.0%} high</th><th>mean Obj</th><th>mean wall s</th><th>solved</th>
</tr></thead><tbody></tbody></table></div>
<ul id="mmfl-points"></ul>
<div id="chart"></div>
{
        markup.notes(
            [
                "Gap: 100 (Obj - Ref) / Ref per instance, Ref = the best cost any stored run found for it "
                "(certified optimal where `exact` proved it); a mean over instances of the per-instance "
                "mean over seeds.",
                f"Interval: the seeded {CONFIDENCE:.0%} BCa bootstrap interval of that mean over instances "
                "(gtspbench.analysis.statistics), precomputed when the site was built.",
                "Instances: a budget's solvers are compared on the same instances, the set that allows the most "
                "comparisons; a solver that ran only part of it is marked (other instances) and never called the best.",
                "Best: the lowest mean gap among the solvers with a tour on every instance (several when tied).",
                "The chart joins a solver's budgets; each point is over its own budget's instance set, which may "
                "differ between budgets (the bench study's 30 instances, the time-to-quality study's 10).",
                f"{STALE_MARK.strip()}: runs of older code than the current identity (the tables' stale mark).",
                "The paper's MMFL point: its own instances (different draws from the same generators) and its "
                "own gap definition (to the best mean of its table), its Time divided by its test-set size.",
            ]
        )
    }
{markup.embedded_json("answers", data)}"""
    return markup.page("Which GTSP solver, for which instances and budget", body, 0, (PLOTLY,))


# ---- studies -----------------------------------------------------------------------------------


def _figures_html(rels: list[str], depth: int) -> str:
    if not rels:
        return ""
    up = "../" * depth
    items = "".join(
        f'<figure><a href="{up}{r}"><img src="{up}{r}" alt="{escape(Path(r).stem)}" loading="lazy"></a>'
        f"<figcaption>{escape(Path(r).name)}</figcaption></figure>"
        for r in rels
    )
    return f'<h2 id="figures">Figures</h2><div class="figures">{items}</div>'


def study_page(study: Study, study_tables: list[tables.StudyTable], figure_rels: list[str]) -> str:
    name = study.name
    command = (
        f"gtspbench time-to-quality --config {name}"
        if "time-to-quality" in study.reports
        else f"gtspbench report --config {name}"
    )
    parts = [
        f'<p class="lead">The tables of the <code>{escape(name)}</code> study '
        f"(<code>{escape(command)}</code>), computed from the same runs by the same code; the figures "
        "are the committed ones. Click a header to sort, type in a box to filter.</p>"
    ]
    if not study_tables:
        parts.append("<p>No stored runs of this study.</p>")
    contents = [f'<a href="#{_safe(t.name)}">{escape(t.name)}</a>' for t in study_tables]
    if figure_rels:
        contents.append('<a href="#figures">figures</a>')
    parts.append(f'<p class="toc">{" ".join(contents)}</p>')
    for t in study_tables:
        parts.append(f'<h2 id="{_safe(t.name)}">{escape(t.name)}</h2>')
        parts.append(markup.table(t.frame, f"t-{_safe(t.name)}", t.caption) + markup.notes(t.notes))
    parts.append(_figures_html(figure_rels, 1))
    return markup.page(f"Study: {name}", "".join(parts), 1)


def studies_index(names: list[str], counts: dict[str, int]) -> str:
    items = "".join(f'<li><a href="{escape(n)}.html">{escape(n)}</a> ({counts[n]} tables)</li>' for n in names)
    return markup.page("Studies", f"<ul>{items}</ul>", 1)


# ---- claims ------------------------------------------------------------------------------------


def claims_page(cells: pd.DataFrame | None, study: str) -> str:
    if cells is None:
        return markup.page(
            "The paper's claims",
            f"<p>The paper's source ({escape(str(PAPER_SOURCE))}) is not here, so its cells cannot be judged.</p>",
            0,
        )
    counts = cells.groupby(["table", "verdict"]).size().unstack(fill_value=0).reset_index()
    reasons = cells[cells["reason"] != "-"].groupby("reason").size().rename("cells").reset_index()
    points = [
        {
            "table": r["table"],
            "family": r["family"],
            "algorithm": r["algorithm"],
            "verdict": r["verdict"],
            "paper": answers.rounded(r["paper Obj"]),
            "ours": answers.rounded(r["our Obj"]),
            "low": answers.rounded(r["our CI low"]),
            "high": answers.rounded(r["our CI high"]),
        }
        for _, r in cells.iterrows()
    ]
    body = (
        '<p class="lead">Every cell of the paper\'s Tables 1-3 and its ablation table beside our '
        f"measurement on the same family (study <code>{escape(study)}</code>), with the verdict decided by "
        "rule and, where they differ, its one reason: the same cells as results/CLAIMS.md, which "
        "states the rule (gtspbench.paper.claims).</p>"
        "<h2>Verdicts per table</h2>"
        + markup.table(counts, "claims-counts")
        + "<h2>Why the differing cells differ</h2>"
        + markup.table(reasons, "claims-reasons")
        + '<h2>Paper against ours</h2><div id="claims-chart" style="height:460px"></div>'
        + "<h2>Every cell</h2>"
        + markup.table(cells, "claims-cells")
        + markup.embedded_json("claims-data", points)
    )
    return markup.page("The paper's claims against our measurements", body, 0, (PLOTLY,))


# ---- instances ---------------------------------------------------------------------------------


def instance_page(key: tuple[str, str], inst: Instance, runs: pd.DataFrame, ref: pd.Series) -> str:
    family, name = key
    drawn = tours.best_tours(runs, inst)
    figures = []
    for t in drawn:
        cert = (
            "proved optimal by this run"
            if t.status == "optimal"
            else "no bound of its own"
            if t.lower_bound is None
            else f"lower bound {markup.number_text(t.lower_bound)}"
        )
        figures.append(
            f'<figure class="drawn" data-solver="{escape(t.solver)}">'
            f"{tours.tour_svg(inst, t.tour, f'{t.solver} tour')}"
            f"<figcaption><b>{escape(t.solver)}</b> [{escape(t.budget)}, seed {t.seed}]: cost "
            f"{markup.number_text(t.cost)}, gap {t.gap:.3f}%, {escape(t.status)}; {escape(cert)}"
            "</figcaption></figure>"
        )
    bound = ref["lower_bound"]
    facts = [
        ("family", family),
        ("vertices", str(inst.n)),
        ("clusters", str(inst.m)),
        ("reference (best stored cost)", f"{markup.number_text(ref['ref'])} by {ref['ref_solver']}"),
        ("certificate", "optimal, proved by exact" if bool(ref["certified"]) else "none: not proved optimal"),
        (
            "best lower bound",
            "-"
            if pd.isna(bound)
            else f"{markup.number_text(bound)} ({100 * (ref['ref'] - bound) / ref['ref']:.3f}% below the reference)",
        ),
    ]
    table = runs.sort_values(["solver", "budget", "seed", "id"])[
        ["solver", "budget", "seed", "status", "cost", "gap", "lower_bound", "wall_s"]
    ]
    body = (
        _facts(facts) + "<h2>Each solver's shortest stored tour</h2>"
        '<p class="lead">Every vertex faint; one marker per cluster, on the vertex the tour visits there '
        "(the depot ringed), edges straight between the instance's (display) coordinates; the cost "
        "is the instance's own (walking distance, Dubins length, ...). Each tour was validated against "
        "the instance and its cost recomputed when the site was built.</p>"
        f'<div class="tours">{"".join(figures) or "<p>No stored tour.</p>"}</div>'
        "<h2>Every current run on this instance</h2>" + markup.table(table, "instance-runs")
    )
    return markup.page(f"Instance {name}", body, 2)


def _facts(rows: list[tuple[str, str]]) -> str:
    return '<dl class="facts">' + "".join(f"<dt>{escape(k)}</dt><dd>{escape(v)}</dd>" for k, v in rows) + "</dl>"


def instances_index(rows: list[dict[str, Any]]) -> str:
    frame = pd.DataFrame(rows, columns=["family", "instance", "n", "m", "reference", "certified", "tours"])
    links = markup.table(
        frame, "instance-list", links={"instance": [f"{r['family']}/{r['instance']}.html" for r in rows]}
    )
    body = (
        '<p class="lead">One page per instance of a bounded set (the first '
        f"{tours.FAMILY_INDICES} instances of every family, the GTSPLIB files of at most "
        f"{tours.GTSPLIB_MAX_VERTICES} vertices with coordinates): each solver's tour drawn, its cost, gap "
        "and certificate.</p>" + links
    )
    return markup.page("Instances", body, 1)


# ---- provenance --------------------------------------------------------------------------------


def provenance_page(runs: pd.DataFrame, runs_path: Path | None, root: Path) -> str:
    body = (
        '<p class="lead">What this site was built from. It is derived: <code>gtspbench site --out DIR</code> '
        "rebuilds it from results/runs.csv.gz and the committed figures.</p>"
        "<h2>Inputs and software of this build</h2>"
        + _facts(provenance.build_facts(runs_path, root / manifest.MANIFEST, root))
        + "<h2>The runs</h2>"
        + _facts(provenance.run_summary(runs))
        + "<h2>Machines the runs were measured on</h2>"
        + markup.table(provenance.machines(runs), "machines")
        + "<h2>Software the runs recorded</h2>"
        + markup.table(provenance.environments(runs), "software")
    )
    return markup.page("Provenance", body, 0)


# ---- the whole site ----------------------------------------------------------------------------


def _study_figures(study: Study, root: Path) -> dict[str, Path]:
    folder = manifest.time_to_quality_dir(study.name)  # the study's own time-to-quality folder
    patterns = [p.format(time_to_quality=folder) for report in study.reports for p in FIGURES.get(report, ())]
    found = sorted({p for pattern in patterns for p in root.glob(pattern) if p.is_file()})
    return {f"figures/{study.name}/{p.name}": p for p in found}


def _study_pages(inputs: Inputs, root: Path, studies: list[Study]) -> Site:
    """A page per study (the committed ones), the studies' index, and the claims (judged on
    the runs of the study that names them)."""
    site = Site({}, {})
    made = {}
    for study in studies:
        made[study.name] = [
            *(tables.study_tables(inputs, study) if "tables" in study.reports else []),
            *(tables.time_to_quality_tables(inputs, study) if "time-to-quality" in study.reports else []),
        ]
        found = _study_figures(study, root)
        site.figures.update(found)
        site.pages[f"studies/{study.name}.html"] = study_page(study, made[study.name], sorted(found))
    site.pages["studies/index.html"] = studies_index(list(made), {n: len(t) for n, t in made.items()})
    claims_study = next(study for study in studies if "claims" in study.reports)
    cells = tables.claim_cells(inputs.runs, inputs.chosen(claims_study))
    site.pages["claims.html"] = claims_page(cells, claims_study.name)
    return site


def _instance_pages(current: pd.DataFrame, refs: pd.DataFrame) -> dict[str, str]:
    """A page per instance of :func:`gtspbench.publish.site.tours.page_instances`, and their index."""
    loaded = tours.load_instances(tours.page_instances(current))
    pages, rows = {}, []
    for key in sorted(loaded):
        family, name = key
        mine = current[(current["family"] == family) & (current["instance"] == name)]
        ref = cast(pd.Series, refs.loc[key])  # a row: (family, instance) is the whole index
        pages[f"instances/{_safe(family)}/{_safe(name)}.html"] = instance_page(key, loaded[key], mine, ref)
        rows.append(
            {
                "family": family,
                "instance": name,
                "n": loaded[key].n,
                "m": loaded[key].m,
                "reference": float(ref["ref"]),
                "certified": bool(ref["certified"]),
                "tours": int(mine["solver"][mine["cost"].notna()].nunique()),
            }
        )
    pages["instances/index.html"] = instances_index(rows)
    return pages


def build_pages(
    runs: pd.DataFrame, runs_path: Path | None = None, root: Path = REPO_ROOT, studies: list[Study] | None = None
) -> Site:
    """Every page of the site from ``runs`` (checked runs: :func:`gtspbench.publish.rebuild.read_runs`);
    a page per study of ``studies`` (default: the committed ones)."""
    if runs.empty:
        raise ConfigError("no runs: a site needs stored runs")
    inputs = Inputs(runs, root)
    refs = inputs.references
    current = current_runs(inputs.gapped)
    have_paper = PAPER_SOURCE.exists()
    data = answers.answers(
        current, paper_tables() if have_paper else None, paper_test_instances() if have_paper else None
    )
    site = _study_pages(inputs, root, committed_studies() if studies is None else studies)
    site.pages["index.html"] = home_page(data)
    site.pages.update(_instance_pages(current, refs))
    site.pages["provenance.html"] = provenance_page(runs, runs_path, root)
    return site


def _plotly_bundle() -> Path:
    try:
        import plotly
    except ImportError:
        raise ConfigError("gtspbench site needs plotly: pip install 'gtspbench[site]'") from None
    path = Path(plotly.__file__).parent / "package_data" / PLOTLY
    if not path.is_file():
        raise ConfigError(f"{path}: plotly's bundled {PLOTLY} is missing")
    return path


def check_target(out: Path) -> None:
    """Refuse an output that is not a folder, or a folder of other files (a build empties it)."""
    _plotly_bundle()
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise ConfigError(f"{out}: not a folder")
    if out.exists() and any(out.iterdir()) and not (out / MARKER).is_file():
        raise ConfigError(f"{out}: not empty and not a gtspbench site (no {MARKER}); choose a new or empty folder")


def write_site(site: Site, out: Path) -> int:
    """Write the site into ``out`` (new, empty, or a previous site, which is replaced whole);
    returns the number of files written."""
    plotly = _plotly_bundle()
    check_target(out)
    try:
        return _write(site, out, plotly)
    except OSError as exc:
        raise GtspbenchError(f"{exc.filename or out}: cannot write the site: {exc.strerror}") from None


def _write(site: Site, out: Path, plotly: Path) -> int:
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    files = {MARKER: b"written by `gtspbench site`; the whole folder is replaced by the next build\n"}
    files.update({rel: text.encode("utf-8") for rel, text in site.pages.items()})
    files.update(
        {
            f"assets/{name}": resources.files("gtspbench.publish.site").joinpath(f"static/{name}").read_bytes()
            for name in ("site.js", "site.css")
        }
    )
    for rel, data in sorted(files.items()):
        path = out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    copies = {f"assets/{PLOTLY}": plotly, **site.figures}
    for rel, src in sorted(copies.items()):
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, out / rel)
    return len(files) + len(copies)
