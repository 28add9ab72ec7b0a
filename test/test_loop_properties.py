"""
Property tests that hunt (Hypothesis): random event streams and random bytes.

Random event streams go through the planner loop, random bytes through the pose decoder.

The properties are stated from the outside, with their own bookkeeping of what was accepted,
not by re-reading the loop's state: the command is always finite and within the physical
caps; it is zero once the last accepted robot pose is older than stale_timeout; it is zero
while a tracked human stands within stop_distance ahead; and no single outlier of any kind
keeps the loop from taking the real stream that follows.

Example counts (CI): EXAMPLES per test below, over 10,000 streams in all; the suite's 'ci'
Hypothesis profile (test/conftest.py) is deterministic, so CI runs the same cases every time.
"""
import math
import os

from friwalk_socnav.bagio import messages as m
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.simulation import with_method
from friwalk_socnav.loop.params import NodeParams, PHYSICAL_CAPS
from friwalk_socnav.loop.planner_loop import HOLD_REASONS, PlannerLoop
from friwalk_socnav.pose_cdr import decode_pose_stamped, PoseDecodeError
from friwalk_socnav.pose_filter import quaternion_of_yaw
from hypothesis import given, settings, strategies as st
import pytest

SCALE = float(os.environ.get('FRIWALK_HYPOTHESIS_SCALE', '1'))
"""Multiplies the example counts (e.g. 10 for a long hunt, 0.1 for a quick look)."""
EXAMPLES = {k: max(1, int(n * SCALE)) for k, n in
            {'streams': 5000, 'outliers': 5000, 'decoder': 2000}.items()}
NODE = NodeParams()
STALE, STOP = NODE.stale_timeout, NODE.stop_distance

finite = st.floats(-6.0, 6.0, allow_nan=False)
KINDS = ('good', 'good', 'good', 'nan', 'quaternion', 'future', 'past', 'jump', 'frame',
         'zero_q')
HUMANS = ('h1', 'h2', 'h3')


def _event(code):
    """
    Decode one 40-bit integer into an event: (kind, time step [s], payload).

    Zero bytes are the simplest event (a robot pose, no time step): Hypothesis shrinks
    toward them. The low bits pick the kind.
    """
    def take(bits):
        nonlocal code
        value, code = code & ((1 << bits) - 1), code >> bits
        return value
    kind = ('robot', 'robot', 'human', 'human', 'tick', 'tick', 'goal', 'undecodable')[take(3)]
    step = take(4) * 0.005                        # 0 .. 0.075 s
    x, y = take(7) * 0.1 - 6.4, take(7) * 0.1 - 6.4
    yaw = take(6) * math.pi / 32 - math.pi
    how = KINDS[take(4) % len(KINDS)]
    offset = (take(5) - 16) / 50.0                # -0.32 .. 0.3
    who = HUMANS[take(2) % len(HUMANS)]
    pose = (x, y, yaw, how, offset)
    if kind == 'robot':
        return kind, step, pose
    if kind == 'human':
        return kind, step, (who, pose)
    if kind == 'goal':
        return kind, step, (x, y)
    if kind == 'undecodable':
        return kind, step, 'robot' if x < 0 else 'h1'
    return kind, step, None


def _events(data):
    """Cut bytes into 5-byte (40-bit) codes, one event each (a short tail is padded)."""
    data = data + bytes(-len(data) % 5)
    return [_event(int.from_bytes(data[i:i + 5], 'little')) for i in range(0, len(data), 5)]


# one binary draw per stream (a list of 60 integer draws costs Hypothesis 10x more)
events = st.binary(min_size=1, max_size=300).map(_events)
core_params = st.builds(
    lambda method, v_max, omega_max: with_method(Params(), method).with_values(
        {'v_max': v_max, 'omega_max': omega_max, 'v_min': min(0.1, v_max)}),
    st.sampled_from(['proposed', 'opinion', 'ovals']),
    st.sampled_from([0.05, 0.3, 0.5, 0.8, PHYSICAL_CAPS['v_max']]),
    st.sampled_from([0.1, 0.5, 1.0, PHYSICAL_CAPS['omega_max']]))


