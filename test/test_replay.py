"""`replay`: sample bags, open/closed loop against the core, storages, bad bags, untidy mocap."""
from dataclasses import replace
import json
import math
from pathlib import Path
import shutil

from friwalk_socnav.bagio import make_samples
from friwalk_socnav.bagio import messages as m
from friwalk_socnav.bagio.reader import Bag
from friwalk_socnav.bagio.recorder import BagRecorder
from friwalk_socnav.bagio.replay import replay, ReplayOptions
from friwalk_socnav.cli.replay import main
from friwalk_socnav.core.controller import make_controller
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import paper_scenarios
from friwalk_socnav.core.simulation import simulate, with_method
from friwalk_socnav.core.types import BodyState
from friwalk_socnav.pose_filter import PoseRules, VelocityEstimator
import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent
SAMPLES = sorted(p for p in (REPO / 'bags').iterdir() if (p / 'metadata.yaml').exists())


@pytest.fixture(scope='module')
def sim(tmp_path_factory):
    """Simulate a head-on run with the current core and write its bag (gains change)."""
    sc = paper_scenarios()['head_on_drift_right']
    sc = replace(sc, duration=12.0)
    run = simulate(sc, Params())
    path = tmp_path_factory.mktemp('sim') / 'head_on'
    make_samples.write_run_bag(run, path, compress=False, params=Params())
    return run, path


def _files(out):
    return {p.relative_to(out).as_posix(): p.read_bytes()
            for p in sorted(out.rglob('*')) if p.is_file()}


@pytest.mark.parametrize('bag', SAMPLES, ids=[p.name for p in SAMPLES])
def test_every_sample_bag_replays(bag, tmp_path, capsys):
    extra = ['--up-axis', 'y', '--goal', '2,0'] if bag.name.startswith('untidy') else []
    assert main([str(bag), '--out', str(tmp_path / 'out')] + extra) == 0
    doc = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert doc['ticks'] > 100 and doc['controller_steps'] > 100
    assert doc['human_topics']
    assert math.isfinite(doc['metrics']['min_distance'])
    assert doc['metrics']['path_length'] > 1.0
    assert (tmp_path / 'out' / 'replay.png').stat().st_size > 10_000
    with Bag(tmp_path / 'out' / 'replay_bag') as out:
        assert out.topics[m.CMD_TOPIC][1] == doc['ticks']
        # the recomputed held ovals, as the planner's markers (5 Hz of 50 Hz ticks)
        assert out.topics[m.OVALS_TOPIC][0] == m.MARKER_ARRAY
        assert out.topics[m.OVALS_TOPIC][1] >= doc['controller_steps'] // 10 - 1
        assert out.topics[m.INTERNAL_TOPICS['reason'][0]][1] == doc['ticks']
    assert sum(doc['reason_shares'].values()) == pytest.approx(1.0)
    if not bag.name.startswith('untidy'):
        assert doc['command_difference']['compared'] > 100


