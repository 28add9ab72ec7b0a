"""package.xml is valid for catkin_pkg (hence colcon and rosdep) and agrees with setup.py."""

from pathlib import Path
import re
import subprocess
import sys

from catkin_pkg.package import parse_package
import pytest

REPO = Path(__file__).resolve().parent.parent

EXEC_DEPENDS = {
    'rclpy', 'geometry_msgs', 'std_msgs', 'visualization_msgs', 'diagnostic_msgs',
    'rosgraph_msgs', 'rcl_interfaces', 'builtin_interfaces', 'python3-numpy', 'python3-numba',
    'python3-yaml',
    'python3-matplotlib', 'ament_index_python', 'python3-rosbags-pip',
}
TEST_DEPENDS = {'ament_flake8', 'ament_pep257', 'python3-pytest', 'python3-hypothesis'}
PIP_ONLY = {'mcap'}
"""Runtime dependencies without a rosdep key: setup.py's install_requires carries them."""
ROSDEP_KEY = {'numpy': 'python3-numpy', 'numba': 'python3-numba', 'PyYAML': 'python3-yaml',
              'matplotlib': 'python3-matplotlib', 'rosbags': 'python3-rosbags-pip'}


@pytest.fixture(scope='module')
def package():
    pkg = parse_package(str(REPO / 'package.xml'))  # raises InvalidPackage if malformed
    pkg.validate()
    return pkg


@pytest.fixture(scope='module')
def setup_py_metadata():
    fields = ['name', 'version', 'license', 'maintainer', 'maintainer-email']
    proc = subprocess.run(
        [sys.executable, 'setup.py'] + [f'--{f}' for f in fields],
        cwd=REPO, capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()[-len(fields):]
    return dict(zip(fields, lines))


def _normalized(name):
    return re.sub(r'[-_.]+', '-', name).lower()


def test_format_and_build_type(package):
    assert package.package_format == 3
    assert package.get_build_type() == 'ament_python'


def test_maintainer_and_license(package):
    assert package.maintainers, 'no maintainer'
    for maintainer in package.maintainers:
        assert re.fullmatch(r'[^@\s]+@[^@\s]+\.[a-z]+', maintainer.email or ''), maintainer
    assert package.licenses == ['MIT']


def test_license_file_is_the_license_package_xml_names(package):
    license_file = package.licenses[0].file
    assert license_file == 'LICENSE'
    text = (REPO / license_file).read_text()
    assert text.startswith('MIT License\n') and 'Permission is hereby granted' in text


def test_urls(package):
    kinds = {u.type: u.url for u in package.urls}
    assert set(kinds) == {'website', 'repository', 'bugtracker'}
    assert all(u.startswith('https://') for u in kinds.values())


def test_exec_depends(package):
    names = {d.name for d in package.exec_depends}
    assert EXEC_DEPENDS <= names, f'missing: {sorted(EXEC_DEPENDS - names)}'


def test_test_depends(package):
    names = {d.name for d in package.test_depends}
    assert TEST_DEPENDS <= names, f'missing: {sorted(TEST_DEPENDS - names)}'


def test_no_duplicate_depends(package):
    for kind in ('build_depends', 'exec_depends', 'test_depends', 'build_export_depends'):
        names = [d.name for d in getattr(package, kind)]
        assert len(names) == len(set(names)), f'duplicate {kind}: {names}'


def test_matches_setup_py(package, setup_py_metadata):
    assert _normalized(setup_py_metadata['name']) == _normalized(package.name)
    assert setup_py_metadata['version'] == package.version
    assert setup_py_metadata['license'] == package.licenses[0]
    assert setup_py_metadata['maintainer'] == package.maintainers[0].name
    assert setup_py_metadata['maintainer-email'] == package.maintainers[0].email


def test_resource_marker(package):
    assert (REPO / 'resource' / package.name).is_file()


def _install_requires():
    text = (REPO / 'setup.py').read_text()
    block = re.search(r'install_requires=\[(.*?)\]', text, re.S).group(1)
    return {re.split(r'[<>=!~ ;]', r)[0] for r in re.findall(r"'([^']+)'", block)}


def test_every_runtime_import_is_declared(package):
    """Each third-party package the code imports at run time: rosdep key and/or pip."""
    requires = _install_requires()
    names = {d.name for d in package.exec_depends}
    for pip_name, key in ROSDEP_KEY.items():
        assert pip_name in requires and key in names, pip_name
    assert PIP_ONLY <= requires
    assert 'mcap' in (REPO / 'package.xml').read_text()      # the comment saying why
