"""
`replay` against hostile bags: exit 2, one line on stderr naming the problem, no outputs.

The bags are written with Foxglove's mcap writer, the rosbags typestore and hand-made
metadata.yaml (test_replay_support), not with friwalk_socnav's own recorder.
"""
import json
import shutil
import struct

from friwalk_socnav.cli.replay import main
from mcap.reader import make_reader
from mcap.stream_reader import CRCValidationError
import pytest
import test_replay_support as hb
import zstandard

OUTPUTS = ('metrics.json', 'replay.png', 'replay_bag')


def _refused(capsys, bag, out, *extra):
    """Run replay; assert exit 2, one stderr line, no outputs in out; return that line."""
    assert main([str(bag), '--out', str(out), '--no-plot', *extra]) == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith('replay: error: '), err
    assert 'Traceback' not in err
    assert not any((out / name).exists() for name in OUTPUTS), sorted(out.iterdir())
    return lines[0]


def _doc(bag):
    return hb.metadata(bag.name, hb.head_on())


def test_a_hand_made_bag_replays(tmp_path, capsys):
    """The unspoiled bag of these tests is accepted: the refusals below are the spoiling's."""
    bag = hb.write_bag(tmp_path / 'good')
    assert main([str(bag), '--out', str(tmp_path / 'out'), '--no-plot']) == 0
    doc = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert doc['controller_steps'] > 50
    assert doc['human_topics'] == [hb.HUMAN]
    assert doc['warnings'] == []


def test_robot_topic_without_messages(tmp_path, capsys):
    msgs = [m for m in hb.head_on() if m[0] != hb.ROBOT]
    bag = hb.write_bag(tmp_path / 'no_robot', msgs)
    line = _refused(capsys, bag, tmp_path / 'out')
    assert f"robot topic '{hb.ROBOT}'" in line and 'holds no message' in line
    assert str(bag) in line
    closed = _refused(capsys, bag, tmp_path / 'out', '--mode', 'closed-loop')
    assert '--start' in closed
    # with a start, closed loop needs no robot pose
    assert main([str(bag), '--out', str(tmp_path / 'cl'), '--no-plot', '--mode',
                 'closed-loop', '--start=-2,0,0']) == 0


def test_robot_topic_whose_messages_cannot_be_decoded(tmp_path, capsys):
    msgs = [(t, ns, d if t != hb.ROBOT else b'\x00\x01\x00\x00' + b'\xff' * 8)
            for t, ns, d in hb.head_on()]
    bag = hb.write_bag(tmp_path / 'garbled', msgs)
    line = _refused(capsys, bag, tmp_path / 'out')
    assert f"'{hb.ROBOT}'" in line and f'all {len(msgs) // 2} cannot be decoded' in line


def test_undecodable_human_messages_are_skipped_with_a_warning(tmp_path, capsys):
    msgs = hb.head_on()
    msgs = [(t, ns, d if t != hb.HUMAN or k % 10 else b'\x00\x01\x00\x00\xff')
            for k, (t, ns, d) in enumerate(msgs)]
    spoiled = sum(1 for k, (t, _ns, _d) in enumerate(msgs) if t == hb.HUMAN and k % 10 == 0)
    bag = hb.write_bag(tmp_path / 'some_bad', msgs)
    assert main([str(bag), '--out', str(tmp_path / 'out'), '--no-plot']) == 0
    err = capsys.readouterr().err
    assert f"replay: warning: {spoiled} message(s) on '{hb.HUMAN}' cannot be decoded" in err
    doc = json.loads((tmp_path / 'out' / 'metrics.json').read_text())
    assert doc['skipped'][hb.HUMAN]['corrupt'] == spoiled


def _file_compressed(tmp_path, name, cut=None):
    bag = tmp_path / name
    bag.mkdir()
    hb.write_mcap(tmp_path / f'{name}.raw.mcap', hb.head_on())
    packed = zstandard.ZstdCompressor().compress((tmp_path / f'{name}.raw.mcap').read_bytes())
    (bag / f'{name}.mcap.zstd').write_bytes(packed[:cut] if cut else packed)
    hb.write_metadata(bag, hb.metadata(name, hb.head_on(), files=[f'{name}.mcap.zstd'],
                                       compression_mode='FILE', compression_format='zstd'))
    return bag, len(packed)


