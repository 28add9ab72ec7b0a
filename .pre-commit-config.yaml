# pre-commit hooks (https://pre-commit.com): `pip install pre-commit && pre-commit install`.
# They run the checks the test suite runs on every commit, from the project's .venv (`make
# venv`): flake8 with the ament_flake8 settings of setup.cfg (pep257 docstrings and import
# order included), and the fast tier of the tests before a push.
repos:
  - repo: local
    hooks:
      - id: flake8
        name: flake8 (ament_flake8 settings, setup.cfg)
        entry: .venv/bin/python -m flake8
        language: system
        types: [python]
      - id: test-fast
        name: make test-fast
        entry: make test-fast
        language: system
        pass_filenames: false
        stages: [pre-push]
