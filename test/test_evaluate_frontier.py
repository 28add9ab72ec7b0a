"""
`evaluate frontier`, the --humans / --protocol choices and the front-steered walker of evaluate.

In-process through evaluate.main(argv) with --jobs 1 and tiny scenario sets. The navground
parts skip where navground (the optional extra) is missing.
"""
import json
import math
from pathlib import Path

from friwalk_socnav.cli import evaluate, frontier
from friwalk_socnav.core.kinematics import FRIWALK_LIMITS, KinematicLimits
from friwalk_socnav.core.opinion import wrap
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import protocol_scenarios
from friwalk_socnav.core.simulation import Scenario, simulate
import numpy as np
import pytest

ENTRY_KEYS = {'knob', 'default', 'runs', 'successes', 'collisions', 'min_distance_mean',
              'min_distance_min', 'path_increase_pct_mean', 'time_to_goal_mean',
              'personal_time_share', 'intimate_time_share', 'backing_time_mean'}
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def run_cli(argv):
    try:
        return evaluate.main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code


def _navground():
    return pytest.importorskip('navground.core', reason='navground (optional extra) missing')


@pytest.fixture(scope='module')
def tiny(tmp_path_factory):
    """`evaluate frontier --scenarios 2 --methods proposed,orca` (proposed alone without ORCA)."""
    try:
        import navground.core  # noqa: F401
        methods = 'proposed,orca'
    except ImportError:
        methods = 'proposed'
    out = tmp_path_factory.mktemp('frontier')
    argv = ['frontier', '--scenarios', 2, '--seed', 5, '--methods', methods, '--jobs', 1,
            '--out', out]
    assert run_cli(argv) == 0
    return out, argv, methods.split(',')


def test_frontier_writes_the_interface_the_checks_read(tiny):
    out, _, methods = tiny
    doc = json.loads((out / 'frontier.json').read_text())
    assert {'methods', 'seed', 'n', 'humans', 'protocol', 'knobs'} <= set(doc)
    assert (doc['seed'], doc['n'], doc['humans'], doc['protocol']) == (5, 2, 'unaware', 'single')
    assert sorted(doc['methods']) == sorted(methods)
    assert doc['knobs']['proposed'] == 'b1'
    for m in methods:
        entries = doc['methods'][m]
        assert len(entries) == 5
        for e in entries:
            assert ENTRY_KEYS <= set(e), m
            assert e['runs'] == 2
        assert [e['knob'] for e in entries] == sorted(e['knob'] for e in entries)
        assert sum(e['default'] for e in entries) == 1
    proposed = {e['knob']: e for e in doc['methods']['proposed']}
    assert sorted(proposed) == list(frontier.KNOBS['proposed'].values)
    assert proposed[Params().oval.b1]['default']
    assert (out / 'frontier.png').read_bytes()[:8] == PNG_MAGIC
    table = (out / 'frontier.md').read_text()
    assert 'front-steered' in table and f'| **{Params().oval.b1}** |' in table


@pytest.mark.slow
def test_frontier_is_byte_identical_on_a_second_run(tiny, tmp_path):
    out, argv, _ = tiny
    again = list(argv[:-1]) + [tmp_path]
    assert run_cli(again) == 0
    for name in ('frontier.json', 'frontier.md'):
        assert (tmp_path / name).read_bytes() == (out / name).read_bytes(), name


def test_frontier_default_point_is_compares_proposed_run(tiny, tmp_path):
    out, _, _ = tiny
    doc = json.loads((out / 'frontier.json').read_text())
    shipped = next(e for e in doc['methods']['proposed'] if e['default'])
    assert run_cli(['compare', '--scenarios', 2, '--seed', 5, '--jobs', 1, '--out',
                    tmp_path]) == 0
    cmp = json.loads((tmp_path / 'results.json').read_text())['methods']['proposed']
    for key in ('path_increase_pct_mean', 'min_distance_mean', 'min_distance_min',
                'successes', 'backing_time_mean'):
        assert shipped[key] == cmp[key], key


def test_orca_margin_buys_clearance(tiny):
    out, _, methods = tiny
    if 'orca' not in methods:
        pytest.skip('navground missing')
    entries = json.loads((out / 'frontier.json').read_text())['methods']['orca']
    by_margin = {e['knob']: e for e in entries}
    assert by_margin[0.0]['default'] and sorted(by_margin) == [0.0, 0.2, 0.4, 0.6, 0.8]
    assert by_margin[0.8]['min_distance_min'] > by_margin[0.0]['min_distance_min'] + 0.5


def test_proposed_knob_keeps_the_oval_shape():
    base = Params()
    params, options = frontier.KNOBS['proposed'].apply(base, 3.5)
    assert options == {}
    assert params.oval.b1 == 3.5
    assert params.oval.x_t / params.oval.b1 == pytest.approx(base.oval.x_t / base.oval.b1)
    assert params.controller == base.controller and params.opinion == base.opinion
    _, options = frontier.KNOBS['orca'].apply(base, 0.4)
    assert options == {'safety_margin': 0.4}


