"""
The one decoder of geometry_msgs/PoseStamped CDR bytes: live (raw subscriptions) and bags.

ROS-free and total: any input gives a decoded pose or a `PoseDecodeError` (a ValueError),
never another exception, so a hostile or truncated message is counted and dropped by the
caller instead of killing it.

Layout (plain CDR, XCDR1, as Fast DDS and rosbag2 write it): 4-byte encapsulation header
(byte 0 = 0, byte 1 = 1 little-endian or 0 big-endian, 2 option bytes), int32 sec,
uint32 nanosec, uint32 length of frame_id including its NUL, the UTF-8 characters and the NUL,
padding to 8 bytes (counted after the header), then 7 float64: position x y z [m],
orientation x y z w.
"""
import struct

_HEAD = {True: struct.Struct('<iII'), False: struct.Struct('>iII')}
_SEVEN = {True: struct.Struct('<7d'), False: struct.Struct('>7d')}
_MAX_FRAME = 4096
"""Longest frame_id accepted [bytes]: anything longer is not a mocap frame name."""


class PoseDecodeError(ValueError):
    """The bytes are not a CDR PoseStamped; the message says what is wrong."""


def decode_pose_stamped(data):
    """
    Decode CDR bytes of a PoseStamped.

    Returns (stamp [ns, int], frame_id, (x, y, z) [m], (qx, qy, qz, qw)); the values are not
    validated (NaN, zero quaternions and odd stamps are the pose rules' business). Raises
    PoseDecodeError for anything that is not laid out as a PoseStamped.
    """
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise PoseDecodeError(f'not bytes but {type(data).__name__}')
    if isinstance(data, memoryview) and (data.ndim != 1 or data.itemsize != 1):
        raise PoseDecodeError('not a flat byte buffer')
    size = len(data)
    if size < 16:
        raise PoseDecodeError(f'{size} bytes: too short for a PoseStamped')
    if data[0] != 0 or data[1] not in (0, 1):
        raise PoseDecodeError(f'encapsulation {data[0]:02x} {data[1]:02x} is not plain CDR')
    little = data[1] == 1
    sec, nsec, n = _HEAD[little].unpack_from(data, 4)
    if n > _MAX_FRAME:
        raise PoseDecodeError(f'frame_id length {n} is out of range')
    end = 16 + n
    off = 4 + ((end - 4 + 7) & ~7)
    if off + 56 != size:
        raise PoseDecodeError(f'{size} bytes: a PoseStamped with a {n}-byte frame_id has '
                              f'{off + 56}')
    if n:
        if data[end - 1] != 0:
            raise PoseDecodeError('frame_id is not NUL-terminated')
        try:
            frame = bytes(data[16:end - 1]).decode('utf-8')
        except UnicodeDecodeError:
            raise PoseDecodeError('frame_id is not UTF-8') from None
    else:
        frame = ''
    v = _SEVEN[little].unpack_from(data, off)
    return sec * 1_000_000_000 + nsec, frame, v[0:3], v[3:7]


def encode_pose_stamped(stamp_ns, frame, position, quaternion):
    """
    Encode a PoseStamped as little-endian plain CDR bytes: the inverse of decode_pose_stamped.

    stamp_ns: header stamp [ns, int >= 0]; frame: frame_id; position (x, y, z) [m];
    quaternion (qx, qy, qz, qw). For feeders that publish raw bytes (rclpy's
    `publish(bytes)`), so no Python message object is built per pose.
    """
    name = frame.encode('utf-8') + b'\0'
    n = len(name)
    end = 16 + n
    pad = ((end - 4 + 7) & ~7) + 4 - end
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return (b'\x00\x01\x00\x00' + _HEAD[True].pack(sec, nsec, n) + name + b'\0' * pad
            + _SEVEN[True].pack(*position, *quaternion))
