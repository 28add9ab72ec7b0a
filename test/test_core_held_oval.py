"""The default method: held oval frames, bounded vortex, velocity compensation, paper preset."""
import copy
import math

from friwalk_socnav.core.controller import (behind_sense, compensated, Encounter,
                                            lane_limited, make_controller,
                                            ProposedController, side_sense)
from friwalk_socnav.core.kinematics import FRIWALK_LIMITS
from friwalk_socnav.core.metrics import summarize
from friwalk_socnav.core.opinion import wrap
from friwalk_socnav.core.oval import encounter_axis, level, OvalShape, to_frame
from friwalk_socnav.core.params import Params, PRESETS
from friwalk_socnav.core.scenarios import paper_scenarios, protocol_scenarios, random_scenarios
from friwalk_socnav.core.simulation import simulate, with_method
from friwalk_socnav.core.types import BodyState
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

LAB = ('head_on', 'head_on_drift_right', 'head_on_drift_left', 'head_on_cooperative',
       'crossing', 'indecisive')
PAPER = Params().with_values({'preset': 'paper'})


def longest_backing(run, threshold=0.02):
    """Longest stretch [s] during which the distance to the goal grows faster than threshold."""
    d = np.hypot(*(run.robot[:, :2] - np.asarray(run.scenario.goal)).T)
    dt = run.t[1] - run.t[0]
    longest = current = 0.0
    for rate in np.diff(d) / dt:
        current = current + dt if rate > threshold else 0.0
        longest = max(longest, current)
    return longest


@pytest.mark.parametrize('name', LAB)
def test_no_backing_off_in_the_papers_scenarios(name):
    run = simulate(paper_scenarios()[name], Params(), limits=FRIWALK_LIMITS)
    assert run.metrics['success']
    assert longest_backing(run) <= 0.2


@pytest.mark.parametrize('name', LAB)
def test_paper_preset_backs_off_where_the_default_does_not(name):
    # the reason for the redesign, kept visible: the per-step oval pushes the walker back
    run = simulate(paper_scenarios()[name], PAPER, limits=FRIWALK_LIMITS)
    assert longest_backing(run) > 0.2


def encounter_log(scenario, params=None):
    """Step the controller along a run and log each held encounter's (axis, gamma) per step."""
    params = params or Params()
    run = simulate(scenario, params, limits=FRIWALK_LIMITS)
    c = ProposedController(params)
    log = []
    for k in range(len(run.t)):
        robot = BodyState(run.robot[k, 0], run.robot[k, 1], run.robot[k, 2],
                          run.robot[k, 3] * math.cos(run.robot[k, 2]),
                          run.robot[k, 3] * math.sin(run.robot[k, 2]))
        humans = []
        for j in range(run.humans.shape[1]):
            nxt = run.humans[min(k + 1, len(run.t) - 1), j]
            cur = run.humans[k, j]
            dt = run.t[1] - run.t[0]
            humans.append(BodyState(cur[0], cur[1], cur[2], (nxt[0] - cur[0]) / dt,
                                    (nxt[1] - cur[1]) / dt))
        c.step(robot, humans, scenario.goal, run.t[1] - run.t[0])
        log.append({key: (e.ex, e.ey, e.gamma) for key, e in c.encounters.items()})
    return log


@pytest.mark.parametrize('name', ('indecisive', 'head_on', 'crossing'))
def test_held_frame_and_sense_do_not_flip_mid_encounter(name):
    log = encounter_log(paper_scenarios()[name])
    held = [entry[0] for entry in log if 0 in entry]
    assert held, 'the robot never entered the oval'
    ex, ey, _ = held[0]
    # the sense is fixed when the human's vortex first acts (once it is in conflict with the
    # walker's plan), and from then on it never changes
    senses = [g for _, _, g in held]
    first = next((k for k, g in enumerate(senses) if g is not None), None)
    if name == 'crossing':
        assert first is None                # let through by speed: no vortex ever acts
    else:
        assert first is not None and senses[first] in (-1, 1)
        assert all(g == senses[first] for g in senses[first:])
    for axis_x, axis_y, _ in held:
        assert (axis_x, axis_y) == (ex, ey)


