"""The safety filter: one sampling-based predictive filter on the field's command."""
import math

from friwalk_socnav.core.controller import ProposedController
from friwalk_socnav.core.kinematics import heading_rollout, KinematicLimits, unicycle_step
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.safety_filter import (
    candidates, CAP_SHARES, clearances, field_rollout, safety_filter, STEP, TIE)
from friwalk_socnav.core.scene import reach_slack
from friwalk_socnav.core.types import BodyState
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

C = Params().with_values({'safety': 'filter'}).controller
LIMITS = KinematicLimits(v_max=C.v_max, v_min=0.0, accel_max=1.0, omega_max=C.omega_max,
                         steering_max=C.steering_max, wheelbase=C.wheelbase,
                         steering_limited=True)
TURN_PER_SPEED = math.tan(C.steering_max) / C.wheelbase
R, T = C.safety_clearance, C.safety_horizon
STEPS = int(round(T / STEP))
TIMES = (T / STEPS) * np.arange(1, STEPS + 1)
GOAL = (6.0, 0.0)


def walker(yaw=0.0, v=0.0, x=0.0, y=0.0):
    """Return the walker's BodyState at (x, y) heading yaw [rad] at speed v [m/s]."""
    return BodyState(x, y, yaw, v * math.cos(yaw), v * math.sin(yaw))


def run(robot, v_f, omega_f, heading_f, humans, rate=None, cap=0.5):
    """Run the filter with the shipped clearance, horizon and limits."""
    return safety_filter(robot, robot.speed, GOAL, v_f, omega_f, heading_f,
                         np.asarray(humans, dtype=float).reshape(-1, 4),
                         None if rate is None else np.asarray(rate, dtype=float), LIMITS,
                         C.k_theta, R, T, cap)


def every_clearance(robot, v_f, heading_f, humans, rate=None, cap=0.5):
    """(v, psi, omega, d) of every candidate plan: the filter's own sets, rolled out."""
    v, psi, omega = candidates(v_f, heading_f, robot.yaw, LIMITS)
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


def test_the_arcs_span_the_turn_rates_the_walker_can_steer_at_their_speed():
    """At each arc speed the candidates' turn rates reach, and keep within, the steerable limit."""
    v, psi, omega = candidates(0.4, 0.0, 0.0, LIMITS)
    arcs = np.isnan(psi)
    for speed in np.unique(v[arcs]):
        rates = np.abs(omega[arcs & (v == speed)])
        assert rates.max() == pytest.approx(min(C.omega_max, speed * TURN_PER_SPEED))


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
        assert (out.v, out.omega, out.reason) == (v, omega, 'field')
    # and the humans left out really stay R away from every plan the walker can drive
    for h in rows[~near]:
        assert every_clearance(robot, v, yaw, [h])[3].min() >= R


def test_a_command_that_keeps_its_distance_passes_unchanged():
    robot = walker(0.0, 0.5)
    beside = [(3.0, 2.0, -1.0, 0.0)]           # walks past 2 m to the left
    assert run(robot, 0.5, 0.0, 0.0, beside)[:3] == (0.5, 0.0, 'field')
    assert run(robot, 0.5, 0.0, 0.0, [])[:3] == (0.5, 0.0, 'field')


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
    assert min(out.clearance, R) >= min(d.max(), R) - TIE - 1e-9
    if out.reason != 'field' or d[0] < R:
        # second in the cost: of the plans tied on clearance, the closest to the field's
        # command (v, omega), omega being what each plan commands now
        now = [omega if n < len(CAP_SHARES) else arc[n] if math.isnan(psi[n]) else
               C.k_theta * math.remainder(psi[n] - yaw, 2 * math.pi) for n in range(len(cv))]
        limit = np.minimum(C.omega_max, cv * TURN_PER_SPEED)
        now = np.clip(now, -limit, limit)
        close = ((cv - v) / C.v_max) ** 2 + ((now - omega) / C.omega_max) ** 2
        tied = np.minimum(d, R) >= min(d.max(), R) - TIE
        chosen = ((out.v - v) / C.v_max) ** 2 + ((out.omega - omega) / C.omega_max) ** 2
        assert chosen <= close[tied].min() + 1e-5
    assert 0.0 <= out.v <= C.v_max
    assert abs(out.omega) <= min(C.omega_max, out.v * TURN_PER_SPEED) + 1e-9 \
        or (out.reason == 'field' and out.omega == omega)
    if out.reason == 'field':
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


