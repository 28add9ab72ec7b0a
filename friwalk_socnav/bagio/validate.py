"""
Checks of what a bag claims about itself: rosbag2 metadata.yaml and its message counts.

`read_metadata(bag_dir)` parses and checks metadata.yaml (versions 1-9) and returns a
`Metadata`; `check_counts` compares the message counts it declares with the ones found in the
storage. Both raise `MetadataError` (a ValueError) whose message names the bag, the file and
the field, so that reader.Bag can pass it on as one line. Pure functions over text and dicts
except for the file reads in read_metadata.
"""
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

import yaml

VERSIONS = (1, 9)                     # rosbag2 metadata versions read (Jazzy writes 9)
STORAGES = ('mcap', 'sqlite3')
COMPRESSION_MODES = ('', 'none', 'file', 'message')
COMPRESSION_FORMATS = ('', 'zstd')
SERIALIZATION = 'cdr'


class MetadataError(ValueError):
    """metadata.yaml is not usable; the message names the bag, metadata.yaml and the field."""


@dataclass(frozen=True)
class Metadata:
    """
    What metadata.yaml says: storage, files, compression and message counts.

    files: absolute paths of the storage files inside the bag directory; compression_mode:
    '' (none), 'file' or 'message'; topics: {name: (type, declared message count)};
    message_count: the declared total.
    """

    version: int
    storage: str
    files: tuple
    compression_mode: str
    compression_format: str
    topics: dict
    message_count: int


def read_metadata(bag_dir):
    """Parse and check <bag_dir>/metadata.yaml; return a Metadata or raise MetadataError."""
    bag_dir = Path(bag_dir)
    where = f'bag {bag_dir}: metadata.yaml'
    try:
        text = (bag_dir / 'metadata.yaml').read_text(encoding='utf-8')
        doc = yaml.load(text, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))
    except (OSError, UnicodeDecodeError) as exc:
        raise MetadataError(f'{where} cannot be read ({_reason(exc)})') from None
    except yaml.YAMLError as exc:
        raise MetadataError(f'{where} is not valid YAML ({_reason(exc)})') from None
    return parse_metadata(doc, bag_dir)


def parse_metadata(doc, bag_dir):
    """Check a loaded metadata.yaml document of the bag at bag_dir; return a Metadata."""
    where = f'bag {bag_dir}: metadata.yaml'
    if not isinstance(doc, dict) or not isinstance(doc.get('rosbag2_bagfile_information'),
                                                   dict):
        raise MetadataError(f"{where} has no 'rosbag2_bagfile_information' mapping")
    info = doc['rosbag2_bagfile_information']
    version = _field(info, 'version', int, where)
    if not VERSIONS[0] <= version <= VERSIONS[1]:
        raise MetadataError(f"{where}: 'version' {version} is not supported "
                            f'({VERSIONS[0]}-{VERSIONS[1]})')
    storage = _field(info, 'storage_identifier', str, where)
    if storage not in STORAGES:
        raise MetadataError(f"{where}: 'storage_identifier' {storage!r} is not one of "
                            f'{list(STORAGES)}')
    mode = _optional(info, 'compression_mode', str, where).lower()
    fmt = _optional(info, 'compression_format', str, where).lower()
    if mode not in COMPRESSION_MODES:
        raise MetadataError(f"{where}: 'compression_mode' {mode!r} is not one of "
                            f'{list(COMPRESSION_MODES)}')
    mode = '' if mode == 'none' else mode
    if mode and fmt not in COMPRESSION_FORMATS[1:]:
        raise MetadataError(f"{where}: 'compression_format' {fmt!r} is not supported "
                            f'({list(COMPRESSION_FORMATS[1:])})')
    files = _files(info, bag_dir, version, where)
    topics = _topics(info, where)
    total = _field(info, 'message_count', int, where)
    if total != sum(n for _t, n in topics.values()):
        raise MetadataError(f"{where}: 'message_count' {total} is not the sum of the "
                            f"topics' message counts ({sum(n for _t, n in topics.values())})")
    for key in ('duration', 'starting_time'):
        value = _field(info, key, dict, where)
        sub = 'nanoseconds' if key == 'duration' else 'nanoseconds_since_epoch'
        _field(value, sub, int, f'{where}: {key!r}')
    return Metadata(version, storage, files, mode, fmt, topics, total)


