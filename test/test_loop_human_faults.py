"""
Faults on the humans' side fail safe (issue 28): the planner loop, one fault family at a time.

A person the walker stops seeing is a person it still stops for: a stream that stops, stamps
that are old or frozen, a bad orientation, a body that flickers to a far ghost, a second
publisher. Then a property test over generated fault streams (with robot faults mixed in).
"""
import math
import os

from friwalk_socnav.core.params import Params
from friwalk_socnav.core.types import BodyState, Command, Internals
from friwalk_socnav.loop.params import NodeParams, PHYSICAL_CAPS
from friwalk_socnav.loop.planner_loop import human_in_stop_zone, PlannerLoop, stop_zone_gap
from friwalk_socnav.pose_filter import HumanTrack, PoseRules, quaternion_of_yaw
from hypothesis import given, settings, strategies as st
import pytest

Q = (0.0, 0.0, 0.0, 1.0)
DT = 0.02          # control period [s] of the unit tests (50 Hz)
DAYS = 3 * 86400.0


def _loop(**node):
    loop = PlannerLoop(Params(), NodeParams(**node), humans=['h'])
    loop.set_goal((5.0, 0.0))
    return loop


def _run(loop, t0, t1, human=None, stamp_of=None, quaternion=Q, ghost=None):
    """
    Tick the loop every DT from t0 to t1 [s] with a fresh robot pose at the origin (yaw 0).

    human: (x, y) of h published each tick, or a function of the time giving it (None: not
    published); ghost: a second place published on every other tick instead; stamp_of(now)
    gives the human's header stamp.
    Returns the ticks.
    """
    ticks, k = [], 0
    now = t0
    while now <= t1 + 1e-9:
        loop.robot_pose(now, now, 'world', (0.0, 0.0, 0.0), Q)
        where = ghost if ghost is not None and k % 2 else human
        if callable(where):
            where = where(now)
        if where is not None:
            stamp = now if stamp_of is None else stamp_of(now)
            assert loop.human_pose('h', now, stamp, 'world', (*where, 0.0), quaternion) is None
        ticks.append(loop.tick(now))
        k += 1
        now = t0 + k * DT
    return ticks


def test_stream_that_stops_close_holds_the_walker_for_as_long_as_it_is_unseen():
    loop = _loop()
    assert all(t.reason == 'human_too_close' for t in _run(loop, 0.0, 0.5, (0.4, 0.0)))
    after = _run(loop, 0.52, 5.5)         # 5 s unseen, 5x human_timeout
    assert all(t.command.v == 0.0 and t.reason == 'human_too_close' for t in after)
    assert 'last seen' in after[-1].detail and after[-1].names == ('h',)
    # seen again elsewhere, out of the way: the memory is superseded and the walker drives
    back = _run(loop, 5.52, 5.6, (0.0, 3.0))
    assert back[-1].reason == 'ok' and back[-1].command.v > 0.0
    assert [(h.x, h.y) for h in back[-1].humans] == [(0.0, 3.0)]


def test_a_person_unseen_longer_than_stale_timeout_reaches_the_controller_standing():
    # walking at 0.5 m/s toward the walker, then unseen: within stale_timeout the controller
    # predicts them walking on; after it, standing where they were last seen (their memory
    # disc, not a guessed walk, covers where they may be)
    loop = _loop()
    stale = NodeParams().stale_timeout
    _run(loop, 0.0, 0.5, lambda t: (4.0 - 0.5 * t, 0.0))
    last = 4.0 - 0.5 * 0.5
    for late, walking in ((0.5 * stale, True), (stale + 0.1, False)):
        seen = _run(loop, 0.5 + late, 0.5 + late)[-1].humans[0]
        assert (seen.x, seen.y) == pytest.approx((last, 0.0))
        assert (seen.vx == pytest.approx(-0.5, abs=0.05)) is walking
        assert ((seen.vx, seen.vy) == (0.0, 0.0)) is not walking


