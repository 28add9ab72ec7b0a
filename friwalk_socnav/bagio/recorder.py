"""
Write rosbag2 bags as `ros2 bag record` does: MCAP storage, metadata v9, offered QoS.

`BagRecorder` takes already serialised messages (rclpy's ``serialize_message`` output or
messages.encode), so the simulator node can record without knowing rosbags, and replay and the
sample generator use the same writer. The bag is written into a hidden sibling directory and
moved to its final name on `close()`: a run that dies half-way leaves no bag that looks
complete (the partial one stays in ``.<name>.partial/`` for inspection). The metadata says
`ros_distro: jazzy` (rosbags would write its own name): the types and QoS are Jazzy's.
"""
import atexit
import os
from pathlib import Path
import re
import shutil
import struct
import threading
import zlib

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

from . import messages

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
_MESSAGE = struct.Struct('<BQHIQQ')   # MCAP message record: opcode, length, channel, seq, times
_CLOCK = struct.Struct('<iI')         # rosgraph_msgs/Clock after the CDR header (little end.)
_U32 = struct.Struct('<I')
_CHUNK_CRC_AT = 9 + 3 * 8              # offset of a chunk record's CRC field from its start
ROS_DISTRO = 'jazzy'
"""The `ros_distro` of every bag written here (the Jazzy typestore, Jazzy's QoS keys)."""


def as_jazzy(metadata):
    """Return rosbag2 metadata YAML text with rosbags' `ros_distro: rosbags` made ROS_DISTRO."""
    return re.sub(r'^(\s*ros_distro:) rosbags$', rf'\1 {ROS_DISTRO}', metadata, flags=re.M)


class _FastMcapWriter(McapWriter):
    """
    rosbags' MCAP storage with a faster `write` and chunk CRCs.

    The record written is byte for byte the one of McapWriter.write (sequence 0, publish
    time = log time, one struct.pack per message record); chunking, indexes and the summary
    are rosbags' own (tested by reading the bags back with rosbags, mcapscan and mcap's
    reader with CRC validation), plus the chunk CRCs rosbags leaves at 0.
    """

    def close(self, version, metadata):
        """Finish the file; its rosbag2 metadata record says ROS_DISTRO."""
        super().close(version, as_jazzy(metadata))

    def close_chunk(self):
        """
        Close the pending chunk as rosbags does, then store the CRC-32 of its records.

        rosbags writes 0 ("no CRC"); with the CRC, readers (mcapscan, mcap's validate_crcs)
        detect a damaged chunk instead of replaying damaged poses. The field sits after the
        record header (opcode u8, length u64) and three u64s (start, end, uncompressed size).
        """
        records = self.chunk.bio.getvalue()
        start = self.bio.tell()
        super().close_chunk()
        end = self.bio.tell()
        self.bio.seek(start + _CHUNK_CRC_AT)
        self.bio.write(_U32.pack(zlib.crc32(records)))
        self.bio.seek(end)

    def write(self, connection, timestamp, data):
        chunk = self.chunk
        if timestamp < self.message_start_time:
            self.message_start_time = timestamp
        if timestamp > self.message_end_time:
            self.message_end_time = timestamp
        if timestamp < chunk.message_start_time:
            chunk.message_start_time = timestamp
        if timestamp > chunk.message_end_time:
            chunk.message_end_time = timestamp
        self.channel_stats[connection.id] += 1
        bio = chunk.bio
        chunk.msgs[connection.id].append((timestamp, bio.tell()))
        bio.write(_MESSAGE.pack(0x05, 22 + len(data), connection.id, 0, timestamp, timestamp))
        bio.write(data)
        if bio.tell() > 2**20:
            self.close_chunk()


class _Sqlite3Writer(Sqlite3Writer):
    """rosbags' sqlite3 storage whose schema table and metadata say ROS_DISTRO."""

    def close(self, version, metadata):
        """Finish the database with ROS_DISTRO in its schema row and metadata."""
        self.cursor.execute('UPDATE schema SET ros_distro = ?', (ROS_DISTRO,))
        super().close(version, as_jazzy(metadata))


class _Writer(Writer):
    """rosbags Writer with the fast MCAP storage and a dict lookup of connections."""

    STORAGE_PLUGINS = dict(Writer.STORAGE_PLUGINS)
    STORAGE_PLUGINS[StoragePlugin.MCAP] = _FastMcapWriter
    STORAGE_PLUGINS[StoragePlugin.SQLITE3] = _Sqlite3Writer

    def write(self, connection, timestamp, data):
        if self.compression_mode.name == 'MESSAGE':
            super().write(connection, timestamp, data)
            return
        if self.storage is None:
            raise WriterError('Bag was not opened.')
        self.storage.write(connection, timestamp, data)
        self.counts[connection.id] += 1
        if timestamp < self.min_timestamp:
            self.min_timestamp = timestamp
        if timestamp > self.max_timestamp:
            self.max_timestamp = timestamp


