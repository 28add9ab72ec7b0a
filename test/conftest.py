"""
Shared pytest fixtures of friwalk_socnav.

``colcon_install`` builds the package once per test session with colcon, as a ROS 2 user
would (``colcon build``, isolated install, no ``--merge-install``), into a temporary folder.
A test that needs the installed package takes it as an argument, e.g.::

    def test_planner_starts(colcon_install):
        proc = colcon_install.popen('planner', '--ros-args', '-p', 'rate:=50.0')
        ...

The environment in ``colcon_install.env`` is the one of ``source install/setup.bash``.

Hypothesis: one configuration for the whole suite, two profiles. ``ci`` (loaded when ``CI``
is set, and by ``make test``) is derandomized: the same cases on every run and machine, no
example database, no deadline (no test here has timing as its property; a loaded CI machine
only makes deadlines flaky) and the failing example's blob printed so that it can be replayed
with ``@reproduce_failure``. ``dev`` draws new cases on every run and keeps the database under
``.hypothesis/`` to replay what it found: for hunting locally, with
``FRIWALK_HYPOTHESIS_PROFILE=dev make test``. Tests set only ``max_examples`` themselves.
"""

import dataclasses
import os
from pathlib import Path
import shutil
import subprocess
import sys

from hypothesis import HealthCheck, settings
import pytest

REPO = Path(__file__).resolve().parent.parent
PACKAGE = 'friwalk_socnav'
EXECUTABLES = ('planner', 'simulator', 'evaluate', 'benchmark', 'replay')

# generating large examples is slow by design in the stream and bag fuzzers: not a defect
_HEALTH = [HealthCheck.too_slow, HealthCheck.data_too_large]
settings.register_profile('ci', derandomize=True, database=None, deadline=None,
                          print_blob=True, suppress_health_check=_HEALTH)
settings.register_profile('dev', derandomize=False, deadline=None, print_blob=True,
                          suppress_health_check=_HEALTH)
HYPOTHESIS_PROFILE = os.environ.get('FRIWALK_HYPOTHESIS_PROFILE') or (
    'ci' if os.environ.get('CI') else 'dev')
settings.load_profile(HYPOTHESIS_PROFILE)


def pytest_report_header(config):
    """Name the Hypothesis profile in pytest's header, so a log says which cases ran."""
    return f'hypothesis profile: {HYPOTHESIS_PROFILE} (FRIWALK_HYPOTHESIS_PROFILE)'


@dataclasses.dataclass(frozen=True)
class ColconInstall:
    """A colcon build of this package: paths into it and the environment to run it in."""

    base: Path
    env: dict

    @property
    def install_base(self):
        return self.base / 'install'

    @property
    def prefix(self):
        """Return install/friwalk_socnav: the package's own install prefix, isolated layout."""
        return self.install_base / PACKAGE

    @property
    def lib_dir(self):
        """Return lib/friwalk_socnav, where `ros2 run` looks for the executables."""
        return self.prefix / 'lib' / PACKAGE

    @property
    def share_dir(self):
        return self.prefix / 'share' / PACKAGE

    @property
    def site_packages(self):
        ver = f'python{sys.version_info.major}.{sys.version_info.minor}'
        return self.prefix / 'lib' / ver / 'site-packages'

    def executable(self, name):
        return self.lib_dir / name

    def run(self, name, *args, timeout=60, **kwargs):
        """Run an installed executable to completion; return the CompletedProcess (text)."""
        kwargs.setdefault('cwd', self.base)
        kwargs.setdefault('env', self.env)
        return subprocess.run(
            [str(self.executable(name)), *map(str, args)], capture_output=True, text=True,
            timeout=timeout, check=False, **kwargs)

    def popen(self, name, *args, **kwargs):
        """Start an installed executable (e.g. a node); the caller stops and waits for it."""
        kwargs.setdefault('cwd', self.base)
        kwargs.setdefault('env', self.env)
        kwargs.setdefault('stdout', subprocess.PIPE)
        kwargs.setdefault('stderr', subprocess.PIPE)
        kwargs.setdefault('text', True)
        return subprocess.Popen([str(self.executable(name)), *map(str, args)], **kwargs)


def _find_colcon():
    """Return the colcon of this interpreter's environment (.venv), else the one on PATH."""
    here = Path(sys.executable).parent / 'colcon'
    if here.is_file() and os.access(here, os.X_OK):
        return str(here)
    return shutil.which('colcon')


def _sourced_env(setup_script, env):
    """Return the environment after sourcing ``setup_script`` in bash on top of ``env``."""
    out = subprocess.run(
        ['bash', '-c', 'source "$1" >/dev/null && env -0', 'bash', str(setup_script)],
        env=env, capture_output=True, check=True, timeout=60).stdout
    pairs = (item.split(b'=', 1) for item in out.split(b'\0') if b'=' in item)
    return {k.decode(): v.decode() for k, v in pairs}


@pytest.fixture(scope='session')
def colcon_install(tmp_path_factory):
    """Build the package with colcon into a temporary base once; return a ColconInstall."""
    colcon = _find_colcon()
    if colcon is None:
        pytest.skip('colcon is not installed (make venv installs it)')
    base = tmp_path_factory.mktemp('colcon')
    env = dict(os.environ)
    # Chain only real underlays (e.g. /opt/ros/jazzy), not .venv that `make test` puts on
    # AMENT_PREFIX_PATH for ament_index: setup.bash would complain it has no local_setup.
    for var in ('AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH'):
        kept = [p for p in env.get(var, '').split(os.pathsep)
                if p and any(Path(p, f).is_file() for f in ('local_setup.bash', 'local_setup.sh'))]
        if kept:
            env[var] = os.pathsep.join(kept)
        else:
            env.pop(var, None)
    cmd = [
        colcon, '--log-base', str(base / 'log'), 'build',
        '--base-paths', str(REPO),
        '--build-base', str(base / 'build'),
        '--install-base', str(base / 'install'),
        '--event-handlers', 'console_cohesion+',
    ]
    proc = subprocess.run(
        cmd, cwd=base, env=env, capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, (
        f'colcon build failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}')
    return ColconInstall(base=base, env=_sourced_env(base / 'install' / 'setup.bash', env))
