"""
Fast sequential reader of MCAP files (the format of Jazzy's default rosbag2 storage).

rosbags reads MCAP message by message through generators and parses QoS YAML with
ruamel; for replay, which needs every message of a few topics, one pass over the file's
records with `struct` is several times faster. Layout (MCAP spec): 8-byte magic, records of
(opcode u8, length u64, content), chunks (0x06) holding schema/channel/message records,
optionally zstd- or lz4-compressed; magic again at the end.

`scan(path)` (or `scan_buffer(data)`) returns (channels {id: (topic, schema name)}, messages
[(log ns, channel id, data)]) in file order; `McapError` for a truncated or corrupt file,
`Unsupported` for valid MCAP this reader cannot handle here (the caller then falls back to
rosbags).

Integrity: every CRC the file carries is checked (a stored CRC of 0 means "not computed", as
the spec says): each chunk's CRC of its uncompressed records, the data-section CRC of the
Data End record and the summary CRC of the footer. When the summary holds a Statistics
record, its message counts (total and per channel) must match the messages found, so a chunk
lost to a damaged record header is an error, not a silent gap.
"""
import os
import stat
import struct
import zlib

MAGIC = b'\x89MCAP0\r\n'
_U16 = struct.Struct('<H')
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_REC = struct.Struct('<BQ')
_MSG = struct.Struct('<HIQQ')
_CHUNK = struct.Struct('<QQQI')
_FOOTER = struct.Struct('<BQQQI')      # opcode, length, summary start, summary offset start, crc
_STATS = struct.Struct('<QHIIIIQQI')   # Statistics up to the channel message counts' byte size
_CHANNEL_COUNT = struct.Struct('<HQ')
MAX_CHUNK_BYTES = 1 << 31              # larger uncompressed chunk sizes are taken as corrupt


class McapError(ValueError):
    """The file is not complete MCAP: truncated or corrupt (the message says where)."""


class Unsupported(Exception):
    """Valid MCAP using a feature this reader does not handle."""


def _string(buf, off):
    n = _U32.unpack_from(buf, off)[0]
    end = off + 4 + n
    if end > len(buf):
        raise McapError(f'string runs past its record at offset {off}')
    try:
        return bytes(buf[off + 4:end]).decode('utf-8'), end
    except UnicodeDecodeError:
        raise McapError(f'string at offset {off} is not UTF-8') from None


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
    raise McapError(f"unknown chunk compression {kind!r} (MCAP has '', 'zstd' and 'lz4')")


def _records(buf, start, end, channels, schemas, out, where):
    """
    Walk the records of buf[start:end], filling channels, schemas and out (messages).

    Returns the offset of the Data End record when one ends the walk, else None.
    """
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
            if length < msg_s.size:
                raise McapError(f'{where}: message record at offset {off} is too short')
            cid, _seq, log_time, _pub = msg_s.unpack_from(buf, body)
            out.append((log_time, cid, buf[body + 22:nxt]))
        elif op == 0x06:
            _s, _e, size, crc = _CHUNK.unpack_from(buf, body)
            kind, p = _string(buf, body + 28)
            n = _U64.unpack_from(buf, p)[0]
            if p + 8 + n > nxt:
                raise McapError(f'{where}: chunk at offset {off} is cut')
            if size > MAX_CHUNK_BYTES:
                raise McapError(f'{where}: chunk at offset {off} claims {size} bytes '
                                'uncompressed')
            inner = _decompress(kind, memoryview(buf)[p + 8:p + 8 + n], size)
            if len(inner) != size:
                raise McapError(f'{where}: chunk at offset {off} has {len(inner)} bytes, '
                                f'expected {size}')
            if crc and zlib.crc32(inner) != crc:
                raise McapError(f'{where}: chunk at offset {off} fails its CRC check (stored '
                                f'0x{crc:08x}, computed 0x{zlib.crc32(inner):08x})')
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
            return off
        off = nxt
    return None


def scan(path):
    """
    Read every message of an MCAP file: (channels {id: (topic, type)}, messages).

    messages: list of (log time [ns], channel id, data memoryview) in file order. Only a
    regular file is read (symlinks followed): anything else is McapError, before opening it
    (a FIFO would block, a device never end).
    """
    mode = os.stat(path).st_mode
    if not stat.S_ISREG(mode):
        raise McapError(f'{path} is not a regular file')
    with open(path, 'rb') as fh:
        buf = fh.read()
    return scan_buffer(buf)


