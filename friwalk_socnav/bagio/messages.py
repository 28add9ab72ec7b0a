"""
Message types, topic names and QoS of the bags, through the rosbags Jazzy typestore.

The topic names and types are the planner's (friwalk_socnav.ros.topics, which imports no
rclpy at module level); this module turns them into CDR bytes and back without rclpy.
Stamps are integers in nanoseconds; poses are in the mocap frame, metres and radians.
"""
from dataclasses import replace
import math
import struct

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.typesys import get_typestore, Stores

from ..core.oval import boundary
from ..ros import topics as ros_topics

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

POSE_STAMPED = 'geometry_msgs/msg/PoseStamped'
TWIST_STAMPED = 'geometry_msgs/msg/TwistStamped'
TWIST = 'geometry_msgs/msg/Twist'
FLOAT64 = 'std_msgs/msg/Float64'
INT8 = 'std_msgs/msg/Int8'
STRING = 'std_msgs/msg/String'
FLOAT64_ARRAY = 'std_msgs/msg/Float64MultiArray'
MARKER_ARRAY = 'visualization_msgs/msg/MarkerArray'

PLANNER = 'planner'
ROBOT_TOPIC = ros_topics.mocap_topic(ros_topics.ROBOT_BODY)
MOCAP_PREFIX = ros_topics.MOCAP_PREFIX
MOCAP_FRAME = ros_topics.MOCAP_FRAME
GOAL_TOPIC = ros_topics.resolved(ros_topics.GOAL, PLANNER)
CMD_TOPIC = ros_topics.resolved(ros_topics.CMD_VEL, PLANNER)
OVALS_TOPIC = ros_topics.resolved(ros_topics.OVALS, PLANNER)
STEERING_TOPIC = ros_topics.resolved(ros_topics.STEERING, PLANNER)
INTERNAL_TOPICS = {
    'z': (ros_topics.resolved(ros_topics.OPINION, PLANNER), FLOAT64),
    'u': (ros_topics.resolved(ros_topics.ATTENTION, PLANNER), FLOAT64),
    'gamma': (ros_topics.resolved(ros_topics.ROTATION_SENSE, PLANNER), INT8),
    'attended': (ros_topics.resolved(ros_topics.ATTENDED, PLANNER), STRING),
    'rho': (ros_topics.resolved(ros_topics.RHO, PLANNER), FLOAT64_ARRAY),
    'k_rep': (ros_topics.resolved(ros_topics.K_REP, PLANNER), FLOAT64),
    'reason': (ros_topics.resolved(ros_topics.REASON, PLANNER), STRING),
}

_T = TYPESTORE.types
_INFINITE = QosTime(9223372036, 854775807)   # how rosbag2 writes an infinite duration


mocap_topic = ros_topics.mocap_topic


def human_topic(i):
    """Topic of the i-th simulated human (1-based): the simulator's mocap body human_<i>."""
    return ros_topics.mocap_topic(f'human_{i}')


def qos(reliability='reliable', durability='volatile', depth=10, history='keep_last'):
    """Make a rosbags Qos as ros2 bag records it (infinite deadline, lifespan, lease)."""
    return Qos(QosHistory[history.upper()], depth, QosReliability[reliability.upper()],
               QosDurability[durability.upper()], _INFINITE, _INFINITE,
               QosLiveliness.AUTOMATIC, _INFINITE, False)


SENSOR_QOS = qos('best_effort', depth=5)
RELIABLE_QOS = qos()
LATCHED_QOS = qos(durability='transient_local', depth=1)


def _policy(value, enum, field):
    """Parse a policy given as rosbags enum, int (rclpy enum .value) or name."""
    value = getattr(value, 'value', value)
    if isinstance(value, str):
        try:
            return enum[value.upper()]
        except KeyError:
            raise ValueError(f'QoS {field} {value!r} is not one of '
                             f'{[m.name.lower() for m in enum]}') from None
    try:
        return enum(int(value))
    except (TypeError, ValueError):
        raise ValueError(f'QoS {field} {value!r} is not a valid policy') from None


def _duration(value):
    if value is None:
        return _INFINITE
    if isinstance(value, QosTime):
        return value
    ns = getattr(value, 'nanoseconds', None)
    if ns is None and isinstance(value, dict):
        return QosTime(int(value['sec']), int(value['nsec']))
    ns = int(ns if ns is not None else value)
    if ns <= 0 or ns >= 9223372036854775807:
        return _INFINITE
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def to_qos(profile):
    """
    Convert None (reliable default), a Qos, a dict or an rclpy QoSProfile to a Qos.

    Duck-typed on the attribute names of rclpy's QoSProfile (history, depth, reliability,
    durability, deadline, lifespan, liveliness, liveliness_lease_duration), so the node need
    not know rosbags and this module need not import rclpy.
    """
    if profile is None:
        return RELIABLE_QOS
    if isinstance(profile, Qos):
        return profile
    get = profile.get if isinstance(profile, dict) else (
        lambda k, d=None: getattr(profile, k, d))
    return Qos(_policy(get('history', 'keep_last'), QosHistory, 'history'),
               int(get('depth', 10)),
               _policy(get('reliability', 'reliable'), QosReliability, 'reliability'),
               _policy(get('durability', 'volatile'), QosDurability, 'durability'),
               _duration(get('deadline')), _duration(get('lifespan')),
               _policy(get('liveliness', 'automatic'), QosLiveliness, 'liveliness'),
               _duration(get('liveliness_lease_duration')),
               bool(get('avoid_ros_namespace_conventions', False)))


