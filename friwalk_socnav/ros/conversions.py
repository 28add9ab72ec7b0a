"""
Messages <-> core types, and validation of incoming mocap poses.

Pure functions on message objects (no node, no rclpy.init): world frame ENU, metres, radians,
seconds. A pose that fails validation never reaches the controller; the reason string says why.
"""
import math
import struct

from .. import pose_filter
from ..core.types import BodyState
from ..pose_filter import QUATERNION_TOLERANCE, VelocityEstimator  # noqa: F401 (re-exported)


def stamp_to_sec(stamp):
    """builtin_interfaces/Time -> seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_stamp(t, stamp):
    """Fill a builtin_interfaces/Time from seconds t >= 0 (rounded to the nanosecond)."""
    ns = int(round(t * 1e9))
    stamp.sec, stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    return stamp


def yaw_from_quaternion(x, y, z, w):
    """Heading [rad] about +z of a unit quaternion (ZYX Euler yaw), in (-pi, pi]."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw):
    """(x, y, z, w) of a rotation by yaw [rad] about +z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def check_values(t, frame, position, quaternion, frame_id, last_stamp=None):
    """
    Return why a pose must be ignored, or None when it is valid.

    t: stamp [s]; frame: its frame_id; position (x, y, z) [m]; quaternion (x, y, z, w).
    Checks: all finite, a unit quaternion (within QUATERNION_TOLERANCE), frame == frame_id
    (skipped when frame_id is ''), and t later than last_stamp [s] (time going backwards, or
    a repeated message). The rules themselves are friwalk_socnav.pose_filter's, shared with
    `replay`.
    """
    reason = pose_filter.check_pose(t, position, quaternion, frame, frame_id, last_stamp,
                                    QUATERNION_TOLERANCE)
    if reason is None:
        return None
    return pose_filter.explain(reason, t, quaternion, frame, frame_id, last_stamp)


def pose_values(msg):
    """Return (t [s], frame_id, (x, y, z), (qx, qy, qz, qw)) of a PoseStamped."""
    p, q = msg.pose.position, msg.pose.orientation
    return (stamp_to_sec(msg.header.stamp), msg.header.frame_id, (p.x, p.y, p.z),
            (q.x, q.y, q.z, q.w))


def check_pose(msg, frame_id, last_stamp=None):
    """Return why a PoseStamped must be ignored, or None when it is valid (check_values)."""
    return check_values(*pose_values(msg), frame_id, last_stamp)


_CDR_HEAD = {True: struct.Struct('<iII'), False: struct.Struct('>iII')}
_CDR_7D = {True: struct.Struct('<7d'), False: struct.Struct('>7d')}


def parse_pose_cdr(data):
    """
    Return pose_values() of a CDR-serialised PoseStamped (a raw subscription's bytes).

    Layout: 4-byte encapsulation header (byte 1: 1 little-endian, 0 big-endian), int32 sec,
    uint32 nanosec, uint32 length of frame_id including its NUL, the characters, padding to
    8 bytes (counted after the header), 7 float64 (position x y z, orientation x y z w).
    Several times faster than deserialising into message objects. Raises ValueError when the
    bytes are not laid out like that.
    """
    data = memoryview(data)
    if len(data) < 16 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError('not a CDR PoseStamped')
    little = data[1] == 1
    sec, nsec, n = _CDR_HEAD[little].unpack_from(data, 4)
    end = 16 + n
    off = 4 + ((end - 4 + 7) & ~7)
    if n < 1 or off + 56 != len(data) or data[end - 1] != 0:
        raise ValueError('not a CDR PoseStamped')
    try:
        frame = bytes(data[16:end - 1]).decode('utf-8')
    except UnicodeDecodeError:
        raise ValueError('frame_id is not UTF-8') from None
    v = _CDR_7D[little].unpack_from(data, off)
    return sec + nsec * 1e-9, frame, v[0:3], v[3:7]


def pose_to_state(msg, vx=0.0, vy=0.0):
    """Convert a validated PoseStamped to a BodyState (x, y, yaw, vx, vy, stamp)."""
    t, _frame, position, quaternion = pose_values(msg)
    return values_to_state(t, position, quaternion, vx, vy)


def values_to_state(t, position, quaternion, vx=0.0, vy=0.0):
    """Return the BodyState (x, y, yaw, vx, vy, stamp) of validated pose values."""
    return BodyState(position[0], position[1], yaw_from_quaternion(*quaternion), vx, vy, t)


def fill_pose(msg, x, y, yaw, t, frame_id):
    """Fill a PoseStamped with a planar pose (x, y [m], yaw [rad]) stamped at t [s]."""
    msg.header.frame_id = frame_id
    sec_to_stamp(t, msg.header.stamp)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), 0.0
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quaternion_from_yaw(yaw)
    return msg


def fill_twist(twist, command):
    """geometry_msgs/Twist from a core Command: linear.x = v [m/s], angular.z = omega [rad/s]."""
    twist.linear.x, twist.linear.y, twist.linear.z = float(command.v), 0.0, 0.0
    twist.angular.x, twist.angular.y, twist.angular.z = 0.0, 0.0, float(command.omega)
    return twist


def twist_to_v_omega(twist):
    """(v [m/s], omega [rad/s]) of a Twist; raises ValueError when either is not finite."""
    v, w = twist.linear.x, twist.angular.z
    if not (math.isfinite(v) and math.isfinite(w)):
        raise ValueError(f'cmd_vel is not finite (linear.x={v}, angular.z={w})')
    return v, w
