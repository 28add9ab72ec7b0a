"""
Fuzz of `replay` (Hypothesis): truncations, byte flips and hostile metadata of small bags.

Every outcome must be either a success (exit 0, the outputs written, and nothing the file
declares silently lost) or a refusal (exit 2, one line on stderr, no outputs); never an
exception out of `main`, never another exit status. `main` runs in-process so that hundreds
of cases fit in well under a minute. Three valid bags are spoiled:

- `crc`: MCAP from Foxglove's writer, zstd chunks, chunk + data-section + summary CRCs;
- `packed`: the same MCAP zstd-compressed as a whole (rosbag2 compression_mode 'file');
- `plain`: MCAP from rosbags' own writer, uncompressed chunks and no CRCs at all (as the
  sample bags in bags/ were written);
- `sqlite`: SQLite3 storage from rosbags' writer (no checksums either).

A flipped pose value cannot be detected in the last two, so their success rule is weaker:
every declared message is still read (undecodable ones are warned about).

For `crc` and `packed`, a success must give the reference metrics exactly: the CRCs leave
no room for silently changed data. REPLAY_FUZZ_SCALE=10 runs ten times the cases (a longer
hunt than the suite's default, ~470 cases).
"""
import contextlib
import io
import itertools
import json
import os
from pathlib import Path
import shutil

from friwalk_socnav.bagio.reader import Bag
from friwalk_socnav.cli.replay import main
from hypothesis import given, settings, strategies as st
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
import test_replay_support as hb
import yaml
import zstandard

OUTPUTS = ('metrics.json', 'replay_bag')
SCALE = float(os.environ.get('REPLAY_FUZZ_SCALE', '1'))
FUZZ = settings(max_examples=int(60 * SCALE))
WEAK = ('plain', 'sqlite')     # no CRCs: a success must still read every declared message
TALLY = {}
_CASE = itertools.count()


def _write_plain(path, msgs, storage=StoragePlugin.MCAP):
    """Write a rosbag2 bag with rosbags' Writer (MCAP: uncompressed chunks, no CRCs)."""
    with Writer(path, version=9, storage_plugin=storage) as writer:
        conns = {t: writer.add_connection(t, hb.POSE, typestore=hb.STORE)
                 for t in (hb.GOAL, hb.ROBOT, hb.HUMAN)}
        for topic, ns, data in msgs:
            writer.write(conns[topic], ns, data)
    return path


@pytest.fixture(scope='module')
def samples(tmp_path_factory):
    """{variant: (bag dir, storage file name, reference metrics)} and a scratch folder."""
    base = tmp_path_factory.mktemp('fuzz')
    msgs = hb.head_on(seconds=1.0)
    crc = hb.write_bag(base / 'crc', msgs)
    packed = base / 'packed'
    packed.mkdir()
    raw = (crc / 'crc.mcap').read_bytes()
    (packed / 'packed.mcap.zstd').write_bytes(zstandard.ZstdCompressor().compress(raw))
    hb.write_metadata(packed, hb.metadata('packed', msgs, files=['packed.mcap.zstd'],
                                          compression_mode='FILE',
                                          compression_format='zstd'))
    plain = _write_plain(base / 'plain', msgs)
    sqlite = _write_plain(base / 'sqlite', msgs, StoragePlugin.SQLITE3)
    found = {}
    for name, bag, storage in (('crc', crc, 'crc.mcap'), ('packed', packed, 'packed.mcap.zstd'),
                               ('plain', plain, 'plain.mcap'), ('sqlite', sqlite, 'sqlite.db3')):
        rc, lines, out = _run(bag, base / f'ref_{name}')
        assert rc == 0 and not lines, (name, lines)
        found[name] = (bag, storage, _metrics(out))
    yield found, base
    print(f'\nreplay fuzz outcomes: {dict(sorted(TALLY.items()))}')


def _metrics(out):
    doc = json.loads((out / 'metrics.json').read_text())
    doc.pop('bag')
    return doc