def _spoil(kind, now, x, y, yaw, offset):
    """(stamp, frame, position, quaternion) of a pose of the given kind arriving at now."""
    stamp, frame, q = now + 0.01 * offset, 'world', quaternion_of_yaw(yaw)
    if kind == 'nan':
        x = math.nan
    elif kind == 'quaternion':
        q = (0.0, 0.0, 0.3, 0.3)
    elif kind == 'zero_q':
        q = (0.0, 0.0, 0.0, 0.0)
    elif kind == 'future':
        stamp = now + 10.0 ** (abs(offset) * 20 - 1)       # 0.1 s .. 1e5 s ahead
    elif kind == 'past':
        stamp = now - 10.0 ** (abs(offset) * 20 - 1)
    elif kind == 'jump':
        x, y = x + 1e4, y - 1e4
    elif kind == 'frame':
        frame = 'map'
    return stamp, frame, (x, y, 0.0), q


def _ahead_within(robot, human, distance):
    """Independent statement of the stop zone: robot-frame x >= 0 and closer than distance."""
    rx, ry, ryaw = robot
    hx, hy = human
    forward = math.cos(ryaw) * (hx - rx) + math.sin(ryaw) * (hy - ry)
    return math.hypot(hx - rx, hy - ry) < distance and forward >= 0.0


@pytest.mark.slow
@settings(max_examples=EXAMPLES['streams'])
@given(stream=events, params=core_params, discover=st.booleans())
def test_random_streams_respect_caps_staleness_and_the_stop_rule(stream, params, discover):
    node = NodeParams(discover_humans=discover)
    loop = PlannerLoop(params, node)
    now = 0.0
    robot = None            # (x, y, yaw, stamp) of the last accepted robot pose
    humans = {}             # name -> (x, y, stamp) of its last accepted pose
    for kind, step, payload in stream:
        now += step
        if kind == 'robot' or kind == 'human':
            name, p = ('robot', payload) if kind == 'robot' else payload
            x, y, yaw, how, offset = p
            stamp, frame, position, q = _spoil(how, now, x, y, yaw, offset)
            if kind == 'robot':
                if loop.robot_pose(now, stamp, frame, position, q) is None:
                    robot = (position[0], position[1], math.atan2(q[2], q[3]) * 2, stamp)
            elif loop.human_pose(name, now, stamp, frame, position, q) is None:
                humans[name] = (position[0], position[1], stamp)
        elif kind == 'goal':
            loop.set_goal(payload)
        elif kind == 'undecodable':
            loop.undecodable(payload)
        else:
            tick = loop.tick(now)
            v, w, s = tick.command
            assert all(math.isfinite(c) for c in tick.command), tick
            assert abs(v) <= PHYSICAL_CAPS['v_max'] and abs(w) <= PHYSICAL_CAPS['omega_max']
            assert abs(s) <= PHYSICAL_CAPS['steering_max']
            assert tick.reason == 'ok' or tick.reason in HOLD_REASONS
            if tick.reason != 'ok':
                assert v == 0.0 and w == 0.0, tick
            if not discover:
                assert tick.reason == 'no_human_source' and v == 0.0
            if robot is None or now - robot[3] > STALE:
                assert v == 0.0 and w == 0.0, (tick, robot, now)
                continue
            pose = (robot[0], robot[1], math.atan2(math.sin(robot[2]), math.cos(robot[2])))
            near = [h for h in humans.values() if now - h[2] <= node.human_timeout
                    and _ahead_within(pose, h[:2], STOP)]
            if near:
                assert v == 0.0, (tick, robot, near)


OUTLIERS = ('nan', 'quaternion', 'zero_q', 'future', 'past', 'jump', 'frame')


