# Two commands set everything up on a fresh machine: `make bench` and `make test`.
VENV ?= .venv
PYTHON ?= python3
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp

.PHONY: bench bench-mine bench-quick test regress report datasets verify constraints

## installs the versions pinned in constraints.txt (those the committed results were made with)
$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[all,test]'
	touch $(STAMP)

## rewrites constraints.txt from this environment (README: Reproducing the environment)
constraints: $(STAMP)
	$(BIN)/python scripts/freeze_constraints.py --pin torch==2.15.0 > constraints.txt.new
	mv constraints.txt.new constraints.txt

## the default sweep (every family x 30 instances x every available solver), then the tables:
## the committed runs are imported first and the plan printed; only runs the committed ones lack
## under the current code's identity are run (none when they are current), then the export and
## every artifact are rebuilt (byte-identical, so `git status` stays clean, when nothing ran)
bench: $(STAMP)
	$(BIN)/gtspbench import
	$(BIN)/gtspbench status --config bench
	$(BIN)/gtspbench run --config bench --no-progress
	$(BIN)/gtspbench export
	$(BIN)/gtspbench rebuild

## your own numbers: the default sweep remeasured on this machine into results/mine/ (a store and
## tables of its own, ignored by git), never touching the committed runs; beside_committed.md sets
## them beside the committed ones, with both machines' calibration
bench-mine: $(STAMP)
	$(BIN)/gtspbench run --config bench --store results/mine/gtspbench.sqlite
	$(BIN)/gtspbench report --config bench --store results/mine/gtspbench.sqlite --out results/mine/tables --beside-committed

## a small version of the sweep (3 families x 3 instances x 8 solvers; about 1.5 minutes, plus numba's
## compilation of the kernels after a change under solvers/, README: Set-up): its plan,
## then its runs (resumed, like any sweep), then its tables in results/tables-quick/ (ignored by git)
bench-quick: $(STAMP)
	$(BIN)/gtspbench run --config bench-quick --store results/quick.sqlite --dry-run
	$(BIN)/gtspbench run --config bench-quick --store results/quick.sqlite
	$(BIN)/gtspbench report --config bench-quick --store results/quick.sqlite --out results/tables-quick

test: $(STAMP)
	$(BIN)/python -m pytest

## the CI regression of gap tables (`make regress-update` rewrites the baseline on purpose)
regress: $(STAMP)
	$(BIN)/gtspbench regress

regress-update: $(STAMP)
	$(BIN)/gtspbench regress --update

## every committed table, figure, CLAIMS.md and README section, from results/runs.csv.gz
report: $(STAMP)
	$(BIN)/gtspbench rebuild

datasets: $(STAMP)
	$(BIN)/gtspbench datasets build

verify: $(STAMP)
	$(BIN)/gtspbench datasets verify
