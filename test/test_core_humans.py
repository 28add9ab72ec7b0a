"""Human models (reactive, erratic), the protocols' human choices and the backing-off metric."""
import math
import pickle

from friwalk_socnav.core.humans import make_human
from friwalk_socnav.core.metrics import backing_time, evaluate_run, longest_backing
from friwalk_socnav.core.scenarios import (
    conflict_time, HUMAN_MODELS, protocol_scenarios, random_scenarios, SEVERAL_PROTOCOL,
    several_scenarios)
from friwalk_socnav.core.simulation import Scenario, simulate
from friwalk_socnav.core.types import BodyState
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

DT = 0.02


def walk(model, robot=None, seconds=10.0, others=None):
    """Positions (T, 2) of a human model stepped alone, the robot standing still."""
    state = model.start()
    xy = [(state.x, state.y)]
    for k in range(int(seconds / DT)):
        if others is None:
            state = model.step(state, robot, k * DT, DT)
        else:
            state = model.step(state, robot, k * DT, DT, others=others)
        xy.append((state.x, state.y))
    return np.array(xy)


def clearance(xy, point):
    return float(np.min(np.hypot(xy[:, 0] - point[0], xy[:, 1] - point[1])))


def test_reactive_human_turns_away_from_a_robot_in_its_path():
    spec = {'start': (4.0, 0.0), 'goal': (-5.0, 0.0), 'speed': 0.8}
    robot = BodyState(0.0, 0.15, 0.0)      # standing just left of the human's line
    unaware = walk(make_human(dict(spec, model='unaware')), robot)
    reactive = walk(make_human(dict(spec, model='reactive')), robot)
    assert clearance(unaware, (robot.x, robot.y)) < 0.2
    # it swerves to the side away from the robot (its right, y < 0) and keeps more than the
    # sum of the two radii (0.6 m) minus a little
    assert clearance(reactive, (robot.x, robot.y)) > 0.55
    k = np.argmin(np.abs(reactive[:, 0]))
    assert reactive[k, 1] < -0.3
    # and still gets on toward its goal past the robot
    assert reactive[-1, 0] < -2.0


def test_reactive_human_ignores_a_far_robot_and_avoids_another_human():
    spec = {'model': 'reactive', 'start': (4.0, 0.0), 'goal': (-5.0, 0.0), 'speed': 0.8}
    far = walk(make_human(spec), BodyState(0.0, 6.0, 0.0))
    assert np.max(np.abs(far[:, 1])) < 0.01
    other = BodyState(0.0, -0.1, 0.0)
    dodged = walk(make_human(spec), None, others=[other])
    assert clearance(dodged, (other.x, other.y)) > 0.55


@pytest.mark.parametrize('model, low, high', [('unaware', 0.0, 0.1), ('reactive', 0.45, 9.0)])
def test_reactive_humans_avoid_each_other_in_the_closed_loop(model, low, high):
    # two humans walking at each other, the robot far away: the reactive ones do not collide
    sc = Scenario('two_humans', (-3.0, 8.0, 0.0), (3.0, 8.0), [
        {'model': model, 'start': (3.0, 0.0), 'goal': (-4.0, 0.05), 'speed': 0.7},
        {'model': model, 'start': (-3.0, 0.05), 'goal': (4.0, 0.0), 'speed': 0.7}], 20.0)
    run = simulate(sc)
    gap = np.hypot(*(run.humans[:, 0, :2] - run.humans[:, 1, :2]).T)
    assert low < gap.min() < high


@given(seed=st.integers(0, 2 ** 31 - 1))
@settings(max_examples=25)
def test_erratic_human_repeats_for_its_seed(seed):
    spec = {'model': 'erratic', 'start': (4.0, 0.0), 'goal': (-5.0, 0.0), 'speed': 0.8,
            'seed': seed}
    a = walk(make_human(spec), seconds=8.0)
    # the same seed gives the same walk, also from a copy that went through pickle
    model = pickle.loads(pickle.dumps(make_human(spec)))
    assert np.array_equal(a, walk(model, seconds=8.0))
    b = walk(make_human(dict(spec, seed=seed + 1)), seconds=8.0)
    assert not np.array_equal(a, b)
    # it walks at its speed and gets on toward its goal
    steps = np.hypot(*np.diff(a, axis=0).T)
    assert np.allclose(steps, 0.8 * DT)
    assert a[-1, 0] < 4.0 - 0.6 * 0.8 * 8.0