def test_between_two_closing_humans_a_held_heading_keeps_more_than_any_arc():
    """Turning to a new heading, then walking straight, beats every constant arc here."""
    robot = walker(0.0, 0.5)
    pincer = [(1.06, -1.94, -0.39, 1.08), (1.64, 1.74, -0.44, -1.14)]
    v, psi, omega, d = every_clearance(robot, 0.5, 0.0, pincer)
    arcs = np.isnan(psi)
    out = run(robot, 0.5, 0.0, 0.0, pincer)
    assert out.reason == 'filter:swerve'
    assert out.clearance > d[arcs].max() + 0.05


@settings(max_examples=100)
@given(st.floats(-3.2, 3.2), st.floats(0.0, 0.5), st.floats(-1.0, 1.0), humans_st)
def test_zero_widening_is_the_constant_velocity_filter(yaw, v, omega, humans):
    robot = walker(yaw, v)
    assert run(robot, v, omega, yaw, humans) == run(robot, v, omega, yaw, humans,
                                                    rate=[0.0] * len(humans))


def test_a_human_whose_prediction_was_wrong_gets_a_wider_berth():
    robot = walker(0.0, 0.5)
    passing = [(3.0, 0.9, -1.0, 0.0)]           # walks past 0.9 m to the left, head-on
    assert run(robot, 0.5, 0.0, 0.0, passing).reason == 'field'
    out = run(robot, 0.5, 0.0, 0.0, passing, rate=[0.3])
    assert out.reason == 'filter:swerve' and out.omega < 0.0     # steps away to the right
    assert out.clearance > every_clearance(robot, 0.5, 0.0, passing, [0.3])[3][0]


def test_the_controller_reports_the_filters_reason():
    robot = walker(0.0, 0.5)
    human = BodyState(1.5, 0.0, math.pi, -1.0, 0.0)
    ctrl = ProposedController(Params().with_values({'safety': 'filter'}))
    command, internals = ctrl.step(robot, [human], (5.0, 0.0), 0.02)
    assert internals.reason.startswith('filter:') and internals.guarded
    far = BodyState(30.0, 0.0, math.pi, -1.0, 0.0)
    _, internals = ProposedController(Params().with_values({'safety': 'filter'})).step(
        robot, [far], (5.0, 0.0), 0.02)
    assert internals.reason == 'field' and not internals.guarded


def test_cap_shares_end_at_standstill():
    assert CAP_SHARES[0] == 1.0 and CAP_SHARES[-1] == 0.0
    assert np.all(np.diff(CAP_SHARES) < 0.0)


# safety: filter_line, the filter taking over the conflict test and the speed plan -----------

LINE = Params().with_values({'preset': 'filter_line'}).controller


def run_line(robot, field, line, humans, rate=None, cap=0.5):
    """Run the filter with the goal line's plans, at the filter_line preset's values."""
    return safety_filter(robot, robot.speed, GOAL, *field,
                         np.asarray(humans, dtype=float).reshape(-1, 4),
                         None if rate is None else np.asarray(rate, dtype=float), LIMITS,
                         C.k_theta, LINE.safety_clearance, LINE.safety_horizon, cap,
                         line=line, spread=LINE.yield_heading_spread)


def test_the_filter_line_preset_switches_the_conflict_test_and_the_speed_plan_off():
    assert (LINE.safety, LINE.conflict_clearance, LINE.plan_clearance) == (
        'filter_line', 0.0, 0.0)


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
    assert out.clearance >= LINE.safety_clearance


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


def test_lab_crossing_the_filter_alone_yields_by_speed_where_it_used_to_swerve():
    """
    The lab crossing with the conflict test and the speed plan off.

    The plain filter lets every oval's vortex act and swerves (path up several %); with the
    goal line's plans first it keeps the line and slows down: no path increase, no swerve,
    the human passed at the filter's clearance.
    """
    from friwalk_socnav.core.scenarios import paper_scenarios
    from friwalk_socnav.core.simulation import simulate
    scenario = paper_scenarios()['crossing']
    plain = simulate(scenario, Params().with_values({'preset': 'filter_line',
                                                     'safety': 'filter'}))
    line = simulate(scenario, Params().with_values({'preset': 'filter_line'}))
    assert plain.metrics['path_increase_pct'] > 3.0
    assert line.metrics['path_increase_pct'] < 0.1
    assert not line.metrics['collision'] and line.metrics['min_distance'] >= 0.8
    assert 'filter:swerve' not in line.reasons
    assert line.metrics['reason_shares']['filter:slow'] > 0.2
