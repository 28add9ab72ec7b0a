"""Tracking noise on the humans' poses in simulation (core/tracking_noise.py), --tracking-noise."""
from dataclasses import replace
import json
import math

from friwalk_socnav.cli import evaluate
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import paper_scenarios, random_scenarios
from friwalk_socnav.core.simulation import simulate
from friwalk_socnav.core.tracking_noise import (NoisyTracker, parse_tracking_noise,
                                                TrackingNoise)
from friwalk_socnav.core.types import BodyState
from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

DT = 0.02


def offsets(noise, yaw, key='h', run='r', steps=500):
    """Seen minus true position of a body standing at the origin facing yaw: (along, across)."""
    tracker = NoisyTracker(noise, run)
    state = BodyState(0.0, 0.0, yaw)
    rows = []
    for k in range(steps):
        seen = tracker.seen(key, state, k * DT)
        rows.append((seen.x * math.cos(yaw) + seen.y * math.sin(yaw),
                     -seen.x * math.sin(yaw) + seen.y * math.cos(yaw)))
    return np.array(rows)


@settings(max_examples=25)
@given(st.floats(-math.pi, math.pi), st.floats(0.005, 0.05))
def test_the_sway_is_across_the_walking_direction_with_its_amplitude(yaw, sway):
    d = offsets(TrackingNoise(sway=sway, frequency=0.9, sigma=0.0), yaw)
    assert np.max(np.abs(d[:, 0])) < 1e-12
    # 500 samples of 0.02 s cover 9 strides: the peak is reached to within the sampling
    assert sway * 0.99 < np.max(np.abs(d[:, 1])) <= sway + 1e-12


def test_the_sway_has_the_stride_frequency():
    d = offsets(TrackingNoise(sway=0.02, frequency=0.9, sigma=0.0), 0.3, steps=5000)
    spectrum = np.abs(np.fft.rfft(d[:, 1]))
    peak = np.fft.rfftfreq(len(d), DT)[int(np.argmax(spectrum))]
    assert peak == pytest.approx(0.9, abs=0.01)


def test_white_noise_has_its_standard_deviation_on_each_axis():
    d = offsets(TrackingNoise(sway=0.0, sigma=0.01), 1.0, steps=20000)
    assert np.std(d, axis=0) == pytest.approx([0.01, 0.01], rel=0.03)
    assert np.mean(d, axis=0) == pytest.approx([0.0, 0.0], abs=5e-4)


def test_the_robot_and_a_second_walker_stay_exact():
    tracker = NoisyTracker(TrackingNoise(sway=0.05, sigma=0.05), 'run')
    state = BodyState(1.0, 2.0, 0.5)
    for key in ('robot', 'agent'):
        assert tracker.seen(key, state, 1.234) == state


def test_the_draws_depend_on_the_seed_the_run_and_the_body_only():
    noise = TrackingNoise(sway=0.02, sigma=0.003, seed=4)
    a = offsets(noise, 0.2, key=3, run='random_0001')
    assert np.array_equal(a, offsets(noise, 0.2, key=3, run='random_0001'))
    for other in (offsets(replace(noise, seed=5), 0.2, key=3, run='random_0001'),
                  offsets(noise, 0.2, key=4, run='random_0001'),
                  offsets(noise, 0.2, key=3, run='random_0002')):
        assert not np.allclose(a, other)


def test_no_noise_leaves_a_run_exactly_as_it_was():
    scenario = random_scenarios(1, 3, humans='erratic')[0]
    exact = simulate(scenario, Params())
    for noise in (None, TrackingNoise(sway=0.0, sigma=0.0)):
        run = simulate(replace(scenario, tracking_noise=noise), Params())
        assert np.array_equal(run.robot, exact.robot)


def test_the_planner_sees_the_noise_and_the_metrics_the_truth():
    scenario = paper_scenarios()['head_on']     # a scripted human: its path is fixed
    exact = simulate(scenario, Params())
    noisy = simulate(replace(scenario, tracking_noise=TrackingNoise(sway=0.03, sigma=0.005)),
                     Params())
    n = min(len(noisy.t), len(exact.t))
    assert np.array_equal(noisy.humans[:n], exact.humans[:n])
    assert not np.allclose(noisy.robot[:n], exact.robot[:n])
    true_min = np.min(np.hypot(noisy.robot[:, 0] - noisy.humans[:, 0, 0],
                               noisy.robot[:, 1] - noisy.humans[:, 0, 1]))
    assert noisy.metrics['min_distance'] == pytest.approx(true_min, abs=1e-12)


@pytest.mark.parametrize('text, words', [
    ('-0.01', ['sway', '>= 0']),
    ('0.02,nan', ['sigma']),
    ('0.02,0.002,0', ['frequency', '> 0']),
    ('0.02,a', ['not numbers']),
    ('0.02,0.1,1,2', ['SWAY[,SIGMA[,FREQUENCY]]']),
    ('', ['SWAY[,SIGMA[,FREQUENCY]]']),
])
def test_bad_noise_settings_name_the_field(text, words):
    with pytest.raises(ValueError) as info:
        parse_tracking_noise(text)
    assert all(w in str(info.value) for w in words)


def test_parse_reads_sway_sigma_and_frequency():
    assert parse_tracking_noise('0.02') == TrackingNoise(sway=0.02, sigma=0.0)
    assert parse_tracking_noise('0.02,0.002,1.1', seed=7) == \
        TrackingNoise(sway=0.02, sigma=0.002, frequency=1.1, seed=7)
    assert not parse_tracking_noise('0').active


@pytest.mark.slow
def test_compare_with_tracking_noise_records_it_and_says_so(tmp_path, capsys):
    out = tmp_path / 'c'
    assert evaluate.main(['compare', '--scenarios', '2', '--seed', '3', '--jobs', '1',
                          '--tracking-noise', '0.02,0.002', '--out', str(out)]) == 0
    doc = json.loads((out / 'results.json').read_text())
    assert doc['tracking_noise'] == {'sway': 0.02, 'sigma': 0.002, 'frequency': 0.9,
                                     'seed': 3}
    assert 'tracking noise (gait sway 0.02 m' in (out / 'table.md').read_text()
    exact = tmp_path / 'e'
    assert evaluate.main(['compare', '--scenarios', '2', '--seed', '3', '--jobs', '1',
                          '--out', str(exact)]) == 0
    plain = json.loads((exact / 'results.json').read_text())
    assert plain['tracking_noise'] is None
    assert plain['methods'] != doc['methods']
    zero = tmp_path / 'z'
    assert evaluate.main(['compare', '--scenarios', '2', '--seed', '3', '--jobs', '1',
                          '--tracking-noise', '0', '--out', str(zero)]) == 0
    assert (zero / 'results.json').read_bytes() == (exact / 'results.json').read_bytes()


def test_a_bad_tracking_noise_option_is_one_line_and_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        evaluate.main(['compare', '--tracking-noise', '0.02,x', '--out', str(tmp_path / 'o')])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and '--tracking-noise' in err and 'not numbers' in err