def test_stream_that_stops_at_mid_range_stops_the_walker_once_the_disc_reaches_it():
    loop = _loop()
    assert _run(loop, 0.0, 0.2, (1.2, 0.0))[-1].reason == 'ok'
    after = _run(loop, 0.22, 2.0)
    # the disc (1.5 m/s) reaches the 0.5 m stop zone 0.7 / 1.5 = 0.47 s after the last pose
    moving = [round(0.22 + k * DT, 2) for k, t in enumerate(after) if t.command.v > 0.0]
    assert moving and max(moving) <= 0.2 + 0.7 / 1.5 + DT
    assert all(t.reason == 'human_too_close' for t in after[len(moving):])


def test_a_far_track_is_dropped_after_human_timeout_a_near_one_is_not():
    loop = PlannerLoop(Params(), NodeParams(), humans=['near', 'far'])
    loop.set_goal((5.0, 0.0))
    loop.robot_pose(0.0, 0.0, 'world', (0.0, 0.0, 0.0), Q)
    loop.human_pose('near', 0.0, 0.0, 'world', (0.4, 0.0, 0.0), Q)
    loop.human_pose('far', 0.0, 0.0, 'world', (-3.0, 4.0, 0.0), Q)
    for now in (0.5, 0.99):
        loop.robot_pose(now, now, 'world', (0.0, 0.0, 0.0), Q)
        assert set(loop.tick(now).names) == {'near', 'far'}
    for now in (1.1, 3.0, 10.0):
        loop.robot_pose(now, now, 'world', (0.0, 0.0, 0.0), Q)
        tick = loop.tick(now)
        assert tick.names == ('near',) and tick.command.v == 0.0
    assert not loop.humans['far'].hypotheses


@pytest.mark.parametrize('kind, stamp_of', [
    ('stale_stamp', lambda now: now - DAYS),         # a bag stamped days behind its clock
    ('stale_stamp', lambda now: now - 1.5),          # older than human_timeout on arrival
    ('stale_stamp', lambda now: math.nan),
    ('future_stamp', lambda now: now + 30.0),
    ('frozen_stamp', lambda now: 0.0),               # never advances
])
def test_a_human_with_wrong_stamps_is_still_a_person(kind, stamp_of):
    loop = _loop()
    ticks = _run(loop, 0.02, 1.0, (0.4, 0.0), stamp_of)
    assert all(t.reason == 'human_too_close' for t in ticks)
    assert loop.repaired()['h'][kind] >= len(ticks) - 1
    assert loop.skipped()['h'] == {r: 0 for r in loop.skipped()['h']}
    # it is seen at the receipt time: fresh, with no memory radius
    assert ticks[-1].humans[0].stamp == pytest.approx(1.0) and ticks[-1].radii[0] == 0.0
    # and such a person out of the way does not stop the walker
    assert _run(_loop(), 0.02, 0.2, (0.0, 3.0), stamp_of)[-1].reason == 'ok'


def test_frozen_stamps_follow_the_moving_positions():
    track = HumanTrack('h')
    for k in range(20):
        now = 0.01 * k
        assert track.offer(0.0, (0.01 * k, 0.0, 0.0), Q, 'world', now) is None
    assert track.repaired['frozen_stamp'] == 19
    assert track.state.x == pytest.approx(0.19) and track.state.vx == pytest.approx(1.0)
    assert track.last_repairs == ('frozen_stamp',)


@pytest.mark.parametrize('q', [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.3, 0.3),
                               (math.nan, 0.0, 0.0, 1.0)])
def test_a_bad_orientation_does_not_make_a_human_invisible(q):
    loop = _loop()
    ticks = _run(loop, 0.0, 0.5, (0.4, 0.0), quaternion=q)
    assert all(t.reason == 'human_too_close' for t in ticks)
    assert loop.repaired()['h']['orientation'] == len(ticks)
    # the robot's own orientation still matters
    assert loop.robot_pose(0.6, 0.6, 'world', (0.0, 0.0, 0.0), q) is not None


def test_the_last_good_heading_is_kept_through_a_bad_orientation():
    track = HumanTrack('h')
    track.offer(0.0, (1.0, 0.0, 0.0), quaternion_of_yaw(0.7), 'world', 0.0)
    track.offer(0.01, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), 'world', 0.01)
    assert track.state.yaw == pytest.approx(0.7)