def _files(info, bag_dir, version, where):
    """Return the storage files: relative paths inside the bag directory, existing, once each."""
    entries = _field(info, 'relative_file_paths', list, where)
    if not entries:
        raise MetadataError(f"{where}: 'relative_file_paths' is empty")
    files = []
    for entry in entries:
        if not isinstance(entry, str) or not entry:
            raise MetadataError(f"{where}: 'relative_file_paths' entry {entry!r} is not a "
                                'file name')
        parts = PurePosixPath(entry.replace('\\', '/')).parts
        if not parts:
            raise MetadataError(f"{where}: 'relative_file_paths' entry {entry!r} is not a "
                                'file name')
        if PurePosixPath(entry).is_absolute() or PureWindowsPath(entry).is_absolute() \
                or '..' in parts:
            raise MetadataError(f"{where}: 'relative_file_paths' entry {entry!r} points "
                                'outside the bag directory')
        # before version 4, rosbag2 wrote the paths with the bag directory's name in front
        name = parts[-1] if version < 4 else PurePosixPath(*parts)
        path = bag_dir / name
        if path in files:
            raise MetadataError(f"{where}: 'relative_file_paths' lists {entry!r} twice")
        if not path.is_file():
            raise MetadataError(f'{where}: storage file {entry!r} listed in '
                                "'relative_file_paths' is missing")
        files.append(path)
    return tuple(files)


def _topics(info, where):
    """{topic: (type, declared count)} of 'topics_with_message_count'."""
    entries = _field(info, 'topics_with_message_count', list, where)
    topics = {}
    for i, entry in enumerate(entries):
        at = f"{where}: 'topics_with_message_count' entry {i}"
        if not isinstance(entry, dict):
            raise MetadataError(f'{at} is not a mapping')
        meta = _field(entry, 'topic_metadata', dict, at)
        name = _field(meta, 'name', str, at)
        at = f"{where}: topic '{name}'"
        msgtype = _field(meta, 'type', str, at)
        serialization = _field(meta, 'serialization_format', str, at)
        if serialization != SERIALIZATION:
            raise MetadataError(f"{at}: 'serialization_format' {serialization!r} is not "
                                f'{SERIALIZATION!r}')
        count = _field(entry, 'message_count', int, at)
        if count < 0:
            raise MetadataError(f"{at}: 'message_count' {count} is negative")
        if name in topics and topics[name][0] != msgtype:
            raise MetadataError(f'{at} is listed with two types, {topics[name][0]} and '
                                f'{msgtype}')
        topics[name] = (msgtype, topics.get(name, (msgtype, 0))[1] + count)
    return topics


def check_counts(bag, declared, found, what='the storage'):
    """
    Raise MetadataError unless every topic has the message count metadata.yaml declares.

    declared: {topic: (type, count)} from Metadata.topics; found: {topic: count} of the
    topics that were read completely (others are not compared).
    """
    for topic in sorted(found):
        want = declared.get(topic, (None, 0))[1]
        if found[topic] != want:
            raise MetadataError(f"bag {bag}: metadata.yaml says topic '{topic}' has {want} "
                                f'messages, {what} holds {found[topic]}')


def _field(mapping, key, kind, where):
    """mapping[key], which must be there and of type kind (bool is not an int)."""
    if key not in mapping:
        raise MetadataError(f'{where}: {key!r} is missing')
    return _typed(mapping[key], key, kind, where)


def _optional(mapping, key, kind, where):
    """mapping[key] of type kind, or '' when missing or null."""
    value = mapping.get(key)
    return '' if value is None else _typed(value, key, kind, where)


def _typed(value, key, kind, where):
    if isinstance(value, bool) and kind is not bool or not isinstance(value, kind):
        text = repr(value)
        text = text if len(text) <= 40 else text[:37] + '...'
        raise MetadataError(f'{where}: {key!r} is {text}, not {_KIND_NAMES[kind]}')
    return value


_KIND_NAMES = {int: 'an integer', str: 'a string', list: 'a list', dict: 'a mapping'}


def _reason(exc):
    """First line of an exception's text (YAML errors span several lines)."""
    text = str(exc).strip() or type(exc).__name__
    return ' '.join(text.splitlines()[0].split())
