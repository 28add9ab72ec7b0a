"""The speed plan: with several humans, the walker yields along the path the field drives."""
from dataclasses import replace
import math

from friwalk_socnav.core.kinematics import FRIWALK_LIMITS
from friwalk_socnav.core.oval import OvalShape
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import paper_scenarios, protocol_scenarios
from friwalk_socnav.core.simulation import simulate
from friwalk_socnav.core.speed_plan import in_reach, planned_speed, rollout, speed_caps
from friwalk_socnav.core.types import BodyState
from hypothesis import example, given, settings, strategies as st
import pytest

C = Params().controller
SHAPE = OvalShape.from_params(Params().oval)
ROBOT = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
GOAL = (6.0, 0.0)


def caps():
    """Return the caps the plan tries [m/s], fastest first."""
    return speed_caps(C)


def test_rollout_with_no_human_keeps_infinite_clearance():
    assert rollout(ROBOT, GOAL, [], [], C.v_max, C, 4.0) == math.inf


def test_rollout_measures_a_standing_human_on_the_line_and_the_vortex_widens_the_pass():
    # a standing human 3 m ahead, 0.2 m off the line: driving straight passes it at 0.2 m
    human = [(3.0, 0.2, 0.0, 0.0)]
    straight = rollout(ROBOT, GOAL, human, [], C.v_max, C, 8.0)
    assert straight == pytest.approx(0.2, abs=0.06)
    # its vortex, axis back along the path, gamma = +1 (pass on the robot's right, -y side)
    vortex = [(0, 1.0, 0.0, 1, C.k_0 + C.k_u * 0.5, SHAPE)]
    around = rollout(ROBOT, GOAL, human, vortex, C.v_max, C, 8.0)
    assert around > straight + 0.4


def test_a_crossing_human_is_let_through_by_a_slower_cap():
    # two humans cross the line 2 m ahead, reaching it as the walker at 0.5 m/s would
    humans = [(2.0, -2.0, 0.0, 1.0), (2.3, -2.6, 0.0, 1.0)]
    use, cap = planned_speed(ROBOT, GOAL, humans, [], C)
    assert not use and cap < C.v_max
    assert rollout(ROBOT, GOAL, humans, [], cap, C, C.plan_horizon) >= C.plan_clearance
    assert rollout(ROBOT, GOAL, humans, [], C.v_max, C, C.plan_horizon) < C.plan_clearance


def test_at_one_cap_the_plan_yields_by_speed_before_it_swerves():
    # a human crossing from the right: at v_max neither the straight path nor the vortex keeps
    # the clearance; at v_min both do, and the plan keeps the straight one (no waits: rates
    # unknown)
    human = [(1.12, -2.48, 0.06, 0.7)]
    rel = math.hypot(0.06 - 0.5, 0.7)
    vortex = [(0, (0.06 - 0.5) / rel, 0.7 / rel, -1, 8.0, SHAPE)]
    goal = (8.0, 0.0)
    for cap in (C.v_max, C.v_min):
        for with_vortex in ([], vortex):
            kept = rollout(ROBOT, goal, human, with_vortex, cap, C, C.plan_horizon)
            assert (kept >= C.plan_clearance) is (cap == C.v_min)
    assert planned_speed(ROBOT, goal, human, vortex, C) == (False, pytest.approx(C.v_min))


def test_the_rollout_turns_as_the_front_steered_walker_can():
    # heading +x, the goal straight to its left, a standing human 1 m to the left: a walker
    # that could turn on the spot would head at the human; the front steering (turning
    # radius L / tan(delta_max) = 0.39 m) carries it past on an arc
    slow = BodyState(0.0, 0.0, 0.0, 0.1, 0.0)
    human = [(0.0, 1.0, 0.0, 0.0)]
    steered = rollout(slow, (0.0, 5.0), human, [], C.v_max, C, 4.0)
    unicycle = rollout(slow, (0.0, 5.0), human, [], C.v_max,
                       replace(C, steering_turn_limit=False), 4.0)
    assert C.turn_per_speed < math.inf and steered > unicycle + 0.05


def test_humans_out_of_reach_leave_the_walker_at_full_speed():
    far = [(20.0, 5.0, -0.5, 0.0), (-15.0, -8.0, 0.3, 0.3)]
    assert in_reach(ROBOT, far, C.plan_horizon, C.v_max, C.plan_clearance) == []
    assert planned_speed(ROBOT, GOAL, far, [], C) == (False, C.v_max)


