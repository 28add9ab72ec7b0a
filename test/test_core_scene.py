"""The scene: a control step looks only at the humans within the walker's reach."""
from dataclasses import replace
import math

from friwalk_socnav.core.controller import make_controller
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scene import in_reach, reach_of
from friwalk_socnav.core.types import BodyState
from hypothesis import given, settings, strategies as st

P = Params()
REACH = reach_of(P)
GOAL = (6.0, 0.0)


def beyond_every_bound(reach, speed):
    """Smallest distance [m] out of every bound for a human walking at `speed` [m/s]."""
    return max(r + t * (reach.v_max + speed) for t, r in reach.bounds)


def test_the_reach_is_the_union_of_the_ovals_the_predictive_stages_and_attention():
    c, o = P.controller, P.oval
    (t_oval, r_oval), (t_pred, r_pred), (t_att, r_att) = REACH.bounds
    assert t_oval == o.lookahead_time and r_oval == o.x_t + o.b1 + o.epsilon * o.b1
    assert t_pred == max(c.plan_horizon, c.plan_wait_horizon, c.safety_horizon)
    assert r_pred >= max(c.conflict_clearance, c.plan_clearance, c.safety_clearance)
    assert (t_att, r_att) == (0.0, c.attention_range)
    out_of_view = replace(P, controller=replace(c, attend='in_oval'))
    assert len(reach_of(out_of_view).bounds) == 2


def test_each_bound_keeps_its_humans_and_only_beyond_all_of_them_is_a_human_dropped():
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    standing_far = BodyState(beyond_every_bound(REACH, 0.0) + 0.01, 0.0, 0.0, 0.0, 0.0)
    assert in_reach(robot, [standing_far], REACH) == []
    # walking at 1.2 m/s the same spot is in reach: the bound grows with the human's speed
    walking = standing_far._replace(vx=-1.2)
    assert in_reach(robot, [walking], REACH) == [0]
    for horizon, radius in REACH.bounds:
        d = radius + horizon * REACH.v_max - 0.01           # just inside this bound, standing
        assert in_reach(robot, [BodyState(0.0, d, 0.0, 0.0, 0.0)], REACH) == [0]


def test_a_human_whose_position_or_velocity_is_not_a_number_is_kept():
    robot = BodyState(0.0, 0.0, 0.0, 0.0, 0.0)
    far = 100.0
    assert in_reach(robot, [BodyState(math.nan, far, 0.0, 0.0, 0.0),
                            BodyState(far, far, 0.0, math.nan, 0.0),
                            BodyState(far, far, 0.0, 0.0, 0.0)], REACH) == [0, 1]


@settings(max_examples=40, deadline=None)
@given(x=st.floats(0.5, 4.0), y=st.floats(-1.5, 1.5), vx=st.floats(-1.2, 0.3),
       far_bearing=st.floats(-math.pi, math.pi), far_speed=st.floats(0.0, 1.5),
       far_heading=st.floats(-math.pi, math.pi), steps=st.integers(1, 30))
def test_a_human_out_of_reach_changes_no_command_and_no_decision(
        x, y, vx, far_bearing, far_speed, far_heading, steps):
    near = BodyState(x, y, math.pi, vx, 0.0)
    d = beyond_every_bound(REACH, far_speed) + 0.5
    far = BodyState(d * math.cos(far_bearing), d * math.sin(far_bearing), 0.0,
                    far_speed * math.cos(far_heading), far_speed * math.sin(far_heading))
    alone, crowded = make_controller(P), make_controller(P)
    robot = BodyState(0.0, 0.0, 0.0, 0.4, 0.0)
    for k in range(steps):
        t = 0.05 * k
        a = alone.step(robot, [near._replace(stamp=t)], GOAL, 0.05, ids=['near'])
        b = crowded.step(robot, [far._replace(stamp=t), near._replace(stamp=t)], GOAL, 0.05,
                         ids=['far', 'near'])
        assert a[0] == b[0]
        assert b[1].rho == (-1.0,) + a[1].rho and math.isnan(b[1].axes[0])
        assert b[1].attended == (-1 if a[1].attended < 0 else a[1].attended + 1)
        assert (a[1].z, a[1].u, a[1].reason) == (b[1].z, b[1].u, b[1].reason)
