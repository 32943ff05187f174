# pre-commit (https://pre-commit.com): `pip install pre-commit && pre-commit install`.
# Local hooks run the versions pinned in pyproject.toml's test extra (`make .venv/.installed-test`,
# then activate .venv), so a commit is checked exactly as `make lint` checks it.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (configured in pyproject.toml)
        entry: mypy
        language: system
        pass_filenames: false
        types: [python]