def test_sense_follows_the_opinion_human_drifting_to_the_robots_right():
    # z > 0 (the human drifts toward the robot's right): the robot passes moving to its left
    for name, side in (('head_on_drift_right', 1.0), ('head_on_drift_left', -1.0)):
        run = simulate(paper_scenarios()[name], Params(), limits=FRIWALK_LIMITS)
        committed = run.z[np.abs(run.z) > 0.05]
        assert np.sign(committed[0]) == side
        passing = np.argmin(np.hypot(*(run.robot[:, :2] - run.humans[:, 0, :2]).T))
        assert side * run.robot[passing, 1] > 0.3


@settings(max_examples=300)
@given(hx=st.floats(-4.0, 6.0), hy=st.floats(-4.0, 4.0), hvx=st.floats(-1.5, 1.5),
       hvy=st.floats(-1.5, 1.5), yaw=st.floats(-math.pi, math.pi), steps=st.integers(1, 30),
       n=st.integers(1, 4), compensation=st.sampled_from((0.0, 0.5, 1.0)))
def test_vortex_never_turns_the_desired_heading_away_from_the_goal(
        hx, hy, hvx, hvy, yaw, steps, n, compensation):
    c = ProposedController(Params().with_values({'velocity_compensation': compensation}))
    goal = (8.0, 0.0)
    robot = BodyState(0.0, 0.0, yaw, 0.5 * math.cos(yaw), 0.5 * math.sin(yaw))
    humans = [BodyState(hx + 0.7 * k, hy - 0.5 * k, math.atan2(hvy, hvx), hvx, hvy)
              for k in range(n)]
    for _ in range(steps):
        cmd, internals = c.step(robot, humans, goal, 0.05)
    off_goal = abs(wrap(internals.heading_desired - math.atan2(goal[1], goal[0])))
    if compensation == 0.0:
        # |sum F_rep| <= bound k_att < k_att: the heading stays within asin(bound) of the goal
        assert off_goal <= math.asin(c.params.controller.vortex_bound) + 1e-9
    else:
        # the humans' velocity added on top never has the robot head back
        assert off_goal <= math.pi / 2 + 1e-9
    assert math.isfinite(cmd.v) and math.isfinite(cmd.omega) and cmd.v >= 0.0


@given(heading=st.floats(-1.5, 1.5), hvx=st.floats(-1.5, 1.5), hvy=st.floats(-1.5, 1.5))
def test_compensated_velocity_never_points_back_and_ignores_oncoming_speed(heading, hvx, hvy):
    h, v = compensated(heading, 0.5, hvx, hvy, 1.0, 0.0)
    assert 0.0 <= v <= 0.5
    if v > 1e-6:
        assert math.cos(h) >= -1e-9
    # an oncoming human (walking against the goal direction) changes nothing
    assert compensated(0.3, 0.5, -abs(hvx), 0.0, 1.0, 0.0) == pytest.approx((0.3, 0.5))


def test_encounter_axis_choices():
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    human = BodyState(3.0, 1.0, math.pi, -0.5, 0.0)
    assert encounter_axis('path', robot, human, (5.0, 0.0)) == pytest.approx((-1.0, 0.0))
    los = encounter_axis('line_of_sight', robot, human, (5.0, 0.0))
    assert los == pytest.approx((-3.0 / math.sqrt(10.0), -1.0 / math.sqrt(10.0)))
    # seen from the human, the robot comes along -x at 1 m/s: the tip points along -x
    assert encounter_axis('relative_velocity', robot, human, (5.0, 0.0)) == \
        pytest.approx((-1.0, 0.0))
    # nobody moving: falls back to the line of sight
    still = BodyState(3.0, 1.0, math.pi)
    assert encounter_axis('relative_velocity', BodyState(0.0, 0.0, 0.0), still, (5.0, 0.0)) \
        == pytest.approx(los)


@pytest.mark.parametrize('margin, by', [(-0.01, 'rule'), (0.01, 'opinion')])
def test_entry_side_offset_is_where_the_crossing_rule_takes_over(margin, by):
    # entering the attended oval farther than entry_side_offset beside its axis: the rule's
    # sense (behind the crossing human); closer: the opinion's, whatever the rule would say
    robot = BodyState(-2.0, 0.0, 0.0, 0.5, 0.0)
    human, (ex, ey), goal = BodyState(1.7, 2.3, -2.6, -0.84, -0.5), (-0.94, -0.35), (3.0, 0.0)
    shape = OvalShape.from_params(Params().oval)
    _, x2 = to_frame(robot.x, robot.y, human.x, human.y, ex, ey, shape.x_t)
    rule = behind_sense(robot, human, goal, x2)
    controller = make_controller(Params().with_values({'entry_side_offset': abs(x2) + margin}))
    enc = Encounter(ex, ey, shape)
    controller._hold_sense(robot, human, goal, enc, True, -rule)
    assert enc.by == by and enc.gamma == (rule if by == 'rule' else -rule)


