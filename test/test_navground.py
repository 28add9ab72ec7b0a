"""
The navground plugin, the navground peers in our loop, and `evaluate peers`.

navground is an optional extra: these tests skip where it is not importable (requirements.txt
installs it, so CI runs them). Gains of the core are tuned elsewhere: nothing here hard-codes
a core number; expected values come from the core itself.
"""
from dataclasses import fields
import importlib.metadata
import io
import json
import math
import os
import subprocess
import sys
import textwrap

from friwalk_socnav.core.controller import make_controller
from friwalk_socnav.core.params import parameter_index, ParameterError, Params
from friwalk_socnav.core.scenarios import paper_scenarios, random_scenarios
from friwalk_socnav.core.simulation import simulate, with_method
from friwalk_socnav.core.types import BodyState
import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OURS = ('opinion', 'ovals', 'proposed')
PEERS = ('orca', 'hl', 'hrvo', 'social_force')
FRIWALK_BEHAVIORS = {'friwalk_proposed': 'proposed', 'friwalk_opinion': 'opinion',
                     'friwalk_ovals': 'ovals'}


def _navground():
    return pytest.importorskip('navground.core', reason='navground (optional extra) missing')


# The core's controller= keyword (no navground needed) ----------------------------------------

def test_simulate_with_a_controller_object_is_the_same_closed_loop():
    params = Params()
    scenario = paper_scenarios()['head_on_drift_right']
    ref = simulate(scenario, params)
    ctrl = make_controller(params)
    ctrl.step(BodyState(0.0, 5.0, 1.0), [BodyState(0.5, 5.0, 3.0)], (9.0, 9.0), 0.02)
    run = simulate(scenario, Params(), controller=ctrl)   # reset first, so the stale step is gone
    assert run.method == ref.method
    np.testing.assert_array_equal(run.robot, ref.robot)
    np.testing.assert_array_equal(run.humans, ref.humans)
    assert run.metrics == ref.metrics


# The plugin through navground's own mechanism (a fresh interpreter) ---------------------------

PLUGIN_SCRIPT = textwrap.dedent('''
    import json, sys
    import numpy as np
    import navground.core as nav
    import navground.sim as sim
    before = sorted(nav.Behavior.types)
    nav.load_plugins()
    after = sorted(nav.Behavior.types)
    yaml = """
    steps: 700
    time_step: 0.1
    record_pose: true
    record_task_events: true
    scenario:
      type: Cross
      side: 8
      tolerance: 0.3
      agent_margin: 0.3
      groups:
        - number: 2
          radius: 0.3
          control_period: 0.1
          kinematics: {type: Ahead, max_speed: 0.5, max_angular_speed: 1.0}
          behavior: {type: BEHAVIOR, optimal_speed: 0.5, horizon: 5.0}
          state_estimation: {type: Bounded, range: 5.0}
        - number: 2
          radius: 0.3
          control_period: 0.1
          kinematics: {type: Ahead, max_speed: 0.5, max_angular_speed: 1.0}
          behavior: {type: ORCA, optimal_speed: 0.5, horizon: 5.0}
          state_estimation: {type: Bounded, range: 5.0}
    """
    out = {'before': before, 'after': after, 'runs': {}}
    for name in sys.argv[1:]:
        exp = sim.load_experiment(yaml.replace('BEHAVIOR', name))
        exp.run()
        run = exp.runs[0]
        agents = []
        for k, agent in enumerate(run.world.agents):
            first = [float(v) for v in agent.task.waypoints[0]]
            d = np.hypot(run.poses[:, k, 0] - first[0], run.poses[:, k, 1] - first[1])
            agents.append({'behavior': agent.behavior.type, 'waypoint': first,
                           'start_distance': float(d[0]), 'closest': float(d.min()),
                           'events': int(len(run.task_events[agent._uid]))})
        out['runs'][name] = agents
    print(json.dumps(out))
''')


