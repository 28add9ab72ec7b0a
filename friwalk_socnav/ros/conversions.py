"""
Messages <-> core types, and validation of incoming mocap poses.

Pure functions on message objects (no node, no rclpy.init): world frame ENU, metres, radians,
seconds. A pose that fails validation never reaches the controller; the reason string says why.
"""
import math

from ..core.types import BodyState

QUATERNION_TOLERANCE = 1e-3
"""Largest accepted | |q| - 1 | of an orientation quaternion."""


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
    last_stamp [s] (time going backwards, or a repeated message).
    """
    p, q = msg.pose.position, msg.pose.orientation
    values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        return 'position or orientation is NaN or infinite'
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        return f'orientation quaternion is not unit (norm {norm:.4g})'
    if frame_id and msg.header.frame_id != frame_id:
        return f"frame '{msg.header.frame_id}' is not '{frame_id}'"
    t = stamp_to_sec(msg.header.stamp)
    if last_stamp is not None and t <= last_stamp:
        return f'stamp {t:.3f} s is not after the previous one ({last_stamp:.3f} s)'
    return None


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


class VelocityEstimator:
    """
    World-frame velocity [m/s] of a body from successive positions, low-passed.

    v_k = v_{k-1} + a (dp/dt - v_{k-1}) with a = dt / (tau + dt); a gap longer than
    max_gap [s] restarts the estimate (velocity 0 until two close samples arrive).
    """

    def __init__(self, tau=0.1, max_gap=0.5):
        """Low-pass time constant tau [s] and the longest gap [s] that is bridged."""
        self.tau, self.max_gap = tau, max_gap
        self.reset()

    def reset(self):
        """Forget the history."""
        self.last = None
        self.vx = self.vy = 0.0
        self.valid = False

    def update(self, x, y, t):
        """Add a position (x, y) [m] at time t [s]; returns the filtered (vx, vy) [m/s]."""
        if self.last is not None:
            lx, ly, lt = self.last
            dt = t - lt
            if dt <= 0.0 or dt > self.max_gap:
                self.reset()
            else:
                rx, ry = (x - lx) / dt, (y - ly) / dt
                if not self.valid:
                    self.vx, self.vy, self.valid = rx, ry, True
                else:
                    a = dt / (self.tau + dt)
                    self.vx += a * (rx - self.vx)
                    self.vy += a * (ry - self.vy)
        self.last = (x, y, t)
        return self.vx, self.vy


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