def _run(bag, out):
    """Run replay in-process: (exit status, stderr lines, out)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main([str(bag), '--out', str(out), '--no-plot'])
    return rc, err.getvalue().splitlines(), out


def _spoiled_copy(samples, variant):
    (bag, storage, reference), base = samples[0][variant], samples[1]
    case = base / f'case{next(_CASE)}'
    shutil.copytree(bag, case / bag.name)
    return case / bag.name, storage, reference, case


def _judge(variant, kind, bag, case, reference, original_counts=None):
    """Replay the spoiled bag and check the promise; tally the outcome."""
    rc, lines, out = _run(bag, case / 'out')
    assert rc in (0, 2), (rc, lines)
    if rc == 2:
        assert len(lines) == 1 and lines[0].startswith('replay: error: '), lines
        assert not any((out / name).exists() for name in OUTPUTS)
    else:
        assert all(line.startswith('replay: warning: ') for line in lines), lines
        assert all((out / name).exists() for name in OUTPUTS)
        if variant in WEAK:
            with Bag(bag) as spoiled:
                counts = {t: n for t, (_ty, n) in spoiled.topics.items()}
            assert counts == original_counts
        else:
            assert _metrics(out) == reference
    TALLY[f'{kind} {variant} exit {rc}'] = TALLY.get(f'{kind} {variant} exit {rc}', 0) + 1
    shutil.rmtree(case)
    return rc


def _counts(bag):
    with Bag(bag) as b:
        return {t: n for t, (_ty, n) in b.topics.items()}


@FUZZ
@given(variant=st.sampled_from(['crc', 'packed', 'plain', 'sqlite']),
       cut=st.floats(0.0, 1.0, exclude_max=True))
def test_truncated_storage_is_always_refused(samples, variant, cut):
    bag, storage, reference, case = _spoiled_copy(samples, variant)
    data = (bag / storage).read_bytes()
    (bag / storage).write_bytes(data[:int(cut * len(data))])
    assert _judge(variant, 'truncated', bag, case, reference) == 2


@pytest.mark.slow
@settings(FUZZ, max_examples=int(200 * SCALE))
@given(variant=st.sampled_from(['crc', 'packed', 'plain', 'sqlite']),
       flips=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True),
                                st.integers(1, 255)), min_size=1, max_size=3))
def test_byte_flips(samples, variant, flips):
    bag, storage, reference, case = _spoiled_copy(samples, variant)
    original = _counts(bag) if variant in WEAK else None
    data = bytearray((bag / storage).read_bytes())
    for where, mask in flips:
        data[int(where * len(data))] ^= mask
    (bag / storage).write_bytes(data)
    _judge(variant, 'flipped', bag, case, reference, original)


@FUZZ
@given(variant=st.sampled_from(['crc', 'plain', 'sqlite']),
       cut=st.floats(0.0, 1.0, exclude_max=True))
def test_truncated_metadata(samples, variant, cut):
    bag, _storage, reference, case = _spoiled_copy(samples, variant)
    original = _counts(bag) if variant in WEAK else None
    text = (bag / 'metadata.yaml').read_bytes()
    (bag / 'metadata.yaml').write_bytes(text[:int(cut * len(text))])
    _judge(variant, 'metadata cut', bag, case, reference, original)


VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-2**64, 2**64) | st.floats(allow_nan=True)
    | st.text(max_size=12) | st.sampled_from(['mcap', 'sqlite3', 'zstd', 'file', 'message',
                                             '../x.mcap', '/etc/passwd', 'crc.mcap']),
    lambda inner: (st.lists(inner, max_size=3)
                   | st.dictionaries(st.text(max_size=8), inner, max_size=3)),
    max_leaves=6)


def _paths(node, prefix=()):
    """Every path (tuple of keys / indices) into a YAML document."""
    yield prefix
    items = node.items() if isinstance(node, dict) else enumerate(node) \
        if isinstance(node, list) else ()
    for key, value in items:
        yield from _paths(value, prefix + (key,))


@pytest.mark.slow
@settings(FUZZ, max_examples=int(150 * SCALE))
@given(variant=st.sampled_from(['crc', 'packed', 'plain', 'sqlite']), data=st.data())
def test_hostile_metadata(samples, variant, data):
    bag, _storage, reference, case = _spoiled_copy(samples, variant)
    original = _counts(bag) if variant in WEAK else None
    doc = yaml.safe_load((bag / 'metadata.yaml').read_text())
    for _ in range(data.draw(st.integers(1, 3), label='changes')):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = data.draw(st.sampled_from(paths), label='path')
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        if data.draw(st.booleans(), label='delete'):
            del parent[path[-1]]
        else:
            parent[path[-1]] = data.draw(VALUES, label='value')
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(doc), encoding='utf-8')
    _judge(variant, 'metadata', bag, case, reference, original)


def test_the_fuzzed_bags_are_small_and_valid(samples):
    """The fuzz spoils bags that replay (exit 0) with controller steps and a human."""
    for variant, (bag, storage, reference) in samples[0].items():
        assert (bag / storage).stat().st_size < 60_000, variant
        assert reference['controller_steps'] > 40 and reference['human_topics'] == [hb.HUMAN]
        assert Path(bag / 'metadata.yaml').exists()
