"""
Read rosbag2 bags (MCAP or SQLite3 directories, metadata v4-v9, or a bare .mcap file).

Everything that can go wrong with a bag file ends in `BagError` (a ValueError) with a message
naming the bag and what is wrong with it: missing, not a bag, truncated, corrupt. Topic names
are matched with or without their leading slash (some recorders drop it).
"""
from pathlib import Path
import struct

from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from . import mcapscan
from ..pose_cdr import decode_pose_stamped


class BagError(ValueError):
    """The bag cannot be used; the message names the bag (and the topic) and the reason."""


def _bag_path(path):
    path = Path(path)
    if not path.exists():
        raise BagError(f'bag {path} does not exist')
    if path.is_dir():
        if not (path / 'metadata.yaml').exists():
            mcaps = sorted(path.glob('*.mcap'))
            if len(mcaps) == 1:
                # a recorder that died before writing metadata.yaml: read the file itself
                return mcaps[0]
            raise BagError(f'bag {path} is not a rosbag2 directory: it has no metadata.yaml')
        return path
    if path.suffix not in ('.mcap', '.db3'):
        raise BagError(f'bag {path} is neither a rosbag2 directory nor a .mcap file')
    return path


def _metadata(path):
    """Storage id and file paths of a rosbag2 directory, from metadata.yaml (v1-v9)."""
    import yaml
    meta = path / 'metadata.yaml'
    try:
        doc = yaml.load(meta.read_text(encoding='utf-8'), Loader=getattr(
            yaml, 'CSafeLoader', yaml.SafeLoader))
        info = doc['rosbag2_bagfile_information']
        version = int(info['version'])
        storage = str(info['storage_identifier'])
        files = [path / Path(f).name for f in info['relative_file_paths']]
    except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise BagError(f'bag {path}: metadata.yaml is not valid rosbag2 metadata '
                       f'({_short(exc)})') from None
    if not 1 <= version <= 9:
        raise BagError(f'bag {path}: metadata version {version} is not supported (1-9)')
    missing = [str(f.name) for f in files if not f.exists()]
    if missing:
        raise BagError(f"bag {path}: storage file(s) {', '.join(missing)} listed in "
                       'metadata.yaml are missing')
    if info.get('compression_mode') not in (None, '', 'none', 'NONE'):
        storage = 'compressed'
    return storage, files


class Bag:
    """
    An open bag: `topics` {name: (type, count)}, `messages(topics)` in log-time order.

    MCAP storage is read in one pass by mcapscan (fast); SQLite3, compressed bags and MCAP
    features mcapscan does not handle go through rosbags. Use as a context manager; errors
    while opening or reading raise BagError.
    """

    def __init__(self, path):
        self.path = Path(path)
        target = _bag_path(path)
        self._reader = None
        self._scanned = None
        files = [target] if target.suffix == '.mcap' else None
        if target.is_dir():
            storage, found = _metadata(target)
            files = found if storage == 'mcap' else None
        if files is not None:
            try:
                self._scan(files)
            except mcapscan.Unsupported:
                self._scanned = None
            except mcapscan.McapError as exc:
                raise BagError(f'bag {self.path} is truncated or corrupt: {exc}') from None
            except OSError as exc:
                raise BagError(f'bag {self.path} cannot be read: {exc.strerror}') from None
        if self._scanned is None:
            self._open_rosbags(target)

    def _scan(self, files):
        topics, msgs = {}, []
        for f in files:
            channels, found = mcapscan.scan(f)
            names = {cid: t for cid, (t, _ty) in channels.items()}
            for cid, (topic, msgtype) in channels.items():
                old = topics.get(topic, (msgtype, 0))
                topics[topic] = (old[0], old[1])
            for ns, cid, data in found:
                topic = names[cid]
                msgs.append((ns, topic, data))
                ty, n = topics[topic]
                topics[topic] = (ty, n + 1)
        self.topics = topics
        self._scanned = msgs

    def _open_rosbags(self, target):
        self._reader = Reader(target)
        try:
            self._reader.open()
        except (ReaderError, OSError, KeyError, ValueError, TypeError, struct.error) as exc:
            raise BagError(f'bag {self.path} cannot be read (missing, truncated or corrupt): '
                           f'{_short(exc)}') from None
        self.topics = {}
        for c in self._reader.connections:
            old = self.topics.get(c.topic, (c.msgtype, 0))
            self.topics[c.topic] = (c.msgtype, old[1] + c.msgcount)

    def close(self):
        if self._reader is not None:
            self._reader.close()
            self._reader = None
        self._scanned = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def find(self, topic):
        """Return the bag's name for `topic` (exact, else without leading slash) or None."""
        if topic in self.topics:
            return topic
        want = topic.lstrip('/')
        matches = [t for t in self.topics if t.lstrip('/') == want]
        return matches[0] if matches else None

    def of_type(self, msgtype):
        """Sorted topic names of the bag with this message type."""
        return sorted(t for t, (ty, _n) in self.topics.items() if ty == msgtype)

    def messages(self, topics):
        """
        Yield (topic, log time [ns], CDR bytes) of the given bag topic names, in log order.

        Messages with equal log times keep their order in the file. Raises BagError when the
        storage turns out truncated or corrupt while reading.
        """
        wanted = set(topics)
        if self._scanned is not None:
            picked = [m for m in self._scanned if m[1] in wanted]
            picked.sort(key=lambda m: m[0])
            for ns, topic, data in picked:
                yield topic, ns, data
            return
        conns = [c for c in self._reader.connections if c.topic in wanted]
        if not conns:
            return
        try:
            for conn, stamp, data in self._reader.messages(connections=conns):
                yield conn.topic, stamp, data
        except (ReaderError, OSError, KeyError, ValueError, TypeError, struct.error) as exc:
            raise BagError(f'bag {self.path} is truncated or corrupt: {_short(exc)}') from None


def _short(exc):
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]


# --- PoseStamped decoding ---------------------------------------------------------------------

def read_pose_fast(data):
    """
    Decode a PoseStamped's CDR bytes: (stamp [ns], frame_id, (x, y, z), (qx, qy, qz, qw)).

    The package's one decoder (friwalk_socnav.pose_cdr), the planner node's too; raises
    PoseDecodeError (a ValueError) for bytes that are not a PoseStamped.
    """
    return decode_pose_stamped(data)
