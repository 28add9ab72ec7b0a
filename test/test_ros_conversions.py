"""Message conversions and pose validation (pure: no node, no rclpy.init)."""
import math

from friwalk_socnav import pose_filter as pf
from friwalk_socnav.core.types import Command
from friwalk_socnav.pose_cdr import decode_pose_stamped, encode_pose_stamped, PoseDecodeError
from friwalk_socnav.ros import conversions as cv
from friwalk_socnav.ros.simulator_node import parse_lost_tracking
from geometry_msgs.msg import PoseStamped, Twist
import pytest


def _pose(x=1.0, y=2.0, yaw=0.3, t=5.0, frame='world'):
    return cv.fill_pose(PoseStamped(), x, y, yaw, t, frame)


def _check(msg, frame_id, last_stamp=None):
    """Text of the pose rules' verdict on a PoseStamped (None: accepted)."""
    t, frame, position, quaternion = cv.pose_values(msg)
    reason = pf.check_pose(t, position, quaternion, frame, frame_id, last_stamp)
    return None if reason is None else pf.explain(reason, t, quaternion, frame, frame_id,
                                                  last_stamp)


@pytest.mark.parametrize('yaw', [0.0, 0.5, -1.2, math.pi - 1e-6, -math.pi + 1e-6, 3.0])
def test_yaw_quaternion_round_trip(yaw):
    q = pf.quaternion_of_yaw(yaw)
    assert math.isclose(math.hypot(*q), 1.0)
    assert pf.yaw_of(q) == pytest.approx(yaw, abs=1e-9)


def test_yaw_ignores_roll_and_pitch_sign_convention():
    # a rotation of +90 deg about z: the body's x axis points to world +y (ENU, CCW positive)
    s = math.sqrt(0.5)
    assert pf.yaw_of((0.0, 0.0, s, s)) == pytest.approx(math.pi / 2)


def test_stamp_round_trip():
    msg = _pose(t=12.345678901)
    assert cv.stamp_to_sec(msg.header.stamp) == pytest.approx(12.345678901, abs=1e-9)
    assert msg.header.stamp.nanosec < 1_000_000_000


def test_valid_pose_to_state():
    msg = _pose()
    assert _check(msg, 'world', last_stamp=4.9) is None
    track = pf.PoseTrack('robot')
    t, frame, position, quaternion = cv.pose_values(msg)
    assert track.offer(t, position, quaternion, frame) is None
    s = track.state
    assert (s.x, s.y, s.stamp) == pytest.approx((1.0, 2.0, 5.0))
    assert s.yaw == pytest.approx(0.3)


@pytest.mark.parametrize('field, value', [
    ('x', math.nan), ('y', math.inf), ('qz', math.nan), ('qw', -math.inf)])
def test_non_finite_rejected(field, value):
    msg = _pose()
    if field in ('x', 'y'):
        setattr(msg.pose.position, field, value)
    else:
        setattr(msg.pose.orientation, field[1], value)
    assert 'NaN or infinite' in _check(msg, 'world')


def test_non_unit_quaternion_rejected_within_tolerance():
    msg = _pose(yaw=0.0)
    msg.pose.orientation.w = 1.0 + 2 * pf.QUATERNION_TOLERANCE
    assert 'not unit' in _check(msg, 'world')
    msg.pose.orientation.w = 1.0 + pf.QUATERNION_TOLERANCE / 2
    assert _check(msg, 'world') is None


def test_frame_and_time_checks():
    assert "frame 'map' is not 'world'" in _check(_pose(frame='map'), 'world')
    assert _check(_pose(frame='map'), '') is None
    assert 'not after' in _check(_pose(t=5.0), 'world', last_stamp=5.0)
    assert 'not after' in _check(_pose(t=4.0), 'world', last_stamp=5.0)


def test_velocity_estimator_converges_and_restarts_after_gap():
    est = pf.VelocityEstimator(tau=0.05, max_gap=0.5)
    vx = vy = 0.0
    for k in range(100):
        t = k / 100.0
        vx, vy = est.update(0.8 * t, -0.3 * t, t)
    assert (vx, vy) == pytest.approx((0.8, -0.3), rel=1e-6)
    # a 1 s gap: the old samples are not differenced across it
    assert est.update(50.0, 50.0, 2.0) == (0.0, 0.0)


