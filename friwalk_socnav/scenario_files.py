"""
Scenario files (config/scenarios/*.yaml) <-> core Scenario, with mocap body names.

File I/O at the edge, shared by the simulator node and the CLIs. A file reads::

    name: head_on
    description: ...
    duration: 30.0                      # time limit [s]
    robot: {body: friwalk, start: [-2.5, 0.0, 0.0], goal: [2.0, 0.0]}   # m, m, rad
    humans:                             # core human models (core.humans.make_human)
      - {body: human1, model: unaware, start: [3.0, 0.0], goal: [-4.0, 0.0], speed: 0.6}
    second_agent: {body: agent, start: [2.5, 0.05, 3.14159], goal: [-2.5, 0.05]}  # optional

A body may carry ``lost_tracking: [t_start, t_end]`` [s]: the mocap publishes nothing for it
in that window. Errors are ValueError naming the file and the key.
"""
from dataclasses import dataclass, field
import math
import os

import yaml

from .core.humans import make_human
from .core.scenarios import paper_scenarios
from .core.simulation import Scenario
from .param_files import read_yaml

FILE_OF_SCENARIO = {
    'head_on': 'head_on',
    'head_on_drift_right': 'head_on_drift_right',
    'head_on_drift_left': 'head_on_drift_left',
    'head_on_cooperative': 'head_on_cooperative',
    'crossing': 'crossing',
    'indecisive': 'indecisive',
    'several_humans': 'several_humans',
    'two_agents': 'two_agents',
}
"""config/scenarios/<file>.yaml -> name of the core paper scenario it mirrors."""

_ROBOT_KEYS = {'body', 'start', 'goal', 'lost_tracking'}
_AGENT_KEYS = {'body', 'start', 'goal', 'lost_tracking'}


@dataclass
class ScenarioFile:
    """
    A parsed scenario file: the core Scenario plus what the mocap stand-in needs.

    robot_body / human_bodies / agent_body: mocap body names (topics
    /vrpn_mocap/<body>/pose); lost_tracking: {body: (t_start, t_end)} [s].
    """

    scenario: Scenario
    robot_body: str = 'friwalk'
    human_bodies: list = field(default_factory=list)
    agent_body: str = None
    lost_tracking: dict = field(default_factory=dict)
    path: str = ''

    def planner_overrides(self):
        """
        Planner parameters this scenario needs beside planner.yaml: {name: value}.

        Its people by name (tracked from the first pose, not after discovery's next look) and,
        in the two-agent scenario, the second walker as an agent sharing its opinion, with
        the oval sized by attention (the paper's Fig. 5). `make demo` and sim.launch.py use it.
        """
        bodies = self.human_bodies + ([self.agent_body] if self.agent_body else [])
        out = {'human_bodies': list(bodies)} if bodies else {}
        if self.agent_body:
            out.update(agent_bodies=[self.agent_body], size_from_attention=True)
        return out


def scenario_dir():
    """Return the config/scenarios folder: the source tree's, else the installed one."""
    here = os.path.dirname(os.path.abspath(__file__))
    source = os.path.join(os.path.dirname(here), 'config', 'scenarios')
    if os.path.isdir(source):
        return source
    try:
        from ament_index_python.packages import get_package_share_directory
        return os.path.join(get_package_share_directory('friwalk_socnav'), 'config',
                            'scenarios')
    except Exception:  # noqa: B902 - no ament index: fall back to the source tree path
        return source


def resolve(name_or_path):
    """
    Return the path of a scenario.

    An existing path, or a file name (with or without .yaml) from scenario_dir().
    Raises ValueError listing the available names.
    """
    if os.path.isfile(name_or_path):
        return name_or_path
    folder = scenario_dir()
    base = name_or_path if name_or_path.endswith('.yaml') else name_or_path + '.yaml'
    path = os.path.join(folder, base)
    if os.path.isfile(path):
        return path
    names = sorted(f[:-5] for f in os.listdir(folder) if f.endswith('.yaml')) \
        if os.path.isdir(folder) else []
    raise ValueError(f"scenario '{name_or_path}' not found (a path, or one of "
                     f"{', '.join(names) or 'none'} in {folder})")


def _numbers(value, n, where):
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ValueError(f'{where} must be a list of {n} numbers, not {value!r}')
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f'{where} must be a list of {n} finite numbers, not {value!r}')
        out.append(float(v))
    return tuple(out)


def _window(value, where):
    t0, t1 = _numbers(value, 2, where)
    if t1 < t0:
        raise ValueError(f'{where} must be [t_start, t_end] with t_end >= t_start')
    return t0, t1


