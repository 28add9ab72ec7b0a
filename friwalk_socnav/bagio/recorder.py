"""
Write rosbag2 bags as `ros2 bag record` does: MCAP storage, metadata v9, offered QoS.

`BagRecorder` takes already serialised messages (rclpy's ``serialize_message`` output or
messages.encode), so the simulator node can record without knowing rosbags, and replay and the
sample generator use the same writer. The bag is written into a hidden sibling directory and
moved to its final name on `close()`: a run that dies half-way leaves no bag that looks
complete (the partial one stays in ``.<name>.partial/`` for inspection).
"""
import os
from pathlib import Path
import shutil

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError

from . import messages

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}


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
        self._writer = Writer(self._partial / self.path.name, version=version,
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