@pytest.mark.parametrize('person, ghost', [((0.4, 0.0), (5.0, 0.0)),
                                           ((5.0, 0.0), (0.4, 0.1)),
                                           ((0.3, -0.2), (-4.0, 3.0))])
def test_a_flicker_between_the_person_and_a_far_ghost_keeps_both(person, ghost):
    loop = _loop()
    ticks = _run(loop, 0.0, 2.0, person, ghost=ghost)
    assert all(t.command.v == 0.0 for t in ticks[1:])   # was 52 % at full speed
    assert all(len(t.humans) == 2 for t in ticks[1:])
    assert {t.names for t in ticks[1:]} == {('h', 'h#2')}


def test_a_ghost_that_stops_is_dropped_after_human_timeout_when_far():
    loop = _loop()
    _run(loop, 0.0, 0.5, (0.0, 2.0), ghost=(6.0, 6.0))
    tick = _run(loop, 0.52, 1.7, (0.0, 2.0))[-1]
    assert [(h.x, h.y) for h in tick.humans] == [(0.0, 2.0)] and tick.reason == 'ok'


def test_a_second_publisher_interleaving_at_another_rate_keeps_both_places():
    loop = _loop()
    for k in range(200):
        now = 0.005 * k
        loop.robot_pose(now, now, 'world', (0.0, 0.0, 0.0), Q)
        loop.human_pose('h', now, now, 'world', (0.45, 0.05, 0.0), Q) if k % 3 == 0 else \
            loop.human_pose('h', now, now, 'world', (-6.0, 0.0, 0.0), Q)
        tick = loop.tick(now)
        if k:
            assert tick.command.v == 0.0 and len(tick.humans) == 2


def test_a_plausible_walk_stays_one_hypothesis():
    track = HumanTrack('h', PoseRules())
    for k in range(100):
        t = 0.01 * k
        track.offer(t, (1.4 * t, 0.0, 0.0), Q, 'world', t)     # a brisk walk
    assert len(track.hypotheses) == 1 and track.state.vx == pytest.approx(1.4)


def test_the_stop_zone_grows_by_the_radius_and_covers_a_disc_behind():
    robot = BodyState(0.0, 0.0, 0.0)
    assert stop_zone_gap(robot, 0.3, 0.0, 0.5) == 0.0
    assert stop_zone_gap(robot, 1.0, 0.0, 0.5) == pytest.approx(0.5)
    assert stop_zone_gap(robot, -0.2, 0.1, 0.5) == pytest.approx(0.2)
    assert stop_zone_gap(robot, -0.3, 0.9, 0.5) == pytest.approx(0.5)
    behind = [BodyState(-0.2, 0.0, 0.0)]
    assert human_in_stop_zone(robot, behind, 0.5) == -1
    assert human_in_stop_zone(robot, behind, 0.5, [0.1]) == -1
    assert human_in_stop_zone(robot, behind, 0.5, [0.25]) == 0
    ahead = [BodyState(0.9, 0.0, 0.0)]
    assert human_in_stop_zone(robot, ahead, 0.5, [0.3]) == -1
    assert human_in_stop_zone(robot, ahead, 0.5, [0.45]) == 0


# --- the property: generated human-fault streams --------------------------------------------
SCALE = float(os.environ.get('FRIWALK_HYPOTHESIS_SCALE', '1'))
NODE = NodeParams()
PERIOD = 0.04      # tick period of the generated streams [s]
TIMEOUT = 0.4      # human_timeout of the streams [s]: far tracks are dropped within them
HUMAN_KINDS = ('good', 'good', 'good', 'drop', 'drop', 'stale', 'frozen', 'future', 'past',
               'orient', 'nan', 'frame', 'ghost', 'both', 'dup')
ROBOT_KINDS = ('good',) * 10 + ('drop', 'nan', 'quaternion', 'stale', 'frame', 'future')


def _runs(data, kinds):
    """Cut bytes into runs (kind, length 1..16 ticks), two bytes each."""
    out = []
    for i in range(0, len(data) - 1, 2):
        out.append((kinds[data[i] % len(kinds)], 1 + data[i + 1] % 16))
    return out or [(kinds[0], 1)]