@pytest.mark.slow
@settings(max_examples=EXAMPLES['outliers'])
@given(code=st.integers(0, 2 ** 32 - 1))
def test_no_single_outlier_blocks_the_stream_that_follows(code):
    """One integer draws the case (cheap for Hypothesis); the names below are what it picks."""
    body = ('robot', 'human')[code & 1]
    kind = OUTLIERS[(code >> 1) % len(OUTLIERS)]
    size = ((code >> 4) & 31) / 100.0                 # 0 .. 0.31
    before, after = (code >> 9) & 15, 1 + ((code >> 13) & 7)
    rate = (30.0, 100.0, 120.0, 240.0)[(code >> 16) & 3]
    latency = ((code >> 18) & 63) / 1000.0           # 0 .. 63 ms
    loop = PlannerLoop(Params(), NodeParams(), humans=['h1'])
    loop.set_goal((10.0, 0.0))
    now, period = 0.0, 1.0 / rate

    def real(k):
        """Return (stamp, arrival) [s] of the k-th real pose (robot on x, human at 4 m)."""
        t = k * period
        return t, t + latency
    k = 0
    for k in range(before):
        stamp, now = real(k)
        assert loop.robot_pose(now, stamp, 'world', (0.01 * k, 0.0, 0.0), (0, 0, 0, 1)) is None
        assert loop.human_pose('h1', now, stamp, 'world', (4.0, 0.0, 0.0), (0, 0, 0, 1)) is None
    k = before
    now = real(k)[1] - 0.5 * period
    if body == 'robot':
        loop.robot_pose(now, *_spoil(kind, now, 0.01 * k, 0.0, 0.0, size))
    else:     # where the human is: a human pose with a valid position is a person there
        loop.human_pose('h1', now, *_spoil(kind, now, 4.0, 0.0, 0.0, size))
    for j in range(after + 1):
        stamp, now = real(k + j)
        took_robot = loop.robot_pose(now, stamp, 'world', (0.01 * (k + j), 0.0, 0.0),
                                     (0, 0, 0, 1)) is None
        took_human = loop.human_pose('h1', now, stamp, 'world', (4.0, 0.0, 0.0),
                                     (0, 0, 0, 1)) is None
        tick = loop.tick(now)
        if j == 0:
            continue      # the outlier may cost the one real pose right after it
        assert took_robot and took_human, (kind, j)
        assert tick.reason == 'ok', (kind, j, tick)
        # the real human is tracked (an outlier far away may be kept as a second place)
        # (at its stamp, or at its arrival while the outlier's stamp was newer)
        assert 4.0 in [h.x for h in tick.humans if h.stamp >= stamp], tick
        assert loop.robot.state.x == 0.01 * (k + j)


def _pose_bytes(stamp_ns, frame, position, quaternion):
    return m.pose_stamped(stamp_ns, frame, position, quaternion)


FRAMES = ('', 'w', 'world', 'abcdefg', 'abcdefgh', 'mocap_world_1', 'é')
REAL = {f: _pose_bytes(1_767_225_600_123_456_789, f, (1.0, -2.0, 0.5), (0.0, 0.0, 0.6, 0.8))
        for f in FRAMES}
messages = st.one_of(st.binary(max_size=160), st.sampled_from(FRAMES).map(REAL.get))


@pytest.mark.slow
@settings(max_examples=EXAMPLES['decoder'])
@given(data=messages, cut=st.integers(0, 160),
       flips=st.lists(st.tuples(st.integers(0, 159), st.integers(1, 255)), max_size=4))
def test_decoder_gives_a_pose_or_its_own_error_for_any_bytes(data, cut, flips):
    spoiled = bytearray(data[:cut] if cut < len(data) else data)
    for at, mask in flips:
        if at < len(spoiled):
            spoiled[at] ^= mask
    for candidate in (bytes(data), bytes(spoiled), memoryview(spoiled)):
        try:
            ns, frame, position, quaternion = decode_pose_stamped(candidate)
        except PoseDecodeError:
            continue
        assert isinstance(ns, int) and isinstance(frame, str)
        assert len(position) == 3 and len(quaternion) == 4


@pytest.mark.parametrize('thing', [None, 7, 'text', [0, 1, 0, 0], memoryview(b'ab').cast('c'),
                                   b'\x00\x01\x00\x00' + b'\xff' * 8])
def test_decoder_refuses_what_is_not_bytes_of_a_pose(thing):
    with pytest.raises(PoseDecodeError):
        decode_pose_stamped(thing)


def test_decoder_reads_every_truncation_of_a_real_message_as_an_error():
    data = _pose_bytes(1_767_225_600_123_456_789, 'world', (1.0, 2.0, 0.0), (0, 0, 0, 1))
    assert decode_pose_stamped(data)[0] == 1_767_225_600_123_456_789
    for n in range(len(data)):
        with pytest.raises(PoseDecodeError):
            decode_pose_stamped(data[:n])
