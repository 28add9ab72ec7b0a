"""Scenario files of the simulator mirror the core's paper scenarios; bad files are named."""
from friwalk_socnav import scenario_files
from friwalk_socnav.core.params import parameter_index
from friwalk_socnav.core.scenarios import paper_scenarios
from friwalk_socnav.param_files import load_params_yaml
import pytest


@pytest.mark.parametrize('fname, core_name', sorted(scenario_files.FILE_OF_SCENARIO.items()))
def test_scenario_file_mirrors_core(fname, core_name):
    sf = scenario_files.load(fname)
    core = paper_scenarios()[core_name]
    assert sf.scenario.robot_start == pytest.approx(core.robot_start)
    assert sf.scenario.goal == pytest.approx(core.goal)
    assert sf.scenario.duration == core.duration
    assert len(sf.scenario.humans) == len(core.humans) == len(sf.human_bodies)
    for a, b in zip(sf.scenario.humans, core.humans):
        assert a.keys() == b.keys()
        for k in a:
            assert a[k] == (pytest.approx(b[k]) if not isinstance(b[k], str) else b[k]), k
    assert (sf.scenario.second_agent is None) == (core.second_agent is None)


def test_issue_scenarios_present():
    for name in ('head_on', 'crossing', 'indecisive', 'several_humans', 'two_agents'):
        assert scenario_files.resolve(name).endswith(name + '.yaml')


def _write(tmp_path, text):
    p = tmp_path / 'bad.yaml'
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize('text, message', [
    ('robot: {start: [0, 0], goal: [1, 0]}', 'robot.start'),
    ('robot: {start: [0, 0, 0]}', "'robot' needs"),
    ('robot: {start: [0, 0, 0], goal: [1, 0]}\nhumans: [{model: walker, start: [1, 1], '
     'goal: [2, 2]}]', 'humans[0]'),
    ('robot: {start: [0, 0, 0], goal: [1, 0]}\nspeed: 3', 'unknown key'),
    ('robot: {start: [0, 0, 0], goal: [1, .nan]}', 'finite'),
    ('robot: {start: [0, 0, 0], goal: [1, 0]}\nhumans: [{body: friwalk, start: [1, 1], '
     'goal: [2, 2]}]', 'used twice'),
    ('robot: [', 'not valid YAML'),
])
def test_bad_scenario_file_named(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ValueError) as exc:
        scenario_files.load(path)
    assert message in str(exc.value) and 'bad.yaml' in str(exc.value)


def test_unknown_scenario_lists_available():
    with pytest.raises(ValueError, match='head_on'):
        scenario_files.resolve('no_such_scenario')


def test_planner_yaml_has_every_core_parameter_and_loads():
    import os
    import yaml
    path = os.path.join(os.path.dirname(__file__), '..', 'config', 'planner.yaml')
    doc = yaml.safe_load(open(path))
    values = doc['planner']['ros__parameters']
    index = parameter_index()
    missing = set(index) - set(values)
    assert not missing, (f'config/planner.yaml lacks core parameters {sorted(missing)}: '
                         'python -m friwalk_socnav.ros.planner_yaml rewrites it')
    load_params_yaml(path)   # raises on a value the core refuses


def test_parameter_file_errors_name_the_file(tmp_path):
    missing = tmp_path / 'nope.yaml'
    with pytest.raises(ValueError, match='nope.yaml'):
        load_params_yaml(missing)
    bad = tmp_path / 'bad.yaml'
    bad.write_text('planner: [unclosed\n')
    with pytest.raises(ValueError, match='bad.yaml is not valid YAML'):
        load_params_yaml(bad)
    other = tmp_path / 'other.yaml'
    other.write_text('simulator:\n  ros__parameters: {}\n')
    with pytest.raises(ValueError, match="no 'planner: ros__parameters:'"):
        load_params_yaml(other)
    wrong = tmp_path / 'wrong.yaml'
    wrong.write_text('planner:\n  ros__parameters:\n    b1: -2.0\n    rate_hz: 50.0\n')
    with pytest.raises(ValueError, match="'b1'"):
        load_params_yaml(wrong)
