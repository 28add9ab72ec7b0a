"""The clearance guard: a last-resort safety filter on the proposed controller's command."""
import math

from friwalk_socnav.core.controller import ProposedController
from friwalk_socnav.core.guard import (_nominal_clearance, arc_points, candidate_arcs, guarded,
                                       HEADING_GAIN, HEADING_OFFSETS, heading_turns,
                                       predicted_clearance)
from friwalk_socnav.core.kinematics import (
    FRIWALK_LIMITS, KinematicLimits, sinc, sinc_array, unicycle_step)
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import protocol_scenarios
from friwalk_socnav.core.simulation import simulate
from friwalk_socnav.core.types import BodyState
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

C = Params().controller
TURN_PER_SPEED = math.tan(C.steering_max) / C.wheelbase
TIMES = np.linspace(2.5 / 12, 2.5, 12)


def guard(robot, v, omega, humans, radius=0.7):
    """(v, omega, active) of the guard with the shipped limits."""
    return guard_plan(robot, v, omega, humans, radius)[:3]


def guard_plan(robot, v, omega, humans, radius=0.7):
    """(v, omega, active, predicted clearance of the plan chosen) with the shipped limits."""
    return guarded(robot, v, omega, np.asarray(humans, dtype=float).reshape(-1, 4), radius,
                   2.5, C.v_max, C.omega_max, TURN_PER_SPEED)


# Both sides use the chord form p + v t sinc(omega t / 2) (cos, sin)(yaw + omega t / 2), exact
# as omega -> 0 (kinematics.sinc). Bound of the difference: each of the 50 unicycle steps
# rounds its position by a few ulp of |p| < 1 m (eps = 2.2e-16: ~4 eps ~ 1e-15 m) and its heading
# by a few ulp of |yaw| < pi (~1e-15 rad), which the rest of the path (< 0.7 m) turns into
# < 1e-15 m; 50 steps give < 1e-13 m. The old v / omega form missed by 1e-7 m at omega ~ 6e-8.
ARC_TOLERANCE = 1e-13
"""|arc point - 50 composed unicycle steps| bound [m] (see above)."""


@given(st.floats(-3.0, 3.0), st.floats(0.0, 0.7),
       st.one_of(st.floats(-1.2, 1.2), st.floats(-1e-6, 1e-6), st.sampled_from([5.96e-08])))
def test_arc_points_follow_the_unicycle(yaw, v, omega):
    limits = KinematicLimits(accel_max=1e9, omega_max=10.0, v_max=10.0)
    state = BodyState(0.3, -0.2, yaw, v * math.cos(yaw), v * math.sin(yaw))
    for _ in range(50):
        state = unicycle_step(state, v, omega, 0.02, limits)
    px, py = arc_points(0.3, -0.2, yaw, [v], [omega], [1.0])
    assert abs(px[0, 0] - state.x) <= ARC_TOLERANCE
    assert abs(py[0, 0] - state.y) <= ARC_TOLERANCE


@given(st.floats(-1e-3, 1e-3))
def test_sinc_is_continuous_at_the_series_threshold(x):
    exact = math.sin(x) / x if x else 1.0
    assert sinc(x) == pytest.approx(exact, rel=4e-16, abs=0.0)
    assert sinc_array(np.array([x]))[0] == sinc(x)


def test_turns_to_a_new_heading_follow_the_unicycle():
    speeds, turns, half, reach = heading_turns(C.v_max, C.omega_max, TURN_PER_SPEED, TIMES)
    assert len(speeds) == 24 and np.all(speeds > 0.0)
    limits = KinematicLimits(accel_max=1e9, omega_max=10.0, v_max=10.0)
    for k in (0, 5, 14, 20, 23):
        limit = min(C.omega_max, speeds[k] * TURN_PER_SPEED)
        target = math.atan2(*reversed(_final_direction(half[k], reach[k])))
        state = BodyState(0.0, 0.0, 0.0, speeds[k], 0.0)
        t, points = 0.0, []
        for sample in TIMES:
            steps = math.ceil((sample - t) / 0.001)
            for _ in range(steps):
                w = max(-limit, min(limit, HEADING_GAIN * (_target(k) - state.yaw)))
                state = unicycle_step(state, speeds[k], w, (sample - t) / steps, limits)
            t = sample
            points.append((state.x, state.y))
        points = np.array(points)
        assert np.allclose(reach[k] * np.cos(half[k]), points[:, 0], atol=5e-4)
        assert np.allclose(reach[k] * np.sin(half[k]), points[:, 1], atol=5e-4)
        assert abs(turns[k]) == pytest.approx(min(limit, HEADING_GAIN * abs(_target(k))))
        if k >= len(speeds) - len(HEADING_OFFSETS):    # at v_max: turned, then straight on
            assert target == pytest.approx(_target(k), abs=0.02)


def _target(k):
    """Heading offset [rad] of candidate k of heading_turns (speeds outer, offsets inner)."""
    return float(HEADING_OFFSETS[k % len(HEADING_OFFSETS)])


