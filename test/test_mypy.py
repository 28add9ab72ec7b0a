"""Type check of the core and the planner loop: mypy with the [mypy] settings of setup.cfg."""

from pathlib import Path

from mypy import api
import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGE = REPO / 'friwalk_socnav'
CHECKED = [PACKAGE / 'core', PACKAGE / 'loop', PACKAGE / 'pose_filter.py', PACKAGE / 'pose_cdr.py']


@pytest.mark.linter
def test_mypy():
    out, err, rc = api.run(['--config-file', str(REPO / 'setup.cfg'), '--no-incremental',
                            '--cache-dir', '/dev/null'] + [str(p) for p in CHECKED])
    assert rc == 0, f'mypy found type errors:\n{out}{err}'
