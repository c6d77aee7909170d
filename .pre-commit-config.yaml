# pre-commit install   (then every commit runs these; `pre-commit run --all-files` runs them on the whole tree)
# Local hooks: pre-commit installs ruff from PyPI (the version pinned in pyproject's test extra); lint-imports
# runs from the environment lateralline is installed in (`pip install -e '.[test]'`), since it imports the package.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check --fix
        entry: ruff check --fix --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        types_or: [python, pyi]
        require_serial: true
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        types_or: [python, pyi]
        require_serial: true
      - id: lint-imports
        name: import-linter contracts (pyproject.toml)
        entry: lint-imports --no-logo
        language: system
        pass_filenames: false
        types: [python]
