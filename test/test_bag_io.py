"""Bag writing and reading (friwalk_socnav.bagio) and the shared pose rules (pose_filter)."""
import math
from pathlib import Path
import subprocess
import sys
from types import SimpleNamespace

from friwalk_socnav import pose_filter as pf
from friwalk_socnav.bagio import mcapscan
from friwalk_socnav.bagio import messages as m
from friwalk_socnav.bagio.reader import Bag, BagError, read_pose_fast
from friwalk_socnav.bagio.recorder import BagRecorder, RecorderError
import numpy as np
import pytest
from rosbags.rosbag2 import Reader
import yaml


def _write_small(path, n=20):
    with BagRecorder(path) as rec:
        for k in range(n):
            ns = 1_000_000_000 + k * 10_000_000
            rec.write(m.ROBOT_TOPIC, 'geometry_msgs/PoseStamped',
                      m.pose_stamped(ns, 'world', (0.1 * k, 0.0, 0.0), (0, 0, 0, 1)), ns,
                      m.SENSOR_QOS)
            if k % 2 == 0:
                rec.write(m.CMD_TOPIC, m.TWIST_STAMPED,
                          m.twist_stamped(ns + 1, 'base_link', 0.5, -0.1 * k), ns + 1)
    return path


def test_metadata_is_what_ros2_bag_info_reads(tmp_path):
    bag = _write_small(tmp_path / 'small')
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['small.mcap']
    assert (bag / 'small.mcap').is_file()
    assert info['message_count'] == 30
    assert info['starting_time']['nanoseconds_since_epoch'] == 1_000_000_000
    assert info['duration']['nanoseconds'] == 19 * 10_000_000
    assert isinstance(info['custom_data'], dict) and info['custom_data']   # a map, not null
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert topics[m.ROBOT_TOPIC]['message_count'] == 20
    assert topics[m.CMD_TOPIC]['message_count'] == 10
    meta = topics[m.ROBOT_TOPIC]['topic_metadata']
    assert meta['type'] == m.POSE_STAMPED
    assert meta['serialization_format'] == 'cdr'
    assert meta['type_description_hash'].startswith('RIHS01_')
    (qos,) = meta['offered_qos_profiles']          # Jazzy (v9): a list of QoS maps
    assert qos['reliability'] == 'best_effort'
    assert qos['durability'] == 'volatile'
    assert qos['history'] == 'keep_last' and qos['depth'] == 5
    assert qos['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
    cmd_qos = topics[m.CMD_TOPIC]['topic_metadata']['offered_qos_profiles'][0]
    assert cmd_qos['reliability'] == 'reliable'
    # no leftovers of the atomic write
    assert sorted(p.name for p in tmp_path.iterdir()) == ['small']


def test_bag_reads_back_with_rosbags(tmp_path):
    bag = _write_small(tmp_path / 'small')
    with Reader(bag) as reader:
        got = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
    assert len(got) == 30
    poses = [m.read_pose(d) for topic, _t, d in got if topic == m.ROBOT_TOPIC]
    assert [p[2][0] for p in poses] == pytest.approx([0.1 * k for k in range(20)])
    cmds = [m.read_command(d, m.TWIST_STAMPED) for topic, _t, d in got if topic == m.CMD_TOPIC]
    assert cmds[3] == pytest.approx((0.5, -0.6))


def test_fast_mcap_scan_matches_rosbags(tmp_path):
    bag = _write_small(tmp_path / 'small')
    with Reader(bag) as reader:
        ref = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
    with Bag(bag) as b:
        assert b._scanned is not None          # the fast path was used
        got = [(topic, t, bytes(d)) for topic, t, d in b.messages(list(b.topics))]
        assert b.topics[m.ROBOT_TOPIC] == (m.POSE_STAMPED, 20)
    assert got == ref


def test_qos_from_an_rclpy_like_profile(tmp_path):
    enum = SimpleNamespace
    profile = SimpleNamespace(history=enum(value=1), depth=3, reliability=enum(value=2),
                              durability=enum(value=1), deadline=SimpleNamespace(nanoseconds=0),
                              lifespan=SimpleNamespace(nanoseconds=5_000_000_000),
                              liveliness=enum(value=1),
                              liveliness_lease_duration=SimpleNamespace(nanoseconds=0),
                              avoid_ros_namespace_conventions=False)
    with BagRecorder(tmp_path / 'q') as rec:
        rec.write('/x', m.FLOAT64, m.scalar(1.0), 5, profile)
    info = yaml.safe_load((tmp_path / 'q' / 'metadata.yaml').read_text())
    qos = info['rosbag2_bagfile_information']['topics_with_message_count'][0][
        'topic_metadata']['offered_qos_profiles'][0]
    assert (qos['history'], qos['depth'], qos['reliability'], qos['durability']) == \
        ('keep_last', 3, 'best_effort', 'transient_local')   # rmw enum values 1, 2, 1
    assert qos['lifespan'] == {'sec': 5, 'nsec': 0}


def test_recorder_errors_name_the_topic(tmp_path):
    with BagRecorder(tmp_path / 'e') as rec:
        rec.write('/a', m.FLOAT64, m.scalar(1.0), 1)
        with pytest.raises(RecorderError, match="'/a'.*Float64"):
            rec.add_topic('/a', m.INT8)
        with pytest.raises(RecorderError, match="'/b'.*no_such_msgs/msg/Thing"):
            rec.write('/b', 'no_such_msgs/Thing', b'', 2)
    with pytest.raises(RecorderError, match='exists already'):
        BagRecorder(tmp_path / 'e')


def test_failed_recording_leaves_no_bag(tmp_path):
    with pytest.raises(ZeroDivisionError):
        with BagRecorder(tmp_path / 'broken') as rec:
            rec.write('/a', m.FLOAT64, m.scalar(1.0), 1)
            1 / 0
    assert list(tmp_path.iterdir()) == []


def test_scalar_and_pose_codecs_agree_with_the_typestore():
    for v in (0.0, -1.5, 1e-300, 12345.678):
        assert m.scalar(v) == m.encode(m.TYPESTORE.types[m.FLOAT64](v), m.FLOAT64)
        assert m.read_scalar(m.scalar(v), m.FLOAT64) == v
    assert m.read_scalar(m.scalar(-1, m.INT8), m.INT8) == -1
    assert m.read_scalar(m.scalar('ped_3', m.STRING), m.STRING) == 'ped_3'
    values, label = m.read_float_array(m.float_array([0.5, -2.0], 'a,b'))
    assert values == [0.5, -2.0] and label == 'a,b'
    types = m.TYPESTORE.types
    for text in ('', 'a', 'ped_12', 'human_1,human_2'):
        assert m.scalar(text, m.STRING) == m.encode(types[m.STRING](text), m.STRING)
        for vals in ([], [0.5], [0.5, -2.0, 3.0]):
            dim = types['std_msgs/msg/MultiArrayDimension'](text, len(vals), len(vals))
            layout = types['std_msgs/msg/MultiArrayLayout']([dim], 0)
            ref = types[m.FLOAT64_ARRAY](layout, np.asarray(vals, dtype=np.float64))
            assert m.float_array(vals, text) == m.encode(ref, m.FLOAT64_ARRAY)
        for ns in (0, 1_767_225_600_123_456_789):
            header = types['std_msgs/msg/Header'](
                types['builtin_interfaces/msg/Time'](ns // 10**9, ns % 10**9), text)
            vec = types['geometry_msgs/msg/Vector3']
            twist = types[m.TWIST](vec(0.5, 0.0, 0.0), vec(0.0, 0.0, -0.25))
            assert m.twist_stamped(ns, text, 0.5, -0.25) == \
                m.encode(types[m.TWIST_STAMPED](header, twist), m.TWIST_STAMPED)
    for v in (-3, 0, 127):
        assert m.scalar(v, m.INT8) == m.encode(types[m.INT8](v), m.INT8)
    for frame in ('', 'w', 'world', 'abcdefgh', 'a_much_longer_frame_name'):
        data = m.pose_stamped(1_767_225_600_123_456_789, frame, (1.0, -2.0, 3.5),
                              (0.1, 0.2, 0.3, 0.9))
        assert read_pose_fast(data) == m.read_pose(data)
        assert read_pose_fast(data)[0] == 1_767_225_600_123_456_789


def test_truncated_and_garbage_mcap_are_reported(tmp_path):
    bag = _write_small(tmp_path / 'small')
    data = (bag / 'small.mcap').read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:len(data) // 2])
    with pytest.raises(mcapscan.McapError, match='truncated'):
        mcapscan.scan(cut)
    with pytest.raises(BagError, match='cut.mcap.*truncated'):
        Bag(cut)
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'not an mcap file at all' * 10)
    with pytest.raises(BagError, match='junk.mcap'):
        Bag(junk)
    with pytest.raises(BagError, match='does not exist'):
        Bag(tmp_path / 'nothing_here')


def test_bagio_does_not_import_rclpy():
    code = ('import sys, friwalk_socnav.bagio.replay, friwalk_socnav.bagio.make_samples, '
            'friwalk_socnav.cli.replay; print("rclpy" in sys.modules)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == 'False'


# --- pose rules -------------------------------------------------------------------------------

def test_y_up_mapping_is_the_optitrack_rotation():
    pos, q = pf.y_up_to_z_up((1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0))
    assert pos == (1.0, -3.0, 2.0)
    # identity orientation in Y-up becomes a +90 deg rotation about x
    assert q == pytest.approx((math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)))
    for yaw in (-2.5, -0.3, 0.0, 1.0, 3.0):
        p_up, q_up = pf.z_up_to_y_up((0.4, -1.2, 1.7), pf.quaternion_of_yaw(yaw))
        assert p_up == pytest.approx((0.4, 1.7, 1.2))
        back_p, back_q = pf.y_up_to_z_up(p_up, q_up)
        assert back_p == pytest.approx((0.4, -1.2, 1.7))
        assert pf.yaw_of(back_q) == pytest.approx(yaw)


def test_check_pose_reasons():
    ok = ((1.0, 2.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    assert pf.check_pose(1.0, *ok, 'world', 'world', 0.5) is None
    assert pf.check_pose(1.0, (math.nan, 0, 0), ok[1], 'world', '', None) == 'nan'
    assert pf.check_pose(math.inf, *ok, 'world', '', None) == 'nan'
    assert pf.check_pose(1.0, ok[0], (0, 0, 0, 0), 'world', '', None) == 'quaternion'
    assert pf.check_pose(1.0, ok[0], (0, 0, 0, 1.01), 'world', '', None) == 'quaternion'
    assert pf.check_pose(1.0, *ok, 'map', 'world', None) == 'frame'
    assert pf.check_pose(1.0, *ok, 'map', '', None) is None
    assert pf.check_pose(1.0, *ok, 'world', 'world', 1.0) == 'duplicate'
    assert pf.check_pose(1.0, *ok, 'world', 'world', 1.5) == 'backwards'
    assert 'not unit' in pf.explain('quaternion', 1.0, (0, 0, 0, 2), 'w', 'w', None)
    assert pf.age_problem(10.0, 9.9, 0.2) is None
    assert pf.age_problem(10.0, 9.7, 0.2) == 'stale'
    assert pf.age_problem(10.0, 10.3, 0.2) == 'future'


def test_pose_track_counts_and_estimates_velocity():
    track = pf.PoseTrack('h', pf.PoseRules(frame_id=''))
    q = pf.quaternion_of_yaw(0.5)
    for k in range(50):
        assert track.offer(0.02 * k, (0.8 * 0.02 * k, 0.0, 0.0), q, 'mocap') is None
    assert track.offer(0.98, (0.8 * 0.98, 0.0, 0.0), q, 'mocap') == 'duplicate'
    assert track.offer(0.5, (0.0, 0.0, 0.0), q, 'mocap') == 'backwards'
    assert track.state.vx == pytest.approx(0.8) and track.state.vy == pytest.approx(0.0)
    assert track.state.yaw == pytest.approx(0.5)
    assert track.accepted == 50
    assert track.skipped['duplicate'] == 1 and track.skipped['backwards'] == 1
    with pytest.raises(ValueError, match='stale_timeout'):
        pf.PoseRules(stale_timeout=0.0)
    with pytest.raises(ValueError, match='up_axis'):
        pf.PoseRules(up_axis='x')


def test_bags_read_with_the_reference_mcap_reader(tmp_path):
    """The mcap package (Foxglove's reader) agrees with metadata.yaml on every sample bag."""
    from pathlib import Path
    from mcap.reader import make_reader
    bags = sorted(p for p in (Path(__file__).resolve().parent.parent / 'bags').iterdir()
                  if (p / 'metadata.yaml').exists())
    bags.append(_write_small(tmp_path / 'small'))
    for bag in bags:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())[
            'rosbag2_bagfile_information']
        (name,) = info['relative_file_paths']
        with open(bag / name, 'rb') as fh:
            reader = make_reader(fh)
            summary = reader.get_summary()
            assert reader.get_header().profile == 'ros2'
            per_topic = {}
            for _schema, channel, _msg in reader.iter_messages():
                per_topic[channel.topic] = per_topic.get(channel.topic, 0) + 1
        expected = {t['topic_metadata']['name']: t['message_count']
                    for t in info['topics_with_message_count']}
        assert per_topic == {k: v for k, v in expected.items() if v}, bag.name
        assert summary.statistics.message_count == info['message_count'], bag.name
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert yaml.safe_load(channel.metadata['offered_qos_profiles']), bag.name


def test_recorded_chunks_carry_crcs_that_catch_a_damaged_pose(tmp_path):
    """Recorded chunks carry their CRC: mcap's reader validates it, a flip is refused."""
    from mcap.reader import make_reader
    from mcap.stream_reader import CRCValidationError
    bag = _write_small(tmp_path / 'small')
    path = bag / 'small.mcap'
    with open(path, 'rb') as fh:
        reader = make_reader(fh, validate_crcs=True)
        assert len(list(reader.iter_messages())) == 30
        chunks = list(reader.get_summary().chunk_indexes)
    assert chunks
    data = bytearray(path.read_bytes())
    data[chunks[0].chunk_start_offset + chunks[0].chunk_length - 20] ^= 0x04   # last pose
    path.write_bytes(data)
    with open(path, 'rb') as fh, pytest.raises(CRCValidationError):
        list(make_reader(fh, validate_crcs=True).iter_messages())
    with pytest.raises(BagError, match='small.*fails its CRC check'):
        Bag(bag)


def test_run_bags_and_the_live_sample_hold_the_ovals_markers():
    """Foxglove shows the limit cycle: every sample bag of a run has /planner/ovals."""
    bags = Path(__file__).resolve().parent.parent / 'bags'
    for name in ('sim_head_on', 'sim_crossing', 'real_crowds_zara01', 'live_head_on'):
        with Reader(bags / name) as reader:
            assert reader.ros_distro == 'jazzy', name
            conns = [c for c in reader.connections if c.topic == m.OVALS_TOPIC]
            assert conns and conns[0].msgtype == m.MARKER_ARRAY, name
            scenes = [m.decode(raw, m.MARKER_ARRAY) for _c, _t, raw in
                      reader.messages(connections=conns)]
        ovals = [k for s in scenes for k in s.markers if k.ns == 'ovals']
        assert ovals and all(len(k.points) > 10 and k.header.frame_id == m.MOCAP_FRAME
                             for k in ovals), name
        assert any(k.ns == 'attended' for s in scenes for k in s.markers), name
        with Reader(bags / name) as reader:       # and the stage that decided every command
            conns = [c for c in reader.connections if c.topic == m.INTERNAL_TOPICS['reason'][0]]
            assert conns and conns[0].msgtype == m.STRING, name
            said = {m.decode(raw, m.STRING).data for _c, _t, raw in
                    reader.messages(connections=conns)}
        assert 'field' in said, (name, said)