def scan_buffer(buf):
    """Read every message of MCAP bytes held in memory; as `scan`."""
    if len(buf) < 2 * len(MAGIC) or buf[:8] != MAGIC:
        raise McapError('no MCAP magic at the start (empty or not an MCAP file)')
    if buf[-8:] != MAGIC:
        raise McapError('no MCAP magic at the end: the file is truncated (a recording '
                        'that did not finish?)')
    view = memoryview(buf)
    channels, schemas, out = {}, {}, []
    try:
        footer = _footer(view)
        data_end = _records(view, 8, footer, channels, schemas, out, 'data section')
        if data_end is None:
            raise McapError('no Data End record: the data section is incomplete')
        _check_data_crc(view, data_end)
        _check_summary(view, footer, data_end, channels, out)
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


def _footer(buf):
    """Offset of the Footer record (just before the closing magic); McapError if it is not."""
    off = len(buf) - 8 - _FOOTER.size
    if off < 8:
        raise McapError('no footer record before the closing magic')
    op, length, _start, _offsets, _crc = _FOOTER.unpack_from(buf, off)
    if op != 0x02 or length != _FOOTER.size - 9:
        raise McapError(f'no footer record before the closing magic (opcode 0x{op:02x}, '
                        f'length {length} at offset {off})')
    return off


def _check_data_crc(buf, data_end):
    """Check the Data End record's CRC of every byte before it (0: none stored)."""
    op, length = _REC.unpack_from(buf, data_end)
    if length < 4:
        raise McapError(f'Data End record at offset {data_end} is too short')
    stored = _U32.unpack_from(buf, data_end + 9)[0]
    if stored and zlib.crc32(buf[:data_end]) != stored:
        raise McapError(f'the data section fails its CRC check (stored 0x{stored:08x}, '
                        f'computed 0x{zlib.crc32(buf[:data_end]):08x})')


def _check_summary(buf, footer, data_end, channels, out):
    """Check the footer's summary CRC and the Statistics record's counts against `out`."""
    _op, _len, start, _offsets, stored = _FOOTER.unpack_from(buf, footer)
    if start and not data_end < start <= footer:
        raise McapError(f'the footer puts the summary at offset {start}, outside the file '
                        f'section after the data ({data_end}-{footer})')
    first = start or footer
    if stored:
        computed = zlib.crc32(buf[first:footer + _FOOTER.size - 4])
        if computed != stored:
            raise McapError(f'the summary fails its CRC check (stored 0x{stored:08x}, '
                            f'computed 0x{computed:08x})')
    if not start:
        return
    off = start
    while off < footer:
        if off + 9 > footer:
            raise McapError(f'summary: record header cut at offset {off}')
        op, length = _REC.unpack_from(buf, off)
        if off + 9 + length > footer:
            raise McapError(f'summary: record (opcode 0x{op:02x}) at offset {off} runs past '
                            'the footer')
        if op == 0x0B:
            _check_statistics(buf, off + 9, off + 9 + length, channels, out)
        off += 9 + length


def _check_statistics(buf, body, end, channels, out):
    """Check the Statistics record's message counts (total, per channel) against `out`."""
    if body + _STATS.size > end:
        raise McapError(f'summary: Statistics record at offset {body - 9} is too short')
    total, *_rest, map_bytes = _STATS.unpack_from(buf, body)
    if total != len(out):
        raise McapError(f'the summary statistics count {total} messages, the data section '
                        f'holds {len(out)}')
    p = body + _STATS.size
    if p + map_bytes > end or map_bytes % _CHANNEL_COUNT.size:
        raise McapError(f'summary: Statistics record at offset {body - 9} is malformed')
    found = {}
    for _ns, cid, _data in out:
        found[cid] = found.get(cid, 0) + 1
    for q in range(p, p + map_bytes, _CHANNEL_COUNT.size):
        cid, count = _CHANNEL_COUNT.unpack_from(buf, q)
        if found.get(cid, 0) != count:
            topic = channels.get(cid, ('?',))[0]
            raise McapError(f'the summary statistics count {count} messages on channel {cid} '
                            f"('{topic}'), the data section holds {found.get(cid, 0)}")


def _ros_type(name):
    """'geometry_msgs/msg/PoseStamped' (the schema name rosbag2 writes), normalised."""
    parts = name.split('/')
    return f'{parts[0]}/msg/{parts[1]}' if len(parts) == 2 else name