@settings(max_examples=60)
@given(st.tuples(st.floats(1.0, 2.5), st.floats(-1.5, 1.5), st.floats(-1.0, 0.0),
                 st.floats(-0.3, 0.3)),
       st.lists(st.tuples(st.floats(0.5, 5.0), st.floats(-3.0, 3.0), st.floats(-1.0, 1.0),
                          st.floats(-1.0, 1.0)), min_size=1, max_size=3),
       st.sampled_from([-1, 1]), st.sampled_from([C.plan_wait_horizon, 0.0]), st.booleans())
# found by a local hunt: the straight path's clearance rounds up to the plan clearance (0.90),
# and a rollout stopped early at 0.905 read as clear although the path later came within
# 0.05 m (the early stop is now at most the clearance)
@example((1.0, 1.0, 0.0, -0.28125), [(0.98828125, 0.0, 0.0, 0.625)], -1, 10.0, False)
@example((1.0, 1.0, 0.0, 0.0), [(0.98828125, 0.0, 0.0, 0.625)], -1, 10.0, False)
def test_the_plan_is_the_first_option_that_keeps_clear_else_the_clearest(first, others, gamma,
                                                                         wait, predictable):
    # the first human, coming toward the walker within reach, is the one whose vortex may act
    c = replace(C, plan_wait_horizon=wait)
    humans = [first] + others
    assert 0 in in_reach(ROBOT, humans, c.plan_horizon, c.v_max, c.plan_clearance)
    vortex = [(0, -1.0, 0.0, gamma, c.k_0 + c.k_u * 0.5, SHAPE)]
    rates = [0.0] * len(humans) if predictable else None
    use, cap = planned_speed(ROBOT, GOAL, humans, vortex, c, rates)

    def least(v, with_vortex, horizon=c.plan_horizon):
        return rollout(ROBOT, GOAL, humans, vortex if with_vortex else [], v, c, horizon)
    # the order tried: straight at v_max, the waits over their horizon (standing last; only
    # for humans known to keep to their prediction), then cap by cap
    # without and with the vortex; the fallback is the clearest of the plan-horizon paths
    order = [(v, w) for v in caps() for w in (False, True)]
    waits = [(v, False, wait) for v in caps()[1:] + [0.0]] if wait > 0.0 and predictable else []
    tried = [(C.v_max, False, c.plan_horizon)] + waits + \
        [(v, w, c.plan_horizon) for v, w in order[1:]]
    found = [t for t in tried if least(*t) >= c.plan_clearance]
    if found:
        assert (cap, use) == found[0][:2]
    else:
        assert round(least(cap, use), 2) == max(round(least(v, w), 2) for v, w in order)


def test_the_plan_waits_for_crossing_humans_before_it_tries_a_vortex():
    # two humans cross the line ahead; the vortex of the first (axis along its walk, the
    # walker passing behind it) would take the walker past at full speed, but a slower cap
    # lets them through on the straight line: the plan waits
    humans = [(2.0, -2.0, 0.0, 1.0), (2.3, -2.6, 0.0, 1.0)]
    vortex = [(0, 0.0, -1.0, 1, C.k_0 + C.k_u * 0.5, SHAPE)]
    assert rollout(ROBOT, GOAL, humans, [], C.v_max, C, C.plan_horizon) < C.plan_clearance
    assert rollout(ROBOT, GOAL, humans, vortex, C.v_max, C, C.plan_horizon) >= C.plan_clearance
    use, cap = planned_speed(ROBOT, GOAL, humans, vortex, C, [0.0, 0.0])
    assert not use and cap < C.v_max
    assert rollout(ROBOT, GOAL, humans, [], cap, C, C.plan_wait_horizon) >= C.plan_clearance
    # without waiting first, the vortex at full speed comes before the slower caps
    assert planned_speed(ROBOT, GOAL, humans, vortex, replace(C, plan_wait_horizon=0.0),
                         [0.0, 0.0]) == (True, C.v_max)


def test_a_wait_is_judged_over_the_longer_horizon():
    # a third human crosses 3.5 m ahead 6.5 s from now: at 0.4 m/s the walker clears the pair
    # and, over 4 s, seems clear, but it would reach that line as the human does
    pair = [(2.0, -2.0, 0.0, 1.0), (2.3, -2.6, 0.0, 1.0)]
    humans = pair + [(3.5, -6.5, 0.0, 1.0)]
    second = caps()[1]
    assert rollout(ROBOT, GOAL, pair, [], second, C, C.plan_wait_horizon) >= C.plan_clearance
    assert rollout(ROBOT, GOAL, humans, [], second, C, C.plan_horizon) >= C.plan_clearance
    assert rollout(ROBOT, GOAL, humans, [], second, C, C.plan_wait_horizon) < C.plan_clearance
    use, cap = planned_speed(ROBOT, GOAL, humans, [], C, [0.0] * 3)
    assert not use and cap < second
    assert rollout(ROBOT, GOAL, humans, [], cap, C, C.plan_wait_horizon) >= C.plan_clearance