def test_erratic_heading_deviates_from_the_straight_line_and_its_prediction():
    lateral, miss = [], []
    for seed in range(40):
        xy = walk(make_human({'model': 'erratic', 'start': (4.0, 0.0), 'goal': (-5.0, 0.0),
                              'speed': 0.8, 'seed': seed}), seconds=8.0)
        lateral.append(np.max(np.abs(xy[:, 1])))
        # constant-velocity prediction made at 2 s, 3 s ahead
        k, ahead = int(2.0 / DT), int(3.0 / DT)
        velocity = (xy[k] - xy[k - 1]) / DT
        miss.append(np.hypot(*(xy[k + ahead] - (xy[k] + velocity * ahead * DT))))
    assert np.median(lateral) > 0.3
    assert np.median(miss) > 0.3 and np.percentile(miss, 90) > 0.7


def test_unknown_human_model_and_bad_keys_are_named():
    with pytest.raises(ValueError, match='wobbly'):
        make_human({'model': 'erratic', 'start': (0, 0), 'goal': (1, 0), 'wobbly': 1.0})
    with pytest.raises(ValueError, match="'start' and 'goal'"):
        make_human({'model': 'reactive', 'goal': (1, 0)})


def test_unaware_protocol_is_todays_for_seed_0():
    scenarios = random_scenarios(3, 0)
    assert [s.description for s in scenarios] == [
        'conflict at x=0.59 m, human 0.49 m/s, approach -68.9 deg',
        'conflict at x=-0.96 m, human 0.87 m/s, approach +61.9 deg',
        'conflict at x=0.52 m, human 0.81 m/s, approach +6.5 deg']
    first = scenarios[0].humans[0]
    assert set(first) == {'model', 'start', 'goal', 'speed'} and first['model'] == 'unaware'
    assert first['start'] == pytest.approx((1.9035402899527316, -3.38977796237897))
    assert first['speed'] == pytest.approx(0.4888506996347092)
    assert protocol_scenarios('single', 3, 0)[2].humans == scenarios[2].humans


@pytest.mark.parametrize('humans', ['reactive', 'erratic', 'mix'])
def test_human_choice_keeps_the_geometry_and_timing_of_the_seed(humans):
    base = random_scenarios(30, 4)
    other = random_scenarios(30, 4, humans=humans)
    for a, b in zip(base, other):
        ha, hb = a.humans[0], b.humans[0]
        assert (ha['start'], ha['goal'], ha['speed']) == (hb['start'], hb['goal'], hb['speed'])
        assert b.description.startswith(a.description)
    models = [s.humans[0]['model'] for s in other]
    if humans == 'mix':
        assert set(models) == set(HUMAN_MODELS)
        assert models == [s.humans[0]['model'] for s in random_scenarios(30, 4, humans='mix')]
    else:
        assert set(models) == {humans}
    seeds = [s.humans[0].get('seed') for s in other if s.humans[0]['model'] == 'erratic']
    assert len(set(seeds)) == len(seeds)


def test_unknown_choices_are_refused():
    with pytest.raises(ValueError, match='calm'):
        random_scenarios(1, 0, humans='calm')
    with pytest.raises(ValueError, match='crowded'):
        protocol_scenarios('crowded', 1, 0)


def _crossing_of_the_path(spec, horizon=40.0):
    """(time [s], x [m]) when the human's (unaware) walk crosses y = 0, the robot's path."""
    model = make_human(spec)
    state = model.start()
    for k in range(int(horizon / DT)):
        nxt = model.step(state, None, k * DT, DT)
        if state.y == 0.0 or state.y * nxt.y < 0.0:
            a = state.y / (state.y - nxt.y) if state.y != nxt.y else 0.0
            return (k + a) * DT, state.x + a * (nxt.x - state.x)
        state = nxt
    return None