@pytest.mark.parametrize('y, velocity, kept', [(2.5, (0.5, 0.5), False),
                                               (2.5, (-0.5, -0.4), True),
                                               (8.0, (-0.3, -0.8), False)])
def test_an_encounter_outlives_the_oval_only_while_the_human_closes_in(y, velocity, kept):
    # the robot outside the held oval: within its reach, the encounter ends once the human no
    # longer closes in and is held while it still does; beyond the reach it ends (the velocity
    # as measured: no low-pass, which would take a second to turn the human round)
    c = ProposedController(Params().with_values({'velocity_filter_tau': 0.0}))
    robot, goal = BodyState(0.0, 0.0, 0.0, 0.5, 0.0), (10.0, 0.0)
    c.step(robot, [BodyState(3.0, 0.0, math.pi, -0.5, 0.0)], goal, 0.02)
    enc = c.encounters[0]
    human = BodyState(3.0, y, math.atan2(velocity[1], velocity[0]), *velocity)
    x1, x2 = to_frame(robot.x, robot.y, human.x, human.y, enc.ex, enc.ey, enc.shape.x_t)
    assert level(x1, x2, enc.shape.b1, enc.shape.b2, enc.shape.nu) <= 0.0     # outside
    within = math.hypot(human.x, human.y) < enc.shape.reach + enc.shape.b2
    assert within == (y < 5.0)
    c.step(robot, [human], goal, 0.02)
    assert (0 in c.encounters) is kept


def test_human_passing_well_to_the_side_does_not_trigger_an_oval():
    # relative-velocity axis: a human whose track misses the robot by 3 m is no encounter
    c = ProposedController()
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    human = BodyState(4.0, 3.0, math.pi, -0.8, 0.0)
    cmd, internals = c.step(robot, [human], (10.0, 0.0), 0.02)
    assert not c.encounters and internals.rho[0] <= 0.0
    assert cmd.omega == pytest.approx(0.0)


def test_held_frame_translates_with_the_human():
    c = ProposedController()
    robot = BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
    human = BodyState(3.0, 0.0, math.pi, -0.5, 0.0)
    c.step(robot, [human], (10.0, 0.0), 0.02)
    e = c.encounters[0]
    shape = OvalShape.from_params(c.params.oval)
    x1, x2 = to_frame(human.x, human.y, human.x, human.y, e.ex, e.ey, shape.x_t)
    assert (x1, x2) == pytest.approx((-shape.x_t, 0.0))
    moved = human._replace(y=0.4)       # the human steps sideways: the axis keeps its direction
    c.step(robot, [moved], (10.0, 0.0), 0.02)
    assert (c.encounters[0].ex, c.encounters[0].ey) == (e.ex, e.ey)


def test_paper_preset_reorients_the_oval_along_the_human_robot_line_every_step():
    c = ProposedController(PAPER)
    robot = BodyState(0.0, 0.0, 0.0)
    for y in (0.0, 0.5, -0.7):
        human = BodyState(2.5, y, math.pi)
        _, internals = c.step(robot, [human], (10.0, 0.0), 0.02)
        assert wrap(internals.axes[0] - math.atan2(-y, -2.5)) == pytest.approx(0.0)
    assert not c.encounters


def test_paper_preset_values():
    assert PAPER.oval.frame == 'per_step' and PAPER.controller.vortex_bound == 0.0
    assert PAPER.controller.k_0 == 0.0 and PAPER.oval.x_t == pytest.approx(0.75 * PAPER.oval.b1)
    assert set(PRESETS['paper']) <= set(PAPER.flat())
    # values given beside the preset override it
    assert Params().with_values({'preset': 'paper', 'k_u': 3.0}).controller.k_u == 3.0


