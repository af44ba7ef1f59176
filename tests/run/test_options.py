"""Issue 31, parts 5 and 6: options, seeds, workers, config fields, labels and the command
line's selection are checked before anything runs; each refusal is one line and exit status 2,
and the extremes a solver does take are accepted."""

from dataclasses import fields

import pytest
from helpers import cli_status, one_line_exit_2

from gtspbench import registry
from gtspbench.errors import ConfigError
from gtspbench.instances.collections import GTSPLIB, load_collection
from gtspbench.run import config
from gtspbench.run.config import apply_overrides, build_config
from gtspbench.run.runner import BudgetSpec
from gtspbench.solver_api import MAX_SEED, Range

DRY = ["run", "--family", "n20-m4", "--instances", "0", "--dry-run", "--no-progress"]
BASE_OPTIONS = {"command": {"run": "python3 -c pass {tour}"}}  # command needs its program


def _dry_run(capsys, argv) -> tuple[str, str]:
    assert cli_status(argv) == 0
    captured = capsys.readouterr()
    return captured.out, captured.err


def _loadable(name: str) -> bool:
    try:
        registry.solver_class(name)
    except ConfigError:  # an optional extra that is not installed
        return False
    return True


SOLVERS = [name for name in registry.names() if _loadable(name)]


# --- 1. options: declared ranges, checked when the spec is parsed -------------------------


@pytest.mark.parametrize(
    "spec, fragment",
    [
        ("lkh:max_swaps=2147483647", "lkh: max_swaps must be an integer in [1, 10000], got 2147483647"),
        ("lkh:precision=2147483647", "lkh: precision must be an integer in [1, 1000]"),
        ("lkh:initial_period=2147483647", "lkh: initial_period must be an integer in [0, 10000]"),
        ("lkh:population_size=2147483647", "lkh: population_size must be an integer in [0, 100]"),
        ("lkh:kick_type=2", "lkh: kick_type must be 0 or an integer in [4, 20], got 2"),
        ("lkh:move_type=7 SPECIAL", "lkh: move_type must be an integer in [2, 6], got 7"),
        ("lkh:max_swaps=true", "lkh: max_swaps must be an integer in [1, 10000], got 'YES'"),
        ("alns:num_iterations=0", "alns: num_iterations must be a number in [0.01, 1000000.0], got 0"),
        ("alns:cold_trials=0", "alns: cold_trials must be an integer in [1, 10000], got 0"),
        ("ortools:cost_scale=0", "ortools: cost_scale must be a number in [1e-06, 1000000000.0], got 0"),
        ("exact:heuristic_starts=0", "exact: heuristic_starts must be an integer in [1, 10000], got 0"),
        ("pyvrp:num_neighbours=0", "pyvrp: num_neighbours must be an integer in [1, 1000], got 0"),
    ],
)
def test_an_option_outside_its_range_is_one_line_naming_the_range(spec, fragment, tmp_path, capsys):
    if not _loadable(spec.split(":")[0]):
        pytest.skip(f"{spec.split(':')[0]} is not installed")
    one_line_exit_2(capsys, DRY + ["--solvers", spec, "--store", str(tmp_path / "s.sqlite")], fragment)


def test_solve_refuses_an_option_out_of_range_before_it_runs(gtsplib_path, capsys):
    one_line_exit_2(
        capsys, ["solve", str(gtsplib_path / "11berlin52.gtsp"), "--solver", "lkh:max_swaps=2147483647"], "[1, 10000]"
    )


def _extremes(rng: Range) -> tuple[list, list]:
    """(accepted, refused) values of a range: its bounds (and 0 where it admits 0), and
    values just outside them."""
    if rng.integral:
        outside = [rng.low - 1, rng.high + 1]
    else:
        outside = [rng.low - max(abs(rng.low), 1e-3) / 2, rng.high + max(abs(rng.high), 1.0) / 1e3]
    accepted = [rng.low, rng.high] + ([0] if rng.or_zero else [])
    return accepted, [v for v in outside if not (rng.or_zero and v == 0)]