def test_open_loop_commands_are_the_cores(sim, tmp_path):
    run, bag = sim
    result = replay(bag, ReplayOptions())
    # the same poses straight through the core controller, at the same 50 Hz steps
    # (velocities estimated from the poses by the same rule as replay's tracks)
    ctrl = make_controller(Params())
    rules = PoseRules()
    estimators = [VelocityEstimator(rules.velocity_tau, rules.velocity_max_gap)
                  for _ in range(1 + run.humans.shape[1])]
    expected = []
    for k in range(len(run.t)):
        x, y, yaw, _v = run.robot[k]
        robot = BodyState(x, y, yaw, *estimators[0].update(x, y, run.t[k]))
        humans = []
        for i in range(run.humans.shape[1]):
            hx, hy, hyaw = run.humans[k, i]
            if np.isfinite(hx):
                humans.append(BodyState(hx, hy, hyaw,
                                        *estimators[1 + i].update(hx, hy, run.t[k])))
        cmd, internals = ctrl.step(robot, humans, run.scenario.goal, 0.02)
        expected.append((0.0, 0.0, cmd.steering) if internals.at_goal else
                        (cmd.v, cmd.omega, cmd.steering))
    n = min(len(expected), len(result.command))
    assert n >= len(run.t) - 1
    np.testing.assert_allclose(result.command[:n], np.array(expected)[:n], atol=1e-9)
    diff = result.metrics['command_difference']
    assert diff['compared'] >= n - 1
    assert diff['v']['max_abs'] < 1e-9 and diff['omega']['max_abs'] < 1e-9
    opinion = result.metrics['opinion_difference']
    assert opinion['compared'] >= n - 1 and opinion['max_abs'] < 1e-9
    np.testing.assert_allclose(result.z[:n], run.z[:n], atol=1e-9)
    # the recorded oval levels (written by a controller stepped alongside) are replay's
    with Bag(bag) as b:
        rho_topic, k_rep_topic = m.INTERNAL_TOPICS['rho'][0], m.INTERNAL_TOPICS['k_rep'][0]
        rho = [m.read_float_array(d)[0] for _t, _ns, d in b.messages([rho_topic])]
        k_rep = [m.read_scalar(d, m.FLOAT64) for _t, _ns, d in b.messages([k_rep_topic])]
    assert len(rho) == len(run.t) and len(k_rep) == len(run.t)
    for k in range(n):
        np.testing.assert_allclose(rho[k], result.rho[k][np.isfinite(result.rho[k])], atol=1e-9)
    np.testing.assert_allclose(k_rep[:n], result.k_rep[:n], atol=1e-9)
    assert result.metrics['skipped_total'] == {r: 0 for r in result.metrics['skipped_total']}


def test_closed_loop_reproduces_the_simulation_and_another_method_differs(sim):
    run, bag = sim
    same = replay(bag, ReplayOptions(mode='closed-loop'))
    n = min(len(run.t), len(same.t))
    np.testing.assert_allclose(same.robot[:n, :2], run.robot[:n, :2], atol=1e-6)
    assert same.metrics['metrics']['min_distance'] == pytest.approx(
        run.metrics['min_distance'], abs=1e-6)
    # the ovals the controller held, row for row: replay's figure draws the simulation's oval
    assert np.isfinite(run.ovals[:n, 0, 0]).sum() > 10
    np.testing.assert_allclose(same.ovals[:n], run.ovals[:n], atol=1e-6)
    other = replay(bag, ReplayOptions(mode='closed-loop',
                                      params=with_method(Params(), 'ovals')))
    k = min(len(other.t), n) - 1
    assert np.max(np.hypot(*(other.robot[:k, :2] - run.robot[:k, :2]).T)) > 0.05
    moved = replay(bag, ReplayOptions(mode='closed-loop', start=(-2.5, 1.0, 0.0)))
    assert moved.robot[0, :2] == pytest.approx((-2.5, 1.0))


def _reference_metrics(bag, tmp_path, name):
    assert main([str(bag), '--out', str(tmp_path / name), '--no-plot']) == 0
    doc = json.loads((tmp_path / name / 'metrics.json').read_text())
    for key in ('bag',):
        doc.pop(key)
    return doc


def _rewrite(src, dst, storage='mcap', version=9):
    with Bag(src) as b:
        msgs = list(b.messages(list(b.topics)))
        types = {t: ty for t, (ty, _n) in b.topics.items()}
    with BagRecorder(dst, storage=storage, version=version) as rec:
        for topic, ns, data in msgs:
            rec.write(topic, types[topic], bytes(data), ns)
    return dst