@pytest.mark.slow
def test_the_default_keeps_the_table_one_ordering():
    # the paper's ordering (opinion < proposed < ovals in path and in clearance) with the
    # ovals baseline as Boldrer runs it (held frame and side, bounded sum); the paper preset's
    # literal reading re-orients the oval every step and detours more than that baseline
    scenarios = random_scenarios(20, 3)
    means = {}
    for method in ('opinion', 'ovals', 'proposed'):
        runs = [simulate(s, with_method(Params(), method), limits=FRIWALK_LIMITS).metrics
                for s in scenarios]
        means[method] = summarize(runs)
    path = {m: s['path_increase_pct_mean'] for m, s in means.items()}
    dist = {m: s['min_distance_mean'] for m, s in means.items()}
    assert path['opinion'] < path['proposed'] < path['ovals']
    assert dist['opinion'] < dist['proposed'] < dist['ovals']


def test_entering_beside_the_axis_keeps_that_side():
    # the indecisive human's sway tilts the held axis: the robot enters 0.5 m to its left, and
    # the opinion's sign at entry (the sway's phase) points the other way
    # (every oval acting, conflict_clearance 0: with the conflict test the vortex acts only
    # later, from wherever the walker then is, and the default passes at 7.8 %)
    scenario = paper_scenarios()['indecisive']
    every = {'conflict_clearance': 0.0}
    keeps = simulate(scenario, Params().with_values(every), limits=FRIWALK_LIMITS)
    by_opinion = simulate(scenario, Params().with_values({**every, 'entry_side_offset': 0.0}),
                          limits=FRIWALK_LIMITS)
    neither = simulate(scenario, Params().with_values({**every, 'entry_side_offset': 0.0,
                                                       'lane_push_share': 1.0}),
                       limits=FRIWALK_LIMITS)
    assert keeps.metrics['path_increase_pct'] <= 10.0
    assert keeps.metrics['min_distance'] >= 0.8
    # cutting the push along the human's lane does part of the work; the rule keeps the target
    assert by_opinion.metrics['path_increase_pct'] > 10.0
    assert neither.metrics['path_increase_pct'] > 15.0
    passing = np.argmin(np.hypot(*(keeps.robot[:, :2] - keeps.humans[:, 0, :2]).T))
    assert keeps.robot[passing, 1] > keeps.humans[passing, 0, 1] + 0.8     # on its left


def test_entering_beside_a_crossing_humans_axis_passes_behind_it():
    # erratic, seed 0, run 91: a human crosses from the robot's left at 72 deg, and the robot
    # enters its oval more than 0.2 m to the right of the held axis, toward where the human
    # walks. Keeping that side raced the human sideways, and the guard then fled it in a loop
    # (63 % path, 7.5 s backing away); a crossing human is passed behind instead, on the side
    # it comes from (its left)
    scenario = protocol_scenarios('single', 200, 0, 'erratic')[91]
    run = simulate(scenario, Params(), limits=FRIWALK_LIMITS)
    assert run.metrics['success']
    assert run.metrics['path_increase_pct'] < 5.0
    assert run.metrics['min_distance'] >= 0.8
    assert longest_backing(run) <= 0.2
    passing = np.argmin(np.hypot(*(run.robot[:, :2] - run.humans[:, 0, :2]).T))
    walking = run.humans[passing + 1, 0, 1] - run.humans[passing - 1, 0, 1]
    assert walking < 0.0                                                # toward the right
    assert run.robot[passing, 1] > run.humans[passing, 0, 1]          # the walker left, behind


def test_passing_behind_a_crossing_human_from_its_walking_side_goes_behind_it():
    # erratic, seed 1, run 56: a human crosses from the robot's front left, down to its right,
    # and the robot enters its oval 0.84 m on the side of the held axis the human walks
    # toward. The sense passes it behind (on its left), but the oval's feedback pushed the
    # robot out to the limit cycle on its own side, where the sense circulates back: the
    # walker dived right, ahead of the human, and passed it at 0.51 m
    scenario = protocol_scenarios('single', 200, 1, 'erratic')[56]
    run = simulate(scenario, Params(), limits=FRIWALK_LIMITS)
    plain = simulate(scenario, Params().with_values({'behind_feedback_share': 1.0}),
                     limits=FRIWALK_LIMITS)
    for r in (run, plain):
        assert r.metrics['success']
    assert run.metrics['min_distance'] >= 0.8 > 0.6 > plain.metrics['min_distance']
    assert run.metrics['path_increase_pct'] < plain.metrics['path_increase_pct']
    assert longest_backing(run) <= 0.2

    def ahead_at_closest(r):
        k = np.argmin(np.hypot(*(r.robot[:, :2] - r.humans[:, 0, :2]).T))
        walking = r.humans[k + 1, 0, :2] - r.humans[k - 1, 0, :2]
        return float((r.robot[k, :2] - r.humans[k, 0, :2]) @ walking)

    assert ahead_at_closest(plain) > 0.0 > ahead_at_closest(run)
    assert run.robot[:, 1].min() > -0.1 and plain.robot[:, 1].min() < -1.0   # never dives


