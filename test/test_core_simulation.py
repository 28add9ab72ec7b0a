"""Closed-loop behaviour of the method on the paper's scenarios and the Table I protocol."""
from dataclasses import replace
import json
import math

from friwalk_socnav.cli.evaluate import METHODS, run_batch
from friwalk_socnav.core.kinematics import (command_path, FRIWALK_LIMITS, KinematicLimits,
                                            unicycle_step)
from friwalk_socnav.core.metrics import evaluate_run, path_increase_pct, summarize
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import paper_scenarios, PROTOCOL, random_scenarios
from friwalk_socnav.core.simulation import simulate, simulate_batch, with_method
from friwalk_socnav.core.types import BodyState
import numpy as np
import pytest

COLLISION_RADIUS = 0.4
SCENARIOS = paper_scenarios()


def run(name, method='proposed', params=None):
    return simulate(SCENARIOS[name], with_method(params or Params(), method))


@pytest.fixture(scope='module')
def table():
    """All three methods on the first 200 scenarios of the protocol, seed 0 (two processes)."""
    return run_batch(random_scenarios(200, seed=0), Params(), METHODS, jobs=2)


def test_the_batch_on_two_processes_is_the_plain_loop():
    # same metrics to the last bit, in the same order (json: a NaN equals a NaN)
    scenarios = random_scenarios(4, seed=3)
    pooled = run_batch(scenarios, Params(), METHODS, jobs=2)
    plain = simulate_batch(scenarios, Params(), METHODS)
    assert json.dumps(pooled, sort_keys=True) == json.dumps(plain, sort_keys=True)


def test_exactly_symmetric_head_on_reaches_goal_without_deadlock():
    r = run('head_on')
    assert r.metrics['reached_goal'] and not r.metrics['collision']
    # no cue at all: z >= 0 picks gamma = -1, the robot moves to its left
    assert r.robot[:, 1].max() > 0.5 and r.robot[:, 1].min() > -0.05


@pytest.mark.parametrize('name, side', [('head_on_drift_right', 1.0),
                                        ('head_on_drift_left', -1.0)])
def test_passing_side_follows_the_humans_drift(name, side):
    r = run(name)
    assert r.metrics['success']
    k = np.nanargmin(np.hypot(*(r.humans[:, 0, :2] - r.robot[:, :2]).T))
    # drift to the robot's right: z > 0, the robot passes with the human on its right
    assert side * (r.robot[k, 1] - r.humans[k, 0, 1]) > 0.3
    assert side * r.z[np.argmax(np.abs(r.z))] > 0


def test_crossing_human_is_passed_behind():
    r = run('crossing')
    assert r.metrics['success']
    # the human walks north along x = 0; when the robot crosses that line the human is
    # already north of it (the robot goes behind the human's back, not in front)
    k = np.argmax(r.robot[:, 0] >= 0.0)
    assert r.robot[k, 0] >= 0.0
    assert r.humans[k, 0, 1] - r.robot[k, 1] > 0.5


@pytest.mark.parametrize('name', ['indecisive', 'several_humans', 'head_on_cooperative'])
def test_paper_scenarios_reach_goal_without_collision(name):
    r = run(name)
    assert r.metrics['success'], r.metrics
    assert r.metrics['min_distance'] > COLLISION_RADIUS


def test_two_agents_agree_and_pass():
    r = run('two_agents')
    assert r.metrics['success'] and r.metrics['min_distance'] > 2 * COLLISION_RADIUS
    assert r.humans.shape[1] == 1      # the other walker is recorded as a body


def test_same_scenario_same_run():
    a, b = run('several_humans'), run('several_humans')
    assert np.array_equal(a.robot, b.robot) and a.metrics == b.metrics


def test_protocol_scenarios_are_collisions_if_the_robot_went_straight():
    limits = KinematicLimits(v_max=PROTOCOL['robot_speed'], accel_max=PROTOCOL['robot_accel'])
    for sc in random_scenarios(40, seed=3):
        robot = BodyState(*sc.robot_start)
        h = sc.humans[0]
        hx, hy = h['start']
        heading = math.atan2(h['goal'][1] - hy, h['goal'][0] - hx)
        closest = math.inf
        for k in range(int(sc.duration / 0.02)):
            t = k * 0.02
            px = hx + h['speed'] * t * math.cos(heading)
            py = hy + h['speed'] * t * math.sin(heading)
            closest = min(closest, math.hypot(px - robot.x, py - robot.y))
            robot = unicycle_step(robot, PROTOCOL['robot_speed'], 0.0, 0.02, limits)
        assert closest < COLLISION_RADIUS, sc.description


def test_protocol_is_deterministic_per_seed():
    a = [s.description for s in random_scenarios(20, seed=5)]
    assert a == [s.description for s in random_scenarios(20, seed=5)]
    assert a != [s.description for s in random_scenarios(20, seed=6)]
    assert a[:10] == [s.description for s in random_scenarios(10, seed=5)]