@pytest.mark.parametrize("name", SOLVERS)
def test_every_bound_is_accepted_and_every_value_past_it_refused(name):
    cls = registry.solver_class(name)
    base = BASE_OPTIONS.get(name, {})
    for key, rng in cls.option_ranges.items():
        accepted, refused = _extremes(rng)
        for value in accepted:
            cls(**base, **{key: value})
        for value in refused:
            with pytest.raises(ConfigError, match=f"{name}: {key} must be"):
                cls(**base, **{key: value})


def test_every_lkh_parameter_bound_is_accepted_and_every_value_past_it_refused():
    from solvers.lkh.parameters import PARAMETER_RANGES

    lkh = registry.solver_class("lkh")
    for keyword, rng in PARAMETER_RANGES.items():
        accepted, refused = _extremes(rng)
        for value in accepted:
            lkh(**{keyword.lower(): value})
            lkh(params={keyword: value})  # the raw parameters are checked alike
        for value in refused:
            with pytest.raises(ConfigError, match=f"lkh: {keyword.lower()} must be"):
                lkh(**{keyword.lower(): value})


@pytest.mark.parametrize("name", SOLVERS)
def test_every_numeric_option_declares_its_range(name):
    cls = registry.solver_class(name)
    if cls.option_types is None:  # lkh: its parameters' table, checked below
        return
    for key, types in cls.option_types.items():
        types = types if isinstance(types, tuple) else (types,)
        if int in types or float in types:
            assert key in cls.option_ranges, f"{name}: option {key} has no declared range"
    assert set(cls.option_ranges) <= set(cls.option_types)


def test_every_numeric_lkh_parameter_declares_its_range():
    from solvers.lkh.parameters import _LEADING_INTEGER, PARAMETER_RANGES

    assert set(PARAMETER_RANGES) == _LEADING_INTEGER | {"EXCESS"}


def test_valid_extremes_run_through_a_dry_run(tmp_path, capsys):
    specs = [
        "lkh:max_swaps=10000:precision=1000:initial_period=10000:population_size=100",
        "alns:num_iterations=0.01:cold_trials=1",
        "ortools:cost_scale=1e9",
    ]
    out, _ = _dry_run(
        capsys,
        DRY
        + [
            "--solvers",
            ",".join(s for s in specs if _loadable(s.split(":")[0])),
            "--store",
            str(tmp_path / "s.sqlite"),
        ],
    )
    assert "lkh:max_swaps=10000" in out


# --- 2. seeds: each solver's own range ----------------------------------------------------


def test_a_seed_past_a_solvers_range_is_refused_on_the_command_line(tmp_path, capsys):
    if not _loadable("pyvrp"):
        pytest.skip("pyvrp is not installed")
    store = ["--store", str(tmp_path / "s.sqlite")]
    one_line_exit_2(
        capsys,
        DRY + ["--solvers", "insertion,pyvrp", "--seeds", "1,4294967296"] + store,
        "pyvrp: seed must be an integer in [0, 4294967295], got 4294967296",
    )
    _dry_run(capsys, DRY + ["--solvers", "pyvrp", "--seeds", "4294967295"] + store)
    _dry_run(capsys, DRY + ["--solvers", "insertion", "--seeds", str(MAX_SEED)] + store)


def test_a_seed_past_a_solvers_range_names_the_config_line(tmp_path, capsys):
    if not _loadable("pyvrp"):
        pytest.skip("pyvrp is not installed")
    path = tmp_path / "seeds.yaml"
    path.write_text("families: [n20-m4]\ninstances: 0\nsolvers: [pyvrp]\nseeds:\n  - 0\n  - 4294967296\n")
    one_line_exit_2(
        capsys,
        ["run", "--config", str(path), "--dry-run", "--store", str(tmp_path / "s.sqlite")],
        f"{path}:6: pyvrp: seed must be",
    )