def test_the_behind_rule_holds_only_for_a_crossing_human_entered_on_its_walking_side():
    params = Params()
    goal = (3.0, 0.0)
    robot = BodyState(-2.0, 0.0, 0.0, 0.5, 0.0)
    cases = {
        # human, held axis (ex, ey): crossing down toward the robot's right, robot entered
        # to the right of the axis (where the human walks) -> the rule; to the left -> not
        'crossing, walking side': (BodyState(1.7, 2.3, -2.6, -0.84, -0.5), (-0.94, -0.35),
                                   True),
        'crossing, other side': (BodyState(2.5, 0.5, -2.6, -0.84, -0.5), (-0.94, -0.35),
                                 False),
        # head-on human, robot off its axis: kept on its side, no rule
        'head-on': (BodyState(2.0, 0.6, math.pi, -1.0, 0.0), (-1.0, 0.0), False),
    }
    for name, (human, (ex, ey), expected) in cases.items():
        controller = make_controller(params)
        shape = OvalShape.from_params(params.oval)
        enc = Encounter(ex, ey, shape)
        _, x2 = to_frame(robot.x, robot.y, human.x, human.y, ex, ey, shape.x_t)
        assert abs(x2) > params.controller.entry_side_offset, name
        controller._hold_sense(robot, human, goal, enc, True, -1)
        assert enc.gamma == behind_sense(robot, human, goal, x2), name
        weak = copy.deepcopy(enc).shape           # what controller.copy() keeps
        assert (weak.alpha2_against < weak.alpha2) is expected, name
        if expected:
            assert weak.alpha2_against == 0.5 * weak.alpha2
    # the plain field: the rule off
    controller = make_controller(params.with_values({'behind_feedback_share': 1.0}))
    enc = Encounter(-0.94, -0.35, OvalShape.from_params(params.oval))
    controller._hold_sense(robot, cases['crossing, walking side'][0], goal, enc, True, -1)
    assert enc.gamma == -1 and enc.shape.alpha2_against == enc.shape.alpha2


def test_lane_limited_cuts_only_the_push_ahead_along_a_moving_humans_lane():
    human = BodyState(0.0, 0.0, 0.0, 1.0, 0.0)            # walks along +x at 1 m/s
    ahead = BodyState(2.0, 0.5, math.pi)
    assert lane_limited(1.0, 1.0, ahead, human, 0.0) == (0.0, 1.0)
    assert lane_limited(1.0, 1.0, ahead, human, 0.5) == (0.5, 1.0)
    assert lane_limited(1.0, 1.0, ahead, human, 1.0) == (1.0, 1.0)
    assert lane_limited(-1.0, 1.0, ahead, human, 0.0) == (-1.0, 1.0)    # a push against it
    behind = BodyState(-2.0, 0.5, 0.0)
    assert lane_limited(1.0, 1.0, behind, human, 0.0) == (1.0, 1.0)
    standing = BodyState(0.0, 0.0, 0.0, 0.1, 0.0)
    assert lane_limited(1.0, 1.0, ahead, standing, 0.0) == (1.0, 1.0)


@given(st.floats(-2, 2), st.floats(-2, 2), st.floats(-3, 3), st.floats(-3, 3),
       st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(0.0, 1.0))
def test_lane_limited_never_strengthens_the_field(fx, fy, rx, ry, hvx, hvy, share):
    human = BodyState(0.0, 0.0, 0.0, hvx, hvy)
    gx, gy = lane_limited(fx, fy, BodyState(rx, ry, 0.0), human, share)
    assert math.hypot(gx, gy) <= math.hypot(fx, fy) + 1e-12
    speed = math.hypot(hvx, hvy)
    if speed > 0.2:
        # the part across the lane is untouched
        ux, uy = hvx / speed, hvy / speed
        assert -gx * uy + gy * ux == pytest.approx(-fx * uy + fy * ux, abs=1e-9)


