"""
Simulation: the simulator (mocap and FriWalk stand-in) and the planner, on simulated time.

    ros2 launch friwalk_socnav sim.launch.py scenario:=head_on
    ros2 launch friwalk_socnav sim.launch.py scenario:=crossing real_time_factor:=4.0 \
        bag:=out/crossing exit_on_done:=true

The simulator takes config/simulator.yaml, the planner config/planner.yaml plus the people of
the scenario by name (friwalk_socnav.scenario_files: the same overrides as `make demo`).
`bag:=DIR` records the run with the package's own recorder (the simulator's bag_path: mocap
poses, /clock, the goal, cmd_vel and the planner's outputs, markers included). When the
simulator ends (exit_on_done:=true, at the goal or its time limit), so does the launch.
"""
import os

from ament_index_python.packages import get_package_share_directory
from friwalk_socnav import scenario_files
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction
from launch.actions import RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'friwalk_socnav'
ARGUMENTS = (
    ('scenario', 'head_on', 'scenario: a name from config/scenarios or a path'),
    ('real_time_factor', '1.0', 'simulated seconds per wall-clock second'),
    ('method', 'proposed', 'planner method: proposed, opinion or ovals'),
    ('bag', '', "record the run as a rosbag2 bag in this directory (must not exist; '': off)"),
    ('exit_on_done', 'false', 'end the simulator, and the launch, when the run is over'),
    ('planner_params', '', "planner parameter file ('': the package's config/planner.yaml)"),
    ('simulator_params', '', "simulator parameter file ('': config/simulator.yaml)"),
)


def node_parameters(values):
    """
    Return (simulator, planner) parameters, a file and overrides each, from argument values.

    `values`: {argument: its string value}. The scenario file names the people.
    """
    config = os.path.join(get_package_share_directory(PACKAGE), 'config')
    scenario = scenario_files.load(values['scenario'])     # ValueError: the launch says why
    simulator = {'scenario': scenario.path,
                 'real_time_factor': float(values['real_time_factor']),
                 'exit_on_done': values['exit_on_done'].lower() == 'true'}
    if values['bag']:
        simulator['bag_path'] = os.path.abspath(values['bag'])
    planner = {'use_sim_time': True, 'method': values['method'],
               **scenario.planner_overrides()}
    return ([values['simulator_params'] or os.path.join(config, 'simulator.yaml'), simulator],
            [values['planner_params'] or os.path.join(config, 'planner.yaml'), planner])


def _nodes(context):
    """Both nodes, from the arguments' values; the launch ends with the simulator."""
    values = {n: LaunchConfiguration(n).perform(context) for n, _d, _t in ARGUMENTS}
    simulator, planner = node_parameters(values)
    sim = Node(package=PACKAGE, executable='simulator', name='simulator', output='screen',
               parameters=simulator)
    return [
        sim,
        Node(package=PACKAGE, executable='planner', name='planner', output='screen',
             parameters=planner),
        RegisterEventHandler(OnProcessExit(target_action=sim, on_exit=[
            EmitEvent(event=Shutdown(reason='the simulator ended'))])),
    ]


def generate_launch_description():
    """Return the launch description: the arguments, then both nodes."""
    return LaunchDescription(
        [DeclareLaunchArgument(n, default_value=d, description=t) for n, d, t in ARGUMENTS]
        + [OpaqueFunction(function=_nodes)])