@pytest.mark.slow
def test_proposed_never_collides_in_200_protocol_scenarios(table):
    runs = table['proposed']
    assert len(runs) == 200
    worst = min(r['min_distance'] for r in runs)
    assert worst > COLLISION_RADIUS
    assert all(r['success'] for r in runs)


@pytest.mark.slow
def test_table_one_ordering(table):
    s = {m: summarize(runs) for m, runs in table.items()}
    inc = {m: v['path_increase_pct_mean'] for m, v in s.items()}
    dmin = {m: v['min_distance_mean'] for m, v in s.items()}
    assert inc['opinion'] < inc['proposed'] < inc['ovals']
    assert dmin['opinion'] < dmin['proposed'] < dmin['ovals']


def test_metrics_of_a_known_path():
    t = np.arange(11) * 0.1
    xy = np.stack([np.linspace(0.0, 1.0, 11), np.zeros(11)], axis=1)
    humans = np.full((11, 1, 2), np.nan)
    humans[:, 0, 0], humans[:, 0, 1] = 0.5, 1.0     # a human standing 1 m beside the path
    m = evaluate_run(t, xy, np.zeros(11), humans, (0.0, 0.0), (1.0, 0.0), True, 1.0)
    assert m['path_increase_pct'] == pytest.approx(0.0, abs=1e-9)
    assert m['min_distance'] == pytest.approx(1.0)
    assert not m['collision'] and m['success']
    assert m['personal_time_share'] > 0 and m['intimate_time_share'] == 0
    assert m['mean_abs_curvature'] == pytest.approx(0.0)
    detour = np.array([[0.0, 0.0], [0.5, 0.5], [1.0, 0.0]])
    assert path_increase_pct(detour, (0, 0), (1, 0)) == pytest.approx(100 * (math.sqrt(2) - 1))


def test_the_simulated_walker_runs_the_robots_planner_loop():
    # one road (issue 29): the simulation runs the planner loop the robot runs, so a person
    # the tracking loses close ahead (here a recorded pedestrian annotated for 1 s only) is
    # remembered and stopped for, as on the robot; the controller alone forgot them
    from friwalk_socnav.core.simulation import Scenario
    lost = {'model': 'replay', 't': [0.0, 1.0], 'x': [0.45, 0.45], 'y': [0.0, 0.0]}
    sc = Scenario('lost_close_ahead', (0.0, 0.0, 0.0), (4.0, 0.0), [lost], 4.0)
    run = simulate(sc, Params())
    assert np.all(run.command[:, :2] == 0.0)
    assert np.hypot(*(run.robot[-1, :2] - run.robot[0, :2])) < 1e-9
    beside = dict(lost, y=[1.5, 1.5])             # the same beside the path: it drives on
    assert simulate(replace(sc, humans=[beside]), Params()).robot[-1, 0] > 0.5


def test_every_step_says_which_stage_decided_it_and_the_metrics_give_the_shares():
    run = simulate(paper_scenarios()['head_on'], Params())
    assert len(run.reasons) == len(run.t) and run.reasons[-1] == 'loop:at_goal'
    shares = run.metrics['reason_shares']
    assert sum(shares.values()) == pytest.approx(1.0)
    assert shares['loop:at_goal'] == pytest.approx(1 / len(run.t))
    lost = {'model': 'replay', 't': [0.0, 1.0], 'x': [0.45, 0.45], 'y': [0.0, 0.0]}
    from friwalk_socnav.core.simulation import Scenario
    held = simulate(Scenario('held', (0.0, 0.0, 0.0), (4.0, 0.0), [lost], 2.0), Params())
    assert set(held.reasons) == {'loop:human_too_close'}


def test_the_command_path_is_the_simulations_walk_holding_the_command():
    state = BodyState(1.0, -0.5, 0.3, 0.2 * math.cos(0.3), 0.2 * math.sin(0.3))
    xs, ys = command_path(state, 0.5, 0.4, 2.5, 0.1, FRIWALK_LIMITS)
    assert len(xs) == len(ys) == 26 and (xs[0], ys[0]) == (1.0, -0.5)
    walked = state
    for k in range(25):
        walked = unicycle_step(walked, 0.5, 0.4, 0.1, FRIWALK_LIMITS)
        assert (xs[k + 1], ys[k + 1]) == pytest.approx((walked.x, walked.y), abs=1e-9)
    # a zero command from standing stays where the walker is
    still = BodyState(1.0, -0.5, 0.3, 0.0, 0.0)
    xs, ys = command_path(still, 0.0, 0.0, 2.5, 0.1, FRIWALK_LIMITS)
    assert set(xs) == {1.0} and set(ys) == {-0.5}
