"""Packaging habits of issue 27 item 6 that need no colcon: no-ROS message, bag metadata."""
import os
from pathlib import Path
import subprocess
import sys

from friwalk_socnav.bagio.recorder import BagRecorder
from friwalk_socnav.ros.entry import missing_ros
import pytest
from rosbags.rosbag2 import Reader
import yaml

REPO = Path(__file__).resolve().parent.parent

WITHOUT_ROS = """
import sys
for name in ('rclpy', 'geometry_msgs', 'rcl_interfaces'):
    sys.modules[name] = None        # as on a machine without ROS 2: the import fails
from friwalk_socnav.ros import entry
entry.{node}()
"""


@pytest.mark.parametrize('node', ['planner', 'simulator'])
def test_without_ros_a_node_says_it_needs_jazzy_in_one_line_and_exits_2(node):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run([sys.executable, '-c', WITHOUT_ROS.format(node=node)], env=env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count('\n') == 1 and 'Traceback' not in proc.stderr, proc.stderr
    assert proc.stderr.startswith(f'error: {node} needs ROS 2 Jazzy'), proc.stderr
    assert proc.stdout == ''


def test_only_a_missing_ros_module_is_taken_for_missing_ros():
    assert missing_ros(ModuleNotFoundError("No module named 'rclpy'", name='rclpy')) == 'rclpy'
    assert missing_ros(ImportError('libfoo.so', name='rclpy._rclpy_pybind11')) == 'rclpy'
    assert missing_ros(ModuleNotFoundError("No module named 'numpy'", name='numpy')) is None


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_bags_written_here_say_jazzy(tmp_path, storage):
    path = tmp_path / 'bag'
    with BagRecorder(path, storage=storage) as rec:
        rec.write('/goal_cancel', 'std_msgs/msg/Empty', b'\x00\x01\x00\x00\x00', 1000)
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())
    assert meta['rosbag2_bagfile_information']['ros_distro'] == 'jazzy'
    with Reader(path) as reader:
        assert reader.ros_distro == 'jazzy'
        assert reader.message_count == 1
    if storage == 'mcap':
        data = (path / 'bag.mcap').read_bytes()
        assert b'ros_distro: jazzy' in data and b'ros_distro: rosbags' not in data
