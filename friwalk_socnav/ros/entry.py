"""
Console entry points of the two nodes, `planner` and `simulator`: they need ROS 2 Jazzy.

A node module imports rclpy and the message packages at its top; without ROS 2 that is a
ModuleNotFoundError traceback. These entry points import the node module themselves and, when
what is missing is ROS 2, say so in one `error:` line and exit 2. Any other import error
is a bug and propagates.
"""
import importlib
import sys

ROS_MODULES = frozenset((
    'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'geometry_msgs', 'std_msgs',
    'visualization_msgs', 'diagnostic_msgs', 'rosgraph_msgs', 'rpyutils', 'rosidl_runtime_py',
    'ament_index_python'))
"""Top-level modules that come with ROS 2 (a system install or the ROS wheels of make venv)."""


def missing_ros(exc):
    """Return the ROS 2 module an ImportError is about, or None when it is about another."""
    top = (getattr(exc, 'name', None) or '').split('.')[0]
    return top if top in ROS_MODULES else None


def run_node(prog, module):
    """Import `module` and call its main(); exit 2 with one line when ROS 2 is missing."""
    try:
        node = importlib.import_module(module)     # here, not at the top: to catch it
    except ImportError as exc:
        missing = missing_ros(exc)
        if missing is None:
            raise
        print(f"error: {prog} needs ROS 2 Jazzy ('{missing}' cannot be imported: {exc}); "
              'source /opt/ros/jazzy/setup.bash, or use the .venv that `make venv` builds',
              file=sys.stderr)
        sys.exit(2)
    node.main()


def planner():
    """Entry point of the `planner` executable."""
    run_node('planner', 'friwalk_socnav.ros.planner_node')


def simulator():
    """Entry point of the `simulator` executable."""
    run_node('simulator', 'friwalk_socnav.ros.simulator_node')