def test_solve_refuses_a_seed_past_the_solvers_range(gtsplib_path, capsys):
    if not _loadable("pyvrp"):
        pytest.skip("pyvrp is not installed")
    one_line_exit_2(
        capsys,
        ["solve", str(gtsplib_path / "11berlin52.gtsp"), "--solver", "pyvrp", "--seed", "4294967296"],
        "[0, 4294967295]",
    )


# --- 3. workers: more than the usable cores only with a warning ---------------------------


def test_more_workers_than_cores_warn_on_stderr(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(config, "usable_cores", lambda: 2)
    store = ["--store", str(tmp_path / "s.sqlite")]
    _, err = _dry_run(capsys, DRY + ["--workers", "3"] + store)
    assert err.startswith("gtspbench: warning: 3 workers on 2 usable cores") and len(err.splitlines()) == 1, err
    _, err = _dry_run(capsys, DRY + ["--workers", "2"] + store)
    assert "warning" not in err


# --- 4. exact: its Settings fields are options --------------------------------------------


def test_exact_takes_its_documented_settings_and_refuses_the_limits():
    from solvers.exact.branch_and_cut import Settings
    from solvers.exact.solver import TUNING_RANGES, ExactSolver

    assert set(TUNING_RANGES) == {f.name for f in fields(Settings)} - {"max_nodes", "deadline"}
    for limit in ("max_nodes", "deadline"):  # they come from the budget
        with pytest.raises(ConfigError, match="unknown option"):
            ExactSolver(**{limit: 1})
    from gtspbench.instances.families import generate
    from gtspbench.solver_api import Budget

    sol = ExactSolver(gap_tolerance=0.5, stall_rounds=1, strong_candidates=1).solve(
        generate("n20-m4", 0), Budget(work_limit=0)
    )
    assert sol.status.has_tour and sol.cost is not None


# --- 5. YAML: every field type-checked, one line naming the file and line ----------------


@pytest.mark.parametrize(
    "text, line, fragment",
    [
        ("families: [n20-m4]\n? [1, 2]\n: x\n", 2, "a key must be a name, not a list"),
        (
            "families: [n20-m4]\ninstances: 0\nsolvers: [{name: insertion, options: {? [1]: 2}}]\n",
            3,
            "a key must be a name, not a list",
        ),
        ("families: [n20-m4]\ninstances: 0\nstore: [a, b]\n", 3, "store must be a file path, not a list"),
        (
            "families: [n20-m4]\ninstances: 0\nbudget: {time_limit: true}\n",
            3,
            "budget values must be numbers (time_limit), not a boolean",
        ),
        ("families: [n20-m4]\ninstances: 0\ntables: [table1_scale, nope]\n", 3, "unknown table 'nope'"),
        ("families: [n20-m4]\ninstances: 0\ntables: summary\n", 3, "tables must be a list of table names"),
        ("families: {a: 1}\ninstances: 0\n", 1, "a family is a name, not a mapping"),
        ("families: [n20-m4]\ninstances: [0, 1]\n", 2, "instances must be a selection"),
        ("families: [gtsplib]\ngtsplib: [1]\n", 2, "gtsplib must be a mapping"),
        ("families: [gtsplib]\ngtsplib: {symmetric: maybe}\n", 2, "gtsplib symmetric must be true or false"),
        ("families: [gtsplib]\ngtsplib: {max_vertices: true}\n", 2, "gtsplib max_vertices must be an integer"),
        ("families: [n20-m4]\ninstances: 0\nsolvers: [{name: [lkh]}]\n", 3, "a solver's name must be text"),
        ("families: [n20-m4]\ninstances: 0\nsolvers: [{name: insertion, label: [a]}]\n", 3, "must be text, not a list"),
        ("families: [n20-m4]\ninstances: 0\nworkers: true\n", 3, "workers must be an integer"),
        (
            "families: [n20-m4]\ninstances: 0\nsolvers: [{name: alns, options: {1: 2}}]\n",
            3,
            "option names of solver 'alns' must be text, not a number",
        ),
        (
            "families: [n20-m4]\ninstances: 0\nsolvers: [{name: lkh, options: {params: [1]}}]\n",
            3,
            "lkh: params must be a mapping",
        ),
        ("families: [n20-m4]\ninstances: 0\nsurprise: 1\n", 3, "unknown key 'surprise'"),
    ],
)
def test_a_config_field_of_the_wrong_type_is_one_line(text, line, fragment, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("GTSPBENCH_RESULTS", str(tmp_path))  # no store where a case lacks one
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    one_line_exit_2(capsys, ["run", "--config", str(path), "--dry-run"], f"{path}:{line}: ", fragment)
    assert not (tmp_path / "gtspbench.sqlite").exists()


# --- 6. labels: one label, one row --------------------------------------------------------


@pytest.mark.parametrize(
    "solvers, fragment",
    [
        ("[{name: insertion, label: lkh}]", "label 'lkh' names the solver 'lkh'"),
        ("[{name: insertion, label: 'lkh:preset=best'}]", "names the solver 'lkh'"),
        (
            "[{name: alns, label: x, options: {cold_trials: 1}}, {name: alns, label: x}]",
            "solver label 'x' is already the label of another solver spec",
        ),
        ("[insertion, insertion]", "solver label 'insertion' is already the label"),
    ],
)
def test_a_label_that_repeats_another_is_one_line(solvers, fragment, tmp_path, capsys):
    path = tmp_path / "labels.yaml"
    path.write_text(f"families: [n20-m4]\ninstances: 0\nsolvers: {solvers}\n")
    one_line_exit_2(
        capsys,
        ["run", "--config", str(path), "--dry-run", "--store", str(tmp_path / "s.sqlite")],
        f"{path}:3: ",
        fragment,
    )


def test_one_label_at_several_budgets_is_one_row_per_budget():
    """The time-to-quality study's ortools rows: the same spec, a column per limit."""
    cfg = build_config(
        {
            "families": ["n20-m4"],
            "instances": "0",
            "solvers": [
                {"name": "insertion", "budget": {"time_limit": 0.1}},
                {"name": "insertion", "budget": {"time_limit": 0.2}},
            ],
        }
    )
    assert [s.label for s in cfg.sweep.solvers] == ["insertion", "insertion"]


def test_a_spec_labelled_with_its_own_name_and_options_is_accepted(tmp_path, capsys):
    _dry_run(capsys, DRY + ["--solvers", "insertion,alns:cold_trials=1", "--store", str(tmp_path / "s.sqlite")])


# --- 7. the command line's selection always applies, or is refused ----------------------


def test_instances_apply_to_a_configs_gtsplib_files(tmp_path, capsys, monkeypatch, gtsplib_path):
    """The issue's probe: glns-compare names 12 GTSPLIB files; --instances picks one."""
    monkeypatch.setenv("GTSPBENCH_GTSPLIB", str(gtsplib_path))
    out, _ = _dry_run(
        capsys,
        [
            "run",
            "--config",
            "glns-compare",
            "--instances",
            "11berlin52",
            "--solvers",
            "insertion",
            "--seeds",
            "1",
            "--dry-run",
            "--store",
            str(tmp_path / "s.sqlite"),
        ],
    )
    rows = [line.split() for line in out.splitlines() if line.startswith("glns-compare")]
    assert [(r[1], r[2]) for r in rows] == [("insertion", "1"), ("(all)", "1")], out


def test_a_vertex_filter_narrows_a_configs_named_gtsplib_files(gtsplib_path):
    """``--config glns --min-vertices 1000`` runs the study's large files: a name the
    filters leave out is dropped, a name no file has is still refused."""
    named = "3burma14,11berlin52,20kroA100"
    kept = load_collection(GTSPLIB, named, min_vertices=52, root=gtsplib_path)
    assert [i.name for i in kept] == ["11berlin52", "20kroA100"]
    with pytest.raises(ConfigError, match="unknown GTSPLIB instance '99nowhere'"):
        load_collection(GTSPLIB, named + ",99nowhere", min_vertices=52, root=gtsplib_path)
    with pytest.raises(ConfigError, match="no GTSPLIB instance of the selection passes"):
        load_collection(GTSPLIB, "3burma14", min_vertices=52, root=gtsplib_path)


@pytest.mark.parametrize(
    "flags, fragment",
    [
        (["--max-vertices", "50"], "--max-vertices filters GTSPLIB files"),
        (["--min-vertices", "5"], "--min-vertices filters GTSPLIB files"),
        (["--symmetric-only"], "--symmetric-only filters GTSPLIB files"),
    ],
)
def test_a_gtsplib_filter_without_gtsplib_is_refused(flags, fragment, tmp_path, capsys):
    one_line_exit_2(capsys, DRY + flags + ["--store", str(tmp_path / "s.sqlite")], fragment)


def test_a_family_override_drops_the_configs_gtsplib_selection(tmp_path, capsys):
    out, _ = _dry_run(
        capsys,
        [
            "run",
            "--config",
            "glns-compare",
            "--family",
            "n20-m4",
            "--instances",
            "0",
            "--solvers",
            "insertion",
            "--seeds",
            "1",
            "--dry-run",
            "--store",
            str(tmp_path / "s.sqlite"),
        ],
    )
    assert [
        line.split()[2] for line in out.splitlines() if line.startswith("glns-compare") and "insertion" in line
    ] == ["1"], out


def test_a_command_line_budget_replaces_the_per_solver_budgets():
    data = {
        "families": ["n20-m4"],
        "instances": "0",
        "solvers": [
            "insertion",
            {"name": "alns", "budget": {"time_limit": 60}},
            {"name": "alns", "budget": {"time_limit": 30}},
        ],
        "solver_budgets": {"insertion": {"time_limit": 60}},
    }
    sweep = build_config(apply_overrides(data, budget={"time_limit": 1.0})).sweep
    assert [(s.label, sweep.budgets_of(s)) for s in sweep.solvers] == [
        ("insertion", [BudgetSpec(time_limit=1.0)]),
        ("alns", [BudgetSpec(time_limit=1.0)]),
    ]


def test_solvers_flag_selects_a_configs_own_entries_with_their_budgets():
    """Time to quality runs exact once at 600 s and ortools from 100 ms: ``--solvers`` naming
    them takes those entries whole (it once ran exact under the 12 anytime limits), a label
    selects one entry, and a spec the config does not hold is taken as given."""
    from gtspbench.run.config import apply_overrides, build_config, embedded_config, load_yaml

    def plan(solvers: str) -> dict[str, set[str]]:
        data = load_yaml(embedded_config("time-to-quality"))
        data.pop("gtsplib")
        data["families"] = ["n20-m4"]
        sweep = build_config(apply_overrides(data, solvers=solvers)).sweep
        budgets: dict[str, set[str]] = {}
        for spec, _inst, _seed, bspec in sweep.tasks():
            budgets.setdefault(spec.label, set()).add(bspec.label)
        return budgets

    assert plan("exact") == {"exact": {"t=600s"}}
    assert len(plan("ortools")["ortools"]) == 7  # 100 ms to 10 s, its own entries
    assert plan("mmfl:greedy-x1").keys() == {"mmfl:greedy-x1"}
    assert len(plan("lkh")["lkh"]) == 12  # an entry without a budget: the config's 12 limits
    assert plan("lkh:preset=fast").keys() == {"lkh:preset=fast"}  # not the config's: as given