def _run_plugin_script(*behaviors):
    proc = subprocess.run([sys.executable, '-c', PLUGIN_SCRIPT, *behaviors],
                          capture_output=True, text=True, timeout=120, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _installed_entry_point():
    """Return the 'navground_behaviors' entry points; skip if the package is not installed."""
    try:
        dist = importlib.metadata.distribution('friwalk_socnav')
    except importlib.metadata.PackageNotFoundError:
        pytest.skip('friwalk_socnav is not installed (make venv installs it editable)')
    eps = [ep for ep in dist.entry_points if ep.group == 'navground_behaviors']
    assert eps, 'the installed friwalk_socnav declares no navground_behaviors entry point'
    return eps


def test_plugin_loads_and_drives_agents_to_their_goals_in_a_cross_scenario():
    _navground()
    eps = _installed_entry_point()
    assert [ep.value for ep in eps] == ['friwalk_socnav.navground_plugin']
    out = _run_plugin_script(*FRIWALK_BEHAVIORS)
    for name in FRIWALK_BEHAVIORS:
        assert name not in out['before']          # only the plugin mechanism brings them
        assert name in out['after']
        agents = out['runs'][name]
        ours = [a for a in agents if a['behavior'] == name]
        assert len(ours) == 2 and len(agents) == 4  # beside two ORCA agents
        for a in agents:
            # Cross: agents start at random in the square, waypoints on opposite sides
            assert a['start_distance'] > 1.0
            assert a['closest'] < 0.3 + 0.05, (name, a)   # within the task's tolerance
            assert a['events'] >= 2                       # navground logged the waypoint


# The behaviours in-process: properties and equivalence with the core -------------------------

def _behavior(name):
    _navground()
    import friwalk_socnav.navground_plugin  # noqa: F401  (registers the behaviours)
    import navground.core as nav
    b = nav.Behavior.make_type(name)
    assert b is not None, f'{name} is not registered'
    return b


def test_every_core_parameter_is_a_navground_property_with_the_core_default():
    b = _behavior('friwalk_proposed')
    props = b.properties
    index = parameter_index()
    assert set(props) == set(index) - {'method'}
    defaults = Params().flat()
    for name in props:
        assert props[name].default_value == pytest.approx(defaults[name]) \
            if isinstance(defaults[name], float) else props[name].default_value == defaults[name]
        assert b.get(name) == pytest.approx(defaults[name]) \
            if isinstance(defaults[name], float) else b.get(name) == defaults[name]
    for group in (Params().opinion, Params().oval, Params().controller):
        for f in fields(group):
            if f.name != 'method':
                assert f.metadata['description'] in props[f.name].description


def test_yaml_properties_reach_the_controller_and_bad_values_name_the_parameter():
    _behavior('friwalk_ovals')
    import navground.core as nav
    k_u = Params().controller.k_u * 0.5 + 0.25
    b = nav.load_behavior(f'type: friwalk_proposed\nk_u: {k_u}\ncue: sin\n')
    p = b.params()
    assert p.controller.k_u == pytest.approx(k_u) and p.opinion.cue == 'sin'
    assert p.controller.method == 'proposed'
    with pytest.raises(ValueError, match="'b1'"):
        nav.load_behavior('type: friwalk_proposed\nb1: -1.0\n')
    with pytest.raises(ValueError, match="'cue'"):
        b.set('cue', 'cosine')
    assert b.get('cue') == 'sin'                       # a rejected value changes nothing
    # x_t < b1 is checked when the controller is next built: order-free YAML, clear error
    b.set('b1', Params().oval.x_t * 0.5)
    b.kinematics = nav.kinematics.AheadKinematics(1.0, 1.0)
    b.target = nav.Target.Point((5.0, 0.0), 0.1)
    with pytest.raises(ParameterError, match="'x_t'"):
        b.compute_cmd(0.05)


@pytest.mark.parametrize('name', sorted(FRIWALK_BEHAVIORS))
def test_behavior_commands_equal_the_core_controller_on_the_same_states(name):
    import navground.core as nav
    b = _behavior(name)
    params = with_method(Params(), FRIWALK_BEHAVIORS[name])
    ctrl = make_controller(params)
    big = 10.0   # limits above the core's, so navground's clipping does not hide differences
    b.kinematics = nav.kinematics.OmnidirectionalKinematics(big, big)
    goal = (3.0, 0.2)
    b.target = nav.Target.Point(goal, 0.01)
    robot = BodyState(-3.0, 0.0, 0.05, 0.4, 0.0)
    human = BodyState(1.0, 0.1, math.pi + 0.1, -0.6, -0.06)
    dt = 0.05
    compared = 0
    for _ in range(60):
        b.pose = nav.Pose2((robot.x, robot.y), robot.yaw)
        b.twist = nav.Twist2((robot.vx, robot.vy), 0.0, frame=nav.Frame.absolute)
        b.environment_state.neighbors = [
            nav.Neighbor((human.x, human.y), 0.3, (human.vx, human.vy), 7)]
        twist = b.compute_cmd(dt, nav.Frame.relative)
        cmd, internals = ctrl.step(robot, [human], goal, dt, ids=[7])
        # navground stores poses in single precision: agreement to float32 rounding
        assert float(twist.velocity[0]) == pytest.approx(cmd.v, rel=1e-3, abs=1e-5)
        assert float(twist.velocity[1]) == pytest.approx(0.0, abs=1e-5)
        assert float(twist.angular_speed) == pytest.approx(cmd.omega, rel=1e-3, abs=1e-4)
        assert b.last_internals.z == pytest.approx(internals.z, rel=1e-3, abs=1e-5)
        compared += 1
        yaw = robot.yaw + cmd.omega * dt
        robot = BodyState(robot.x + cmd.v * dt * math.cos(yaw), robot.y + cmd.v * dt *
                          math.sin(yaw), yaw, cmd.v * math.cos(yaw), cmd.v * math.sin(yaw))
        human = BodyState(human.x + human.vx * dt, human.y + human.vy * dt, human.yaw,
                          human.vx, human.vy)
    assert compared == 60


# navground peers driving the FriWalk in our loop ----------------------------------------------

@pytest.mark.parametrize('peer', PEERS)
def test_peer_drives_the_friwalk_within_its_limits_to_the_goal(peer):
    _navground()
    from friwalk_socnav.navground_plugin.driver import NavgroundController
    from friwalk_socnav.core.simulation import Scenario
    params = Params()
    c = params.controller
    scenario = Scenario('empty', (-2.0, 0.0, 0.0), (2.0, 0.5), [], 30.0)
    run = simulate(scenario, params, controller=NavgroundController(peer, params))
    assert run.method == peer
    assert run.metrics['reached_goal']
    assert np.all(run.command[:, 0] >= 0.0) and np.all(run.command[:, 0] <= c.v_max + 1e-9)
    assert np.all(np.abs(run.command[:, 1]) <= c.omega_max + 1e-9)
    assert np.all(np.abs(run.command[:, 2]) <= c.steering_max + 1e-9)


def test_unknown_peer_is_a_clear_error():
    _navground()
    from friwalk_socnav.navground_plugin.driver import NavgroundController
    with pytest.raises(ValueError, match="unknown navground behaviour 'rvo9'"):
        NavgroundController('rvo9')


# evaluate peers --------------------------------------------------------------------------------

def _spy_simulate(monkeypatch):
    import friwalk_socnav.core.simulation as simulation
    calls = []
    real = simulation.simulate

    def spy(scenario, params=None, dt=0.02, *args, controller=None, **kw):
        method = params.controller.method if controller is None else controller.method
        calls.append((method, scenario))
        return real(scenario, params, dt, *args, controller=controller, **kw)

    import friwalk_socnav.cli.evaluate as evaluate
    import friwalk_socnav.cli.peers as peers
    for module in (simulation, evaluate, peers):    # each command's own name for it
        monkeypatch.setattr(module, 'simulate', spy)
    return calls


@pytest.mark.slow
def test_evaluate_peers_gives_every_method_the_same_scenarios(tmp_path, monkeypatch, capsys):
    _navground()
    from friwalk_socnav.cli import evaluate
    n, seed = 3, 11
    calls = _spy_simulate(monkeypatch)
    out = tmp_path / 'peers'
    assert evaluate.main(['peers', '--scenarios', str(n), '--seed', str(seed), '--out',
                          str(out), '--jobs', '1']) == 0
    monkeypatch.undo()
    doc = json.loads((out / 'results.json').read_text())
    expected = random_scenarios(n, seed)
    assert set(doc['methods']) == set(OURS + PEERS)
    assert [s['name'] for s in doc['scenarios']] == [sc.name for sc in expected]
    assert [s['description'] for s in doc['scenarios']] == [sc.description for sc in expected]
    for s in doc['scenarios']:
        assert set(s['methods']) == set(OURS + PEERS)
    for m in OURS + PEERS:
        assert doc['methods'][m]['runs'] == n
        given = [sc for method, sc in calls if method == m]
        assert given[:n] == expected      # the batch: exactly the compare set, in order
    assert (out / 'comparison.png').stat().st_size > 0
    table = (out / 'table.md').read_text()
    for label in ('ORCA', 'HL', 'HRVO', 'SocialForce', 'proposed'):
        assert label in table
    assert table in capsys.readouterr().out

    # our three methods give exactly the numbers of `evaluate compare` on the same set
    cmp_out = tmp_path / 'compare'
    assert evaluate.main(['compare', '--scenarios', str(n), '--seed', str(seed), '--out',
                          str(cmp_out), '--jobs', '1']) == 0
    cmp = json.loads((cmp_out / 'results.json').read_text())
    assert set(cmp) <= set(doc)
    for m in OURS:
        assert doc['methods'][m] == cmp['methods'][m]
        assert [s['methods'][m] for s in doc['scenarios']] == \
            [s['methods'][m] for s in cmp['scenarios']]


def _write_crowd(path, people=8, seconds=60.0):
    """Write a small ETH/UCY-format file: people crossing a 10 m square, 2.5 Hz."""
    rng = np.random.default_rng(3)
    lines = []
    for pid in range(people):
        a = rng.uniform(-math.pi, math.pi)
        speed = rng.uniform(0.6, 1.2)
        x0, y0 = -6.0 * math.cos(a), -6.0 * math.sin(a)
        for k in range(int(seconds / 0.4)):
            t = k * 0.4
            x = x0 + speed * t * math.cos(a) * (12.0 / (speed * seconds))
            y = y0 + speed * t * math.sin(a) * (12.0 / (speed * seconds))
            lines.append(f'{10 * k}\t{pid}.0\t{x:.3f}\t{y:.3f}')
    lines.sort(key=lambda s: int(s.split('\t')[0]))
    path.write_text('\n'.join(lines) + '\n')
    return path


@pytest.mark.slow
def test_evaluate_peers_with_a_crowd_runs_the_crowd_windows(tmp_path):
    _navground()
    from friwalk_socnav import datasets
    from friwalk_socnav.cli import evaluate
    crowd = _write_crowd(tmp_path / 'crowd.txt')
    out = tmp_path / 'peers'
    assert evaluate.main(['peers', '--scenarios', '1', '--seed', '2', '--crowd', str(crowd),
                          '--runs', '2', '--out', str(out), '--jobs', '1']) == 0
    doc = json.loads((out / 'crowd' / 'results.json').read_text())
    windows = datasets.crowd_scenarios(datasets.load_pedestrians(str(crowd)), 2, 2,
                                       source='crowd.txt')
    assert [s['name'] for s in doc['scenarios']] == [w.name for w in windows]
    assert [s['description'] for s in doc['scenarios']] == [w.description for w in windows]
    assert set(doc['methods']) == set(OURS + PEERS)
    assert 'crowd.txt' in (out / 'table.md').read_text()


def test_evaluate_peers_bad_input_exits_2_naming_it(tmp_path, capsys):
    _navground()
    from friwalk_socnav.cli import evaluate
    missing = tmp_path / 'nope.txt'
    assert evaluate.main(['peers', '--scenarios', '1', '--crowd', str(missing), '--out',
                          str(tmp_path / 'o')]) == 2
    assert str(missing) in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        evaluate.main(['peers', '--scenarios', '0'])
    assert exc.value.code == 2


# Per-step compute time beside ORCA and HL (benchmark's peers_step_us) -------------------------

def test_peer_step_times_cover_1_10_100_neighbours_on_the_same_states():
    _navground()
    from friwalk_socnav.navground_plugin.timing import (format_peer_times, peer_step_times,
                                                        random_states)
    a, b = random_states(10, 3, 5), random_states(10, 3, 5)
    assert a == b and len(a) == 3 and all(len(h) == 10 for _, h, _ in a)
    doc = peer_step_times(counts=(1, 10, 100), states=3, repeats=3, seed=1)
    assert list(doc['neighbours']) == ['1', '10', '100']
    for row in doc['neighbours'].values():
        for key in ('proposed', 'orca', 'hl'):
            assert row[key] > 0.0
        assert row['ratio_proposed_over_orca'] == pytest.approx(row['proposed'] / row['orca'])
        assert row['ratio_proposed_over_hl'] == pytest.approx(row['proposed'] / row['hl'])
    # one vortex per human in the oval: our step costs grow with the crowd
    assert doc['neighbours']['100']['proposed'] > doc['neighbours']['1']['proposed']
    table = format_peer_times(doc)
    assert table.count('\n') == 5 and '| 100 |' in table


@pytest.mark.slow
def test_benchmark_json_has_peers_step_us(tmp_path):
    _navground()
    from friwalk_socnav.cli import benchmark
    path = tmp_path / 'bench.json'
    assert benchmark.main(['--quick', '--json', str(path), '--jobs', '1',
                           '--compare-scenarios', '1']) == 0
    peers = json.loads(path.read_text())['peers_step_us']
    assert sorted(peers['neighbours'], key=int) == ['1', '10', '100']
    for row in peers['neighbours'].values():
        assert row['ratio_proposed_over_orca'] == pytest.approx(row['proposed'] / row['orca'])
    buf = io.StringIO()   # the printed ratios
    assert benchmark._peers_step_us(True, buf)['states'] > 0
    assert 'proposed / ORCA' in buf.getvalue()


def test_evaluate_peers_without_navground_exits_2_and_says_how_to_install(
        tmp_path, monkeypatch, capsys):
    from friwalk_socnav.cli import evaluate
    monkeypatch.setitem(sys.modules, 'navground.core', None)   # import fails as if missing
    assert evaluate.main(['peers', '--scenarios', '1', '--out', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err
    assert 'navground is not installed' in err and 'friwalk_socnav[navground]' in err
    assert not (tmp_path / 'o').exists()