def normalize_type(name):
    """'geometry_msgs/PoseStamped' or 'geometry_msgs/msg/PoseStamped' -> the latter."""
    parts = name.split('/')
    if len(parts) == 2:
        return f'{parts[0]}/msg/{parts[1]}'
    return name


def _stamp(ns):
    return _T['builtin_interfaces/msg/Time'](int(ns // 1_000_000_000), int(ns % 1_000_000_000))


def _header(ns, frame_id):
    return _T['std_msgs/msg/Header'](_stamp(ns), frame_id)


def encode(msg, msgtype):
    """CDR bytes of a typestore message."""
    return bytes(TYPESTORE.serialize_cdr(msg, msgtype))


def decode(data, msgtype):
    """Typestore message from CDR bytes (raises on malformed data)."""
    return TYPESTORE.deserialize_cdr(data, msgtype)


def pose_stamped(stamp_ns, frame_id, position, quaternion):
    """CDR of a PoseStamped: position (x, y, z) [m], quaternion (x, y, z, w)."""
    pose = _T['geometry_msgs/msg/Pose'](
        _T['geometry_msgs/msg/Point'](*(float(v) for v in position)),
        _T['geometry_msgs/msg/Quaternion'](*(float(v) for v in quaternion)))
    return encode(_T[POSE_STAMPED](_header(stamp_ns, frame_id), pose), POSE_STAMPED)


def _marker(stamp_ns, frame_id, ns, kind, points=(), position=(0.0, 0.0, 0.0), scale=0.03,
            rgb=(1.0, 1.0, 1.0), text='', action=0):
    """Return a typestore visualization_msgs/Marker (Jazzy's fields, unused ones empty)."""
    t = _T
    point = t['geometry_msgs/msg/Point']
    marker = t['visualization_msgs/msg/Marker']
    return marker(
        header=_header(stamp_ns, frame_id), ns=ns, id=0, type=kind, action=action,
        pose=t['geometry_msgs/msg/Pose'](point(*(float(v) for v in position)),
                                         t['geometry_msgs/msg/Quaternion'](0.0, 0.0, 0.0, 1.0)),
        scale=t['geometry_msgs/msg/Vector3'](float(scale), float(scale), float(scale)),
        color=t['std_msgs/msg/ColorRGBA'](*(float(c) for c in rgb), 1.0),
        lifetime=t['builtin_interfaces/msg/Duration'](0, 0), frame_locked=False,
        points=[point(float(x), float(y), 0.0) for x, y in points], colors=[],
        texture_resource='', texture=t['sensor_msgs/msg/CompressedImage'](
            _header(0, ''), '', np.zeros(0, dtype=np.uint8)),
        uv_coordinates=[], text=text, mesh_resource='',
        mesh_file=t['visualization_msgs/msg/MeshFile']('', np.zeros(0, dtype=np.uint8)),
        mesh_use_embedded_materials=False)


def oval_markers(stamp_ns, frame_id, ovals, attended=None):
    """
    CDR of the planner's MarkerArray (/planner/ovals) for a bag written without the node.

    ovals: [(name, [(x, y), ...] boundary points [m], is_attended)]; attended: (name, x, y)
    of the attended person or None. The same scene the node draws (ros/planner_node.py):
    a clear-all, each oval (red when attended, grey otherwise), a sphere on the attended one.
    """
    kinds = _T['visualization_msgs/msg/Marker']
    markers = [_marker(stamp_ns, frame_id, '', 0, action=kinds.DELETEALL)]
    for k, (name, points, is_attended) in enumerate(ovals):
        m = _marker(stamp_ns, frame_id, 'ovals', kinds.LINE_STRIP, points, text=name,
                    rgb=(1.0, 0.2, 0.2) if is_attended else (0.6, 0.6, 0.6))
        m.id = k
        markers.append(m)
    if attended is not None:
        name, x, y = attended
        markers.append(_marker(stamp_ns, frame_id, 'attended', kinds.SPHERE,
                               position=(x, y, 0.0), scale=0.35, rgb=(1.0, 0.2, 0.2),
                               text=name))
    return encode(_T[MARKER_ARRAY](markers), MARKER_ARRAY)


MARKER_PERIOD = 0.2
"""Period [s] of the /planner/ovals markers in a bag written offline (the node's 5 Hz)."""
MARKER_SAMPLES = 24
"""Points per half of an oval marker, as the node draws it."""


def marker_every(t):
    """Return every how many steps of times `t` [s] a marker scene is written (MARKER_PERIOD)."""
    return max(1, int(round(MARKER_PERIOD / float(t[1] - t[0])))) if len(t) > 1 else 1


def oval_scene(stamp_ns, frame_id, humans, ovals, attended, names, shape):
    """
    CDR of the /planner/ovals scene of one step: the held ovals, the attended person.

    humans: (N, >= 2) positions [m] (NaN: not seen); ovals: (N, 3) held oval rows, axis yaw
    [rad], b1, x_t [m] (NaN: none held; core.controller_base.held_oval); attended: its row
    or -1; shape: the OvalShape whose b1 and x_t the rows replace.
    """
    drawn, person = [], None
    for i, name in enumerate(names):
        hx, hy = float(humans[i][0]), float(humans[i][1])
        axis, b1, x_t = (float(v) for v in ovals[i])
        if not (math.isfinite(hx) and math.isfinite(axis)):
            continue                       # not seen, or no oval held for this person
        own = replace(shape, b1=b1, x_t=x_t)       # the held, stretched size
        xs, ys = boundary(hx, hy, axis, own, samples=MARKER_SAMPLES)
        drawn.append((name, list(zip(xs, ys)), i == attended))
        if i == attended:
            person = (name, hx, hy)
    return oval_markers(stamp_ns, frame_id, drawn, person)


def read_pose(data):
    """
    (stamp [ns, int], frame_id, (x, y, z), (qx, qy, qz, qw)) of a PoseStamped's CDR bytes.

    The stamp stays an integer: seconds since 1970 as a float keep only ~0.2 us.
    """
    m = decode(data, POSE_STAMPED)
    p, q, s = m.pose.position, m.pose.orientation, m.header.stamp
    return (s.sec * 1_000_000_000 + s.nanosec, m.header.frame_id, (p.x, p.y, p.z),
            (q.x, q.y, q.z, q.w))


def _twist(v, omega):
    vec = _T['geometry_msgs/msg/Vector3']
    return _T[TWIST](vec(float(v), 0.0, 0.0), vec(0.0, 0.0, float(omega)))


def _cdr_string(out, text):
    """Append a CDR string (u32 length with NUL, bytes, NUL) aligned to 4 after the header."""
    data = text.encode('utf-8') + b'\x00'
    out += b'\x00' * (-(len(out) - 4) % 4)
    out += struct.pack('<I', len(data)) + data
    return out


def _align(out, n):
    out += b'\x00' * (-(len(out) - 4) % n)
    return out


def twist_stamped(stamp_ns, frame_id, v, omega):
    """
    CDR of a TwistStamped command: linear.x = v [m/s], angular.z = omega [rad/s].

    Packed directly (same bytes as the typestore's, see the tests): replay writes one a tick.
    """
    out = bytearray(_CDR_LE)
    out += struct.pack('<iI', int(stamp_ns // 1_000_000_000), int(stamp_ns % 1_000_000_000))
    _align(_cdr_string(out, frame_id), 8)
    out += struct.pack('<6d', float(v), 0.0, 0.0, 0.0, 0.0, float(omega))
    return bytes(out)


def read_command(data, msgtype):
    """(v [m/s], omega [rad/s]) of a Twist or TwistStamped's CDR bytes."""
    m = decode(data, msgtype)
    t = m.twist if msgtype == TWIST_STAMPED else m
    return t.linear.x, t.angular.z


_CDR_LE = b'\x00\x01\x00\x00'    # CDR encapsulation header, little endian
_F64 = struct.Struct('<d')


def scalar(value, msgtype=FLOAT64):
    """CDR of a std_msgs Float64 / Int8 / String, packed directly (the typestore's bytes)."""
    if msgtype == FLOAT64:
        return _CDR_LE + _F64.pack(float(value))
    if msgtype == INT8:
        return _CDR_LE + struct.pack('<b', int(value))
    if msgtype == STRING:
        return bytes(_cdr_string(bytearray(_CDR_LE), str(value)))
    raise ValueError(f'scalar(): {msgtype} is not Float64, Int8 or String')


def read_scalar(data, msgtype):
    """Value of a std_msgs Float64 / Int8 / String's CDR bytes."""
    return decode(data, msgtype).data


def float_array(values, label=''):
    """CDR of a one-dimensional Float64MultiArray whose dimension's label is `label` (packed)."""
    n = len(values)
    out = bytearray(_CDR_LE) + struct.pack('<I', 1)
    _cdr_string(out, label)
    _align(out, 4)
    out += struct.pack('<III', n, n, 0)
    out += struct.pack('<I', n)
    if n:
        _align(out, 8)
        out += struct.pack(f'<{n}d', *(float(v) for v in values))
    return bytes(out)


def read_float_array(data):
    """(values as a list, label of the first dimension or '') of a Float64MultiArray."""
    m = decode(data, FLOAT64_ARRAY)
    label = m.layout.dim[0].label if len(m.layout.dim) else ''
    return [float(v) for v in m.data], label
