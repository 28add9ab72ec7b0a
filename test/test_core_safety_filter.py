"""The safety filter: one sampling-based predictive filter on the field's command."""
import math

from friwalk_socnav.core.controller import ProposedController
from friwalk_socnav.core.kinematics import heading_rollout, KinematicLimits, unicycle_step
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.safety_filter import (
    _with_turned, blocks_the_line, candidates, CAP_SHARES, clearances, field_rollout,
    safety_filter, STEP, TIE, turned)
from friwalk_socnav.core.scene import reach_slack
from friwalk_socnav.core.types import BodyState
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

C = Params().controller
LIMITS = KinematicLimits(v_max=C.v_max, v_min=0.0, accel_max=1.0, omega_max=C.omega_max,
                         steering_max=C.steering_max, wheelbase=C.wheelbase,
                         steering_limited=True)
TURN_PER_SPEED = math.tan(C.steering_max) / C.wheelbase
R, T = C.filter_clearance, C.filter_horizon
STEPS = int(round(T / STEP))
TIMES = (T / STEPS) * np.arange(1, STEPS + 1)
GOAL = (6.0, 0.0)


def walker(yaw=0.0, v=0.0, x=0.0, y=0.0):
    """Return the walker's BodyState at (x, y) heading yaw [rad] at speed v [m/s]."""
    return BodyState(x, y, yaw, v * math.cos(yaw), v * math.sin(yaw))


def run(robot, v_f, omega_f, heading_f, humans, rate=None, cap=0.5, line=None, spread=0.0):
    """
    Run the filter with the shipped clearance, horizon and limits.

    line: the goal line's (v, omega, psi); by default the field's own command, so that the
    goal line's plans are the field's at its speed caps.
    """
    field = (v_f, omega_f, heading_f)
    return safety_filter(robot, robot.speed, GOAL, field, field if line is None else line,
                         np.asarray(humans, dtype=float).reshape(-1, 4),
                         None if rate is None else np.asarray(rate, dtype=float), LIMITS,
                         C.k_theta, R, T, cap, spread)


def every_clearance(robot, v_f, heading_f, humans, rate=None, cap=0.5):
    """(v, psi, omega, d) of every candidate plan: the filter's own sets, rolled out."""
    v, psi, omega = candidates(v_f, heading_f, robot.yaw, LIMITS, heading_f)
    px, py = heading_rollout(robot.x, robot.y, robot.yaw, robot.speed, v, psi, C.k_theta,
                             T / STEPS, STEPS, LIMITS, omega)
    rows = np.asarray(humans, dtype=float).reshape(-1, 4)
    return v, psi, omega, clearances(px, py, rows, TIMES,
                                     None if rate is None else np.asarray(rate), cap)


@settings(max_examples=200)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(0.0, 0.5), st.floats(-1.5, 1.5),
       st.floats(-3.2, 3.2), st.booleans())
def test_the_rollout_is_the_simulations_kinematics_step(yaw, v0, v_cmd, omega, heading, arc):
    """heading_rollout = unicycle_step repeated, for an arc and for a held heading alike."""
    dt, steps = 0.2, 12
    px, py = heading_rollout(0.4, -0.3, yaw, v0, [v_cmd], [math.nan if arc else heading],
                             C.k_theta, dt, steps, LIMITS, [omega])
    state, v = BodyState(0.4, -0.3, yaw), v0
    for n in range(steps):
        err = math.remainder(heading - state.yaw, 2.0 * math.pi)
        state = unicycle_step(state, v_cmd, omega if arc else C.k_theta * err, dt, LIMITS, v)
        v = state.speed
        assert px[0, n] == pytest.approx(state.x, abs=1e-9)
        assert py[0, n] == pytest.approx(state.y, abs=1e-9)


@settings(max_examples=100)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(0.0, 0.5), st.floats(-3.2, 3.2))
def test_the_fields_plain_float_rollout_is_the_array_rollout(yaw, v0, v_f, heading):
    robot = BodyState(0.2, 0.1, yaw)
    plain = field_rollout(robot, v0, v_f, heading, C.k_theta, 0.2, 12, LIMITS)
    arrays = heading_rollout(0.2, 0.1, yaw, v0, [v_f], [heading], C.k_theta, 0.2, 12, LIMITS)
    assert np.allclose(plain, arrays, atol=1e-9)


