"""
Messages <-> core types, and validation of incoming mocap poses.

Pure functions on message objects (no node, no rclpy.init): world frame ENU, metres, radians,
seconds. A pose that fails validation never reaches the controller; the reason string says why.
"""
import math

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


def check_pose(msg, frame_id, last_stamp=None):
    """
    Reason a PoseStamped must be ignored, or None when it is valid.

    Checks: finite position and orientation, a unit quaternion (within QUATERNION_TOLERANCE),
    header.frame_id == frame_id (skipped when frame_id is ''), and a stamp later than
    last_stamp [s] (time going backwards, or a repeated message). The rules themselves are
    friwalk_socnav.pose_filter's, shared with `replay`.
    """
    p, q = msg.pose.position, msg.pose.orientation
    t = stamp_to_sec(msg.header.stamp)
    quat = (q.x, q.y, q.z, q.w)
    reason = pose_filter.check_pose(t, (p.x, p.y, p.z), quat, msg.header.frame_id, frame_id,
                                    last_stamp, QUATERNION_TOLERANCE)
    if reason is None:
        return None
    return pose_filter.explain(reason, t, quat, msg.header.frame_id, frame_id, last_stamp)


def pose_to_state(msg, vx=0.0, vy=0.0):
    """Convert a validated PoseStamped to a BodyState (x, y, yaw, vx, vy, stamp)."""
    p, q = msg.pose.position, msg.pose.orientation
    return BodyState(p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w), vx, vy,
                     stamp_to_sec(msg.header.stamp))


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
