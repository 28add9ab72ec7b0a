"""
On the robot: the planner with config/planner.yaml, beside the mocap driver.

Start the mocap driver first (vrpn_mocap; its bodies appear as /vrpn_mocap/<body>/pose in
frame `world`), then this:

    ros2 launch vrpn_mocap client.launch.yaml server:=<motive-host> port:=3883
    ros2 launch friwalk_socnav robot.launch.py goal_x:=2.0 goal_y:=0.0

The goal can also come later on `goal_pose` (RViz or Foxglove, frames `world` or `map`).
Arguments: a namespace for the node and its relative topics, remaps of the command and goal
topics to what the base and the operator's tools use, another parameter file, the mocap
prefix and body of the walker. `ros2 launch friwalk_socnav robot.launch.py --show-args`
lists them.
"""
import math
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'friwalk_socnav'
ARGUMENTS = (
    ('namespace', '', "namespace of the planner and its relative topics ('': none)"),
    ('params_file', '', "planner parameter file ('': the package's config/planner.yaml)"),
    ('goal_x', '', "goal x in the mocap frame [m] ('': wait for goal_pose)"),
    ('goal_y', '', "goal y in the mocap frame [m] ('': wait for goal_pose)"),
    ('cmd_vel', 'cmd_vel', 'topic of the command to the base (TwistStamped)'),
    ('steering_angle', 'steering_angle', 'topic of the front steering angle (Float64, rad)'),
    ('goal_pose', 'goal_pose', 'topic of the goal (PoseStamped)'),
    ('goal_cancel', 'goal_cancel', 'topic that cancels the goal (Empty)'),
    ('mocap_prefix', '/vrpn_mocap', 'prefix of the mocap pose topics'),
    ('robot_body', 'friwalk', 'mocap body name of the walker'),
    ('use_sim_time', 'false', 'run on /clock (a bag or a simulator)'),
)


def planner_setup(values):
    """
    Return (parameters, remappings) of the planner from argument values ({name: string}).

    Parameters: the parameter file, then the overrides (the goal only when given).
    """
    params = {'mocap_prefix': values['mocap_prefix'], 'robot_body': values['robot_body'],
              'use_sim_time': values['use_sim_time'].lower() == 'true'}
    for name in ('goal_x', 'goal_y'):
        if values[name]:
            value = float(values[name])
            if not math.isfinite(value):
                raise ValueError(f'launch argument {name}:={values[name]} is not a finite '
                                 'number')
            params[name] = value
    default = os.path.join(get_package_share_directory(PACKAGE), 'config', 'planner.yaml')
    remaps = [(topic, values[topic]) for topic in
              ('cmd_vel', 'steering_angle', 'goal_pose', 'goal_cancel') if values[topic] != topic]
    return [values['params_file'] or default, params], remaps


def _planner(context):
    """The planner node, from the arguments' values."""
    values = {n: LaunchConfiguration(n).perform(context) for n, _d, _t in ARGUMENTS}
    parameters, remaps = planner_setup(values)
    return [Node(package=PACKAGE, executable='planner', name='planner',
                 namespace=values['namespace'], output='screen',
                 parameters=parameters, remappings=remaps)]


def generate_launch_description():
    """Return the launch description: the arguments, then the planner."""
    return LaunchDescription(
        [DeclareLaunchArgument(n, default_value=d, description=t) for n, d, t in ARGUMENTS]
        + [OpaqueFunction(function=_planner)])
