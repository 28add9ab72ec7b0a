"""The constant-velocity prediction error of each human (core/prediction.py)."""
import math

from friwalk_socnav.core.prediction import PredictionError
from friwalk_socnav.core.types import BodyState
from hypothesis import given, settings, strategies as st
import pytest

DT = 0.02


def straight(x0, y0, vx, vy, steps, t0=0.0):
    """States of a human walking at constant velocity, sampled every DT."""
    return [BodyState(x0 + vx * k * DT, y0 + vy * k * DT, math.atan2(vy, vx), vx, vy,
                      t0 + k * DT) for k in range(steps)]


def turning(speed, omega, steps):
    """States of a human walking a circle at speed [m/s] and turn rate omega [rad/s]."""
    out = []
    for k in range(steps):
        t = k * DT
        yaw = omega * t
        x, y = speed / omega * math.sin(yaw), speed / omega * (1.0 - math.cos(yaw))
        out.append(BodyState(x, y, yaw, speed * math.cos(yaw), speed * math.sin(yaw), t))
    return out


def rates(tracker, states, key='h'):
    return [tracker.update([key], [s])[0] for s in states]


@settings(max_examples=50)
@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5))
def test_a_human_keeping_its_course_has_no_error(x0, y0, vx, vy):
    assert max(rates(PredictionError(1.0, 3.0), straight(x0, y0, vx, vy, 300))) < 1e-9


def test_a_turning_human_has_the_error_of_the_arc_against_its_tangent():
    speed, omega, lag = 1.0, 0.5, 1.0
    out = rates(PredictionError(lag, 3.0), turning(speed, omega, 200))
    assert out[int(0.9 * lag / DT)] == 0.0             # no sample a lag old yet
    # from any point of the circle, the chord after lag against the tangent's straight line
    chord = 2.0 * speed / omega * math.sin(omega * lag / 2.0)
    gap = math.hypot(chord * math.cos(omega * lag / 2.0) - speed * lag,
                     chord * math.sin(omega * lag / 2.0))
    assert out[-1] == pytest.approx(gap / lag, rel=0.05)


def test_the_error_is_remembered_for_the_window_then_forgotten():
    tracker = PredictionError(1.0, 3.0)
    turn = turning(1.0, 0.5, 100)                       # 2 s of turning
    last = turn[-1]
    after = straight(last.x, last.y, last.vx, last.vy, 300, t0=last.stamp + DT)
    out = rates(tracker, turn + after)
    assert out[99] > 0.05
    assert out[99 + int(2.5 / DT)] > 0.05               # within 3 s of the last error
    assert out[-1] < 1e-9                               # 1 s of lag + 3 s of window later


def test_a_tracker_that_reports_zero_velocity_does_not_start_a_prediction():
    tracker = PredictionError(1.0, 3.0)
    walk = straight(0.0, 0.0, 1.0, 0.0, 200)
    first = walk[0]._replace(vx=0.0, vy=0.0)           # no velocity before two positions
    assert max(rates(tracker, [first] + walk[1:])) == 0.0


def test_repeated_stamps_change_nothing_and_older_ones_restart_the_history():
    tracker = PredictionError(1.0, 3.0)
    states = turning(1.0, 0.5, 150)
    before = rates(tracker, states)[-1]
    assert before > 0.0
    assert tracker.update(['h'], [states[-1]]) == [before]            # the same sample again
    stale = BodyState(9.0, 9.0, 0.0, 0.0, 0.0, states[-1].stamp)       # same stamp, moved
    assert tracker.update(['h'], [stale]) == [before]
    assert tracker.update(['h'], [states[10]]) == [0.0]               # the clock went back


def test_a_human_absent_from_a_step_is_forgotten():
    tracker = PredictionError(1.0, 3.0)
    states = turning(1.0, 0.5, 150)
    rates(tracker, states, 'a')
    assert tracker.update(['b'], [states[0]]) == [0.0]
    assert set(tracker.tracks) == {'b'}
    assert tracker.update(['a'], [states[-1]]) == [0.0]


@pytest.mark.parametrize('lag, window', [(0.0, 3.0), (-1.0, 3.0), (1.0, -0.5)])
def test_impossible_settings_are_refused(lag, window):
    with pytest.raises(ValueError, match='prediction error'):
        PredictionError(lag, window)
