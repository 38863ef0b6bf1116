# Git hooks for working on wmm: `pip install -e ".[dev]" && pre-commit install`.
# The same checks run in CI through the test suite (tests/test_tooling.py), with the
# versions pyproject.toml bounds; here they run on the files of each commit.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: mypy
        name: mypy (wmm/)
        entry: mypy
        language: system
        pass_filenames: false
        files: ^wmm/
