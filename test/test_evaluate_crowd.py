"""Tests of the ETH/UCY loader, the crowd window protocol and `evaluate crowd`."""

import json
import math
import os
from pathlib import Path

from friwalk_socnav import datasets
from friwalk_socnav.cli import evaluate
from friwalk_socnav.core.humans import make_human
import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
PROTOCOL = datasets.CROWD_PROTOCOL
METHODS = ('opinion', 'ovals', 'proposed')


def run_cli(argv):
    try:
        return evaluate.main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code


def synthetic_crowd(path, seconds=90.0, people=8, seed=0):
    """
    Write a small recording: people walking straight lines across a 12 m square.

    Each person is in view for a random part of the recording; frames step by 10 (0.4 s).
    Returns {ped_id: [(frame, x, y), ...]} as written.
    """
    rng = np.random.default_rng(seed)
    frames = np.arange(0, int(seconds / 0.04) + 1, 10)
    rows, truth = [], {}
    for pid in range(1, people + 1):
        first = int(rng.integers(0, len(frames) // 3))
        last = int(rng.integers(2 * len(frames) // 3, len(frames)))
        x0, y0 = rng.uniform(0.0, 12.0, size=2)
        heading = rng.uniform(-math.pi, math.pi)
        speed = rng.uniform(0.05, 0.15)   # m per 0.4 s frame step: slow strollers
        track = []
        for k, f in enumerate(frames[first:last + 1]):
            x = x0 + speed * k * math.cos(heading)
            y = y0 + speed * k * math.sin(heading)
            track.append((int(f), x, y))
            rows.append((int(f), pid, x, y))
        truth[str(pid)] = track
    rows.sort()
    path.write_text(''.join(f'{f}.0\t{p}.0\t{x:.6f}\t{y:.6f}\n' for f, p, x, y in rows))
    return truth


def test_loader_returns_timed_tracks_per_pedestrian(tmp_path):
    path = tmp_path / 'crowd.txt'
    truth = synthetic_crowd(path)
    peds = datasets.load_pedestrians(path)
    assert [p.ped_id for p in peds] == sorted(truth, key=int)
    for p in peds:
        track = truth[p.ped_id]
        assert np.allclose(p.t, [f * datasets.FRAME_PERIOD for f, _, _ in track])
        assert np.allclose(p.x, [x for _, x, _ in track], atol=1e-6)
        assert np.allclose(p.y, [y for _, _, y in track], atol=1e-6)
        assert np.all(np.diff(p.t) > 0)
    # frame ids step by 10 for 0.4 s
    assert math.isclose(peds[0].t[1] - peds[0].t[0], 0.4)


@pytest.mark.parametrize('bad,why', [
    ('10\t1.0\t2.0\n', '4 fields'),
    ('10\t1.0\tnorth\t2.0\n', 'numbers'),
    ('10\t1.0\tnan\t2.0\n', 'finite'),
    ('0\t1.0\t5.0\t5.0\n', 'twice'),
])
def test_loader_names_file_and_line_of_a_malformed_line(tmp_path, bad, why):
    path = tmp_path / 'bad.txt'
    path.write_text('0\t1.0\t1.0\t1.0\n0\t2.0\t3.0\t1.0\n' + bad)
    with pytest.raises(datasets.DatasetError) as err:
        datasets.load_pedestrians(path)
    assert f'{path}:3' in str(err.value) and why in str(err.value)


def test_loader_errors_for_missing_and_empty_files(tmp_path):
    with pytest.raises(datasets.DatasetError, match='missing.txt'):
        datasets.load_pedestrians(tmp_path / 'missing.txt')
    (tmp_path / 'empty.txt').write_text('\n')
    with pytest.raises(datasets.DatasetError, match='empty.txt'):
        datasets.load_pedestrians(tmp_path / 'empty.txt')


def test_windows_follow_the_protocol(tmp_path):
    path = tmp_path / 'crowd.txt'
    synthetic_crowd(path, people=10, seed=2)
    peds = datasets.load_pedestrians(path)
    first, last = datasets.time_span(peds)
    windows = datasets.crowd_scenarios(peds, 12, seed=5, source='crowd.txt')
    assert [w.name for w in windows] == [f'crowd_{k:04d}' for k in range(12)]
    for w in windows:
        assert w.duration == PROTOCOL['duration']
        sx, sy, yaw = w.robot_start
        gx, gy = w.goal
        assert math.isclose(math.hypot(gx - sx, gy - sy), PROTOCOL['path_length'])
        assert math.isclose(math.atan2(gy - sy, gx - sx), yaw, abs_tol=1e-9)
        t0 = float(w.description.split('t0=')[1].split(' s')[0])
        assert first - 0.01 <= t0 <= last - PROTOCOL['duration'] + 0.01
        # the path's middle is the centroid of the pedestrians present at the window's middle
        mid = t0 + PROTOCOL['duration'] / 2
        at_mid = [p.position(mid) for p in peds if p.present(mid)]
        assert len(at_mid) >= PROTOCOL['min_present_at_middle']
        assert math.isclose((sx + gx) / 2, np.mean([a for a, _ in at_mid]), abs_tol=1e-4)
        assert math.isclose((sy + gy) / 2, np.mean([b for _, b in at_mid]), abs_tol=1e-4)
        # humans: replayed, window time from 0, clear of the robot's start at t = 0
        annotated = [p for p in peds if p.t[0] <= t0 + w.duration and p.t[-1] >= t0]
        assert 0 < len(w.humans) <= len(annotated)
        for h in w.humans:
            assert h['model'] == 'replay'
            assert min(h['t']) >= -1e-9 and max(h['t']) <= w.duration + 1e-9
            model = make_human(h)
            if model.present(0.0):
                s = model.start()
                assert math.hypot(s.x - sx, s.y - sy) >= PROTOCOL['min_start_clearance']


def test_windows_replay_the_recorded_positions(tmp_path):
    path = tmp_path / 'crowd.txt'
    synthetic_crowd(path, people=6, seed=4)
    peds = {p.ped_id: p for p in datasets.load_pedestrians(path)}
    first, last = datasets.time_span(list(peds.values()))
    t0 = first + 0.37 * (last - first - PROTOCOL['duration'])
    w = datasets.window_at(list(peds.values()), t0, 0.3)
    assert w is not None
    annotated = [p for p in peds.values()
                 if p.t[0] < t0 + w.duration and p.t[-1] > t0 and len(p.t) > 1]
    assert sorted(h['name'] for h in w.humans) == sorted(f'ped_{p.ped_id}' for p in annotated)
    for h in w.humans:
        ped = peds[h['name'].removeprefix('ped_')]
        model = make_human(h)
        for t in np.linspace(min(h['t']), max(h['t']), 7):
            state = model.step(None, None, t - 0.02, 0.02)
            assert np.allclose((state.x, state.y), ped.position(t + t0), atol=1e-9)
        assert math.isclose(min(h['t']), max(ped.t[0] - t0, 0.0), abs_tol=1e-9)


def test_windows_are_a_deterministic_prefix(tmp_path):
    path = tmp_path / 'crowd.txt'
    synthetic_crowd(path)
    peds = datasets.load_pedestrians(path)
    long = datasets.crowd_scenarios(peds, 5, seed=9)
    short = datasets.crowd_scenarios(peds, 3, seed=9)
    assert [w.description for w in short] == [w.description for w in long[:3]]
    assert [w.description for w in datasets.crowd_scenarios(peds, 3, seed=10)] != \
        [w.description for w in short]


def test_a_window_with_one_pedestrian_is_excluded(tmp_path):
    path = tmp_path / 'alone.txt'
    path.write_text(''.join(f'{f}\t1\t{0.01 * f:.3f}\t0.0\n' for f in range(0, 2000, 10)))
    peds = datasets.load_pedestrians(path)
    stats = {}
    with pytest.raises(datasets.DatasetError, match='no valid window'):
        datasets.crowd_scenarios(peds, 1, seed=0, source='alone.txt', stats=stats)
    assert stats == {'few_pedestrians': PROTOCOL['max_draws']}


def test_a_pedestrian_at_the_start_excludes_the_window(tmp_path):
    """
    Exclude windows whose start has a pedestrian within the clearance.

    Two people standing still 1.5 m apart: the start, 4 m from their centroid, is clear. With
    a ring of people on the 4 m circle around the centroid every start is blocked.
    """
    frames = range(0, 2000, 10)
    base = [(1, -0.75, 0.0), (2, 0.75, 0.0)]
    path = tmp_path / 'still.txt'
    path.write_text(''.join(f'{f}\t{p}\t{x}\t{y}\n' for f in frames for p, x, y in base))
    w = datasets.crowd_scenarios(datasets.load_pedestrians(path), 1, seed=0)[0]
    sx, sy, _ = w.robot_start
    assert math.isclose(math.hypot(sx, sy), PROTOCOL['path_length'] / 2, abs_tol=1e-9)
    # a ring of people at the start radius blocks every direction
    ring = [(10 + k, 4.0 * math.cos(k * 0.2), 4.0 * math.sin(k * 0.2)) for k in range(32)]
    far = [(p, x * 100, y) for p, x, y in base]   # keep the centroid at the origin
    path.write_text(''.join(f'{f}\t{p}\t{x}\t{y}\n' for f in frames for p, x, y in far + ring))
    stats = {}
    with pytest.raises(datasets.DatasetError, match='no valid window'):
        datasets.crowd_scenarios(datasets.load_pedestrians(path), 1, seed=0, stats=stats)
    assert stats == {'blocked_start': PROTOCOL['max_draws']}


def test_recording_shorter_than_a_window_is_an_error(tmp_path):
    path = tmp_path / 'short.txt'
    path.write_text(''.join(f'{f}\t{p}\t{p}.0\t0.0\n' for f in range(0, 200, 10)
                            for p in (1, 2)))
    with pytest.raises(datasets.DatasetError, match='shorter'):
        datasets.crowd_scenarios(datasets.load_pedestrians(path), 1, seed=0, source='short.txt')


@pytest.mark.slow
def test_crowd_cli_on_a_synthetic_file(tmp_path):
    path = tmp_path / 'crowd.txt'
    synthetic_crowd(path)
    out1, out2 = tmp_path / 'a', tmp_path / 'b'
    args = ['crowd', path, '--runs', 3, '--seed', 2, '--jobs', 1]
    assert run_cli(args + ['--out', out1]) == 0
    assert run_cli(args + ['--out', out2]) == 0
    assert (out1 / 'results.json').read_bytes() == (out2 / 'results.json').read_bytes()
    doc = json.loads((out1 / 'results.json').read_text())
    assert doc['command'] == 'crowd' and doc['seed'] == 2 and doc['n'] == 3
    assert doc['file']['name'] == 'crowd.txt'
    assert doc['file']['pedestrians'] == len(datasets.load_pedestrians(path))
    counted = {}
    datasets.crowd_scenarios(datasets.load_pedestrians(path), 3, 2, stats=counted)
    assert doc['excluded_windows'] == {'few_pedestrians': counted.get('few_pedestrians', 0),
                                       'blocked_start': counted.get('blocked_start', 0)}
    assert set(doc['methods']) == set(METHODS)
    expected = datasets.crowd_scenarios(datasets.load_pedestrians(path), 3, 2,
                                        source='crowd.txt')
    assert [s['description'] for s in doc['scenarios']] == [w.description for w in expected]
    for m in METHODS:
        assert doc['methods'][m]['runs'] == 3
        assert {'successes', 'collisions', 'path_increase_pct_mean', 'min_distance_mean'} <= \
            set(doc['methods'][m])
        assert all(set(s['methods']) == set(METHODS) for s in doc['scenarios'])
    assert (out1 / 'table.md').is_file()
    assert (out1 / 'comparison.png').read_bytes()[:4] == b'\x89PNG'
    # nothing depends on where the file is: the path is not in the results
    assert str(tmp_path) not in (out1 / 'results.json').read_text()


@pytest.mark.parametrize('content,line', [
    ('0\t1\t0.0\t0.0\n10\t1\t0.1\n', 2),
    ('0\t1\t0.0\t0.0\n\n10\t1\t0.1\t0.0\n20\t1\tx\t0.0\n', 4),
])
def test_crowd_cli_malformed_file_exits_2(tmp_path, capsys, content, line):
    path = tmp_path / 'broken.txt'
    path.write_text(content)
    assert run_cli(['crowd', path, '--out', tmp_path / 'out']) == 2
    err = capsys.readouterr().err
    assert f'{path}:{line}' in err and 'Traceback' not in err
    assert len(err.strip().splitlines()) == 1


def _zara01():
    """Return crowds_zara01.txt where `make results` finds it ($FRIWALK_PEDESTRIANS), or None."""
    path = Path(os.environ.get('FRIWALK_PEDESTRIANS', REPO / '..' / 'shared' / 'data' /
                               'pedestrians' / 'crowds_zara01.txt'))
    return path if path.is_file() else None


@pytest.mark.slow
@pytest.mark.skipif(_zara01() is None, reason='crowds_zara01.txt not found (FRIWALK_PEDESTRIANS)')
def test_crowd_cli_on_the_real_file(tmp_path):
    path = _zara01()
    assert run_cli(['crowd', path, '--runs', 2, '--seed', 0, '--jobs', 1,
                    '--out', tmp_path]) == 0
    doc = json.loads((tmp_path / 'results.json').read_text())
    ids = {line.split()[1] for line in path.read_text().splitlines() if line.strip()}
    assert doc['file']['pedestrians'] == len(ids)
    assert len(doc['scenarios']) == 2
    for m in METHODS:
        assert doc['methods'][m]['runs'] == 2
        for s in doc['scenarios']:
            assert s['methods'][m]['min_distance'] is not None
