"""
Messages <-> plain values: stamps, planar poses, twists.

Pure functions on message objects (no node, no rclpy.init): world frame ENU, metres, radians,
seconds. Decoding pose bytes is friwalk_socnav.pose_cdr's job and the pose rules are
friwalk_socnav.pose_filter's (the yaw/quaternion helpers too): one of each in the package.
"""
import math

from ..pose_filter import quaternion_of_yaw


def stamp_to_sec(stamp):
    """builtin_interfaces/Time -> seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_stamp(t, stamp):
    """Fill a builtin_interfaces/Time from seconds t >= 0 (rounded to the nanosecond)."""
    ns = int(round(t * 1e9))
    stamp.sec, stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    return stamp


def pose_values(msg):
    """Return (t [s], frame_id, (x, y, z), (qx, qy, qz, qw)) of a PoseStamped."""
    p, q = msg.pose.position, msg.pose.orientation
    return (stamp_to_sec(msg.header.stamp), msg.header.frame_id, (p.x, p.y, p.z),
            (q.x, q.y, q.z, q.w))


def fill_pose(msg, x, y, yaw, t, frame_id):
    """Fill a PoseStamped with a planar pose (x, y [m], yaw [rad]) stamped at t [s]."""
    msg.header.frame_id = frame_id
    sec_to_stamp(t, msg.header.stamp)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), 0.0
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quaternion_of_yaw(yaw)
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
