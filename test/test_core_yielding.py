"""The conflict test and yielding by speed: a crossing human is let through, not swerved round."""
import math

from friwalk_socnav.core.kinematics import FRIWALK_LIMITS
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import paper_scenarios, protocol_scenarios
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
