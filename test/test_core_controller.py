"""The combined controller (Algorithm 1), the baselines and the FriWalk kinematics."""
import math

from friwalk_socnav.core.baselines import boldrer_side, OvalsOnlyController
from friwalk_socnav.core.controller import make_controller, ProposedController
from friwalk_socnav.core.controller_base import goal_attraction
from friwalk_socnav.core.kinematics import KinematicLimits, steering_angle, unicycle_step
from friwalk_socnav.core.oval import OvalShape, vortex_field_along
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.simulation import with_method
from friwalk_socnav.core.types import BodyState
import pytest

GOAL = (5.0, 0.0)


def params(**values):
    return Params().with_values(values)


def test_no_human_drives_straight_to_goal_at_cruise_speed():
    c = ProposedController()
    cmd, internals = c.step(BodyState(0.0, 0.0, 0.0), [], GOAL, 0.02)
    assert cmd.v == pytest.approx(c.params.controller.v_max)
    assert cmd.omega == pytest.approx(0.0) and cmd.steering == pytest.approx(0.0)
    assert internals.attended == -1 and internals.gamma == 0


def test_turn_rate_saturates_and_steering_matches_bicycle_model():
    p = params()
    c = ProposedController(p)
    c_ = p.controller
    cmd, _ = c.step(BodyState(0.0, 0.0, 0.0), [], (3.0, 3.0), 0.02)   # goal 45 deg left
    assert cmd.v > 0.0
    # the turn rate is what the front steering allows at this speed, and at most omega_max
    feasible = cmd.v * math.tan(c_.steering_max) / c_.wheelbase
    assert cmd.omega == pytest.approx(min(c_.omega_max, feasible))
    assert cmd.steering == pytest.approx(math.atan(c_.wheelbase * cmd.omega / cmd.v))
    assert cmd.steering <= c_.steering_max + 1e-12
    free = ProposedController(params(steering_turn_limit=False))
    cmd, _ = free.step(BodyState(0.0, 0.0, 0.0), [], (3.0, 3.0), 0.02)
    assert cmd.omega == pytest.approx(c_.omega_max)           # the paper's unicycle
    expected = math.atan(c_.wheelbase * cmd.omega / cmd.v)
    assert cmd.steering == pytest.approx(min(expected, c_.steering_max))


def test_stops_at_goal():
    c = ProposedController()
    cmd, internals = c.step(BodyState(4.95, 0.0, 0.0), [], GOAL, 0.02)
    assert internals.at_goal and cmd.v == 0.0 and cmd.omega == 0.0


@pytest.mark.parametrize('share, at_goal', [(0.9, True), (1.1, False)])
def test_the_goal_is_reached_within_goal_tolerance(share, at_goal):
    c = ProposedController()
    tolerance = c.params.controller.goal_tolerance
    cmd, internals = c.step(BodyState(GOAL[0] - share * tolerance, 0.0, 0.0), [], GOAL, 0.02)
    assert bool(internals.at_goal) == at_goal and (cmd.v == 0.0) == at_goal


@pytest.mark.parametrize('share', [0.5, 0.8, 1.0, 2.0])
def test_speed_ramps_down_linearly_within_slowdown_radius(share):
    # facing the goal, no human: v = v_max min(1, d / slowdown_radius), never below v_min
    c = ProposedController()
    c_ = c.params.controller
    d = share * c_.slowdown_radius
    cmd, _ = c.step(BodyState(GOAL[0] - d, 0.0, 0.0), [], GOAL, 0.02)
    assert cmd.v == pytest.approx(max(c_.v_max * min(1.0, share), c_.v_min))


def test_human_outside_oval_exerts_no_field():
    for p in (Params(), params(preset='paper')):
        c = ProposedController(p)
        reach = OvalShape.from_params(p.oval).reach
        far = BodyState(reach + 0.1, 0.0, math.pi)       # beyond x_t + b1
        cmd, internals = c.step(BodyState(0.0, 0.0, 0.0), [far], (10.0, 0.0), 0.02)
        assert internals.rho[0] < 0 and not c.encounters
        assert cmd.omega == pytest.approx(0.0)
    # the paper attends only to a human whose oval holds the robot; the default forms its
    # opinion about the most urgent human in view before the oval is reached
    assert internals.attended == -1


def run_encounter(human_yaw, steps=60, method='proposed'):
    c = make_controller(with_method(Params(), method))
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)          # walking at the human, who stands
    reach = OvalShape.from_params(Params().oval).reach
    human = BodyState(0.8 * reach, 0.0, human_yaw)     # inside the oval, straight ahead
    out = None
    for _ in range(steps):
        out = c.step(robot, [human], (10.0, 0.0), 0.02)
    return out