def test_storages_and_metadata_versions_give_the_same_replay(sim, tmp_path):
    _run, bag = sim
    ref = _reference_metrics(bag, tmp_path, 'ref')
    sqlite = _rewrite(bag, tmp_path / 'sq', storage='sqlite3')
    assert (sqlite / 'sq.db3').exists()
    v8 = _rewrite(bag, tmp_path / 'v8', version=8)
    v7 = _rewrite(bag, tmp_path / 'v7', version=8)
    meta = v7 / 'metadata.yaml'
    doc = yaml.safe_load(meta.read_text())
    info = doc['rosbag2_bagfile_information']
    info['version'] = 7                       # Humble-era: no type hashes
    for t in info['topics_with_message_count']:
        t['topic_metadata'].pop('type_description_hash')
    meta.write_text(yaml.safe_dump(doc))
    bare = tmp_path / 'bare.mcap'
    shutil.copy(bag / f'{bag.name}.mcap', bare)
    for name, path in (('sqlite3', sqlite), ('v8', v8), ('v7', v7), ('bare', bare)):
        got = _reference_metrics(path, tmp_path, name)
        assert got == ref, name


def test_bad_bags_exit_2_without_output(sim, tmp_path, capsys):
    _run, bag = sim
    cut = tmp_path / 'cut'
    shutil.copytree(bag, cut)
    storage = cut / f'{bag.name}.mcap'
    storage.rename(cut / 'cut.mcap')
    meta = cut / 'metadata.yaml'
    meta.write_text(meta.read_text().replace(f'{bag.name}.mcap', 'cut.mcap'))
    data = (cut / 'cut.mcap').read_bytes()
    (cut / 'cut.mcap').write_bytes(data[:len(data) * 2 // 3])
    garbage = tmp_path / 'garbage'
    shutil.copytree(bag, garbage)
    (garbage / f'{bag.name}.mcap').write_bytes(b'\x89MCAP0\r\n' + bytes(range(256)) * 40)
    badmeta = tmp_path / 'badmeta'
    shutil.copytree(bag, badmeta)
    (badmeta / 'metadata.yaml').write_text('rosbag2_bagfile_information: [1, 2')
    empty = tmp_path / 'empty'
    empty.mkdir()
    cases = {tmp_path / 'missing': 'does not exist', cut: 'truncated', garbage: 'corrupt',
             badmeta: 'metadata.yaml', empty: 'no metadata.yaml'}
    for path, words in cases.items():
        out = tmp_path / f'out_{path.name}'
        assert main([str(path), '--out', str(out)]) == 2, path
        err = capsys.readouterr().err
        assert words in err and str(path) in err and 'Traceback' not in err, err
        assert not (out / 'metrics.json').exists()
        assert not out.exists() or not any(out.iterdir())


def test_missing_topic_lists_the_pose_topics(sim, tmp_path, capsys):
    _run, bag = sim
    assert main([str(bag), '--out', str(tmp_path / 'o'), '--robot-topic', '/nope/pose']) == 2
    err = capsys.readouterr().err
    assert '/nope/pose' in err
    for topic in (m.ROBOT_TOPIC, m.human_topic(1), m.GOAL_TOPIC):
        assert topic in err
    assert main([str(bag), '--out', str(tmp_path / 'o'), '--human-topics', '/h/pose']) == 2
    assert m.human_topic(1) in capsys.readouterr().err
    assert main([str(bag), '--out', str(tmp_path / 'o'), '--mode', 'closed-loop',
                 '--robot-topic', '/none']) == 2
    assert '--start' in capsys.readouterr().err


def test_replaying_twice_gives_identical_files(sim, tmp_path):
    _run, bag = sim
    assert main([str(bag), '--out', str(tmp_path / 'a')]) == 0
    assert main([str(bag), '--out', str(tmp_path / 'b')]) == 0
    first = _files(tmp_path / 'a')
    assert first == _files(tmp_path / 'b')
    assert set(first) >= {'metrics.json', 'replay.png', 'replay_bag/metadata.yaml',
                          'replay_bag/replay_bag.mcap'}
    assert main([str(bag), '--out', str(tmp_path / 'a')]) == 0     # same dir again
    assert _files(tmp_path / 'a') == first


def test_y_up_stream_with_untidy_names_and_stamps(sim, tmp_path):
    run, bag = sim
    untidy = make_samples.write_untidy_bag(run, tmp_path / 'untidy')
    ref = replay(bag, ReplayOptions())
    hinted = replay(untidy, ReplayOptions(robot_topic=m.ROBOT_TOPIC, goal=run.scenario.goal))
    assert any('--up-axis y' in w for w in hinted.metrics['warnings'])
    mapped = replay(untidy, ReplayOptions(goal=run.scenario.goal,
                                          rules=PoseRules(frame_id='', up_axis='y')))
    assert mapped.metrics['warnings'] == []
    assert mapped.metrics['frame_id'] == 'optitrack'
    assert mapped.metrics['robot_topic'] == 'vrpn_mocap/friwalk/pose'
    # the skipped poses are exactly the ones write_untidy_bag spoiled
    robot = mapped.metrics['skipped']['vrpn_mocap/friwalk/pose']
    assert robot['nan'] == 1 and robot['backwards'] == 1 and robot['quaternion'] >= 1
    assert robot['duplicate'] > 10
    # ground positions match the tidy bag's robot wherever both have a pose
    n = min(len(ref.t), len(mapped.t))
    k = np.arange(n)[(np.arange(n) < 35) | (np.arange(n) > 90)]   # away from the spoiled poses
    np.testing.assert_allclose(mapped.robot[k, :3], ref.robot[k, :3], atol=1e-9)


def test_stream_gap_stops_the_robot(sim, tmp_path):
    run, bag = sim
    gap = (3.0, 4.0)   # s of bag time without robot poses
    with Bag(bag) as b:
        msgs = list(b.messages(list(b.topics)))
        types = {t: ty for t, (ty, _n) in b.topics.items()}
    t0 = make_samples.EPOCH_NS
    with BagRecorder(tmp_path / 'gap') as rec:
        for topic, ns, data in msgs:
            if topic == m.ROBOT_TOPIC and gap[0] <= (ns - t0) * 1e-9 < gap[1]:
                continue
            rec.write(topic, types[topic], bytes(data), ns)
    result = replay(tmp_path / 'gap', ReplayOptions())
    stale = PoseRules().stale_timeout
    held = (result.t > gap[0] + stale + 0.03) & (result.t < gap[1] - 0.03)
    assert held.sum() > 30
    assert np.all(result.command[held, :2] == 0.0)
    assert not result.stepped[held].any()
    assert result.metrics['robot_stream_gaps'] == 1
    assert result.metrics['held_ticks']['stale'] == pytest.approx(
        (gap[1] - gap[0] - stale) * 50, abs=2)
    assert np.any(result.command[result.t > gap[1] + 0.1, 0] > 0.0)   # drives on after


def test_bodies_in_different_frames_and_missing_goal(tmp_path, capsys):
    with BagRecorder(tmp_path / 'frames') as rec:
        for k in range(20):
            ns = k * 20_000_000
            rec.write(m.ROBOT_TOPIC, m.POSE_STAMPED,
                      m.pose_stamped(ns, 'world', (0, 0, 0), (0, 0, 0, 1)), ns)
            rec.write(m.human_topic(1), m.POSE_STAMPED,
                      m.pose_stamped(ns, 'map', (2, 0, 0), (0, 0, 0, 1)), ns)
    assert main([str(tmp_path / 'frames'), '--out', str(tmp_path / 'o'), '--goal', '2,0']) == 2
    err = capsys.readouterr().err
    assert "'world'" in err and "'map'" in err and m.human_topic(1) in err
    with BagRecorder(tmp_path / 'nogoal') as rec:
        for k in range(20):
            ns = k * 20_000_000
            rec.write(m.ROBOT_TOPIC, m.POSE_STAMPED,
                      m.pose_stamped(ns, 'world', (0, 0, 0), (0, 0, 0, 1)), ns)
    assert main([str(tmp_path / 'nogoal'), '--out', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err
    assert '--goal' in err and m.GOAL_TOPIC in err
    assert not (tmp_path / 'o' / 'metrics.json').exists()


def test_a_bad_goal_message_is_skipped_and_an_explicit_goal_wins(tmp_path):
    # goal_pose messages in the bag: a NaN one is counted and skipped (no traceback), the next
    # finite one is the goal; --goal, when given, is the goal whatever the bag says
    with BagRecorder(tmp_path / 'goals') as rec:
        rec.write(m.GOAL_TOPIC, m.POSE_STAMPED,
                  m.pose_stamped(0, 'world', (math.nan, 0, 0), (0, 0, 0, 1)), 0)
        rec.write(m.GOAL_TOPIC, m.POSE_STAMPED,
                  m.pose_stamped(1, 'world', (3.0, 0, 0), (0, 0, 0, 1)), 1)
        for k in range(20):
            ns = 10 + k * 20_000_000
            rec.write(m.ROBOT_TOPIC, m.POSE_STAMPED,
                      m.pose_stamped(ns, 'world', (0, 0, 0), (0, 0, 0, 1)), ns)
            rec.write(m.human_topic(1), m.POSE_STAMPED,
                      m.pose_stamped(ns, 'world', (0, 4, 0), (0, 0, 0, 1)), ns)
    assert main([str(tmp_path / 'goals'), '--out', str(tmp_path / 'o'), '--no-plot']) == 0
    doc = json.loads((tmp_path / 'o' / 'metrics.json').read_text())
    assert doc['goal'] == [3.0, 0.0] and doc['goal_messages_skipped'] == 1
    assert main([str(tmp_path / 'goals'), '--out', str(tmp_path / 'o2'), '--no-plot',
                 '--goal', '0,-3']) == 0
    doc = json.loads((tmp_path / 'o2' / 'metrics.json').read_text())
    assert doc['goal'] == [0.0, -3.0]


def test_params_yaml_and_bad_values(sim, tmp_path, capsys):
    _run, bag = sim
    good = tmp_path / 'p.yaml'
    good.write_text(yaml.safe_dump({'planner': {'ros__parameters': {
        'method': 'ovals', 'rate_hz': 25.0, 'robot_body': 'friwalk'}}}))
    assert main([str(bag), '--out', str(tmp_path / 'o'), '--params', str(good),
                 '--no-plot']) == 0
    doc = json.loads((tmp_path / 'o' / 'metrics.json').read_text())
    assert doc['method'] == 'ovals' and doc['rate_hz'] == 25.0
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump({'planner': {'ros__parameters': {'b1': -1.0}}}))
    assert main([str(bag), '--out', str(tmp_path / 'o2'), '--params', str(bad)]) == 2
    assert "'b1'" in capsys.readouterr().err
    assert not (tmp_path / 'o2' / 'metrics.json').exists()
    assert main([str(bag), '--out', str(tmp_path / 'o3'), '--goal', '1,nan']) == 2
    assert 'goal' in capsys.readouterr().err


def test_evaluate_scenario_leaves_a_bag_next_to_its_plot(tmp_path):
    """`evaluate scenario` writes its run as a bag that replays to the same commands."""
    from friwalk_socnav.cli.evaluate import main as evaluate_main
    out = tmp_path / 'demo'
    assert evaluate_main(['scenario', 'head_on_drift_left', '--out', str(out)]) == 0
    assert (out / 'scenario.png').exists()
    bag = out / 'scenario_bag'
    assert (bag / 'metadata.yaml').exists()
    result = replay(bag, ReplayOptions())
    diff = result.metrics['command_difference']
    assert diff['compared'] > 100 and diff['omega']['max_abs'] < 1e-9
    evaluated = json.loads((out / 'metrics.json').read_text())['metrics']
    assert result.metrics['metrics']['min_distance'] == pytest.approx(
        evaluated['min_distance'], abs=1e-6)
