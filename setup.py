"""
Build script of the friwalk_socnav ament_python package.

Used by colcon (``colcon build``) and by pip (``make venv`` installs it editable into .venv).
Paths are relative to this directory: both colcon and pip run it from here.
"""

from glob import glob
import os
import sys

from setuptools import find_packages
from setuptools import setup

package_name = 'friwalk_socnav'
share = os.path.join('share', package_name)


def _tree_data_files(root, dest):
    """
    Map every file under ``root`` into ``dest``, keeping sub-folders (rosbag2 bags are dirs).

    Returns an empty list when ``root`` is missing or empty, so optional data is fine.
    """
    entries = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith('.'))
        files = sorted(
            os.path.join(dirpath, f) for f in filenames if not f.startswith('.'))
        if files:
            rel = os.path.relpath(dirpath, root)
            entries.append((os.path.normpath(os.path.join(dest, rel)), files))
    return entries


COMMANDS = {
    'planner': 'friwalk_socnav.ros.entry:planner',
    'simulator': 'friwalk_socnav.ros.entry:simulator',
    'evaluate': 'friwalk_socnav.cli.evaluate:main',
    'benchmark': 'friwalk_socnav.cli.benchmark:main',
    'replay': 'friwalk_socnav.cli.replay:main',
}
# Names of the executables. colcon runs the legacy `setup.py install` / `setup.py develop`,
# which setup.cfg sends to lib/friwalk_socnav: there `ros2 run friwalk_socnav planner` wants
# the ament names. A wheel (`pip install .`, or the editable wheel of `make venv`) puts them
# on PATH, where `planner` or `replay` could be anybody's: there they carry the package
# prefix (friwalk-planner, friwalk-replay, ...). setuptools' PEP 517 backend runs this file
# with one of these commands when pip builds a wheel or its metadata.
WHEEL_COMMANDS = ('bdist_wheel', 'editable_wheel', 'dist_info')
SCRIPT_PREFIX = 'friwalk-' if any(c in sys.argv[1:] for c in WHEEL_COMMANDS) else ''

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        (share, ['package.xml', 'LICENSE']),
        # parameter files, the RViz config and the Foxglove layout
        (os.path.join(share, 'config'), sorted(
            glob('config/*.yaml') + glob('config/*.rviz') + glob('config/*.json'))),
        (os.path.join(share, 'config', 'scenarios'), sorted(glob('config/scenarios/*.yaml'))),
        (os.path.join(share, 'launch'), sorted(glob('launch/*.launch.py'))),
    ] + _tree_data_files('bags', os.path.join(share, 'bags')),
    # what `pip install .` needs at run time (rclpy and the messages come from ROS 2 itself;
    # package.xml names the same dependencies by their rosdep keys where they have one)
    install_requires=['setuptools', 'numpy', 'numba', 'PyYAML', 'matplotlib', 'mcap', 'rosbags'],
    zip_safe=False,     # numba reads the kernels' source files (core/jit.py)
    maintainer='FriWalk socnav maintainers',
    maintainer_email='friwalk-socnav@example.com',
    description='Socially-aware opinion-based navigation with oval limit cycles for FriWalk.',
    license='MIT',
    # --- optional extras -------------------------------------------------------------------
    # The navground plugin (friwalk_socnav/navground_plugin) needs navground; nothing else does.
    extras_require={'navground': ['navground==0.7.0']},
    entry_points={
        'console_scripts': [f'{SCRIPT_PREFIX}{name} = {target}'
                            for name, target in COMMANDS.items()],
        # --- navground plugin entry points ----------------------------------------------------
        # navground.core.load_plugins() imports this module, which registers the behaviours
        # friwalk_proposed, friwalk_opinion and friwalk_ovals.
        'navground_behaviors': ['friwalk = friwalk_socnav.navground_plugin'],
    },
)