def test_the_shipped_value_is_swept_even_off_the_grid():
    params = Params().with_values({'b1': 2.2, 'x_t': 1.1})
    assert 2.2 in frontier.knob_values('proposed', params)
    assert frontier.knob_values('proposed', Params()) == list(frontier.KNOBS['proposed'].values)


@pytest.mark.slow
def test_frontier_on_the_several_humans_protocol_with_mixed_humans(tmp_path):
    assert run_cli(['frontier', '--scenarios', 1, '--seed', 2, '--protocol', 'several',
                    '--humans', 'mix', '--methods', 'proposed', '--jobs', 1,
                    '--out', tmp_path]) == 0
    doc = json.loads((tmp_path / 'frontier.json').read_text())
    assert (doc['humans'], doc['protocol'], doc['n']) == ('mix', 'several', 1)
    assert list(doc['methods']) == ['proposed']
    assert 'humans_count' in doc['protocol_parameters']


@pytest.mark.slow
def test_frontier_on_crowd_windows(tmp_path):
    from test_evaluate_crowd import synthetic_crowd
    crowd = tmp_path / 'crowd.txt'
    synthetic_crowd(crowd)
    out = tmp_path / 'out'
    assert run_cli(['frontier', '--crowd', crowd, '--runs', 1, '--methods', 'proposed',
                    '--jobs', 1, '--out', out]) == 0
    doc = json.loads((out / 'frontier.json').read_text())
    assert (doc['protocol'], doc['humans'], doc['n']) == ('crowd', 'recorded', 1)
    assert doc['file']['name'] == 'crowd.txt'
    assert str(tmp_path) not in (out / 'frontier.json').read_text()
    assert run_cli(['crowd', crowd, '--runs', 1, '--jobs', 1, '--out', tmp_path / 'c']) == 0
    crowd_doc = json.loads((tmp_path / 'c' / 'results.json').read_text())
    shipped = next(e for e in doc['methods']['proposed'] if e['default'])
    assert shipped['path_increase_pct_mean'] == \
        crowd_doc['methods']['proposed']['path_increase_pct_mean']


@pytest.mark.parametrize('argv, words', [
    (['--scenarios', '1', '--methods', 'proposed,dwa'], 'dwa'),
    (['--scenarios', '1', '--methods', 'proposed,proposed'], 'twice'),
    (['--scenarios', '1', '--runs', '3'], '--crowd'),
    (['--crowd', 'nowhere.txt', '--humans', 'reactive'], '--humans'),
    (['--crowd', 'nowhere.txt', '--scenarios', '3'], '--scenarios'),
    (['--crowd', 'nowhere.txt'], 'nowhere.txt'),
    (['--humans', 'calm'], 'calm'),
    (['--protocol', 'crowded'], 'crowded'),
])
def test_bad_frontier_input_is_one_line_and_exit_2(argv, words, tmp_path, capsys):
    status = run_cli(['frontier', '--methods', 'proposed', '--jobs', 1, '--out', tmp_path]
                     + argv)
    err = capsys.readouterr().err
    assert status == 2
    assert words in err and len(err.strip().splitlines()) == 1


# --humans / --protocol in compare and peers ---------------------------------------------------

def test_compare_runs_the_chosen_protocol_and_humans(tmp_path):
    assert run_cli(['compare', '--scenarios', 2, '--seed', 1, '--protocol', 'several',
                    '--humans', 'reactive', '--jobs', 1, '--out', tmp_path]) == 0
    doc = json.loads((tmp_path / 'results.json').read_text())
    assert (doc['protocol'], doc['humans']) == ('several', 'reactive')
    expected = protocol_scenarios('several', 2, 1, 'reactive')
    assert [s['description'] for s in doc['scenarios']] == [s.description for s in expected]
    assert 'Several-humans protocol' in (tmp_path / 'table.md').read_text()


def test_peers_record_protocol_and_humans(tmp_path):
    _navground()
    assert run_cli(['peers', '--scenarios', 1, '--seed', 1, '--humans', 'erratic', '--jobs',
                    1, '--out', tmp_path]) == 0
    doc = json.loads((tmp_path / 'results.json').read_text())
    assert (doc['protocol'], doc['humans'], doc['peer_safety_margin']) == \
        ('single', 'erratic', 0.0)
    assert doc['scenarios'][0]['description'].endswith('erratic human')
    assert 'front-steered' in (tmp_path / 'table.md').read_text()


# The front-steered walker -------------------------------------------------------------------

def _spy_limits(monkeypatch):
    """Record the limits of every simulate() call the evaluate commands make."""
    import friwalk_socnav.cli.evaluate as evaluate
    import friwalk_socnav.cli.peers as peers
    import friwalk_socnav.core.simulation as simulation
    seen = []
    real = simulation.simulate

    def spy(scenario, params=None, dt=0.02, limits=simulation.FRIWALK_LIMITS, **kw):
        seen.append(limits)
        return real(scenario, params, dt, limits=limits, **kw)

    for module in (simulation, evaluate, peers):    # each command's own name for it
        monkeypatch.setattr(module, 'simulate', spy)
    return seen


