"""Code style of the package, its tests and setup.py, as `colcon test` checks it (ament_flake8)."""

from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    # Explicit paths instead of the template's '.', so .venv/, build/ and install/ are not linted.
    paths = [REPO / 'friwalk_socnav', REPO / 'test', REPO / 'setup.py']
    rc, errors = main_with_errors(argv=[str(p) for p in paths])
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)