def _final_direction(half, reach):
    """Direction (dx, dy) of the last leg of a sampled candidate."""
    x, y = reach * np.cos(half), reach * np.sin(half)
    return x[-1] - x[-2], y[-1] - y[-2]


def test_between_two_closing_humans_a_turn_keeps_more_than_any_arc():
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    pincer = np.array([(1.06, -1.94, -0.39, 1.08), (1.64, 1.74, -0.44, -1.14)])
    speeds, turns = candidate_arcs(C.v_max, C.omega_max, TURN_PER_SPEED)
    best_arc = predicted_clearance(robot, speeds, turns, pincer, TIMES).max()
    v, omega, active, chosen = guard_plan(robot, 0.5, 0.0, pincer)
    assert active and best_arc < 0.55
    assert chosen > best_arc + 0.05


def test_a_command_that_keeps_its_distance_passes_unchanged():
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    beside = [(3.0, 2.0, -1.0, 0.0)]           # walks past 2 m to the left
    assert guard(robot, 0.5, 0.0, beside) == (0.5, 0.0, False)
    assert guard(robot, 0.5, 0.0, []) == (0.5, 0.0, False)
    far = [(20.0, 0.0, -1.0, 0.0)]             # on the line, but out of reach for 2.5 s
    assert guard(robot, 0.5, 0.0, far) == (0.5, 0.0, False)


def test_a_human_crossing_just_ahead_makes_the_walker_give_way():
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    crossing = [(1.0, -1.0, 0.0, 1.0)]         # crosses the path 1 m ahead in 1 s
    v, omega, active, chosen = guard_plan(robot, 0.5, 0.0, crossing)
    assert active
    nominal = predicted_clearance(robot, [0.5], [0.0], np.array(crossing), TIMES)[0]
    assert nominal < 0.5 and chosen >= 0.7 - 0.01


def test_a_human_walking_into_a_standing_walker_makes_it_move_aside():
    robot = BodyState(0.0, 0.0, 0.0)
    oncoming = [(2.0, 0.1, -1.0, 0.0)]         # walks into the walker in 2 s
    v, omega, active, chosen = guard_plan(robot, 0.0, 0.0, oncoming)
    assert active and v > 0.0 and omega != 0.0
    assert chosen > 0.3


humans_st = st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(-1.5, 1.5),
                               st.floats(-1.5, 1.5)), min_size=1, max_size=6)


@settings(max_examples=300)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(-1.0, 1.0), humans_st)
def test_the_guard_never_lowers_the_clearance_and_stays_within_the_walkers_limits(
        yaw, v, omega, humans):
    robot = BodyState(0.0, 0.0, yaw, v * math.cos(yaw), v * math.sin(yaw))
    omega = max(-v * TURN_PER_SPEED, min(v * TURN_PER_SPEED, omega))
    gv, gomega, active, after = guard_plan(robot, v, omega, humans)
    rows = np.array(humans, dtype=float)
    before = predicted_clearance(robot, [v], [omega], rows, TIMES)[0]
    assert after >= min(before, 0.7) - 0.01 - 1e-9
    assert 0.0 <= gv <= C.v_max
    assert abs(gomega) <= min(C.omega_max, gv * TURN_PER_SPEED) + 1e-9
    if not active:
        assert (gv, gomega) == (v, omega)


def several_case():
    """Return a several-humans draw (seed 7, index 1) in which the vortices alone hit a human."""
    return protocol_scenarios('several', 30, 7, 'unaware')[1]


def test_the_guard_avoids_the_collision_the_vortices_alone_run_into():
    scenario = several_case()
    # the vortices alone: no guard, and no speed plan (which keeps clear of this one too)
    unguarded = simulate(scenario, Params().with_values({'safety_clearance': 0.0,
                                                         'plan_clearance': 0.0}),
                         limits=FRIWALK_LIMITS)
    guarded_run = simulate(scenario, Params(), limits=FRIWALK_LIMITS)
    assert unguarded.metrics['collision']
    assert not guarded_run.metrics['collision'] and guarded_run.metrics['success']
    assert guarded_run.metrics['min_distance'] > 0.5


def test_the_guard_reports_itself_and_is_off_in_the_paper_preset():
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    human = BodyState(1.5, 0.0, math.pi, -1.0, 0.0)
    ctrl = ProposedController(Params())
    _, internals = ctrl.step(robot, [human], (5.0, 0.0), 0.02)
    assert internals.guarded
    paper = Params().with_values({'preset': 'paper'})
    assert paper.controller.safety_clearance == 0.0
    _, internals = ProposedController(paper).step(robot, [human], (5.0, 0.0), 0.02)
    assert not internals.guarded


@settings(max_examples=200)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(-1.0, 1.0),
       st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(-1.5, 1.5),
                          st.floats(-1.5, 1.5)), min_size=1, max_size=4))
