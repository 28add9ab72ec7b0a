"""
ROS parameter habits of both nodes (issue 27, item 3), without ros2cli.

A dump of the parameters (what `ros2 param dump` writes: every declared parameter, rclpy's
own included, empty lists as `[]`) loads back unchanged; read-only descriptors are what
`set` refuses; `--help` shows the descriptors' ranges; an argument that is not ROS's and not
-h/--help is one `error:` line and exit 2.
"""
import math
import os
from pathlib import Path
import subprocess

from friwalk_socnav.cli.demo import node_command
from friwalk_socnav.core.params import parameter_index
from friwalk_socnav.loop.params import field_bounds, node_field_index, NodeParams
from friwalk_socnav.ros.common import check_command_line, parameter_help, user_arguments
from friwalk_socnav.ros.planner_node import PlannerNode
from friwalk_socnav.ros.simulator_node import SimulatorNode
import pytest
from rclpy.parameter import Parameter
from test_nodes_support import new_domain, RosContext
import yaml

REPO_CONFIG = Path(__file__).resolve().parent.parent / 'config'


def _dump(node):
    """Return the node's parameters as `ros2 param dump` writes them: {name: value}, all."""
    return {name: node.get_parameter(name).value for name in sorted(node._parameters)}


def _write_dump(path, node_name, values):
    path.write_text(yaml.safe_dump({node_name: {'ros__parameters': values}}))
    return str(path)


def _same(a, b):
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a)
                      and math.isnan(b))


def test_a_planner_dump_loads_back_unchanged(tmp_path):
    """From the shipped file: the dump has rclpy's parameters and empty lists; it loads."""
    with RosContext() as ros:
        first = ros.add(PlannerNode(context=ros.context, cli_args=[
            '--ros-args', '--params-file', str(REPO_CONFIG / 'planner.yaml')]))
        dump = _dump(first)
        assert dump['start_type_description_service'] is True
        assert dump['use_sim_time'] is False
        assert dump['human_bodies'] == [] and dump['human_topics'] == []
        path = _write_dump(tmp_path / 'dump.yaml', 'planner', dump)
        assert 'human_bodies: []' in open(path).read()
        again = ros.add(PlannerNode(context=ros.context,
                                    cli_args=['--ros-args', '--params-file', path]))
        reloaded = _dump(again)
    assert sorted(reloaded) == sorted(dump)
    assert [n for n in dump if not _same(dump[n], reloaded[n])] == []


def test_empty_lists_load_from_a_file_and_a_non_empty_one_still_wins(tmp_path):
    path = _write_dump(tmp_path / 'p.yaml', 'planner', {
        'human_bodies': [], 'human_topics': [], 'agent_bodies': [],
        'ignore_bodies': ['prop'], 'start_type_description_service': True})
    with RosContext() as ros:
        node = ros.add(PlannerNode(context=ros.context, cli_args=[
            '--ros-args', '--params-file', path, '-p', 'human_bodies:=[alice]']))
        assert node.node_params.human_bodies == ('alice',)
        assert node.node_params.ignore_bodies == ('prop',)
        assert node.get_parameter('human_topics').value == []


def test_an_empty_list_for_a_parameter_that_is_not_a_list_is_refused_by_name(tmp_path):
    path = _write_dump(tmp_path / 'p.yaml', 'planner', {'stop_distance': []})
    with RosContext() as ros:
        with pytest.raises(ValueError, match="'stop_distance'"):
            PlannerNode(context=ros.context, cli_args=['--ros-args', '--params-file', path])


def test_a_simulator_dump_loads_back_unchanged(tmp_path):
    with RosContext() as ros:
        first = ros.add(SimulatorNode(context=ros.context, cli_args=[
            '--ros-args', '-p', 'wait_for_planner:=false']))
        dump = _dump(first)
        assert dump['lost_tracking'] == [] and 'start_type_description_service' in dump
        path = _write_dump(tmp_path / 'dump.yaml', 'simulator', dump)
        again = ros.add(SimulatorNode(context=ros.context,
                                      cli_args=['--ros-args', '--params-file', path]))
        reloaded = _dump(again)
    assert [n for n in dump if not _same(dump[n], reloaded[n])] == []


def _refused_as_read_only(node, name):
    """Set `name` to its own value: only a read-only parameter refuses that."""
    p = node.get_parameter(name)
    res = node.set_parameters([Parameter(name, p.type_, p.value)])[0]
    return not res.successful and 'read-only' in res.reason


def _simulator(ctx):
    return SimulatorNode(context=ctx, cli_args=['--ros-args', '-p', 'wait_for_planner:=false'])


@pytest.mark.parametrize('make', [lambda ctx: PlannerNode(context=ctx), _simulator],
                         ids=['planner', 'simulator'])
