"""
Hostile bags for the replay tests, written without the package's own writer.

The MCAP files come from Foxglove's `mcap` writer (chunk, summary and optionally data-section
CRCs as a C++ rosbag2 recorder writes them), the CDR payloads from the rosbags Jazzy
typestore and metadata.yaml from a plain dict, so a bug in friwalk_socnav.bagio cannot hide
itself by being on both sides of a test. Stamps in nanoseconds, positions in metres.
"""
from pathlib import Path

from mcap.writer import CompressionType, Writer
from rosbags.typesys import get_typestore, Stores
import yaml

STORE = get_typestore(Stores.ROS2_JAZZY)
POSE = 'geometry_msgs/msg/PoseStamped'
ROBOT = '/vrpn_mocap/friwalk/pose'
HUMAN = '/vrpn_mocap/human_1/pose'
GOAL = '/goal_pose'
T0_NS = 1_767_225_600_000_000_000     # 2026-01-01T00:00:00Z
QOS = ('- history: keep_last\n  depth: 5\n  reliability: best_effort\n  durability: volatile\n'
       '  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n'
       '    sec: 9223372036\n    nsec: 854775807\n  liveliness: automatic\n'
       '  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n'
       '  avoid_ros_namespace_conventions: false\n')


def pose_cdr(stamp_ns, x, y, frame='world'):
    """CDR bytes of a PoseStamped at (x, y, 0) [m], yaw 0, from the rosbags typestore."""
    t = STORE.types
    header = t['std_msgs/msg/Header'](
        t['builtin_interfaces/msg/Time'](stamp_ns // 10**9, stamp_ns % 10**9), frame)
    pose = t['geometry_msgs/msg/Pose'](t['geometry_msgs/msg/Point'](float(x), float(y), 0.0),
                                       t['geometry_msgs/msg/Quaternion'](0.0, 0.0, 0.0, 1.0))
    return bytes(STORE.serialize_cdr(t[POSE](header, pose), POSE))


def head_on(seconds=2.0, rate_hz=50.0):
    """
    Messages [(topic, log ns, cdr)] of a short head-on run: goal once, robot and one human.

    The robot walks +x at 0.5 m/s from (-2, 0), the human -x at 0.5 m/s from (2, 0.2); the
    goal is (2, 0).
    """
    msgs = [(GOAL, T0_NS, pose_cdr(T0_NS, 2.0, 0.0))]
    n = int(seconds * rate_hz)
    for k in range(n):
        t = k / rate_hz
        ns = T0_NS + 1_000_000 + int(round(t * 1e9))
        msgs.append((ROBOT, ns, pose_cdr(ns, -2.0 + 0.5 * t, 0.0)))
        msgs.append((HUMAN, ns, pose_cdr(ns, 2.0 - 0.5 * t, 0.2)))
    return msgs


def write_mcap(path, msgs, topics=(GOAL, ROBOT, HUMAN), compression=CompressionType.ZSTD,
               chunk_size=4096, data_crcs=True):
    """Write msgs as a ros2-profile MCAP file with Foxglove's writer (CRCs on); return path."""
    path = Path(path)
    with open(path, 'wb') as fh:
        writer = Writer(fh, chunk_size=chunk_size, compression=compression,
                        enable_crcs=True, enable_data_crcs=data_crcs)
        writer.start(profile='ros2', library='test_replay_support')
        schema = writer.register_schema(POSE, 'ros2msg', b'std_msgs/Header header\n'
                                        b'geometry_msgs/Pose pose\n')
        channels = {topic: writer.register_channel(topic, 'cdr', schema,
                                                   {'offered_qos_profiles': QOS})
                    for topic in topics}
        for topic, ns, data in msgs:
            writer.add_message(channels[topic], log_time=ns, data=data, publish_time=ns)
        writer.finish()
    return path


def metadata(name, msgs, topics=(GOAL, ROBOT, HUMAN), storage='mcap', version=9,
             files=None, compression_mode='', compression_format=''):
    """Return the rosbag2 metadata.yaml dict of a one-file bag holding msgs (true counts)."""
    counts = {t: sum(1 for m in msgs if m[0] == t) for t in topics}
    stamps = [ns for _t, ns, _d in msgs] or [0]
    files = files if files is not None else [f'{name}.mcap']
    return {'rosbag2_bagfile_information': {
        'version': version,
        'storage_identifier': storage,
        'duration': {'nanoseconds': max(stamps) - min(stamps)},
        'starting_time': {'nanoseconds_since_epoch': min(stamps)},
        'message_count': len(msgs),
        'topics_with_message_count': [
            {'topic_metadata': {'name': t, 'type': POSE, 'serialization_format': 'cdr',
                                'offered_qos_profiles': yaml.safe_load(QOS),
                                'type_description_hash': ''},
             'message_count': counts[t]} for t in topics],
        'compression_format': compression_format,
        'compression_mode': compression_mode,
        'relative_file_paths': files,
        'files': [],
        'custom_data': {},
        'ros_distro': 'jazzy',
    }}


def write_bag(path, msgs=None, topics=(GOAL, ROBOT, HUMAN), **mcap_options):
    """Write a rosbag2 directory <path>/{metadata.yaml, <name>.mcap}; return the path."""
    path = Path(path)
    msgs = head_on() if msgs is None else msgs
    path.mkdir(parents=True)
    write_mcap(path / f'{path.name}.mcap', msgs, topics, **mcap_options)
    write_metadata(path, metadata(path.name, msgs, topics))
    return path


def write_metadata(path, doc):
    """Write doc (a dict, or raw text) as <path>/metadata.yaml."""
    text = doc if isinstance(doc, str) else yaml.safe_dump(doc, sort_keys=False)
    (Path(path) / 'metadata.yaml').write_text(text, encoding='utf-8')
