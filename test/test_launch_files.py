"""
The launch files (issue 27 item 2) and the simulator's parameter file.

The launch descriptions are built with the real `launch` / `launch_ros` where they are
importable (a system ROS 2); without them those tests are skipped, saying so. `make demo` and
the node tests cover running the nodes without launch.
"""
import importlib.util
from pathlib import Path

from friwalk_socnav import scenario_files
from friwalk_socnav.ros import simulator_yaml
from friwalk_socnav.ros.simulator_node import simulator_parameters, SimulatorNode
import pytest
from test_nodes_support import RosContext
import yaml

REPO = Path(__file__).resolve().parent.parent
LAUNCH = REPO / 'launch'

try:
    import launch
    if getattr(launch, '__file__', None) is None:    # only this repository's launch/ folder
        raise ImportError('no launch package on the path')
    from launch.launch_context import LaunchContext
    import launch_ros.actions
    LAUNCH_MISSING = None
except ImportError as exc:       # no system ROS 2: the pip wheels have no launch
    LAUNCH_MISSING = f'launch / launch_ros not importable ({exc}): a system ROS 2 has them'

needs_launch = pytest.mark.skipif(LAUNCH_MISSING is not None, reason=str(LAUNCH_MISSING))


def test_the_launch_files_are_there_and_setup_py_installs_them():
    names = sorted(p.name for p in LAUNCH.glob('*.launch.py'))
    assert names == ['robot.launch.py', 'sim.launch.py']
    assert "glob('launch/*.launch.py')" in (REPO / 'setup.py').read_text()
    robot = (LAUNCH / 'robot.launch.py').read_text()
    assert 'ros2 launch vrpn_mocap' in robot       # the driver to start beside the planner


def test_shipped_simulator_yaml_is_current_and_loads_as_the_defaults():
    path = REPO / 'config' / 'simulator.yaml'
    assert path.read_text() == simulator_yaml.text()
    values = yaml.safe_load(path.read_text())['simulator']['ros__parameters']
    with RosContext() as ros:
        defaults = ros.add(SimulatorNode(context=ros.context))
        loaded = ros.add(SimulatorNode(context=ros.context, cli_args=[
            '--ros-args', '--params-file', str(path)]))
        for name, value in values.items():
            assert loaded.get_parameter(name).value == value, name
            assert defaults.get_parameter(name).value == value, name
    assert set(values) == {name for name, *_ in simulator_parameters()}


def test_scenario_planner_overrides_name_the_people_and_the_second_agent():
    assert scenario_files.load('head_on').planner_overrides() == {'human_bodies': ['human1']}
    two = scenario_files.load('two_agents').planner_overrides()
    assert two == {'human_bodies': ['agent'], 'agent_bodies': ['agent'],
                   'size_from_attention': True}


def _module(name):
    spec = importlib.util.spec_from_file_location(name.replace('.', '_'), LAUNCH / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _values(module, **values):
    return {n: values.get(n, d) for n, d, _t in module.ARGUMENTS}


def _context(module, **values):
    context = LaunchContext()
    context.launch_configurations.update(_values(module, **values))
    return context


@needs_launch
@pytest.mark.parametrize('name', ['sim.launch.py', 'robot.launch.py'])
def test_launch_description_declares_every_argument(name):
    module = _module(name)
    description = module.generate_launch_description()
    assert isinstance(description, launch.LaunchDescription)
    declared = {a.name for a in description.get_launch_arguments()}
    assert declared == {n for n, _d, _t in module.ARGUMENTS}


@needs_launch
def test_sim_launch_runs_both_nodes_on_sim_time_with_the_scenario_people(tmp_path):
    module = _module('sim.launch.py')
    bag = tmp_path / 'bag'
    (sim_file, sim), (planner_file, planner) = module.node_parameters(_values(
        module, scenario='two_agents', bag=str(bag), real_time_factor='4.0'))
    assert sim_file.endswith('config/simulator.yaml') and Path(sim_file).is_file()
    assert sim['scenario'].endswith('two_agents.yaml') and sim['bag_path'] == str(bag)
    assert sim['real_time_factor'] == 4.0 and sim['exit_on_done'] is False
    assert planner_file.endswith('config/planner.yaml') and Path(planner_file).is_file()
    assert planner['use_sim_time'] is True and planner['agent_bodies'] == ['agent']
    _sim, unset = module.node_parameters(_values(module))
    assert 'bag_path' not in _sim[1] and unset[1]['human_bodies'] == ['human1']
    actions = module._nodes(_context(module))
    nodes = [a for a in actions if isinstance(a, launch_ros.actions.Node)]
    assert sorted(n.node_executable for n in nodes) == ['planner', 'simulator']
    assert any(isinstance(a, launch.actions.RegisterEventHandler) for a in actions)


@needs_launch
def test_robot_launch_takes_namespace_remaps_and_an_optional_goal():
    module = _module('robot.launch.py')
    (params_file, params), remaps = module.planner_setup(_values(module,
                                                                 cmd_vel='/base/cmd_vel'))
    assert params_file.endswith('config/planner.yaml') and Path(params_file).is_file()
    assert 'goal_x' not in params and params['use_sim_time'] is False
    assert remaps == [('cmd_vel', '/base/cmd_vel')]
    (_f, params), _r = module.planner_setup(_values(module, goal_x='2.0', goal_y='0'))
    assert params['goal_x'] == 2.0 and params['goal_y'] == 0.0
    with pytest.raises(ValueError, match='goal_x'):
        module.planner_setup(_values(module, goal_x='nan', goal_y='0'))
    (node,) = module._planner(_context(module, namespace='robot1'))
    assert node.node_executable == 'planner' and node.node_package == 'friwalk_socnav'
