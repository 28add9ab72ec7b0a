"""
Read rosbag2 bags (MCAP or SQLite3 directories, metadata v4-v9, or a bare .mcap file).

Everything that can go wrong with a bag file ends in `BagError` (a ValueError) with a message
naming the bag and what is wrong with it: missing, not a bag, truncated, corrupt, a CRC that
fails, metadata.yaml that is malformed or whose message counts are not those of the storage
(bagio.validate). Topic names are matched with or without their leading slash (some
recorders drop it).
"""
import os
from pathlib import Path
import stat
import struct

from rosbags.rosbag2 import Reader

from . import mcapscan, validate
from ..pose_cdr import decode_pose_stamped


class BagError(ValueError):
    """The bag cannot be used; the message names the bag (and the topic) and the reason."""


_KINDS = ((stat.S_ISFIFO, 'a FIFO (named pipe)'), (stat.S_ISCHR, 'a character device'),
          (stat.S_ISBLK, 'a block device'), (stat.S_ISSOCK, 'a socket'),
          (stat.S_ISDIR, 'a directory'))


def require_regular(path, what='bag'):
    """
    Raise BagError unless `path` (symlinks followed) is a regular file; never opens it.

    A FIFO would block the reader forever, a device (/dev/zero) never ends, a socket cannot
    be read: every file of a bag is checked here before anything opens it.
    """
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise BagError(f'{what} {path} cannot be read: {exc.strerror}') from None
    if stat.S_ISREG(mode):
        return
    kind = next((name for test, name in _KINDS if test(mode)), 'not a regular file')
    link = f' (a symlink to {os.path.realpath(path)})' if os.path.islink(path) else ''
    raise BagError(f'{what} {path} is {kind}{link}, not a regular file: replay reads only '
                   'regular files')


def _bag_path(path):
    path = Path(path)
    if not path.exists():
        raise BagError(f'bag {path} does not exist')
    if path.is_dir():
        if not (path / 'metadata.yaml').exists():
            mcaps = sorted(path.glob('*.mcap'))
            if len(mcaps) == 1:
                # a recorder that died before writing metadata.yaml: read the file itself
                require_regular(mcaps[0], f'bag {path}: storage file')
                return mcaps[0]
            raise BagError(f'bag {path} is not a rosbag2 directory: it has no metadata.yaml')
        require_regular(path / 'metadata.yaml', f'bag {path}:')
        return path
    if path.suffix not in ('.mcap', '.db3'):
        raise BagError(f'bag {path} is neither a rosbag2 directory nor a .mcap file')
    require_regular(path)
    return path


def _decompressed(path):
    """
    Bytes of a zstd-compressed storage file (rosbag2 compression_mode 'file'), checked whole.

    Raises mcapscan.McapError when the zstd stream is corrupt or ends early (a truncated
    file), mcapscan.Unsupported without the zstandard module.
    """
    try:
        import zstandard   # installed with mcap; without it, rosbags reads the bag
    except ImportError:
        raise mcapscan.Unsupported('zstd files without the zstandard module') from None
    data = Path(path).read_bytes()
    parts = []
    try:
        while True:
            frame = zstandard.ZstdDecompressor().decompressobj()
            parts.append(frame.decompress(data))
            if not frame.eof:
                raise mcapscan.McapError(f'{Path(path).name} is a truncated zstd stream '
                                         '(it ends inside a frame)')
            data = frame.unused_data
            if not data:
                return b''.join(parts)
    except zstandard.ZstdError as exc:
        raise mcapscan.McapError(f'{Path(path).name} is not a valid zstd stream '
                                 f'({_short(exc)})') from None


_SQLITE_MAGIC = b'SQLite format 3\x00'


def _sqlite_size_problem(path):
    """
    Return why a SQLite3 file is cut short, from its header, or None when its size is whole.

    Header (sqlite.org/fileformat.html): page size u16 big-endian at 16 (1 means 65536), file
    change counter at 24, size in pages at 28, valid when the counter at 92 equals the one at
    24. SQLite reads a truncated file without complaint when the cut falls in its last page.
    """
    with open(path, 'rb') as fh:
        head = fh.read(100)
        size = fh.seek(0, 2)
    if len(head) < 100 or not head.startswith(_SQLITE_MAGIC):
        return None          # not SQLite at all: rosbags says so
    page = struct.unpack_from('>H', head, 16)[0]
    page = 65536 if page == 1 else page
    counter, pages = struct.unpack_from('>II', head, 24)
    valid = struct.unpack_from('>I', head, 92)[0] == counter
    if page < 512 or size % page:
        return f'{Path(path).name} is {size} bytes, not a whole number of {page}-byte pages'
    if valid and pages * page > size:
        return (f'{Path(path).name} is {size} bytes, its header says {pages} pages of '
                f'{page} bytes')
    return None


