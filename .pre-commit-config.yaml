# The checks every commit passes, run by `make lint` (and so by `make test` and CI) as well.
# All hooks are local and run from the project's venv (scripts/setup-env.sh installs pre-commit
# and pre-commit-hooks from requirements-test.txt): pre-commit cannot clone hook repositories on a
# machine that reaches only the package registries. Install the git hook once with
#   .venv/bin/pre-commit install
repos:
  - repo: local
    hooks:
      - id: check-merge-conflict
        name: merge-conflict markers
        # --assume-in-merge: look for markers in every commit, not only while a merge is under way
        # (a conflict block committed inside a docstring went unnoticed for months).
        entry: .venv/bin/check-merge-conflict --assume-in-merge
        language: system
        types: [text]
      - id: end-of-file-fixer
        name: files end in one newline
        entry: .venv/bin/end-of-file-fixer
        language: system
        types: [text]
      - id: trailing-whitespace
        name: no trailing whitespace
        # A Markdown line break (two trailing spaces) is kept.
        entry: .venv/bin/trailing-whitespace-fixer --markdown-linebreak-ext=md
        language: system
        types: [text]
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy (the package and the tests, mypy.ini)
        entry: .venv/bin/mypy
        language: system
        types_or: [python, pyi]
        pass_filenames: false
