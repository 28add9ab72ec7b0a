"""
Fast sequential reader of MCAP files (the format of Jazzy's default rosbag2 storage).

rosbags reads MCAP message by message through generators and parses QoS YAML with
ruamel; for replay, which needs every message of a few topics, one pass over the file's
records with `struct` is several times faster. Layout (MCAP spec): 8-byte magic, records of
(opcode u8, length u64, content), chunks (0x06) holding schema/channel/message records,
optionally zstd- or lz4-compressed; magic again at the end.

`scan(path)` returns (channels {id: (topic, schema name)}, messages [(log ns, channel id,
data)]) in file order; `McapError` for a truncated or corrupt file, `Unsupported` for valid
MCAP this reader does not handle (the caller then falls back to rosbags).
"""
import struct

MAGIC = b'\x89MCAP0\r\n'
_U16 = struct.Struct('<H')
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_REC = struct.Struct('<BQ')
_MSG = struct.Struct('<HIQQ')
_CHUNK = struct.Struct('<QQQI')


class McapError(ValueError):
    """The file is not complete MCAP: truncated or corrupt (the message says where)."""


class Unsupported(Exception):
    """Valid MCAP using a feature this reader does not handle."""


def _string(buf, off):
    n = _U32.unpack_from(buf, off)[0]
    end = off + 4 + n
    if end > len(buf):
        raise McapError(f'string runs past its record at offset {off}')
    return bytes(buf[off + 4:end]).decode('utf-8'), end


def _decompress(kind, data, size):
    if kind == '':
        return data
    if kind == 'zstd':
        try:
            import zstandard   # installed with mcap; without it, rosbags reads the bag
        except ImportError:
            raise Unsupported('zstd chunks without the zstandard module') from None
        try:
            return zstandard.ZstdDecompressor().decompress(bytes(data), max_output_size=size)
        except zstandard.ZstdError as exc:
            raise McapError(f'zstd chunk cannot be decompressed: {exc}') from None
    if kind == 'lz4':
        try:
            import lz4.frame
        except ImportError:
            raise Unsupported('lz4 chunks without the lz4 module') from None
        try:
            return lz4.frame.decompress(bytes(data))
        except RuntimeError as exc:
            raise McapError(f'lz4 chunk cannot be decompressed: {exc}') from None
    raise Unsupported(f'chunk compression {kind!r}')


def _records(buf, start, end, channels, schemas, out, where):
    """Walk the records of buf[start:end], filling channels, schemas and out (messages)."""
    off = start
    rec, msg_s = _REC, _MSG
    while off < end:
        if off + 9 > end:
            raise McapError(f'{where}: record header cut at offset {off}')
        op, length = rec.unpack_from(buf, off)
        body = off + 9
        nxt = body + length
        if nxt > end:
            raise McapError(f'{where}: record (opcode 0x{op:02x}) at offset {off} runs past '
                            'the end of the data')
        if op == 0x05:
            cid, _seq, log_time, _pub = msg_s.unpack_from(buf, body)
            out.append((log_time, cid, buf[body + 22:nxt]))
        elif op == 0x06:
            _s, _e, size, _crc = _CHUNK.unpack_from(buf, body)
            kind, p = _string(buf, body + 28)
            n = _U64.unpack_from(buf, p)[0]
            if p + 8 + n > nxt:
                raise McapError(f'{where}: chunk at offset {off} is cut')
            inner = _decompress(kind, memoryview(buf)[p + 8:p + 8 + n], size)
            if len(inner) != size:
                raise McapError(f'{where}: chunk at offset {off} has {len(inner)} bytes, '
                                f'expected {size}')
            _records(inner, 0, len(inner), channels, schemas, out, f'{where} chunk@{off}')
        elif op == 0x03:
            sid = _U16.unpack_from(buf, body)[0]
            name, _p = _string(buf, body + 2)
            schemas[sid] = name
        elif op == 0x04:
            cid, sid = struct.unpack_from('<HH', buf, body)
            topic, p = _string(buf, body + 4)
            encoding, _p = _string(buf, p)
            channels[cid] = (topic, sid, encoding)
        elif op == 0x0F:   # data end: the summary section follows
            return True
        off = nxt
    return False


def scan(path):
    """
    Read every message of an MCAP file: (channels {id: (topic, type)}, messages).

    messages: list of (log time [ns], channel id, data memoryview) in file order.
    """
    with open(path, 'rb') as fh:
        buf = fh.read()
    if len(buf) < 2 * len(MAGIC) or buf[:8] != MAGIC:
        raise McapError('no MCAP magic at the start (empty or not an MCAP file)')
    if buf[-8:] != MAGIC:
        raise McapError('no MCAP magic at the end: the file is truncated (a recording '
                        'that did not finish?)')
    view = memoryview(buf)
    channels, schemas, out = {}, {}, []
    try:
        _records(view, 8, len(buf) - 8, channels, schemas, out, 'data section')
    except struct.error as exc:
        raise McapError(f'malformed record: {exc}') from None
    topics = {}
    for cid, (topic, sid, encoding) in channels.items():
        if encoding != 'cdr':
            raise Unsupported(f"topic '{topic}' is encoded as {encoding!r}, not cdr")
        topics[cid] = (topic, _ros_type(schemas.get(sid, '')))
    unknown = {cid for _t, cid, _d in out if cid not in topics}
    if unknown:
        raise McapError(f'messages on undeclared channel(s) {sorted(unknown)}')
    return topics, out


def _ros_type(name):
    """'geometry_msgs/msg/PoseStamped' (the schema name rosbag2 writes), normalised."""
    parts = name.split('/')
    return f'{parts[0]}/msg/{parts[1]}' if len(parts) == 2 else name