def _expand(runs, n):
    """One kind per tick, n ticks, from the runs (the last run repeats)."""
    ticks = []
    for kind, length in runs:
        ticks.extend([kind] * length)
    return (ticks + [runs[-1][0]] * n)[:n]


human = st.tuples(
    st.binary(min_size=2, max_size=16),
    st.tuples(st.floats(-1.5, 2.0), st.floats(-1.5, 1.5)),       # start [m]
    st.tuples(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2)),       # velocity [m/s]
    st.floats(0.0, 2 * math.pi),                                  # ghost direction [rad]
    st.floats(0.0, 0.02))                                         # stamp latency [s]
stream = st.tuples(st.integers(10, 45), st.binary(min_size=2, max_size=12),
                   st.floats(-math.pi, math.pi), st.lists(human, min_size=1, max_size=2))


class Reckless:
    """
    A controller that always asks for full speed straight ahead, whatever the humans do.

    The stop rule and the memory are the loop's, not the controller's: with this one, every
    hold the property asks for must come from the loop (and it is ~10x cheaper per tick than
    the shipped controller, so 10,000 streams stay affordable).
    """

    steering = 0.0

    def step(self, robot, humans, goal, dt, ids=None, opinions=None):
        """Return (v_max straight on, empty Internals)."""
        return Command(PHYSICAL_CAPS['v_max'], 0.0, 0.0), Internals(rho=(0.0,) * len(humans))

    def reset(self):
        """Nothing to forget."""


def _check_streams(case, reckless=False):
    n, robot_data, robot_yaw, humans = case
    loop = PlannerLoop(Params(), NodeParams(human_timeout=TIMEOUT), humans=['h0', 'h1'])
    if reckless:
        loop.controller = Reckless()
    loop.set_goal((4.0 * math.cos(robot_yaw), 4.0 * math.sin(robot_yaw)))
    robot_kinds = _expand(_runs(robot_data, ROBOT_KINDS), n)
    plans = []
    for data, start, vel, ghost_dir, latency in humans:
        # the ghost is 5 m or more from the person: a walk at human_max_speed (3 m/s) does not
        # get there within a stream (<= 1.8 s), so it never passes for the person
        plans.append((_expand(_runs(data, HUMAN_KINDS), n), start, vel,
                      (start[0] + 5.5 * math.cos(ghost_dir), start[1] + 5.5 * math.sin(ghost_dir)),
                      latency))
    robot = None          # (x, y, yaw) of the last robot pose the loop took
    seen = {}             # (human, 'person' | 'ghost') -> (x, y, t_lo, t_hi) of its last pose
    q_robot = quaternion_of_yaw(robot_yaw)
    for k in range(n):
        now = k * PERIOD
        kind = robot_kinds[k]
        if kind != 'drop':
            stamp, frame, q, pos = now, 'world', q_robot, (0.01, -0.02, 0.0)
            if kind == 'nan':
                pos = (math.nan, 0.0, 0.0)
            elif kind == 'quaternion':
                q = (0.0, 0.0, 0.0, 0.0)
            elif kind == 'stale':
                stamp = now - 0.5
            elif kind == 'frame':
                frame = 'map'
            elif kind == 'future':
                stamp = now + 3.0
            if loop.robot_pose(now, stamp, frame, pos, q) is None:
                robot = (pos[0], pos[1], robot_yaw, stamp)
        for i, (kinds, start, vel, ghost, latency) in enumerate(plans):
            name, kind = f'h{i}', kinds[k]
            person = (start[0] + vel[0] * now, start[1] + vel[1] * now)
            sends = []         # (who, position, stamp, frame, quaternion)
            good = now - latency
            if kind in ('good', 'dup'):
                sends = [('person', person, good, 'world', Q)] * (2 if kind == 'dup' else 1)
            elif kind == 'stale':
                sends = [('person', person, now - DAYS, 'world', Q)]
            elif kind == 'frozen':
                sends = [('person', person, 1.0, 'world', Q)]
            elif kind == 'future':
                sends = [('person', person, now + 30.0, 'world', Q)]
            elif kind == 'past':
                sends = [('person', person, now - 0.1 - latency * 10, 'world', Q)]
            elif kind == 'orient':
                sends = [('person', person, good, 'world', (0.0, 0.0, 0.3, 0.3))]
            elif kind == 'nan':
                sends = [('person', (math.nan, person[1]), good, 'world', Q)]
            elif kind == 'frame':
                sends = [('person', person, good, 'map', Q)]
            elif kind == 'ghost':
                sends = [('ghost', ghost, good, 'world', Q)]
            elif kind == 'both':
                sends = [('person', person, good, 'world', Q), ('ghost', ghost, good, 'world', Q)]
                if k % 2:
                    sends.reverse()
            for who, (x, y), stamp, frame, q in sends:
                if loop.human_pose(name, now, stamp, frame, (x, y, 0.0), q) is None:
                    assert math.isfinite(x) and frame == 'world'
                    lo = min(now, stamp) if math.isfinite(stamp) else now
                    hi = max(now, stamp) if math.isfinite(stamp) else now
                    seen[(name, who)] = (x, y, lo, hi)
                else:
                    assert not math.isfinite(x) or frame != 'world'
        tick = loop.tick(now)
        if robot is None or now - robot[3] > NODE.stale_timeout:
            assert tick.command.v == 0.0
            continue
        pose = BodyState(robot[0], robot[1], robot[2])
        for (name, who), (x, y, lo, hi) in seen.items():
            # last seen within stop_distance ahead: held, however long ago
            gap = stop_zone_gap(pose, x, y, NODE.stop_distance)
            held = gap == 0.0 and math.hypot(x - pose.x, y - pose.y) < 0.5
            # or within the memory radius of it, before human_timeout could drop it
            radius = 1.5 * max(0.0, now - hi)
            if now - lo <= TIMEOUT and gap < radius:
                held = True
            if held:
                assert tick.command.v <= 0.0, (k, name, who, tick.reason, (x, y), seen)