@pytest.mark.parametrize('argv', [
    ['compare', '--scenarios', 1],
    ['scenario', 'crossing'],
    ['frontier', '--scenarios', 1, '--methods', 'proposed'],
])
def test_every_evaluate_run_uses_the_front_steered_walker(argv, monkeypatch, tmp_path):
    seen = _spy_limits(monkeypatch)
    assert run_cli(argv + ['--jobs', 1, '--out', tmp_path]) == 0
    assert seen and all(lim == FRIWALK_LIMITS for lim in seen)
    assert FRIWALK_LIMITS.steering_limited


def _yaw_rate_excess(run, limits):
    """Largest |yaw rate| beyond v tan(steering_max) / L over the run [rad/s]."""
    rate = np.abs(np.angle(np.exp(1j * np.diff(run.robot[:, 2])))) / np.diff(run.t)
    allowed = run.robot[1:, 3] * math.tan(limits.steering_max) / limits.wheelbase
    return float(np.max(rate - allowed))


def test_a_peer_that_would_turn_almost_on_the_spot_is_held_to_the_steering():
    _navground()
    from friwalk_socnav.cli.peers import simulate_method
    # the goal 76 deg to the left: ORCA (Ahead kinematics) turns hard while crawling
    sc = Scenario('sharp_left', (0.0, 0.0, 0.0), (0.5, 2.0), [], 20.0)
    run = simulate_method(sc, Params(), 'orca', 0.02)
    assert _yaw_rate_excess(run, FRIWALK_LIMITS) <= 1e-9
    assert run.metrics['reached_goal']
    from friwalk_socnav.navground_plugin.driver import NavgroundController
    free = simulate(sc, Params(), limits=KinematicLimits(),
                    controller=NavgroundController('orca', Params()))
    assert _yaw_rate_excess(free, FRIWALK_LIMITS) > 0.5


def test_simulate_defaults_to_the_front_steered_walker():
    class Spin:
        """Ask for a hard turn at crawling speed."""

        method = 'spin'

        def reset(self):
            pass

        def step(self, robot, humans, goal, dt, ids=None, opinions=None):
            from friwalk_socnav.core.types import Command, Internals
            return Command(0.05, 1.0, 0.0), Internals()

    sc = Scenario('spin', (0.0, 0.0, 0.0), (5.0, 0.0), [], 2.0)
    run = simulate(sc, Params(), controller=Spin())
    assert _yaw_rate_excess(run, FRIWALK_LIMITS) <= 1e-9
    turned = abs(wrap(run.robot[-1, 2] - run.robot[0, 2]))
    assert turned == pytest.approx(2.0 * 0.05 * math.tan(1.2) / 0.6, rel=0.05)


def test_evaluate_help_lists_frontier(capsys):
    assert run_cli(['--help']) == 0
    assert 'frontier' in capsys.readouterr().out


# make results ---------------------------------------------------------------------------------

def test_make_results_shows_the_frontiers_in_the_readme(tmp_path, monkeypatch):
    _navground()
    from friwalk_socnav.cli import results
    from friwalk_socnav.navground_plugin import timing
    readme = tmp_path / 'README.md'
    readme.write_text(f'# title\n\nbefore\n{results.BEGIN}\nold\n{results.END}\nafter\n')
    crowd = tmp_path / 'crowd.txt'
    crowd.write_text('0\t1\t0.0\t0.0\n')
    out = tmp_path / 'out'
    ran = []

    def fake_evaluate(args):
        """Write what each evaluate subcommand would, marked with its name."""
        ran.append(args)
        folder = Path(args[args.index('--out') + 1])
        folder.mkdir(parents=True, exist_ok=True)
        name = 'frontier.md' if args[0] == 'frontier' else 'table.md'
        (folder / name).write_text(f'# {args[0]} {folder.name}\n\n| a |\n')
        if args[0] == 'frontier':
            (folder / 'frontier.png').write_bytes(PNG_MAGIC + folder.name.encode())

    monkeypatch.setattr(results, '_evaluate', fake_evaluate)
    monkeypatch.setattr(timing, 'peer_step_times', lambda: {
        'states': 1, 'repeats': 1, 'navground_version': 'x', 'method': 'proposed',
        'neighbours': {}})
    assert results.main(['--n', '3', '--jobs', '1', '--crowd', str(crowd), '--out', str(out),
                         '--readme', str(readme)]) == 0
    frontiers = [a for a in ran if a[0] == 'frontier']
    assert len(frontiers) == 3 and ['--humans', 'mix'] == frontiers[1][3:5]
    assert ['--humans', 'mix', '--tracking-noise', '0.02,0.002'] == frontiers[2][3:7]
    text = readme.read_text()
    assert text.startswith('# title\n\nbefore\n') and text.endswith('after\n')
    assert '#### frontier frontier\n' in text and '#### frontier frontier_mix\n' in text
    for name in ('frontier', 'frontier_mix', 'frontier_mix_noise'):
        assert f'](results/{name}.png)' in text
        assert (tmp_path / 'results' / f'{name}.png').read_bytes() == \
            PNG_MAGIC + name.encode()
    assert 'evaluate frontier --scenarios 3 --seed 0 --humans mix --out' in text