def test_the_rollout_keeps_the_front_steering_limit():
    """Asked to turn on the spot, the front-steered walker turns only as fast as it moves."""
    px, py = heading_rollout(0.0, 0.0, 0.0, 0.0, [0.0, 0.2], [math.nan, math.nan], C.k_theta,
                             0.1, 1, LIMITS, [1.0, 1.0])
    assert px[0, 0] == 0.0 and py[0, 0] == 0.0
    state = unicycle_step(BodyState(0.0, 0.0, 0.0), 0.2, 1.0, 0.1, LIMITS, 0.0)
    assert (px[1, 0], py[1, 0]) == pytest.approx((state.x, state.y), abs=1e-12)
    assert state.yaw == pytest.approx(0.1 * min(C.omega_max, 0.1 * TURN_PER_SPEED))


far_humans = st.lists(st.tuples(st.floats(-20.0, 20.0), st.floats(-20.0, 20.0),
                                st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)),
                      min_size=0, max_size=5)


@settings(max_examples=200)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(-1.0, 1.0), far_humans)
def test_with_nobody_in_reach_the_fields_command_passes_unchanged(yaw, v, omega, humans):
    """Humans out of reach cannot come within R in T: the filter never sees them."""
    robot = walker(yaw, v)
    rows = np.array(humans, dtype=float).reshape(-1, 4)
    near = reach_slack(np.hypot(rows[:, 0], rows[:, 1]), np.hypot(rows[:, 2], rows[:, 3]), T,
                       C.v_max) <= R
    out = run(robot, v, omega, yaw, rows[near])
    if not near.any():
        assert (out.v, out.omega, out.reason) == (v, omega, 'line')
    # and the humans left out really stay R away from every plan the walker can drive
    for h in rows[~near]:
        assert every_clearance(robot, v, yaw, [h])[3].min() >= R


def test_a_command_that_keeps_its_distance_passes_unchanged():
    robot = walker(0.0, 0.5)
    beside = [(3.0, 2.0, -1.0, 0.0)]           # walks past 2 m to the left
    assert run(robot, 0.5, 0.0, 0.0, beside)[:3] == (0.5, 0.0, 'line')
    assert run(robot, 0.5, 0.0, 0.0, [])[:3] == (0.5, 0.0, 'line')


@settings(max_examples=200)
@given(st.floats(0.45, R - 0.02), st.floats(-0.1, 0.1), st.floats(0.0, 0.5),
       st.floats(-1.0, 1.0))
def test_a_human_standing_dead_ahead_inside_the_clearance_is_never_closed_in_on(
        distance, offset, v_f, omega_f):
    """From standstill, whatever the field asks, the plan driven keeps the distance it has."""
    robot = walker(0.0, 0.0)
    human = [(distance, offset, 0.0, 0.0)]
    out = run(robot, v_f, omega_f, 0.0, human)
    now = math.hypot(distance, offset)
    assert out.clearance >= now - TIE - 1e-9
    # the command itself, driven through the walker's step, does not close in either
    state = robot
    for _ in range(STEPS):
        state = unicycle_step(state, out.v, out.omega, T / STEPS, LIMITS)
    if out.reason == 'filter:stop':
        assert out.v == 0.0
    assert math.hypot(state.x - distance, state.y - offset) >= now - TIE - 1e-9 \
        or out.reason == 'filter:swerve'


humans_st = st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(-1.5, 1.5),
                               st.floats(-1.5, 1.5)), min_size=1, max_size=6)


@settings(max_examples=300)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(-1.0, 1.0), st.floats(-0.8, 0.8),
       humans_st)
def test_the_plan_chosen_keeps_the_most_clearance_and_the_walkers_limits(
        yaw, v, omega, turn, humans):
    robot = walker(yaw, v)
    omega = max(-v * TURN_PER_SPEED, min(v * TURN_PER_SPEED, omega))
    heading = yaw + turn
    out = run(robot, v, omega, heading, humans)
    cv, psi, arc, d = every_clearance(robot, v, heading, humans)
    held = ~np.isnan(psi)           # the caps and the swerves, rolled out as the filter does
    assert min(out.clearance, R) >= min(d[held].max(), R) - TIE - 1e-9
    tied = held & (np.minimum(d, R) >= min(d.max(), R) - TIE)
    rows = np.asarray(humans, dtype=float).reshape(-1, 4)
    if tied[:len(CAP_SHARES)].any() and not blocks_the_line(robot, GOAL, rows, R):
        # second in the cost: the goal line (here the field's own heading), the fastest first
        assert out.reason in ('line', 'filter:slow', 'filter:stop')
        assert out.v == pytest.approx(cv[:len(CAP_SHARES)][tied[:len(CAP_SHARES)]].max())
    assert 0.0 <= out.v <= C.v_max
    assert abs(out.omega) <= min(C.omega_max, out.v * TURN_PER_SPEED) + 1e-9 \
        or (out.reason in ('field', 'line') and out.omega == omega)
    if out.reason in ('field', 'line'):
        assert (out.v, out.omega) == (v, omega)
    if out.reason in ('filter:slow', 'filter:stop'):
        assert out.heading == heading and out.v < v
    if out.reason == 'filter:stop':
        assert out.v == 0.0


