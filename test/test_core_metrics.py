"""The evaluation metrics (core/metrics.py) on runs small enough to compute by hand."""
import math

from friwalk_socnav.core.metrics import (BACKING_SPEED, backing_time, evaluate_run,
                                         mean_abs_curvature, summarize)
import numpy as np
import pytest

DT = 0.1


def straight_run(human_offset, steps=41):
    """Return a run along x from 0 to 4 m in 4 s, one human standing `human_offset` m off x=2."""
    t = np.arange(steps) * DT
    robot = np.column_stack((np.linspace(0.0, 4.0, steps), np.zeros(steps)))
    humans = np.tile([[2.0, human_offset]], (steps, 1, 1))
    return t, robot, np.zeros(steps), humans


@pytest.mark.parametrize('offset, collision', [(0.39, True), (0.41, False)])
def test_a_collision_is_a_centre_distance_below_the_collision_radius(offset, collision):
    t, robot, yaw, humans = straight_run(offset)
    m = evaluate_run(t, robot, yaw, humans, (0.0, 0.0), (4.0, 0.0), True, 4.0)
    assert m['min_distance'] == pytest.approx(offset)
    assert m['collision'] is collision
    # reaching the goal is a success only without a collision
    assert m['reached_goal'] and m['success'] is not collision
    assert m['path_increase_pct'] == pytest.approx(0.0, abs=1e-9)


def test_a_run_that_stops_short_pays_for_the_rest_of_the_way():
    t, robot, yaw, humans = straight_run(2.0)
    half = robot[:21]                       # stopped at x = 2 m of a 4 m task
    m = evaluate_run(t[:21], half, yaw[:21], humans[:21], (0.0, 0.0), (4.0, 0.0), False,
                     math.nan)
    assert m['path_increase_pct'] == pytest.approx(0.0, abs=1e-9) and not m['success']
    assert math.isnan(m['time_to_goal'])


def test_turning_on_the_spot_adds_no_curvature():
    # a quarter turn while standing, then 1 m straight: no bend of the path
    xy = np.array([[0.0, 0.0], [0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    yaw = np.array([0.0, math.pi / 2, math.pi / 2, math.pi / 2])
    assert mean_abs_curvature(xy, yaw) == pytest.approx(0.0)
    # the same quarter turn spread over a 1 m arc of radius 2/pi m: curvature pi/2 per metre
    arc = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    assert mean_abs_curvature(arc, np.array([0.0, math.pi / 4, math.pi / 2])) == \
        pytest.approx(math.pi / 2)


@pytest.mark.parametrize('rate, counted', [(2.0 * BACKING_SPEED, True),
                                           (0.5 * BACKING_SPEED, False)])
def test_backing_away_is_the_goal_distance_growing_faster_than_backing_speed(rate, counted):
    # the walker drifts away from a goal 5 m ahead for 1 s at `rate` [m/s]
    t = np.arange(11) * DT
    xy = np.column_stack((-rate * t, np.zeros(11)))
    assert backing_time(t, xy, (5.0, 0.0)) == pytest.approx(1.0 if counted else 0.0)


def test_summary_counts_and_means_over_every_run():
    runs = [{'success': True, 'collision': False, 'path_increase_pct': 2.0,
             'min_distance': 0.9},
            {'success': False, 'collision': True, 'path_increase_pct': 4.0,
             'min_distance': 0.2},
            {'success': False, 'collision': False, 'path_increase_pct': 6.0,
             'min_distance': math.nan}]
    s = summarize(runs)
    assert (s['runs'], s['successes'], s['collisions']) == (3, 1, 1)
    assert s['path_increase_pct_mean'] == pytest.approx(4.0)      # every run, not successes
    assert s['min_distance_mean'] == pytest.approx(0.55)          # NaN (nobody seen) left out
    assert s['min_distance_min'] == pytest.approx(0.2)            # the worst run
