# The checks CI runs (.ci/run) on each commit, with this project's own tools in .venv (`make test`
# installs them): local hooks only, so nothing is fetched when they run. Once per clone:
# `pre-commit install`; on every file: `pre-commit run --all-files`. The tests and
# `gtspbench rebuild --check` stay in `make test` and CI (too slow for a commit hook).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy (files and settings from pyproject.toml)
        entry: .venv/bin/mypy
        language: system
        types_or: [python, pyi]
        pass_filenames: false
        require_serial: true
