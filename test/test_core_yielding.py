"""The conflict test and yielding by speed: a crossing human is let through, not swerved round."""
import math

from friwalk_socnav.core.kinematics import FRIWALK_LIMITS
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import (LAB_START, paper_scenarios, protocol_scenarios,
                                           Scenario)
from friwalk_socnav.core.simulation import simulate
from friwalk_socnav.core.yielding import (closest_approach, conflicts, MOVING_SPEED, turned,
                                          yield_speed)
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

coordinate = st.floats(-5.0, 5.0)
velocity = st.floats(-1.5, 1.5)


@given(coordinate, coordinate, st.floats(-3.2, 3.2), st.floats(0.0, 0.6), coordinate, coordinate,
       velocity, velocity)
def test_closest_approach_is_the_least_sampled_distance(x, y, heading, s, hx, hy, hvx, hvy):
    humans = np.array([[hx, hy, hvx, hvy]])
    c, t = closest_approach(x, y, heading, [s], humans, 4.0)
    assert t[0, 0] >= 0.0
    if math.hypot(hvx, hvy) <= MOVING_SPEED:
        # a (nearly) standing human is predicted without a horizon: the distance from the
        # origin to the ray q0 + w t, t >= 0, of the relative motion, however long it takes
        qx, qy = x - hx, y - hy
        wx, wy = s * math.cos(heading) - hvx, s * math.sin(heading) - hvy
        w = math.hypot(wx, wy)
        if w > 1e-6 and qx * wx + qy * wy < 0.0:
            expected = abs(qx * wy - qy * wx) / w
        else:
            expected = math.hypot(qx, qy)
        assert c[0, 0] == pytest.approx(expected, abs=1e-6)
        return
    times = np.linspace(0.0, 4.0, 4001)
    rx, ry = x + s * math.cos(heading) * times, y + s * math.sin(heading) * times
    sampled = np.hypot(rx - (hx + hvx * times), ry - (hy + hvy * times))
    assert c[0, 0] <= sampled.min() + 1e-9
    assert c[0, 0] >= sampled.min() - 2e-3         # the samples are 1 ms apart, |w| < 2.2 m/s
    assert t[0, 0] <= 4.0


def test_turned_rotates_the_velocity_only():
    rows = np.array([[1.0, 2.0, 1.0, 0.0]])
    out = turned(rows, math.pi / 2)
    assert out[0] == pytest.approx([1.0, 2.0, 0.0, 1.0])
    assert rows[0, 2] == 1.0                        # the input is not modified


def test_a_human_crossing_ahead_is_let_through_by_slowing_down():
    # the walker at the origin drives along +x; the human crosses x = 2 m at 1 m/s and reaches
    # the walker's line after 2 s, when the walker at 0.5 m/s would be there too
    humans = np.array([[2.0, -2.0, 0.0, 1.0]])
    v = yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0)
    assert 0.1 <= v < 0.5
    c, _ = closest_approach(0.0, 0.0, 0.0, [v, 0.5], humans, 4.0)
    assert c[0, 0] >= 1.2 > c[1, 0]
    speed, conflict, _ = conflicts(0.0, 0.0, (6.0, 0.0), 0.5, 0.1, humans, 1.2, 4.0)
    assert speed == v and not conflict[0]


def test_a_human_coming_head_on_is_not_waited_for():
    # no speed keeps a human walking down the walker's line away: it is passed, not waited for
    humans = np.array([[4.0, 0.1, -1.0, 0.0]])
    assert yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0) == 0.5
    speed, conflict, when = conflicts(0.0, 0.0, (6.0, 0.0), 0.5, 0.1, humans, 1.2, 4.0)
    assert speed == 0.5 and conflict[0]
    assert when[0] == pytest.approx(4.0 / 1.5)


def test_a_standing_human_on_the_line_is_passed_not_crept_up_to():
    # 6 m ahead: within a 4 s horizon any speed up to 1.2 m/s would look safe, and the walker
    # would slow to a crawl toward it; without a horizon no speed is, and it is in conflict
    humans = np.array([[6.0, 0.2, 0.0, 0.0]])
    speed, conflict, _ = conflicts(0.0, 0.0, (10.0, 0.0), 0.5, 0.1, humans, 1.2, 4.0)
    assert speed == 0.5 and conflict[0]


def test_a_human_too_close_to_creep_behind_is_waited_for_standing():
    # the human crosses x = 1.3 m: standing, its line misses the walker by 1.3 m, but even at
    # v_min the walker creeps to within 1.09 m of it before it is past
    humans = np.array([[1.3, -2.0, 0.0, 1.0]])
    c, _ = closest_approach(0.0, 0.0, 0.0, [0.1], humans, 4.0)
    assert c[0, 0] < 1.2
    assert yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0) == 0.5
    assert yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0, stop=True) == 0.0
    speed, conflict, when = conflicts(0.0, 0.0, (6.0, 0.0), 0.5, 0.1, humans, 1.2, 4.0,
                                      stop=True)
    assert speed == 0.0 and not conflict[0]
    assert when[0] == pytest.approx(2.0)             # abreast of the standing walker
    # turned by 0.3 rad one hypothesis walks within 0.7 m of the walker: it does not stand
    assert yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0, 0.3, stop=True) == 0.5


@pytest.mark.parametrize('speed, stands', [(0.15, False), (0.25, True)])
def test_a_human_slower_than_moving_speed_is_not_waited_for(speed, stands):
    # a crossing 1.3 m ahead at a stroll: slower than MOVING_SPEED (0.2 m/s) the human counts
    # as standing, who does not walk out of the way of a walker that waits for it
    humans = np.array([[1.3, -1.0, 0.0, speed]])
    assert (MOVING_SPEED > speed) is not stands
    v = yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0, stop=True)
    assert (v == 0.0) is stands and v in (0.0, 0.5)