def test_steep_crossings_are_passed_behind_not_run_ahead_of():
    # two humans crossing at +65 deg (0.8 m/s): pushed along the first one's lane, the walker
    # turns with it and runs ahead before it passes behind both. The second one's vortex
    # passing behind it (unattended_sense) also avoids this run on its own, and so does the
    # speed plan once the walker may stand for a human whose line misses it (yield_stop) or
    # waits before it tries a vortex (plan_wait_horizon), so the lane cut is pinned with that
    # vortex borrowing the opinion, no standing and no waiting first, as before those rules
    scenario = protocol_scenarios('several', 8, 0, 'unaware')[7]
    borrowed = Params().with_values({'unattended_sense': 'opinion', 'yield_stop': False,
                                     'plan_wait_horizon': 0.0})
    stepped_out = simulate(scenario, borrowed, limits=FRIWALK_LIMITS)
    ran_ahead = simulate(scenario, borrowed.with_values({'lane_push_share': 1.0}),
                         limits=FRIWALK_LIMITS)
    assert stepped_out.metrics['success'] and not stepped_out.metrics['collision']
    assert stepped_out.metrics['path_increase_pct'] < 5.0
    assert stepped_out.metrics['min_distance'] >= 0.7
    assert ran_ahead.metrics['path_increase_pct'] > 10.0
    assert PAPER.controller.lane_push_share == 1.0


def test_behind_sense_passes_a_crossing_human_on_the_side_it_comes_from():
    robot, goal = BodyState(0.0, 0.0, 0.0), (6.0, 0.0)
    # from the robot's right, walking left (+y): the robot keeps right (gamma +1), behind it
    assert behind_sense(robot, BodyState(2.0, -2.0, math.pi / 2, 0.0, 0.8), goal, -0.5) == 1
    # from its left, walking right: the robot keeps left (gamma -1)
    assert behind_sense(robot, BodyState(2.0, 2.0, -math.pi / 2, 0.0, -0.8), goal, 0.5) == -1
    # along the goal line (head-on, or a slow sideways drift): the side of the held axis
    head_on = BodyState(3.0, 0.1, math.pi, -0.8, 0.15)
    assert behind_sense(robot, head_on, goal, 0.3) == side_sense(0.3) == 1
    assert behind_sense(robot, head_on, goal, -0.3) == side_sense(-0.3) == -1


@given(st.floats(-math.pi, math.pi), st.floats(-4.0, 4.0), st.floats(-4.0, 4.0),
       st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(-1.0, 1.0))
def test_behind_sense_turns_with_the_scene_and_flips_in_its_mirror(angle, hx, hy, vx, vy, x2):
    """Rotating robot, goal and human together keeps the sense; mirroring the scene flips it."""
    def rot(x, y):
        return (math.cos(angle) * x - math.sin(angle) * y,
                math.sin(angle) * x + math.cos(angle) * y)
    goal = (5.0, 0.0)
    lateral = vy          # the goal line is +x: v . n = vy
    if abs(abs(lateral) - 0.2) < 1e-6 or abs(x2) < 1e-6:
        return            # on a threshold, rounding may decide
    sense = behind_sense(BodyState(0.0, 0.0, 0.0), BodyState(hx, hy, 0.0, vx, vy), goal, x2)
    turned = behind_sense(BodyState(0.0, 0.0, angle), BodyState(*rot(hx, hy), 0.0, *rot(vx, vy)),
                          rot(*goal), x2)
    mirrored = behind_sense(BodyState(0.0, 0.0, 0.0), BodyState(hx, -hy, 0.0, vx, -vy), goal,
                            -x2)
    assert turned == sense and mirrored == -sense


def test_the_lab_several_humans_pass_shorter_with_unattended_vortices_passing_behind():
    """The crossing human's vortex no longer borrows the opinion about the head-on one."""
    scenario = paper_scenarios()['several_humans']
    behind = simulate(scenario, Params(), limits=FRIWALK_LIMITS).metrics
    borrowed = simulate(scenario, Params().with_values({'unattended_sense': 'opinion'}),
                        limits=FRIWALK_LIMITS).metrics
    assert behind['success'] and not behind['collision'] and behind['min_distance'] >= 0.6
    assert behind['path_increase_pct'] < borrowed['path_increase_pct'] - 0.5