def test_human_drifting_to_robots_right_gives_positive_opinion_and_left_turn():
    cmd, internals = run_encounter(math.pi + 0.25)
    assert internals.attended == 0
    assert internals.z > 0 and internals.gamma == -1
    assert cmd.omega > 0                       # robot turns to its left


def test_mirror_human_drifting_to_robots_left():
    cmd, internals = run_encounter(math.pi - 0.25)
    assert internals.z < 0 and internals.gamma == 1
    assert cmd.omega < 0


def test_mirror_symmetry_of_the_whole_step():
    a_cmd, a = run_encounter(math.pi + 0.25)
    b_cmd, b = run_encounter(math.pi - 0.25)
    assert a.z == pytest.approx(-b.z) and a_cmd.omega == pytest.approx(-b_cmd.omega)


def test_human_behind_the_robot_is_not_attended():
    behind = BodyState(-2.0, 0.0, 0.0)
    c = ProposedController(params(hold_in_oval=False, preset='paper'))
    _, internals = c.step(BodyState(0.0, 0.0, 0.0), [behind], GOAL, 0.02)
    assert internals.rho[0] > 0 and internals.attended == -1
    c = ProposedController(params(hold_in_oval=False))
    _, internals = c.step(BodyState(0.0, 0.0, 0.0), [behind], GOAL, 0.02)
    assert internals.attended == -1


def test_attended_is_the_closest_in_view():
    c = ProposedController()
    humans = [BodyState(3.0, 0.5, math.pi), BodyState(2.0, -0.3, math.pi),
              BodyState(-1.0, 0.0, 0.0)]
    _, internals = c.step(BodyState(0.0, 0.0, 0.0), humans, (10.0, 0.0), 0.02)
    assert internals.attended == 1


def test_copy_and_reset_keep_state_independent():
    c = ProposedController()
    for _ in range(30):
        c.step(BodyState(0.0, 0.0, 0.0), [BodyState(2.5, 0.0, math.pi + 0.2)], GOAL, 0.02)
    twin = c.copy()
    c.reset()
    assert c.opinion.z == c.params.opinion.z_initial and twin.opinion.z > 0


def test_many_humans_step_is_finite():
    humans = [BodyState(1.0 + 0.3 * k, (-1) ** k * 0.2 * k, math.pi) for k in range(50)]
    for method in ('proposed', 'opinion', 'ovals'):
        cmd, internals = make_controller(with_method(Params(), method)).step(
            BodyState(0.0, 0.0, 0.0), humans, GOAL, 0.02)
        assert all(math.isfinite(v) for v in (cmd.v, cmd.omega, cmd.steering))
        assert len(internals.rho) in (0, 50)


def test_opinion_only_baseline_heading_law():
    p = Params()
    c = make_controller(with_method(p, 'opinion'))
    cmd, internals = c.step(BodyState(0.0, 0.0, 0.3), [], GOAL, 0.02)
    assert cmd.omega == pytest.approx(p.controller.k_r * math.sin(-0.3))
    assert cmd.v == pytest.approx(p.controller.v_max)


def test_boldrer_side_prefers_the_goal_side_and_passing_behind():
    robot = BodyState(0.0, 0.0, 0.0)
    standing = BodyState(2.0, 0.0, math.pi)
    # goal to the robot's right (-y): h_perp for this pair points -y, so gamma = +1
    assert boldrer_side(robot, standing, (5.0, -2.0)) == 1
    assert boldrer_side(robot, standing, (5.0, 2.0)) == -1
    # a human walking toward the robot's left (+y): go the other way (behind it)
    crossing = BodyState(2.0, 0.0, math.pi / 2, 0.0, 1.0)
    assert boldrer_side(robot, crossing, (5.0, 0.0)) == 1


def test_ovals_baseline_freezes_side_per_encounter():
    c = OvalsOnlyController()
    robot = BodyState(0.0, 0.0, 0.0)
    c.step(robot, [BodyState(2.0, 0.0, math.pi)], (5.0, 2.0), 0.02, ids=['a'])
    side = c.encounters['a'].gamma
    assert c.encounters['a'].by == 'rule'
    # the goal moves to the other side: the frozen side does not change during the encounter
    c.step(robot, [BodyState(2.0, 0.0, math.pi)], (5.0, -2.0), 0.02, ids=['a'])
    assert c.encounters['a'].gamma == side
    c.step(robot, [BodyState(9.0, 0.0, math.pi)], (5.0, -2.0), 0.02, ids=['a'])
    assert 'a' not in c.encounters             # encounter over: forgotten