def test_velocity_estimator_takes_poses_given_the_same_time():
    # a pose at the time of the one before (a repeated sample, or two poses given one
    # receipt time): the later position replaces the earlier, the estimate stands
    est = pf.VelocityEstimator(tau=0.05, max_gap=0.5)
    for k in range(50):
        t = k / 50.0
        v = est.update(1.0 * t, 0.0, t)
        assert est.update(1.0 * t, 0.0, t) == v
    assert est.vx == pytest.approx(1.0, abs=1e-6)
    est.update(2.0, 0.0, 0.98)
    assert est.last == (2.0, 0.0, 0.98) and est.vx == pytest.approx(1.0, abs=1e-6)
    assert est.update(0.0, 0.0, 0.5) == (0.0, 0.0)         # time going back restarts


def test_velocity_estimator_low_passes_noise():
    import random
    rng = random.Random(1)
    est = pf.VelocityEstimator(tau=0.1)
    raw_err, est_err, prev = [], [], 0.0
    for k in range(1, 400):
        t = k / 120.0
        x = 0.5 * t + rng.gauss(0.0, 0.002)
        vx, _ = est.update(x, 0.0, t)
        if k > 60:
            est_err.append(abs(vx - 0.5))
            raw_err.append(abs((x - prev) * 120.0 - 0.5))
        prev = x
    assert sum(est_err) < 0.5 * sum(raw_err)


def test_twist_conversions():
    tw = cv.fill_twist(Twist(), Command(0.4, -0.2, 0.1))
    assert (tw.linear.x, tw.angular.z) == (0.4, -0.2)
    assert cv.twist_to_v_omega(tw) == (0.4, -0.2)
    tw.angular.z = math.nan
    with pytest.raises(ValueError, match='not finite'):
        cv.twist_to_v_omega(tw)


def test_parse_lost_tracking():
    assert parse_lost_tracking(['friwalk:1.0:2.5', 'h:0:1']) == {
        'friwalk': [(1.0, 2.5)], 'h': [(0.0, 1.0)]}
    with pytest.raises(ValueError, match="'lost_tracking'"):
        parse_lost_tracking(['friwalk:2.0'])
    with pytest.raises(ValueError, match='t_start <= t_end'):
        parse_lost_tracking(['friwalk:2.0:1.0'])


@pytest.mark.parametrize('frame', ['', 'w', 'world', 'abcdefg', 'abcdefgh', 'mocap_world_1'])
def test_parse_pose_cdr_matches_deserialised_message(frame):
    from rclpy.serialization import serialize_message
    msg = _pose(1.25, -3.5, 2.0, 1234.000000789, frame)
    msg.pose.position.z = 0.7
    data = serialize_message(msg)
    ns, f, p, q = decode_pose_stamped(data)
    t, frame_of, position, quaternion = cv.pose_values(msg)
    assert (ns * 1e-9, f, p, q) == (pytest.approx(t), frame_of, position, quaternion)
    assert ns == 1234_000_000_789 and f == frame
    assert decode_pose_stamped(bytearray(data)) == decode_pose_stamped(memoryview(data))


@pytest.mark.parametrize('frame', ['', 'w', 'world', 'abcdefg', 'abcdefgh', 'mocap_world_1'])
def test_encoded_pose_is_the_message_rclpy_reads(frame):
    from rclpy.serialization import deserialize_message, serialize_message
    position, quaternion = (1.25, -3.5, 0.7), (0.0, 0.0, 0.6, 0.8)
    data = encode_pose_stamped(1234_000_000_789, frame, position, quaternion)
    assert decode_pose_stamped(data) == (1234_000_000_789, frame, position, quaternion)
    msg = deserialize_message(data, PoseStamped)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1234, 789)
    assert cv.pose_values(msg)[1:] == (frame, position, quaternion)
    assert len(serialize_message(msg)) == len(data)


def test_parse_pose_cdr_refuses_other_bytes():
    from geometry_msgs.msg import TwistStamped
    from rclpy.serialization import serialize_message
    for data in (b'', b'\x00\x01\x00\x00' + b'\x00' * 8, serialize_message(TwistStamped())):
        with pytest.raises(PoseDecodeError):
            decode_pose_stamped(data)


def test_a_position_beyond_1000_km_is_rejected_as_corrupt():
    # a flipped exponent bit gives a finite but absurd coordinate; squared it overflows
    assert _check(_pose(x=1e200), 'world').startswith('position or orientation is NaN')
    assert _check(_pose(y=-2e6), 'world') is not None
    assert _check(_pose(x=999_999.0), 'world') is None