def parse(doc, path='<scenario>'):
    """Parse a loaded YAML document into a ScenarioFile; ValueError names `path` and key."""
    if not isinstance(doc, dict):
        raise ValueError(f'{path}: a scenario file is a mapping (name, robot, humans, ...)')
    unknown = set(doc) - {'name', 'description', 'duration', 'robot', 'humans', 'second_agent'}
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}")
    robot = doc.get('robot')
    if not isinstance(robot, dict) or 'start' not in robot or 'goal' not in robot:
        raise ValueError(f"{path}: 'robot' needs 'start: [x, y, yaw]' and 'goal: [x, y]'")
    bad = set(robot) - _ROBOT_KEYS
    if bad:
        raise ValueError(f"{path}: robot: unknown key(s) {', '.join(sorted(bad))}")
    start = _numbers(robot['start'], 3, f'{path}: robot.start')
    goal = _numbers(robot['goal'], 2, f'{path}: robot.goal')
    duration = doc.get('duration', 30.0)
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or duration <= 0:
        raise ValueError(f'{path}: duration must be a positive number of seconds')
    lost = {}
    robot_body = str(robot.get('body', 'friwalk'))
    if 'lost_tracking' in robot:
        lost[robot_body] = _window(robot['lost_tracking'], f'{path}: robot.lost_tracking')
    humans, bodies = [], []
    raw = doc.get('humans') or []
    if not isinstance(raw, list):
        raise ValueError(f"{path}: 'humans' must be a list")
    for k, h in enumerate(raw):
        where = f'{path}: humans[{k}]'
        if not isinstance(h, dict):
            raise ValueError(f'{where} must be a mapping')
        h = dict(h)
        body = str(h.pop('body', f'human{k + 1}'))
        if body in bodies or body == robot_body:
            raise ValueError(f"{where}: body '{body}' is used twice")
        if 'lost_tracking' in h:
            lost[body] = _window(h.pop('lost_tracking'), f'{where}.lost_tracking')
        try:
            make_human(h)
        except (ValueError, TypeError) as exc:
            raise ValueError(f'{where}: {exc}') from None
        humans.append(h)
        bodies.append(body)
    agent, agent_body = None, None
    if doc.get('second_agent') is not None:
        a = doc['second_agent']
        if not isinstance(a, dict) or 'start' not in a or 'goal' not in a:
            raise ValueError(f"{path}: 'second_agent' needs 'start' and 'goal'")
        bad = set(a) - _AGENT_KEYS
        if bad:
            raise ValueError(f"{path}: second_agent: unknown key(s) {', '.join(sorted(bad))}")
        agent_body = str(a.get('body', 'agent'))
        agent = {'start': _numbers(a['start'], 3, f'{path}: second_agent.start'),
                 'goal': _numbers(a['goal'], 2, f'{path}: second_agent.goal')}
        if 'lost_tracking' in a:
            lost[agent_body] = _window(a['lost_tracking'], f'{path}: second_agent.lost_tracking')
    name = str(doc.get('name', os.path.splitext(os.path.basename(path))[0]))
    sc = Scenario(name, start, goal, humans, float(duration), agent,
                  str(doc.get('description', '')))
    return ScenarioFile(sc, robot_body, bodies, agent_body, lost, path)


def load(name_or_path):
    """Read and parse a scenario file (see `resolve` for the name)."""
    path = resolve(name_or_path)
    return parse(read_yaml(path, 'scenario file'), path)


def to_document(scenario, robot_body='friwalk', agent_body='agent'):
    """Plain dict (YAML-ready) of a core Scenario; humans get bodies human1, human2, ..."""
    def plain(v):
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
    doc = {'name': scenario.name, 'description': scenario.description,
           'duration': float(scenario.duration),
           'robot': {'body': robot_body, 'start': plain(scenario.robot_start),
                     'goal': plain(scenario.goal)},
           'humans': [dict({'body': f'human{k + 1}'},
                           **{key: plain(val) for key, val in h.items()})
                      for k, h in enumerate(scenario.humans)]}
    if scenario.second_agent is not None:
        doc['second_agent'] = {'body': agent_body,
                               'start': plain(scenario.second_agent['start']),
                               'goal': plain(scenario.second_agent['goal'])}
    return doc


def write_paper_files(folder=None):
    """(Re)write config/scenarios/*.yaml from core.scenarios.paper_scenarios()."""
    folder = folder or scenario_dir()
    os.makedirs(folder, exist_ok=True)
    scenarios = paper_scenarios()
    written = []
    for fname, core_name in FILE_OF_SCENARIO.items():
        doc = to_document(scenarios[core_name])
        doc['name'] = fname
        path = os.path.join(folder, fname + '.yaml')
        with open(path, 'w', encoding='utf-8') as fh:
            fh.write(f'# Mirrors core.scenarios.paper_scenarios()[{core_name!r}]; regenerate '
                     'with\n# python -m friwalk_socnav.scenario_files\n')
            yaml.safe_dump(doc, fh, sort_keys=False, default_flow_style=None, width=99)
        written.append(path)
    return written


if __name__ == '__main__':
    for p in write_paper_files():
        print(p)