class Bag:
    """
    An open bag: `topics` {name: (type, count)}, `messages(topics)` in log-time order.

    MCAP storage, also zstd-compressed as a file, is read in one pass by mcapscan (fast, CRCs
    checked); SQLite3, message-compressed bags and MCAP that mcapscan cannot handle here
    (no zstandard / lz4 module, non-CDR encodings) go through rosbags. Message counts are
    checked against metadata.yaml on both paths. Use as a context manager; errors while
    opening or reading raise BagError.
    """

    def __init__(self, path):
        self.path = Path(path)
        target = _bag_path(path)
        self._reader = None
        self._scanned = None
        self._declared = None
        self._files = [target]
        files, packed = ([target], False) if target.suffix == '.mcap' else (None, False)
        if target.is_dir():
            try:
                meta = validate.read_metadata(target)
            except validate.MetadataError as exc:
                raise BagError(str(exc)) from None
            self._declared = meta.topics
            self._files = list(meta.files)
            for f in self._files:
                if Path(f).exists():      # a missing one: the metadata check names it
                    require_regular(f, f'bag {self.path}: storage file')
            if meta.storage == 'mcap' and meta.compression_mode in ('', 'file'):
                files, packed = meta.files, meta.compression_mode == 'file'
        if files is not None:
            try:
                self._scan(files, packed)
            except mcapscan.Unsupported:
                self._scanned = None
            except mcapscan.McapError as exc:
                raise BagError(f'bag {self.path} is truncated or corrupt: {exc}') from None
            except OSError as exc:
                raise BagError(f'bag {self.path} cannot be read: {exc.strerror}') from None
            except validate.MetadataError as exc:
                raise BagError(str(exc)) from None
        if self._scanned is None:
            self._open_rosbags(target)

    def _scan(self, files, packed):
        topics, msgs = {}, []
        for f in files:
            channels, found = (mcapscan.scan_buffer(_decompressed(f)) if packed
                               else mcapscan.scan(f))
            names = {cid: t for cid, (t, _ty) in channels.items()}
            for cid, (topic, msgtype) in channels.items():
                old = topics.get(topic, (msgtype, 0))
                topics[topic] = (old[0], old[1])
            for ns, cid, data in found:
                topic = names[cid]
                msgs.append((ns, topic, data))
                ty, n = topics[topic]
                topics[topic] = (ty, n + 1)
        if self._declared is not None:
            counts = {t: n for t, (_ty, n) in topics.items()}
            counts.update({t: counts.get(t, 0) for t in self._declared})
            validate.check_counts(self.path, self._declared, counts)
        self.topics = topics
        self._scanned = msgs

    def _open_rosbags(self, target):
        for f in (f for f in self._files if f.suffix == '.db3'):
            try:
                problem = _sqlite_size_problem(f)
            except OSError as exc:
                raise BagError(f'bag {self.path} cannot be read: {exc.strerror}') from None
            if problem:
                raise BagError(f'bag {self.path} is truncated or corrupt: {problem}')
        self._reader = Reader(target)
        try:
            self._reader.open()
        except Exception as exc:  # noqa: B902 - rosbags parses untrusted files: any failure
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
        found = {c.topic: 0 for c in conns}
        try:
            for conn, stamp, data in self._reader.messages(connections=conns):
                if type(stamp) is not int:
                    # SQLite keeps any type in any column: a damaged row's time can be NULL,
                    # a real, text or a blob, and rosbags passes it on as it is
                    raise BagError(f'bag {self.path} is corrupt: a message on {conn.topic} has '
                                   f'no integer log time ({type(stamp).__name__})')
                found[conn.topic] += 1
                yield conn.topic, stamp, data
        except BagError:
            raise
        except Exception as exc:  # noqa: B902 - rosbags parses untrusted files: any failure
            raise BagError(f'bag {self.path} is truncated or corrupt: {_short(exc)}') from None
        if self._declared is not None:
            try:
                validate.check_counts(self.path, self._declared, found)
            except validate.MetadataError as exc:
                raise BagError(str(exc)) from None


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