@given(seed=st.integers(0, 10_000))
@settings(max_examples=20)
def test_several_humans_protocol_converges_2_to_5_humans_on_the_path(seed):
    scenarios = several_scenarios(3, seed)
    for sc in scenarios:
        assert 2 <= len(sc.humans) <= 5
        assert sc.description.startswith(f'{len(sc.humans)} humans')
        starts = [h['start'] for h in sc.humans]
        for i, s in enumerate(starts):
            assert math.dist(s, sc.robot_start[:2]) >= SEVERAL_PROTOCOL['min_start_distance']
            assert all(math.dist(s, o) >= SEVERAL_PROTOCOL['min_human_separation']
                       for o in starts[:i])
        for h in sc.humans:
            crossing = _crossing_of_the_path(h)
            assert crossing is not None
            t, x = crossing
            low, high = SEVERAL_PROTOCOL['conflict_x']
            assert low - 1e-6 <= x <= high + 1e-6
            # there exactly when a robot driving straight at cruise speed would be
            assert t == pytest.approx(conflict_time(x, SEVERAL_PROTOCOL), abs=2 * DT)
    assert [s.description for s in scenarios] == \
        [s.description for s in several_scenarios(3, seed)]


def test_several_humans_protocol_counts_and_mix():
    scenarios = several_scenarios(40, 0, humans='mix')
    assert {len(s.humans) for s in scenarios} == {2, 3, 4, 5}
    assert {h['model'] for s in scenarios for h in s.humans} == set(HUMAN_MODELS)
    plain = several_scenarios(40, 0)
    assert [[h['start'] for h in s.humans] for s in plain] == \
        [[h['start'] for h in s.humans] for s in scenarios]


def _metrics_of(xy, goal=(3.0, 0.0)):
    t = np.arange(len(xy)) * DT
    humans = np.full((len(xy), 0, 2), np.nan)
    return evaluate_run(t, xy, np.zeros(len(xy)), humans, tuple(xy[0]), goal, True,
                        t[-1])


def test_backing_time_is_zero_for_a_straight_run_and_counts_a_reversal():
    straight = np.stack([np.linspace(-3.0, 3.0, 301), np.zeros(301)], axis=1)
    m = _metrics_of(straight)
    assert m['backing_time'] == 0.0 and m['backing_longest'] == 0.0
    # 2 m toward the goal, then 1 m back toward the start over 2 s (0.5 m/s), then on again
    out = np.linspace(-3.0, -1.0, 101)
    back = np.linspace(-1.0, -2.0, 101)[1:]
    on = np.linspace(-2.0, 3.0, 251)[1:]
    xs = np.concatenate([out, back, on])
    reversing = np.stack([xs, np.zeros(len(xs))], axis=1)
    m = _metrics_of(reversing)
    assert m['backing_time'] == pytest.approx(2.0, abs=1e-9)
    assert m['backing_longest'] == pytest.approx(2.0, abs=1e-9)


def test_backing_sums_separate_stretches_and_ignores_a_slow_creep_back():
    goal = (4.0, 0.0)
    # two reversals of 0.4 s each at 0.5 m/s
    xs = np.concatenate([np.linspace(0, 1, 51), np.linspace(1, 0.8, 21)[1:],
                         np.linspace(0.8, 2, 51)[1:], np.linspace(2, 1.8, 21)[1:],
                         np.linspace(1.8, 4, 51)[1:]])
    path = np.stack([xs, np.zeros(len(xs))], axis=1)
    t = np.arange(len(xs)) * DT
    assert backing_time(t, path, goal) == pytest.approx(0.8, abs=1e-9)
    assert longest_backing(t, path, goal) == pytest.approx(0.4, abs=1e-9)
    # creeping back at 0.01 m/s (below the 0.02 m/s noise threshold) is not backing off
    creep = np.stack([1.0 - 0.01 * t, np.zeros(len(t))], axis=1)
    assert backing_time(t, creep, goal) == 0.0


def test_scenario_files_take_the_new_models():
    from friwalk_socnav.scenario_files import parse
    doc = {'name': 'mixed', 'robot': {'start': [-3.0, 0.0, 0.0], 'goal': [3.0, 0.0]},
           'humans': [{'model': 'erratic', 'start': [3.0, 0.0], 'goal': [-4.0, 0.0],
                       'speed': 0.6, 'seed': 4},
                      {'model': 'reactive', 'start': [3.0, 1.5], 'goal': [-4.0, 1.5]}]}
    sc = parse(doc).scenario
    a, b = simulate(sc), simulate(sc)
    assert np.array_equal(a.humans, b.humans)
    with pytest.raises(ValueError, match=r'humans\[0\].*sigmaa'):
        parse(dict(doc, humans=[dict(doc['humans'][0], sigmaa=1.0)]))