def test_standing_is_no_yield_to_a_head_on_or_standing_human():
    # a head-on walker reaches a standing walker as surely as a moving one, whatever the
    # horizon says; a standing human does not move out of the way of one who waits
    for human in ([5.4, 0.1, -1.0, 0.0], [6.0, 0.2, 0.0, 0.0]):
        humans = np.array([human])
        speed, conflict, _ = conflicts(0.0, 0.0, (10.0, 0.0), 0.5, 0.1, humans, 1.2, 4.0,
                                       stop=True)
        assert speed == 0.5 and conflict[0]


@settings(max_examples=200)
@given(coordinate, coordinate, velocity, velocity, st.floats(0.0, 0.6))
def test_the_walker_stands_only_where_standing_keeps_the_clearance(hx, hy, hvx, hvy, spread):
    humans = np.array([[hx, hy, hvx, hvy]])
    moving = yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0, spread)
    v = yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0, spread, stop=True)
    if moving < 0.5:
        assert v == moving                          # a speed that keeps clear is driven
    elif v != 0.5:
        assert v == 0.0 and math.hypot(hvx, hvy) > MOVING_SPEED
        for hypothesis in (humans, turned(humans, spread), turned(humans, -spread)):
            c, _ = closest_approach(0.0, 0.0, 0.0, [0.0], hypothesis, math.inf)
            assert c[0, 0] >= 1.2


def test_the_walker_stands_for_a_crossing_human_it_cannot_creep_behind():
    # the lab crossing with the human 1.25 s later: creeping at v_min would take the walker
    # up to the human's line, so without standing it swerves; standing, it keeps its line
    scenario = Scenario('late_crossing', LAB_START, (3.0, 0.0), [
        {'model': 'crossing', 'point': (0.0, 0.0), 'heading': math.pi / 2, 'speed': 0.5,
         'lead_time': 6.5}], 30.0)
    stands = simulate(scenario, Params(), limits=FRIWALK_LIMITS)
    creeps = simulate(scenario, Params().with_values({'yield_stop': False}),
                      limits=FRIWALK_LIMITS)
    assert stands.metrics['success'] and creeps.metrics['success']
    assert stands.metrics['path_increase_pct'] < 0.5
    assert creeps.metrics['path_increase_pct'] > 3.0
    assert stands.metrics['min_distance'] > creeps.metrics['min_distance'] >= 1.0
    speed = np.hypot(*np.diff(stands.robot[:, :2], axis=0).T) / np.diff(stands.t)
    stood = speed < 1e-6
    assert stood.sum() * 0.02 >= 0.5 and not (np.diff(creeps.robot[:, 0]) < 1e-6).any()
    # it stood before the human's line, while the human was still to its right
    k = np.nonzero(stood)[0]
    assert (stands.robot[k, 0] < -1.2).all() and (stands.humans[k, 0, 1] < 0.0).all()


def test_nobody_near_the_plan_means_full_speed_and_no_conflict():
    humans = np.array([[3.0, 4.0, 1.0, 0.0]])       # walks parallel, 4 m to the side
    speed, conflict, _ = conflicts(0.0, 0.0, (6.0, 0.0), 0.5, 0.1, humans, 1.2, 4.0)
    assert speed == 0.5 and not conflict[0]
    assert yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, np.empty((0, 4)), 1.2, 4.0) == 0.5


@settings(max_examples=200)
@given(coordinate, coordinate, velocity, velocity, st.floats(0.0, 0.6))
def test_a_slower_yield_speed_keeps_the_clearance_for_every_heading_hypothesis(
        hx, hy, hvx, hvy, spread):
    humans = np.array([[hx, hy, hvx, hvy]])
    v = yield_speed(0.0, 0.0, 0.0, 0.5, 0.1, humans, 1.2, 4.0, spread)
    assert 0.1 <= v <= 0.5
    if v < 0.5:
        for hypothesis in (humans, turned(humans, spread), turned(humans, -spread)):
            c, _ = closest_approach(0.0, 0.0, 0.0, [v], hypothesis, 4.0)
            assert c[0, 0] >= 1.2


def test_the_lab_crossing_is_let_through_on_a_straight_line():
    scenario = paper_scenarios()['crossing']
    yields = simulate(scenario, Params(), limits=FRIWALK_LIMITS)
    swerves = simulate(scenario, Params().with_values({'conflict_clearance': 0.0}),
                       limits=FRIWALK_LIMITS)
    assert yields.metrics['success'] and yields.metrics['min_distance'] >= 1.0
    assert yields.metrics['path_increase_pct'] < 0.5
    assert swerves.metrics['path_increase_pct'] > 5.0
    # it waited: slower than v_max for a while, so it arrives later than on the swerve
    assert yields.metrics['time_to_goal'] > swerves.metrics['time_to_goal']
    assert abs(yields.robot[:, 1]).max() < 0.05


@pytest.mark.slow
def test_several_humans_one_vortex_at_a_time_is_shorter_and_collision_free():
    scenarios = protocol_scenarios('several', 12, 0, 'unaware')

    def mean_path(values):
        runs = [simulate(s, Params().with_values(values), limits=FRIWALK_LIMITS).metrics
                for s in scenarios]
        assert not any(m['collision'] for m in runs)
        return np.mean([m['path_increase_pct'] for m in runs])
    one = mean_path({})
    every = mean_path({'vortex_for': 'every'})
    none = mean_path({'conflict_clearance': 0.0})
    assert one < every and one < none