def test_file_compressed_bag_and_truncated_ones(tmp_path, capsys):
    bag, size = _file_compressed(tmp_path, 'whole')
    assert main([str(bag), '--out', str(tmp_path / 'ok'), '--no-plot']) == 0
    capsys.readouterr()
    for cut in (size - 1, size // 2, 20):
        bag, _n = _file_compressed(tmp_path, f'cut{cut}', cut)
        line = _refused(capsys, bag, tmp_path / f'out{cut}')
        assert f'cut{cut}.mcap.zstd' in line and 'truncated zstd stream' in line


def test_truncated_plain_mcap_at_many_offsets(tmp_path, capsys):
    bag = hb.write_bag(tmp_path / 'full')
    data = (bag / 'full.mcap').read_bytes()
    cut = tmp_path / 'cut'
    shutil.copytree(bag, cut)
    for n in sorted({0, 1, 8, 9, 50, 500, len(data) // 3, len(data) // 2, len(data) - 40,
                     len(data) - 9, len(data) - 1}):
        (cut / 'full.mcap').write_bytes(data[:n])
        line = _refused(capsys, cut, tmp_path / 'out')
        assert str(cut) in line and ('truncated' in line or 'magic' in line), (n, line)


def _chunk_offsets(data):
    """Offsets of the chunk records (opcode 0x06) of an MCAP file's data section."""
    off, found = 8, []
    while True:
        op, length = struct.unpack_from('<BQ', data, off)
        if op == 0x0F:
            return found
        if op == 0x06:
            found.append(off)
        off += 9 + length


def test_chunk_crc_failure_is_refused_like_the_reference_reader_does(tmp_path, capsys):
    bag = hb.write_bag(tmp_path / 'crc', compression=hb.CompressionType.NONE, data_crcs=False)
    path = bag / 'crc.mcap'
    data = bytearray(path.read_bytes())
    chunk = _chunk_offsets(data)[1]
    flip = chunk + 9 + 40 + 200           # inside the second chunk's records: a pose value
    data[flip] ^= 0x10
    path.write_bytes(data)
    with open(path, 'rb') as fh, pytest.raises(CRCValidationError):
        list(make_reader(fh, validate_crcs=True).iter_messages())
    line = _refused(capsys, bag, tmp_path / 'out')
    assert f'chunk at offset {chunk} fails its CRC check' in line and str(bag) in line


def test_data_section_and_summary_crcs_are_checked(tmp_path, capsys):
    bag = hb.write_bag(tmp_path / 'dcrc')
    path = bag / 'dcrc.mcap'
    data = bytearray(path.read_bytes())
    off = 8
    while struct.unpack_from('<B', data, off)[0] != 0x07:     # the first message index
        off += 9 + struct.unpack_from('<Q', data, off + 1)[0]
    spoiled = bytearray(data)
    spoiled[off + 9 + 2 + 4 + 3] ^= 0x01                     # a log time in that index
    path.write_bytes(spoiled)
    line = _refused(capsys, bag, tmp_path / 'out')
    assert 'the data section fails its CRC check' in line
    spoiled = bytearray(data)
    summary_start = struct.unpack_from('<Q', data, len(data) - 8 - 20)[0]
    spoiled[summary_start + 12] ^= 0x01
    path.write_bytes(spoiled)
    line = _refused(capsys, bag, tmp_path / 'out')
    assert 'the summary fails its CRC check' in line


def test_a_lost_chunk_without_crcs_is_caught_by_the_statistics(tmp_path, capsys):
    """A chunk whose opcode is damaged would be skipped; the summary's counts say so."""
    bag = hb.write_bag(tmp_path / 'lost', compression=hb.CompressionType.NONE,
                       data_crcs=False)
    path = bag / 'lost.mcap'
    data = bytearray(path.read_bytes())
    data[_chunk_offsets(data)[1]] = 0x80          # a user opcode: readers skip the record
    path.write_bytes(data)
    line = _refused(capsys, bag, tmp_path / 'out')
    assert 'summary statistics count' in line


def _hostile_metadata():
    """(name, change to the metadata dict, words of the expected error line)."""
    def info(doc):
        return doc['rosbag2_bagfile_information']

    def drop(key):
        return lambda doc: info(doc).pop(key)

    def put(key, value):
        return lambda doc: info(doc).__setitem__(key, value)

    def topic0(key, value):
        return lambda doc: info(doc)['topics_with_message_count'][1].__setitem__(key, value)

    def lie(doc):
        info(doc)['topics_with_message_count'][1]['message_count'] += 7
        info(doc)['message_count'] += 7
    return [
        ('no info', lambda doc: doc.pop('rosbag2_bagfile_information'),
         "no 'rosbag2_bagfile_information'"),
        ('no version', drop('version'), "'version' is missing"),
        ('no storage', drop('storage_identifier'), "'storage_identifier' is missing"),
        ('no files', drop('relative_file_paths'), "'relative_file_paths' is missing"),
        ('no topics', drop('topics_with_message_count'),
         "'topics_with_message_count' is missing"),
        ('version str', put('version', 'nine'), "'version' is 'nine', not an integer"),
        ('version bool', put('version', True), "'version' is True, not an integer"),
        ('version 0', put('version', 0), "'version' 0 is not supported (1-9)"),
        ('version 10', put('version', 10), "'version' 10 is not supported (1-9)"),
        ('storage', put('storage_identifier', 'rosbag_v2'),
         "'storage_identifier' 'rosbag_v2' is not one of"),
        ('storage int', put('storage_identifier', 3), "'storage_identifier' is 3, not a string"),
        ('files str', put('relative_file_paths', 'x.mcap'),
         "'relative_file_paths' is 'x.mcap', not a list"),
        ('files empty', put('relative_file_paths', []), "'relative_file_paths' is empty"),
        ('escape', put('relative_file_paths', ['../good/good.mcap']),
         "'../good/good.mcap' points outside the bag directory"),
        ('absolute', put('relative_file_paths', ['/etc/passwd']),
         "'/etc/passwd' points outside the bag directory"),
        ('missing file', put('relative_file_paths', ['other.mcap']),
         "storage file 'other.mcap' listed in 'relative_file_paths' is missing"),
        ('compression',
         lambda doc: info(doc).update(compression_mode='file', compression_format='lz4'),
         "'compression_format' 'lz4' is not supported"),
        ('count type', topic0('message_count', '100'), "'message_count' is '100', not an integer"),
        ('count negative', topic0('message_count', -1), "'message_count' -1 is negative"),
        ('total', put('message_count', 5), "'message_count' 5 is not the sum"),
        ('count lie', lie, f"says topic '{hb.ROBOT}' has 107 messages, the storage holds 100"),
        ('serialization', lambda doc: info(doc)['topics_with_message_count'][0][
            'topic_metadata'].__setitem__('serialization_format', 'ros1'),
         "'serialization_format' 'ros1' is not 'cdr'"),
        ('not a mapping', lambda doc: doc.clear() or doc.update(x=[1, 2]),
         "no 'rosbag2_bagfile_information'"),
    ]


@pytest.mark.parametrize('name,change,words', _hostile_metadata(),
                         ids=[c[0] for c in _hostile_metadata()])
def test_hostile_metadata(tmp_path, capsys, name, change, words):
    bag = hb.write_bag(tmp_path / 'good')
    doc = _doc(bag)
    change(doc)
    hb.write_metadata(bag, doc)
    line = _refused(capsys, bag, tmp_path / 'out')
    assert f'bag {bag}: metadata.yaml' in line and words in line, line


def test_metadata_that_is_not_yaml_or_not_text(tmp_path, capsys):
    bag = hb.write_bag(tmp_path / 'good')
    hb.write_metadata(bag, 'rosbag2_bagfile_information: {version: [9\n  storage: :\n')
    line = _refused(capsys, bag, tmp_path / 'out')
    assert 'metadata.yaml is not valid YAML' in line
    (bag / 'metadata.yaml').write_bytes(b'\xff\xfe\x00garbage')
    line = _refused(capsys, bag, tmp_path / 'out')
    assert 'metadata.yaml cannot be read' in line


def test_counts_are_checked_on_the_rosbags_path_too(tmp_path, capsys):
    """Message compression goes through rosbags; a lying count is caught after reading."""
    bag = hb.write_bag(tmp_path / 'msgmode')
    # the same MCAP with every payload zstd-compressed, as compression_mode 'message' stores
    msgs = [(t, ns, zstandard.ZstdCompressor().compress(d)) for t, ns, d in hb.head_on()]
    hb.write_mcap(bag / 'msgmode.mcap.tmp', msgs)
    (bag / 'msgmode.mcap.tmp').replace(bag / 'msgmode.mcap')
    doc = hb.metadata('msgmode', msgs, compression_mode='MESSAGE', compression_format='zstd')
    hb.write_metadata(bag, doc)
    assert main([str(bag), '--out', str(tmp_path / 'ok'), '--no-plot']) == 0
    doc['rosbag2_bagfile_information']['topics_with_message_count'][2]['message_count'] += 3
    doc['rosbag2_bagfile_information']['message_count'] += 3
    hb.write_metadata(bag, doc)
    line = _refused(capsys, bag, tmp_path / 'out')
    assert f"says topic '{hb.HUMAN}' has 103 messages, the storage holds 100" in line
    # rosbags yields nothing of a topic whose QoS in metadata.yaml differs from the
    # storage's: before the count check, that replayed with exit 0 and no poses at all
    doc['rosbag2_bagfile_information']['topics_with_message_count'][2]['message_count'] -= 3
    doc['rosbag2_bagfile_information']['message_count'] -= 3
    for entry in doc['rosbag2_bagfile_information']['topics_with_message_count']:
        entry['topic_metadata']['offered_qos_profiles'] = []
    hb.write_metadata(bag, doc)
    line = _refused(capsys, bag, tmp_path / 'out')
    assert 'has 1 messages, the storage holds 0' in line


# --- outputs: replaced only on success, never over what replay did not write -----------------

def _replay_ok(bag, out, *extra):
    assert main([str(bag), '--out', str(out), *extra]) == 0
    return json.loads((out / 'metrics.json').read_text())


def test_a_failed_replay_leaves_no_older_outputs(tmp_path, capsys):
    good = hb.write_bag(tmp_path / 'good')
    out = tmp_path / 'out'
    _replay_ok(good, out)
    (out / 'notes.txt').write_text('mine')
    assert sorted(p.name for p in out.iterdir()) == [
        '.replay-outputs.json', 'metrics.json', 'notes.txt', 'replay.png', 'replay_bag']
    bad = hb.write_bag(tmp_path / 'bad', [m for m in hb.head_on() if m[0] != hb.ROBOT])
    assert main([str(bad), '--out', str(out)]) == 2
    assert sorted(p.name for p in out.iterdir()) == ['notes.txt']   # the user's file stays
    capsys.readouterr()


def test_outputs_named_like_replays_but_not_written_by_it_are_never_deleted(tmp_path, capsys):
    good = hb.write_bag(tmp_path / 'good')
    for name, make in (('replay_bag', 'dir'), ('replay.png', 'dir'), ('metrics.json', 'file'),
                       ('replay_bag', 'file')):
        out = tmp_path / f'out_{name}_{make}'
        out.mkdir()
        target = out / name
        if make == 'dir':
            target.mkdir()
            (target / 'precious.txt').write_text('keep me')
        else:
            target.write_text('keep me')
        assert main([str(good), '--out', str(out)]) == 2
        line = capsys.readouterr().err.strip()
        assert line.count('\n') == 0 and f'{name} exists' in line and 'did not write' in line
        kept = target / 'precious.txt' if make == 'dir' else target
        assert kept.read_text() == 'keep me'
        assert sorted(p.name for p in out.iterdir()) == [name]


def test_a_directory_replay_wrote_earlier_is_replaced_but_a_swapped_one_is_not(tmp_path, capsys):
    good = hb.write_bag(tmp_path / 'good')
    out = tmp_path / 'out'
    _replay_ok(good, out, '--no-plot')
    _replay_ok(good, out, '--no-plot')          # its own outputs: replaced
    shutil.rmtree(out / 'replay_bag')
    (out / 'replay_bag').write_text('the user put a file here since')
    assert main([str(good), '--out', str(out), '--no-plot']) == 2
    assert (out / 'replay_bag').read_text() == 'the user put a file here since'
    assert not (out / 'metrics.json').exists()   # replay's own metrics.json: removed
    capsys.readouterr()


def test_no_plot_after_a_plot_removes_replays_old_plot_only(tmp_path, capsys):
    good = hb.write_bag(tmp_path / 'good')
    out = tmp_path / 'out'
    _replay_ok(good, out)
    assert (out / 'replay.png').exists()
    _replay_ok(good, out, '--no-plot')
    assert not (out / 'replay.png').exists()     # an old plot next to new metrics would lie
    assert json.loads((out / '.replay-outputs.json').read_text())['outputs'] == [
        'metrics.json', 'replay_bag']


def test_a_hostile_marker_cannot_make_replay_delete_other_paths(tmp_path, capsys):
    good = hb.write_bag(tmp_path / 'good')
    out = tmp_path / 'out'
    out.mkdir()
    victim = tmp_path / 'victim'
    victim.mkdir()
    (victim / 'data').write_text('keep me')
    (out / '.replay-outputs.json').write_text(json.dumps(
        {'written_by': 'friwalk_socnav replay', 'outputs': ['../victim', str(victim)]}))
    bad = hb.write_bag(tmp_path / 'bad', [m for m in hb.head_on() if m[0] != hb.ROBOT])
    assert main([str(bad), '--out', str(out)]) == 2
    assert (victim / 'data').read_text() == 'keep me'
    (out / 'link').symlink_to(victim)
    (out / 'replay_bag').symlink_to(victim)
    (out / '.replay-outputs.json').write_text(json.dumps(
        {'written_by': 'friwalk_socnav replay', 'outputs': ['replay_bag']}))
    assert main([str(good), '--out', str(out)]) == 2          # a symlink is never replay's
    assert 'replay_bag exists' in capsys.readouterr().err
    assert (victim / 'data').read_text() == 'keep me'


def test_out_that_is_a_file_is_refused(tmp_path, capsys):
    good = hb.write_bag(tmp_path / 'good')
    (tmp_path / 'out').write_text('x')
    assert main([str(good), '--out', str(tmp_path / 'out')]) == 2
    assert 'is not a directory' in capsys.readouterr().err
    assert (tmp_path / 'out').read_text() == 'x'


def test_a_writer_failing_half_way_leaves_the_directory_as_it_was(tmp_path):
    from friwalk_socnav.bagio import outputs
    out = tmp_path / 'out'
    outputs.publish(out, [('replay.png', lambda p: p.write_text('old plot')),
                          ('metrics.json', lambda p: p.write_text('old'))])
    before = sorted(p.name for p in out.iterdir())

    def broken(path):
        path.write_text('half')
        raise OSError('disk full')
    with pytest.raises(OSError, match='disk full'):
        outputs.publish(out, [('replay.png', lambda p: p.write_text('new plot')),
                              ('metrics.json', broken)])
    assert sorted(p.name for p in out.iterdir()) == before
    assert (out / 'metrics.json').read_text() == 'old'
    assert (out / 'replay.png').read_text() == 'old plot'


def test_a_marker_replay_did_not_write_is_refused_and_kept(tmp_path, capsys):
    good = hb.write_bag(tmp_path / 'good')
    out = tmp_path / 'out'
    out.mkdir()
    (out / '.replay-outputs.json').write_text('{"outputs": ["metrics.json"]}')
    (out / 'metrics.json').write_text('someone else')
    assert main([str(good), '--out', str(out)]) == 2
    assert 'is not the marker replay writes' in capsys.readouterr().err
    assert (out / 'metrics.json').read_text() == 'someone else'
    assert (out / '.replay-outputs.json').exists()


def _sqlite_bag(bag):
    """Write the head-on bag with rosbags' SQLite3 storage at bag (a directory); return it."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    with Writer(bag, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        conns = {t: writer.add_connection(t, hb.POSE, typestore=hb.STORE)
                 for t in (hb.GOAL, hb.ROBOT, hb.HUMAN)}
        for topic, ns, data in hb.head_on():
            writer.write(conns[topic], ns, data)
    return bag


def test_truncated_sqlite3_storage(tmp_path, capsys):
    bag = _sqlite_bag(tmp_path / 'sq')
    assert main([str(bag), '--out', str(tmp_path / 'ok'), '--no-plot']) == 0
    capsys.readouterr()
    data = (bag / 'sq.db3').read_bytes()
    for cut in (0, 100, len(data) // 2, len(data) - 1):
        (bag / 'sq.db3').write_bytes(data[:cut])
        line = _refused(capsys, bag, tmp_path / 'out')
        assert str(bag) in line


@pytest.mark.parametrize('stamp', [None, 1.5, 'ten', b'\x01'])
def test_sqlite3_message_without_an_integer_log_time(tmp_path, capsys, stamp):
    """A flipped byte can turn a row's timestamp into NULL, a real, text or a blob (CI fuzz)."""
    import sqlite3
    bag = _sqlite_bag(tmp_path / 'sq')
    db = sqlite3.connect(bag / 'sq.db3')
    with db:
        # a copy of the table has no NOT NULL constraint, as a damaged file may not either
        db.execute('CREATE TABLE loose AS SELECT * FROM messages')
        db.execute('DROP TABLE messages')
        db.execute('ALTER TABLE loose RENAME TO messages')
        db.execute('UPDATE messages SET timestamp = ? WHERE id = 7', (stamp,))
    db.close()
    line = _refused(capsys, bag, tmp_path / 'out')
    assert str(bag) in line and 'log time' in line