@pytest.mark.slow
@settings(max_examples=max(1, int(10000 * SCALE)))
@given(case=stream)
def test_no_command_toward_a_person_seen_or_remembered_in_the_stop_zone(case):
    _check_streams(case, reckless=True)


@settings(max_examples=max(1, int(800 * SCALE)))
@given(case=stream)
def test_no_command_toward_a_person_seen_or_remembered_in_the_stop_zone_fast(case):
    _check_streams(case)


def test_a_newer_pose_supersedes_only_what_the_body_could_have_walked_from():
    from friwalk_socnav.pose_filter import JUMP_SLACK, supersedes
    rules = PoseRules()                         # human_max_speed 3 m/s
    reach = rules.human_max_speed * 0.01 + JUMP_SLACK
    assert supersedes(rules, (1.0, 0.0), 10.01, (1.0 - 0.99 * reach, 0.0), 10.0)
    assert not supersedes(rules, (1.0, 0.0), 10.01, (1.0 - 1.01 * reach, 0.0), 10.0)
    assert not supersedes(rules, (4.0, 4.0), 10.01, (1.0, 0.0), 10.0)      # a ghost
    assert not supersedes(rules, (1.0, 0.0), 10.01, (math.nan, 0.0), 10.0)
    assert supersedes(rules, (1.0, 0.0), 10.0, (1.0, 0.04), 10.01)          # out of order


def test_at_a_tick_the_newest_pose_and_every_other_place_are_taken():
    from friwalk_socnav.pose_filter import taken_at_tick
    rules = PoseRules()
    walk = [(10.0 + 0.008 * k, 'world', (0.01 * k, 0.0)) for k in range(3)]
    assert taken_at_tick(rules, walk) == [2]                    # one body: the newest
    ghost = [walk[0], (10.004, 'world', (4.0, 4.0)), walk[1], walk[2]]
    assert taken_at_tick(rules, ghost) == [1, 3]                # the ghost is another place
    other = [(10.0, 'map', (0.0, 0.0)), walk[2]]
    assert taken_at_tick(rules, other) == [0, 1]                # another frame: its own reason
    assert taken_at_tick(rules, []) == []