def test_read_only_descriptors_are_what_set_refuses(make):
    with RosContext() as ros:
        node = ros.add(make(ros.context))
        names = sorted(node._parameters)
        marked = {n for n in names if node.describe_parameter(n).read_only}
        refused = {n for n in names if _refused_as_read_only(node, n)}
    assert marked == refused
    if isinstance(node, PlannerNode):
        assert set(NodeParams.READ_ONLY) <= marked
        assert {'human_bodies', 'human_topics', 'ignore_bodies', 'agent_bodies'} <= marked
        assert 'stop_distance' not in marked and 'v_max' not in marked
    else:
        assert 'lost_tracking' in marked and 'scenario' in marked


def test_help_shows_the_ranges_of_the_descriptors():
    """Every range in `planner --help` is the descriptor's: v_max up to its physical cap."""
    with RosContext() as ros:
        node = ros.add(PlannerNode(context=ros.context))
        lines = {line.split(' = ')[0].strip(): line
                 for line in parameter_help(NodeParams, with_core=True).splitlines()
                 if ' = ' in line}
        fields = {**node_field_index(), **{n: f for n, (_g, f) in parameter_index().items()}}
        checked = 0
        for name, f in fields.items():
            d = node.describe_parameter(name)
            ranges = list(d.floating_point_range) + list(d.integer_range)
            assert (field_bounds(f) is not None) == bool(ranges), name
            if ranges:
                low, high = ranges[0].from_value, ranges[0].to_value
                if d.integer_range:     # an integer range stands for infinity by 2**62
                    low = -math.inf if low <= -2 ** 62 else low
                    high = math.inf if high >= 2 ** 62 else high
                assert f' in [{low:g}, {high:g}]' in lines[name] or \
                    f' in ({low:g}, {high:g}]' in lines[name] or \
                    f' in [{low:g}, {high:g})' in lines[name] or \
                    f' in ({low:g}, {high:g})' in lines[name], (name, lines[name], low, high)
                checked += 1
    assert checked > 20
    assert ' in (0, 1] [m/s]' in lines['v_max']


def test_simulator_help_shows_its_ranges():
    lines = SimulatorNode.help_lines()
    assert any(line.startswith('  v_max = ') and ' in [0, 1]' in line for line in lines)
    assert any(line.startswith('  mocap_qos = ') and '{sensor_data|reliable}' in line
               for line in lines)


@pytest.mark.parametrize('argv, user', [
    (['planner'], []),
    (['planner', '--ros-args', '--params-file', 'F', '-p', 'a:=1'], []),
    (['planner', '--params-file', 'F'], ['--params-file', 'F']),
    (['planner', '--ros-args', '-p', 'a:=1', '--', '--bogus'], ['--bogus']),
    (['planner', '-h', '--ros-args', '-r', '__node:=x'], ['-h']),
])
def test_user_arguments_are_those_outside_ros_args(argv, user):
    assert user_arguments(argv) == user


@pytest.mark.parametrize('argv', [['planner', '--params-file', 'F'], ['planner', '--bogus'],
                                  ['planner', 'extra', '--ros-args', '-p', 'a:=1']])
def test_a_stray_argument_is_one_error_line_and_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as exit_:
        check_command_line(argv, 'planner', 'HELP')
    out, err = capsys.readouterr()
    assert exit_.value.code == 2 and out == ''
    assert err.count('\n') == 1 and err.startswith('error: planner: unrecognized argument')
    if '--params-file' in argv:
        assert 'planner --ros-args --params-file FILE' in err


def test_help_exits_0_and_ros_arguments_pass(capsys):
    with pytest.raises(SystemExit) as exit_:
        check_command_line(['planner', '--help'], 'planner', 'HELP TEXT')
    assert exit_.value.code == 0 and capsys.readouterr().out == 'HELP TEXT\n'
    check_command_line(['planner', '--ros-args', '--params-file', 'F'], 'planner', 'HELP')


@pytest.mark.parametrize('name, args, expect', [
    ('planner', ['--params-file', str(REPO_CONFIG / 'planner.yaml')],
     'error: planner: unrecognized argument(s) --params-file'),
    ('simulator', ['--bogus'], 'error: simulator: unrecognized argument(s) --bogus'),
    ('planner', ['--ros-args', '--bogus'], 'error: unknown ROS argument(s)'),
])
def test_the_executables_refuse_stray_arguments_before_starting(name, args, expect):
    env = dict(os.environ, ROS_DOMAIN_ID=str(new_domain()))
    proc = subprocess.run(node_command(name) + args, capture_output=True, text=True,
                          timeout=30, env=env)
    assert proc.returncode == 2, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith('error:')]
    assert errors and errors[0].startswith(expect), proc.stderr
    assert len(errors) == 1 and 'Traceback' not in proc.stderr
    assert proc.stdout == ''


def test_a_global_node_remap_leaves_one_planner_node():
    """ros2 launch renames the process's nodes (`-r __node:=planner`): not the hidden one."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(args=['planner', '--ros-args', '-r', '__node:=walker', '-r', '__ns:=/robot1'],
               context=context, domain_id=new_domain())
    try:
        node = PlannerNode(context=context)
        names = (node.get_fully_qualified_name(), node.intake_node.get_fully_qualified_name())
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    assert names == ('/robot1/walker', '/robot1/_walker_humans')
