"""
Replay refuses what is not a regular file, and sizes its memory by the messages (issue 28).

A FIFO given as the .mcap used to block forever, a .mcap symlinked to /dev/zero ended in a
MemoryError traceback, and a sparse bag whose many topics span hours asked for arrays of
span x topics up front.
"""
import os
import socket

from friwalk_socnav.bagio import messages as m
from friwalk_socnav.bagio.recorder import BagRecorder
from friwalk_socnav.bagio.replay import replay, ReplayOptions
from friwalk_socnav.cli.replay import main
import pytest


def _refused(capsys, bag, out):
    """Run replay; assert exit 2 and one stderr line; return it."""
    assert main([str(bag), '--out', str(out), '--no-plot', '--goal', '5,0']) == 2
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith('replay: error: '), err
    assert 'Traceback' not in err
    return lines[0]


def test_fifo_as_the_mcap_is_refused_without_opening_it(tmp_path, capsys):
    fifo = tmp_path / 'live.mcap'
    os.mkfifo(fifo)
    line = _refused(capsys, fifo, tmp_path / 'out')    # opening it would block forever
    assert str(fifo) in line and 'a FIFO' in line and 'regular file' in line


def test_mcap_symlinked_to_dev_zero_is_refused(tmp_path, capsys):
    link = tmp_path / 'zero.mcap'
    link.symlink_to('/dev/zero')
    line = _refused(capsys, link, tmp_path / 'out')
    assert str(link) in line and 'character device' in line and '/dev/zero' in line


def test_socket_as_the_mcap_is_refused(tmp_path, capsys):
    path = tmp_path / 's.mcap'
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.bind(str(path))
        line = _refused(capsys, path, tmp_path / 'out')
    finally:
        sock.close()
    assert str(path) in line and 'a socket' in line


def test_fifo_as_metadata_or_storage_file_of_a_bag_directory_is_refused(tmp_path, capsys):
    bag = tmp_path / 'bag'
    bag.mkdir()
    os.mkfifo(bag / 'metadata.yaml')
    line = _refused(capsys, bag, tmp_path / 'out')
    assert 'metadata.yaml' in line and 'a FIFO' in line
    lone = tmp_path / 'lone'
    lone.mkdir()
    os.mkfifo(lone / 'lone_0.mcap')                 # no metadata.yaml: the .mcap is read
    line = _refused(capsys, lone, tmp_path / 'out2')
    assert 'lone_0.mcap' in line and 'a FIFO' in line


HOURS, TOPICS, RATE = 2.0, 60, 50.0
"""The sparse bag: its topics span hours, with few messages."""


def _sparse_bag(path):
    """Robot poses for 1 s, then one pose per human topic spread over HOURS, robot at the end."""
    t0 = 1_700_000_000 * 10**9
    q = (0.0, 0.0, 0.0, 1.0)
    span_ns = int(HOURS * 3600e9)
    with BagRecorder(path) as rec:
        for k in range(50):
            ns = t0 + k * 20_000_000
            rec.write(m.ROBOT_TOPIC, m.POSE_STAMPED, m.pose_stamped(ns, 'world', (-1, 0, 0), q),
                      ns, m.SENSOR_QOS)
        for i in range(TOPICS):
            ns = t0 + (i + 1) * span_ns // (TOPICS + 1)
            rec.write(f'/vrpn_mocap/h{i:02d}/pose', m.POSE_STAMPED,
                      m.pose_stamped(ns, 'world', (2.0, 0.5, 0), q), ns, m.SENSOR_QOS)
        ns = t0 + span_ns
        rec.write(m.ROBOT_TOPIC, m.POSE_STAMPED, m.pose_stamped(ns, 'world', (-1, 0, 0), q), ns,
                  m.SENSOR_QOS)
    return 50 + TOPICS + 1


@pytest.mark.parametrize('mode', ['open-loop', 'closed-loop'])
def test_sparse_bag_spanning_hours_with_many_topics_runs_in_bounded_memory(tmp_path, mode):
    n_msgs = _sparse_bag(tmp_path / 'sparse')
    result = replay(tmp_path / 'sparse', ReplayOptions(mode=mode, goal=(5.0, 0.0),
                                                       rate_hz=RATE))
    ticks = int(HOURS * 3600 * RATE) + 1
    # closed loop: the simulated robot stops the replay when it reaches the goal
    assert result.ticks_total == ticks if mode == 'open-loop' else result.ticks_total <= ticks
    assert len(result.human_names) == TOPICS
    dense = ticks * TOPICS * 3 * 8            # bytes the span x topics array would take
    # stored: the ticks near a message, each message keeping at most human_timeout of ticks
    near = n_msgs * (1.0 + 0.3) * RATE + 10
    assert len(result.t) <= near, len(result.t)
    assert result.humans.nbytes == len(result.t) * TOPICS * 3 * 8 < dense / 50
    print(f'{mode}: {len(result.t)} of {ticks} ticks stored, humans '
          f'{result.humans.nbytes / 1e6:.2f} MB (dense: {dense / 1e6:.0f} MB)')
    assert result.rho.shape == (len(result.t), TOPICS)
    # the idle ticks are counted, not lost
    held = result.metrics['held_ticks']
    stored = len(result.t)
    assert result.metrics['idle_ticks_not_stored'] == result.ticks_total - stored
    if mode == 'open-loop':
        assert sum(held.values()) + result.metrics['controller_steps'] >= ticks - 1
        assert result.t[-1] == pytest.approx(HOURS * 3600.0)
