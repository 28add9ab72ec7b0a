"""
Build script of the friwalk_socnav ament_python package.

Used by colcon (``colcon build``) and by pip (``make venv`` installs it editable into .venv).
Paths are relative to this directory: both colcon and pip run it from here.
"""

from glob import glob
import os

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


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        (share, ['package.xml']),
        (os.path.join(share, 'config'), sorted(glob('config/*.yaml'))),
        (os.path.join(share, 'config', 'scenarios'), sorted(glob('config/scenarios/*.yaml'))),
    ] + _tree_data_files('bags', os.path.join(share, 'bags')),
    # what `pip install .` needs at run time (rclpy and the messages come from ROS 2 itself;
    # package.xml names the same dependencies by their rosdep keys where they have one)
    install_requires=['setuptools', 'numpy', 'PyYAML', 'matplotlib', 'mcap', 'rosbags'],
    zip_safe=True,
    maintainer='FriWalk socnav maintainers',
    maintainer_email='friwalk-socnav@example.com',
    description='Socially-aware opinion-based navigation with oval limit cycles for FriWalk.',
    license='MIT',
    # --- optional extras -------------------------------------------------------------------
    # The navground plugin (friwalk_socnav/navground_plugin) needs navground; nothing else does.
    extras_require={'navground': ['navground==0.7.0']},
    entry_points={
        'console_scripts': [
            'planner = friwalk_socnav.ros.planner_node:main',
            'simulator = friwalk_socnav.ros.simulator_node:main',
            'evaluate = friwalk_socnav.cli.evaluate:main',
            'benchmark = friwalk_socnav.cli.benchmark:main',
            'replay = friwalk_socnav.cli.replay:main',
        ],
        # --- navground plugin entry points ----------------------------------------------------
        # navground.core.load_plugins() imports this module, which registers the behaviours
        # friwalk_proposed, friwalk_opinion and friwalk_ovals.
        'navground_behaviors': ['friwalk = friwalk_socnav.navground_plugin'],
    },
)