def test_the_plan_stands_for_humans_it_can_predict_and_waits_for_no_one_it_cannot():
    # a pair crossing 1 m ahead: creeping at v_min meets them (0.85 m over the wait horizon),
    # standing lets them pass 0.99 m away
    robot = BodyState(0.0, 0.0, 0.0, 0.3, 0.0)
    pair = [(1.0, -1.5, 0.0, 1.0), (1.2, -2.2, 0.0, 1.0)]
    assert rollout(robot, GOAL, pair, [], C.v_min, C, C.plan_wait_horizon) < C.plan_clearance
    assert rollout(robot, GOAL, pair, [], 0.0, C, C.plan_wait_horizon) >= C.plan_clearance
    assert planned_speed(robot, GOAL, pair, [], C, [0.0, 0.05]) == (False, 0.0)
    # one of them has left its constant-velocity prediction, or nothing is known of it: no
    # bet on their walking past, the plan is the one without waits (here: creep at v_min)
    without = planned_speed(robot, GOAL, pair, [], replace(C, plan_wait_horizon=0.0),
                            [0.0, 0.0])
    assert without[1] == pytest.approx(C.v_min)
    for rates in ([0.0, 2 * C.plan_wait_error_rate], None):
        assert planned_speed(robot, GOAL, pair, [], C, rates) == without


def test_a_standing_rollout_stays_where_it_stopped():
    robot = BodyState(0.0, 0.0, 0.0, 0.0, 0.0)
    # a human walking past 1.0 m beside a walker at rest, whatever its goal
    passing = [(3.0, 1.0, -1.0, 0.0)]
    assert rollout(robot, GOAL, passing, [], 0.0, C, 8.0) == pytest.approx(1.0, abs=1e-9)
    moving = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    # from 0.5 m/s it brakes at ACCEL in STEPs (0.3, 0.1, then 0 m/s: 0.08 m), then stands
    ahead = [(20.0, 0.0, 0.0, 0.0)]
    assert rollout(moving, (30.0, 0.0), ahead, [], 0.0, C, 8.0) == pytest.approx(19.92)


def test_the_plan_waits_for_the_crossing_humans_instead_of_swerving_into_them():
    # drawn several-humans scenarios where the straight-line test gives up (a head-on human
    # no speed clears) and the walker swerved into the others: with the plan it yields
    scenarios = protocol_scenarios('several', 57, 0, 'unaware')
    for k in (13, 56):
        planned = simulate(scenarios[k], Params(), limits=FRIWALK_LIMITS).metrics
        straight = simulate(scenarios[k], Params().with_values({'plan_clearance': 0.0}),
                            limits=FRIWALK_LIMITS).metrics
        assert planned['success'] and straight['success']
        assert planned['path_increase_pct'] < 10.0 < 25.0 < straight['path_increase_pct']
        assert planned['min_distance'] >= 0.65
        assert planned['backing_longest'] <= 0.2


@pytest.mark.slow
def test_the_walker_waits_on_its_line_where_it_swerved_before():
    # drawn several-humans scenarios where the plan, trying the vortex before a slower cap,
    # swerved around humans it could wait for: waiting first (standing in 0 and 23, where
    # creeping would meet them), it keeps its line
    scenarios = protocol_scenarios('several', 57, 0, 'unaware')
    for k in (0, 1, 23, 46):
        waited = simulate(scenarios[k], Params(), limits=FRIWALK_LIMITS).metrics
        swerved = simulate(scenarios[k], Params().with_values({'plan_wait_horizon': 0.0}),
                           limits=FRIWALK_LIMITS).metrics
        assert waited['success'] and swerved['success']
        assert waited['path_increase_pct'] < 5.0 < 10.0 < swerved['path_increase_pct']
        assert waited['min_distance'] >= 0.85 > 0.75 > swerved['min_distance']
        assert waited['backing_longest'] <= 0.2


def test_one_human_is_left_to_the_straight_line_test():
    scenario = paper_scenarios()['head_on']
    default = simulate(scenario, Params(), limits=FRIWALK_LIMITS)
    without = simulate(scenario, Params().with_values({'plan_clearance': 0.0}),
                       limits=FRIWALK_LIMITS)
    assert (default.robot == without.robot).all()


def test_the_paper_preset_has_no_plan():
    assert Params().with_values({'preset': 'paper'}).controller.plan_clearance == 0.0