def test_ovals_baseline_holds_its_frame_through_an_encounter():
    """Boldrer's held frame: axis and sense fixed at the first activation, field in that frame."""
    c = OvalsOnlyController()
    shape = OvalShape.from_params(c.params.oval)
    human = BodyState(2.5, 0.3, math.pi, -0.8, 0.0)     # walking at the robot along -x
    c.step(BodyState(0.0, 0.0, 0.0, 0.5, 0.0), [human], GOAL, 0.02, ids=['a'])
    enc = c.encounters['a']
    axis, side = (enc.ex, enc.ey), enc.gamma
    assert axis == pytest.approx((-1.0, 0.0))          # relative velocity v_i - v_r: -x
    for k in range(1, 40):
        # the robot slides to its left and the human walks on: the line of sight turns
        robot = BodyState(0.02 * k, 0.03 * k, 0.3, 0.5, 0.0)
        human = BodyState(2.5 - 0.016 * k, 0.3, math.pi, -0.8, 0.0)
        _, internals = c.step(robot, [human], GOAL, 0.02, ids=['a'])
        assert (c.encounters['a'].ex, c.encounters['a'].ey) == axis
        assert c.encounters['a'].gamma == side
        assert abs(internals.axes[0]) == pytest.approx(math.pi)
    # the field acts in the held frame, not in the per-step (line of sight) frame
    fx, fy, level = vortex_field_along(robot.x, robot.y, human.x, human.y, *axis, side,
                                       c.params.controller.k_rep_ovals, shape)
    assert level > 0.0 and internals.rho[0] == pytest.approx(level)
    ax, ay = goal_attraction(robot, GOAL, c.params.controller.k_att)
    limit = 0.99 * c.params.controller.k_att
    clip = lambda v: min(limit, max(-limit, v))                         # noqa: E731
    assert internals.heading_desired == pytest.approx(math.atan2(ay + clip(fy), ax + clip(fx)))


def test_ovals_baseline_clips_the_summed_field_below_the_attraction():
    """
    Boldrer's bound: each component of the summed vortex within 0.99 k_att.

    With the goal along +x the desired heading then never points back, even between two humans.
    """
    c = OvalsOnlyController(params())         # k_rep = 1.25 k_att, above the bound
    for y in (-0.6, -0.2, 0.0, 0.3, 0.7):
        c.reset()
        humans = [BodyState(1.0, y + 0.5, math.pi), BodyState(1.2, y - 0.6, math.pi)]
        _, internals = c.step(BodyState(0.0, y, 0.0), humans, GOAL, 0.02)
        assert any(r > 0.0 for r in internals.rho)
        assert math.cos(internals.heading_desired) > 0.0


def test_unicycle_step_limits_and_arc():
    lim = KinematicLimits(v_max=0.5, accel_max=1.0, omega_max=1.0)
    s = BodyState(0.0, 0.0, 0.0)
    s1 = unicycle_step(s, 10.0, 10.0, 0.1, lim, 0.0)
    assert s1.speed == pytest.approx(0.1)               # accel limit 1 m/s^2 over 0.1 s
    assert s1.yaw == pytest.approx(0.1)                 # omega limit 1 rad/s
    s = BodyState(0.0, 0.0, 0.0)
    for _ in range(300):                                # half a circle of radius 0.5 m
        s = unicycle_step(s, 0.5, 1.0, math.pi / 300, lim, 0.5)
    assert (s.x, s.y) == (pytest.approx(0.0, abs=1e-6), pytest.approx(1.0, abs=1e-6))


def test_steering_angle_holds_at_standstill_and_saturates():
    assert steering_angle(0.0, 1.0, 0.6, 1.0, previous=0.3) == 0.3
    assert steering_angle(0.5, 1.0, 0.6, 1.0) == pytest.approx(math.atan(1.2))
    assert steering_angle(0.01, 1.0, 0.6, 1.0) == 1.0


def test_check_value_coerces_and_names_the_parameter():
    from friwalk_socnav.core.params import check_value, ParameterError
    assert check_value('n', 7) == 7.0 and isinstance(check_value('n', 7), float)
    for name, bad in (('b1', -1.0), ('u_max', float('inf')), ('cue', 'cos'), ('nope', 1.0)):
        with pytest.raises(ParameterError, match=f"'{name}'"):
            check_value(name, bad)
    with pytest.raises(ParameterError, match="'x_t'"):
        Params().with_values({'x_t': 4.0})


def test_front_steered_walker_cannot_turn_on_the_spot():
    lim = KinematicLimits(steering_limited=True, steering_max=1.0, wheelbase=0.6)
    still = unicycle_step(BodyState(0.0, 0.0, 0.0), 0.0, 1.0, 0.1, lim, 0.0)
    assert still.yaw == 0.0
    s = unicycle_step(BodyState(0.0, 0.0, 0.0), 0.2, 1.0, 0.1, lim, 0.2)
    assert s.yaw == pytest.approx(0.1 * 0.2 * math.tan(1.0) / 0.6)
    free = unicycle_step(BodyState(0.0, 0.0, 0.0), 0.0, 1.0, 0.1, KinematicLimits(), 0.0)
    assert free.yaw == pytest.approx(0.1)            # the paper's unicycle can