class RecorderError(RuntimeError):
    """The bag cannot be written; the message names the bag and the topic."""


class BagRecorder:
    """
    A rosbag2 bag being written: `write(topic, type_name, data, stamp_ns, qos)`, `close()`.

    path: the bag directory to create (must not exist); storage 'mcap' (Jazzy's default) or
    'sqlite3'; version 8 or 9 (Jazzy writes 9); custom_data: extra str -> str metadata;
    compress: zstd chunk compression of the MCAP file (storage compression, as
    ``ros2 bag record --storage-preset-profile zstd_fast`` does).
    """

    def __init__(self, path, storage='mcap', version=9, custom_data=None, compress=False):
        self.path = Path(path)
        if self.path.exists():
            raise RecorderError(f'bag {self.path} exists already; not overwriting it')
        if storage not in STORAGES:
            raise RecorderError(f'bag storage {storage!r} is not one of {sorted(STORAGES)}')
        self._partial = self.path.parent / f'.{self.path.name}.partial'
        if self._partial.exists():
            shutil.rmtree(self._partial)
        # written as .<name>.partial/<name>/ so the storage file is already <name>.mcap
        self._writer = _Writer(self._partial / self.path.name, version=version,
                               storage_plugin=STORAGES[storage])
        if compress and storage == 'mcap':
            from rosbags.rosbag2 import CompressionFormat, CompressionMode
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        data = {'recorder': 'friwalk_socnav'}
        data.update(custom_data or {})
        for key, value in data.items():
            self._writer.set_custom_data(str(key), str(value))
        self._writer.open()
        self._connections = {}
        self.counts = {}
        self.closed = False

    def add_topic(self, topic, type_name, qos=None):
        """
        Register a topic (done on first `write` too); qos: offered QoS (see messages.to_qos).

        Raises RecorderError when the type is unknown to the Jazzy typestore or the topic was
        registered with another type.
        """
        type_name = messages.normalize_type(type_name)
        known = self._connections.get(topic)
        if known is not None:
            if known.msgtype != type_name:
                raise RecorderError(f"topic '{topic}' is recorded as {known.msgtype}, "
                                    f'not {type_name}')
            return known
        if type_name not in messages.TYPESTORE.types:
            raise RecorderError(f"topic '{topic}': message type {type_name} is not a ROS 2 "
                                'Jazzy type known to the bag writer')
        try:
            conn = self._writer.add_connection(topic, type_name, typestore=messages.TYPESTORE,
                                               offered_qos_profiles=[messages.to_qos(qos)])
        except (WriterError, ValueError) as exc:
            raise RecorderError(f"bag {self.path}, topic '{topic}': {exc}") from None
        self._connections[topic] = conn
        self.counts[topic] = 0
        return conn

    def write(self, topic, type_name, data, stamp_ns, qos=None):
        """Append one serialised message received at `stamp_ns` [ns] (the bag's log time)."""
        if self.closed:
            raise RecorderError(f'bag {self.path} is closed')
        conn = self._connections.get(topic) or self.add_topic(topic, type_name, qos)
        self._writer.write(conn, int(stamp_ns), bytes(data))
        self.counts[topic] += 1

    def close(self):
        """Finish the file and metadata.yaml, then give the bag its final name."""
        if self.closed:
            return
        self.closed = True
        self._writer.close()
        meta = self._partial / self.path.name / 'metadata.yaml'
        meta.write_text(as_jazzy(meta.read_text(encoding='utf-8')), encoding='utf-8')
        os.replace(self._partial / self.path.name, self.path)
        self._partial.rmdir()

    def abort(self):
        """Stop writing and remove the partial bag."""
        if not self.closed:
            self.closed = True
            self._writer.abort()
        shutil.rmtree(self._partial, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort()
        return False


def ros_type_name(msg_type):
    """'geometry_msgs/msg/PoseStamped' of an rclpy message class (from its module path)."""
    package = msg_type.__module__.split('.')[0]
    return f'{package}/msg/{msg_type.__name__}'


class NodeRecorder:
    """
    Record, as `ros2 bag record` would, every topic a running node publishes or subscribes.

    Duck-typed on the rclpy Node API (publishers, subscriptions, create_subscription with
    raw=True, get_publishers_info_by_topic, get_clock), so this module imports no rclpy: the
    node passes itself. Each topic gets a raw subscription (CDR bytes, nothing decoded);
    its log time is the latest /clock time when the node publishes or hears /clock (as
    ``ros2 bag record --use-sim-time``), else the node clock at arrival; its offered QoS
    is the first publisher's, as discovered when the first message arrives. Each recording
    subscription copies the reliability and durability of the node's own endpoint on that
    topic (a reliable publisher is recorded reliably, a latched goal is still received when
    published before discovery), with a queue of at least 100.
    """

    SKIP = ('/rosout', '/parameter_events')

    def __init__(self, node, path, custom_data=None, linger=0.3, extra=()):
        self.node = node
        self.linger = linger         # s of node clock to keep recording after close()
        self._linger_timer = None
        # executors may run timers on their own thread (rclpy's EventsExecutor): writes and
        # the finish are serialised so the bag is closed exactly once, with nothing after
        self._lock = threading.Lock()
        data = {'node': node.get_name()}
        data.update(custom_data or {})
        self.bag = BagRecorder(path, custom_data=data)
        # a process that exits before the linger timer fires still gets a complete bag
        atexit.register(self._finish_at_exit)
        self.path = self.bag.path
        self._subs = []
        self._types = {}
        self._failed = False
        self._sim_ns = None          # latest /clock time [ns], when there is a /clock
        endpoints = [(p.topic_name, p.msg_type, p.qos_profile) for p in node.publishers]
        endpoints += [(s.topic_name, s.msg_type, s.qos_profile) for s in node.subscriptions]
        endpoints += list(extra)     # (topic, message class, QoS) the node does not use itself
        for topic, msg_type, qos in endpoints:
            if topic in self.SKIP or topic in self._types:
                continue
            self._types[topic] = ros_type_name(msg_type)
            if topic == '/clock':
                self._sim_ns = 0     # simulated time starts at 0, before the first /clock
            sub = node.create_subscription(msg_type, topic, self._callback(topic),
                                           self._listen_qos(qos), raw=True)
            self._subs.append(sub)

    @staticmethod
    def _listen_qos(qos):
        """Copy the endpoint's reliability and durability (so compatible); deep queue."""
        return type(qos)(history=qos.history, depth=max(int(qos.depth), 100),
                         reliability=qos.reliability, durability=qos.durability)

    def _offered(self, topic):
        try:
            infos = self.node.get_publishers_info_by_topic(topic)
        except Exception:  # noqa: B902 - graph queries can fail during shutdown
            infos = []
        return infos[0].qos_profile if infos else None

    def _callback(self, topic):
        def on_message(data):
            with self._lock:
                self._record(topic, data)
        return on_message

    def _record(self, topic, data):
        if self.bag.closed:
            return
        try:
            if topic not in self.bag.counts:
                self.bag.add_topic(topic, self._types[topic], self._offered(topic))
            if topic == '/clock':
                sec, nsec = _CLOCK.unpack_from(data, 4)
                self._sim_ns = sec * 1_000_000_000 + nsec
            stamp = self._sim_ns if self._sim_ns is not None else \
                self.node.get_clock().now().nanoseconds
            self.bag.write(topic, self._types[topic], data, stamp)
        except (RecorderError, ValueError, OSError, struct.error) as exc:
            if not self._failed:
                self._failed = True
                self.node.get_logger().error(f'bag {self.path}: {exc}')

    def close(self):
        """
        Finish the bag (metadata.yaml, final name), after `linger` seconds of the node clock.

        The first call comes from inside the node's own callback (the simulator's last step):
        messages it just published are still on their way to the recording subscriptions,
        so recording goes on for `linger` seconds (a one-shot node timer; the node's process
        spins 0.5 s after the run). A second call or linger = 0 finishes at once; a process
        that exits first finishes the bag at exit.
        """
        with self._lock:
            if self.bag.closed:
                return
            if self.linger > 0 and self._linger_timer is None:
                self._linger_timer = self.node.create_timer(self.linger, self._finish)
                return
            self._finish_locked()

    def _finish_at_exit(self):
        try:
            self._finish()
        except (OSError, RecorderError, WriterError):
            pass     # the bag's folder is gone (a test's temporary directory): nothing to save

    def _finish(self):
        with self._lock:
            self._finish_locked()

    def _finish_locked(self):
        if self.bag.closed:
            return
        if self._linger_timer is not None:
            try:
                self.node.destroy_timer(self._linger_timer)
            except Exception:  # noqa: B902 - the node may already be shutting down
                pass
        for sub in self._subs:
            try:
                self.node.destroy_subscription(sub)
            except Exception:  # noqa: B902 - the node may already be shutting down
                pass
        self._subs = []
        if not self.bag.closed:
            self.bag.close()


def open_recorder(node, path, extra=()):
    """
    Record the node's topics into a new bag at `path` (the simulator's `bag_path`).

    extra: further (topic, message class, QoS profile) to record, e.g. the planner's
    /steering_angle, /planner/rotation_sense, /planner/attended, /planner/k_rep, which the
    simulator does not subscribe to itself.
    """
    return NodeRecorder(node, path, extra=extra)