def test_the_plain_float_test_of_the_fields_arc_matches_the_arrays(yaw, v, omega, rows):
    """guarded() tests the field's own arc in plain floats: the same d as predicted_clearance."""
    robot = BodyState(0.3, -0.2, yaw)
    expected = predicted_clearance(robot, [v], [omega], np.array(rows), TIMES)[0]
    assert _nominal_clearance(robot, v, omega, rows, tuple(TIMES)) == pytest.approx(
        expected, abs=1e-9)


@settings(max_examples=200)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(-1.0, 1.0),
       st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(-1.5, 1.5),
                          st.floats(-1.5, 1.5), st.floats(0.0, 0.6)), min_size=1, max_size=4),
       st.floats(0.0, 0.8))
def test_the_widened_plain_float_test_matches_the_arrays(yaw, v, omega, rows, cap):
    """With growth rates, d counts each distance less min(g t, cap), in both forms."""
    robot = BodyState(0.3, -0.2, yaw)
    humans, growth = [r[:4] for r in rows], [r[4] for r in rows]
    expected = predicted_clearance(robot, [v], [omega], np.array(humans), TIMES, growth, cap)[0]
    assert _nominal_clearance(robot, v, omega, humans, tuple(TIMES), growth, cap) == \
        pytest.approx(expected, abs=1e-9)
    plain = predicted_clearance(robot, [v], [omega], np.array(humans), TIMES)[0]
    assert plain - cap - 1e-9 <= expected <= plain + 1e-9


@settings(max_examples=100)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(-1.0, 1.0), humans_st)
def test_zero_growth_is_the_constant_velocity_guard(yaw, v, omega, humans):
    robot = BodyState(0.0, 0.0, yaw, v * math.cos(yaw), v * math.sin(yaw))
    omega = max(-v * TURN_PER_SPEED, min(v * TURN_PER_SPEED, omega))
    rows = np.asarray(humans, dtype=float)
    plain = guarded(robot, v, omega, rows, 0.7, 2.5, C.v_max, C.omega_max, TURN_PER_SPEED)
    zero = guarded(robot, v, omega, rows, 0.7, 2.5, C.v_max, C.omega_max, TURN_PER_SPEED,
                   growth=[0.0] * len(humans), growth_cap=0.5)
    assert zero == plain


def test_a_human_whose_prediction_was_wrong_gets_a_wider_berth():
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    passing = [(3.0, 0.9, -1.0, 0.0)]           # walks past 0.9 m to the left, head-on
    limits = (0.7, 2.5, C.v_max, C.omega_max, TURN_PER_SPEED)
    assert guarded(robot, 0.5, 0.0, np.array(passing), *limits)[2] is False
    v, omega, active, chosen = guarded(robot, 0.5, 0.0, np.array(passing), *limits,
                                       growth=[0.3], growth_cap=0.5)
    assert active and omega < 0.0              # steps away to the right
    assert chosen > predicted_clearance(robot, [0.5], [0.0], np.array(passing), TIMES,
                                        [0.3], 0.5)[0]
    # in a crowd (more humans within reach than growth_max_humans) the widening is off
    crowd = passing + [(-1.4, -1.4, 0.0, 0.0), (-1.4, 1.4, 0.0, 0.0)]     # standing behind
    plain = guarded(robot, 0.5, 0.0, np.array(crowd), *limits)
    widened = [guarded(robot, 0.5, 0.0, np.array(crowd), *limits, growth=[0.3, 0.3, 0.3],
                       growth_cap=0.5, growth_max_humans=most) for most in (2, 3)]
    assert widened[0] == plain and widened[1] != plain


@pytest.mark.slow
def test_the_widening_only_acts_for_humans_who_leave_their_course():
    """Unaware humans keep their course: the runs are the same with the widening on or off."""
    off = Params().with_values({'guard_growth_gain': 0.0})
    for scenario in (protocol_scenarios('single', 3, 0, 'unaware')
                     + protocol_scenarios('several', 2, 0, 'unaware')):
        on_run = simulate(scenario, Params(), limits=FRIWALK_LIMITS)
        off_run = simulate(scenario, off, limits=FRIWALK_LIMITS)
        assert np.array_equal(on_run.robot, off_run.robot)


def test_the_widening_escapes_the_wanderer_the_constant_velocity_guard_runs_into():
    """
    Erratic seed 0, draw 177: the human turns toward the walker's side after the sense is held.

    Predicted at constant velocity, the guard stops the walker 1.1 m from it and then drives
    across its front; with the widening from its observed prediction error it keeps away.
    """
    scenario = protocol_scenarios('single', 178, 0, 'erratic')[177]
    plain = simulate(scenario, Params().with_values({'guard_growth_gain': 0.0}),
                     limits=FRIWALK_LIMITS)
    widened = simulate(scenario, Params(), limits=FRIWALK_LIMITS)
    assert plain.metrics['collision']
    assert widened.metrics['success'] and widened.metrics['min_distance'] > 0.8