def test_a_human_crossing_just_ahead_makes_the_walker_give_way():
    robot = walker(0.0, 0.5)
    crossing = [(1.0, -1.0, 0.0, 1.0)]         # crosses the path 1 m ahead in 1 s
    out = run(robot, 0.5, 0.0, 0.0, crossing)
    assert every_clearance(robot, 0.5, 0.0, crossing)[3][0] < 0.5
    assert out.reason != 'field' and out.clearance >= R - TIE


def test_a_human_walking_into_a_standing_walker_makes_it_move_aside():
    robot = walker(0.0, 0.0)
    oncoming = [(2.0, 0.1, -1.0, 0.0)]         # walks into the walker in 2 s
    out = run(robot, 0.0, 0.0, 0.0, oncoming)
    assert out.reason == 'filter:swerve' and out.v > 0.0 and out.omega != 0.0
    assert out.clearance > 0.3


@settings(max_examples=100)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(-1.0, 1.0), humans_st)
def test_zero_widening_is_the_constant_velocity_filter(yaw, v, omega, humans):
    robot = walker(yaw, v)
    assert run(robot, v, omega, yaw, humans) == run(robot, v, omega, yaw, humans,
                                                    rate=[0.0] * len(humans))


def test_a_human_whose_prediction_was_wrong_gets_a_wider_berth():
    robot = walker(0.0, 0.5)
    passing = [(3.0, 0.9, -1.0, 0.0)]           # walks past 0.9 m to the left, head-on
    assert run(robot, 0.5, 0.0, 0.0, passing).reason == 'line'
    out = run(robot, 0.5, 0.0, 0.0, passing, rate=[0.3])
    assert out.reason == 'filter:swerve' and out.omega < 0.0     # steps away to the right
    assert out.clearance > every_clearance(robot, 0.5, 0.0, passing, [0.3])[3][0]


def test_the_controller_reports_the_filters_reason():
    robot = walker(0.0, 0.5)
    human = BodyState(1.0, -1.0, math.pi / 2, 0.0, 1.0)     # crosses 1 m ahead in 1 s
    ctrl = ProposedController(Params())
    command, internals = ctrl.step(robot, [human], (5.0, 0.0), 0.02)
    assert internals.reason.startswith('filter:') and internals.guarded
    far = BodyState(30.0, 0.0, math.pi, -1.0, 0.0)
    _, internals = ProposedController(Params()).step(robot, [far], (5.0, 0.0), 0.02)
    assert internals.reason == 'field' and not internals.guarded


@settings(max_examples=100)
@given(humans_st, st.floats(0.0, 1.5))
def test_the_compiled_hypotheses_are_the_turned_rows_to_the_last_bit(humans, spread):
    rows = np.array(humans, dtype=float)
    expected = np.vstack((rows, turned(rows, spread), turned(rows, -spread)))
    assert np.array_equal(_with_turned(rows, spread), expected)


def test_cap_shares_end_at_standstill():
    assert CAP_SHARES[0] == 1.0 and CAP_SHARES[-1] == 0.0
    assert np.all(np.diff(CAP_SHARES) < 0.0)


# the goal line's plans first --------------------------------------------------------------


def run_line(robot, field, line, humans, rate=None, cap=0.5):
    """Run the filter with a goal line distinct from the field's command."""
    return safety_filter(robot, robot.speed, GOAL, field, line,
                         np.asarray(humans, dtype=float).reshape(-1, 4),
                         None if rate is None else np.asarray(rate, dtype=float), LIMITS,
                         C.k_theta, R, T, cap, C.filter_heading_spread)


def test_retired_safety_parameters_say_what_took_their_place():
    for name, hint in (('guard_radius', 'filter_clearance'), ('plan_clearance', 'speed plan'),
                       ('conflict_clearance', 'conflict test'), ('safety', 'filter')):
        with pytest.raises(ValueError, match=f"'{name}'.*unknown parameter: .*{hint}"):
            Params().with_values({name: 1.0})


