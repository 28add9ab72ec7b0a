"""Docstring style (ament convention of PEP 257), as `colcon test` checks it (ament_pep257)."""

from pathlib import Path

from ament_pep257.main import main
import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    # Explicit paths instead of the template's '.', so .venv/, build/ and install/ are skipped.
    paths = [REPO / 'friwalk_socnav', REPO / 'test', REPO / 'setup.py']
    rc = main(argv=[str(p) for p in paths])
    assert rc == 0, 'Found code style errors / warnings'
