"""
The package installs as a ROS 2 ament_python package should.

``colcon build`` (see the ``colcon_install`` fixture in conftest.py) must put the executables in
lib/friwalk_socnav, the ament index marker, package.xml and the config in share/, and the
installed executables must run from the install (not from the source tree).
"""

import os
from pathlib import Path
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGE = 'friwalk_socnav'
EXECUTABLES = ('planner', 'simulator', 'evaluate', 'benchmark', 'replay')


@pytest.mark.parametrize('name', EXECUTABLES)
def test_executable_in_lib_package(colcon_install, name):
    exe = colcon_install.executable(name)
    assert exe.is_file(), f'{exe} missing; installed: {sorted(os.listdir(exe.parent))}'
    assert os.access(exe, os.X_OK), f'{exe} is not executable'


def test_ament_index_marker(colcon_install):
    marker = (colcon_install.prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
              / PACKAGE)
    assert marker.is_file()


def test_share_files(colcon_install):
    share = colcon_install.share_dir
    assert (share / 'package.xml').is_file()
    assert (share / 'config' / 'planner.yaml').is_file()
    assert (share / 'config' / 'simulator.yaml').is_file()
    assert (share / 'config' / 'friwalk_socnav.rviz').is_file()
    assert (share / 'config' / 'foxglove_layout.json').is_file()
    assert (share / 'LICENSE').is_file()
    for src in sorted((REPO / 'launch').glob('*.launch.py')):
        assert (share / 'launch' / src.name).is_file(), src.name
    for src in sorted((REPO / 'config' / 'scenarios').glob('*.yaml')):
        assert (share / 'config' / 'scenarios' / src.name).is_file(), src.name
    for src in sorted(p for p in (REPO / 'bags').rglob('*') if p.is_file()):
        rel = src.relative_to(REPO / 'bags')
        if not any(part.startswith('.') for part in rel.parts):
            assert (share / 'bags' / rel).is_file(), str(rel)


def test_env_is_that_of_setup_bash(colcon_install):
    env = colcon_install.env
    assert str(colcon_install.site_packages) in env.get('PYTHONPATH', '').split(os.pathsep)
    assert str(colcon_install.prefix) in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep)


def test_install_is_imported_not_source(colcon_install):
    proc = subprocess.run(
        [sys.executable, '-c', 'import friwalk_socnav; print(friwalk_socnav.__file__)'],
        cwd=colcon_install.base, env=colcon_install.env, capture_output=True, text=True,
        timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr
    assert Path(proc.stdout.strip()).is_relative_to(colcon_install.site_packages), proc.stdout


def test_installed_evaluate_help(colcon_install):
    if not (REPO / PACKAGE / 'cli' / 'evaluate.py').is_file():
        pytest.skip('friwalk_socnav/cli/evaluate.py is not written yet')
    proc = colcon_install.run('evaluate', '--help')
    assert proc.returncode == 0, f'{proc.stdout}\n{proc.stderr}'
    assert 'usage' in proc.stdout.lower(), proc.stdout


@pytest.mark.skipif(Path(sys.prefix).resolve() != (REPO / '.venv').resolve(),
                    reason='checks the .venv made by `make venv`')
@pytest.mark.parametrize('name', EXECUTABLES)
def test_venv_bin_executable(name):
    # `make venv` installs the package editable; the console scripts must be in .venv/bin,
    # with the package prefix (on PATH `planner` could be anybody's), and not in
    # .venv/lib/friwalk_socnav, where setup.cfg sends legacy `setup.py develop`.
    exe = Path(sys.prefix) / 'bin' / f'friwalk-{name}'
    assert exe.is_file() and os.access(exe, os.X_OK), f'{exe} missing'
    assert not (Path(sys.prefix) / 'bin' / name).exists(), f'generic {name} on PATH'
    assert not (Path(sys.prefix) / 'lib' / PACKAGE / name).exists()