def test_with_nobody_in_reach_the_goal_line_is_driven_not_the_vortex():
    """The field turned 40 deg by a vortex; nobody near: the plan straight at the goal."""
    out = run_line(walker(v=0.5), (0.45, 1.0, math.radians(40.0)), (0.5, 0.0, 0.0), [])
    assert (out.v, out.omega, out.reason, out.heading) == (0.5, 0.0, 'line', 0.0)


def test_a_human_crossing_ahead_is_let_through_by_speed_on_the_goal_line():
    """
    A human crosses the goal line 2 m ahead just as the walker would get there.

    The field swerves on the vortex (heading 35 deg); the filter keeps the goal line's
    heading and lowers the speed (or stands): the walker lets the human through.
    """
    human = [2.0, -2.5, 0.0, 0.6]                   # at the line in about 4 s
    out = run_line(walker(v=0.5), (0.4, 1.0, math.radians(35.0)), (0.5, 0.0, 0.0), [human])
    assert out.reason in ('filter:slow', 'filter:stop')
    assert out.heading == 0.0 and out.v < 0.5
    assert out.clearance >= R


def test_a_head_on_human_is_not_waited_for():
    """Standing on the line keeps nobody clear of a human walking at it: the field's plan."""
    human = [3.5, 0.0, -0.6, 0.0]
    field = (0.45, 0.6, math.radians(30.0))
    out = run_line(walker(v=0.5), field, (0.5, 0.0, 0.0), [human])
    assert out.reason in ('field', 'filter:swerve', 'filter:slow')
    assert out.heading != 0.0


def test_a_bounded_arc_turns_at_its_rate_until_its_heading_then_holds_it():
    """heading_rollout's turn_cap: the heading law within the cap, step for step."""
    dt, steps, cap, target = 0.2, 30, 0.3, math.pi / 2
    px, py = heading_rollout(0.0, 0.0, 0.0, 0.5, [0.5], [target], C.k_theta, dt, steps,
                             LIMITS, None, [cap])
    state, v = BodyState(0.0, 0.0, 0.0), 0.5
    for n in range(steps):
        omega = max(-cap, min(cap, C.k_theta * math.remainder(target - state.yaw, 2 * math.pi)))
        state = unicycle_step(state, 0.5, omega, dt, LIMITS, v)
        v = state.speed
        assert (px[0, n], py[0, n]) == pytest.approx((state.x, state.y), abs=1e-9)
    assert state.yaw == pytest.approx(target, abs=1e-3)     # never past it: no curl back


def test_a_human_standing_on_the_goal_line_is_passed_not_waited_for():
    """Standing keeps a standing person clear, and for ever: the field's plan takes over."""
    human = [2.0, 0.1, 0.0, 0.0]
    field = (0.45, 0.6, math.radians(30.0))
    rows = np.array([human])
    assert blocks_the_line(walker(v=0.5), GOAL, rows, R)
    assert not blocks_the_line(walker(v=0.5), GOAL, rows + [0.0, R, 0.0, 0.0], R)
    assert not blocks_the_line(walker(v=0.5), GOAL, rows + [0.0, 0.0, 0.5, 0.0], R)  # away
    # a human walking at the walker: waiting for it ends in its way
    assert blocks_the_line(walker(v=0.5), GOAL, np.array([[4.0, 0.3, -0.6, 0.0]]), R)
    assert not blocks_the_line(walker(v=0.5), GOAL, np.array([[4.0, 1.5, -0.6, 0.0]]), R)
    # one crossing the line ahead walks out of the way: the walker may wait for it
    assert not blocks_the_line(walker(v=0.5), GOAL, np.array([[2.0, -2.0, 0.0, 0.6]]), R)
    out = run_line(walker(v=0.5), field, (0.5, 0.0, 0.0), [human])
    assert out.reason in ('field', 'filter:swerve') and out.v > 0.0


def test_lab_crossing_yields_by_speed_on_the_goal_line():
    """
    The lab crossing is let through on the goal line.

    Every oval's vortex acts in the field, yet the goal line's plans come first: the walker
    keeps the line and slows down (no path increase, no swerve) and passes the human at the
    filter's clearance.
    """
    from friwalk_socnav.core.scenarios import paper_scenarios
    from friwalk_socnav.core.simulation import simulate
    line = simulate(paper_scenarios()['crossing'], Params())
    assert line.metrics['path_increase_pct'] < 0.1
    assert not line.metrics['collision'] and line.metrics['min_distance'] >= R
    assert 'filter:swerve' not in line.reasons
    assert line.metrics['reason_shares']['filter:slow'] > 0.2
