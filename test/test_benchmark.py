"""Tests of the `benchmark` CLI: the JSON it writes (no timing thresholds: machines differ)."""

import json
import math

from friwalk_socnav.cli import benchmark
import numpy as np
import pytest

COUNTS = ('1', '10', '100', '1000')
METHODS = ('opinion', 'ovals', 'proposed')


def run_cli(argv):
    try:
        return benchmark.main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code


pytestmark = pytest.mark.slow     # the benchmark's quick run takes 5 s


def positive(value):
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


@pytest.fixture(scope='module')
def result(tmp_path_factory):
    path = tmp_path_factory.mktemp('bench') / 'bench.json'
    assert run_cli(['--quick', '--json', path, '--jobs', 2, '--compare-scenarios', 2]) == 0
    return json.loads(path.read_text())


def test_json_has_the_documented_keys_with_positive_numbers(result):
    assert set(result['controller_step_us']) == set(COUNTS)
    assert all(positive(result['controller_step_us'][c]) for c in COUNTS)
    assert positive(result['sim_robot_steps_per_s'])
    for m in METHODS:
        assert set(result['controller_step_us_by_method'][m]) == set(COUNTS)
        assert all(positive(v) for v in result['controller_step_us_by_method'][m].values())
        assert positive(result['sim_robot_steps_per_s_by_method'][m])
    assert result['controller_step_us'] == result['controller_step_us_by_method']['proposed']
    assert result['sim_robot_steps_per_s'] == result['sim_robot_steps_per_s_by_method'][
        'proposed']
    compare = result['compare']
    assert compare['scenarios_measured'] == 2 and compare['jobs'] == 2
    assert positive(compare['scenarios_per_s'])
    assert positive(compare['scenarios_per_s_serial'])
    assert positive(compare['scenarios_per_s_steady'])
    # the worker start is measured and the extrapolation is the better of the two estimates
    assert positive(compare['worker_startup_s'])
    serial_estimate = 1000.0 / compare['scenarios_per_s_serial']
    parallel_estimate = compare['worker_startup_s'] + 1000.0 / compare['scenarios_per_s_steady']
    assert math.isclose(compare['extrapolated_1000_scenarios_s'],
                        min(serial_estimate, parallel_estimate))
    assert result['quick'] is True
    assert positive(result['startup']['import_cached_s'])
    assert result['startup']['import_compiling_s'] is None        # not measured when quick


def test_more_humans_put_some_inside_ovals(result):
    """The placement is realistic: with 1000 humans in the square some are inside ovals."""
    inside = result['humans_inside_ovals_mean']
    assert inside['1000'] > inside['10'] >= 0.0
    assert inside['1000'] < 1000


def test_random_humans_fill_the_square_and_keep_clear():
    rng = np.random.default_rng(1)
    humans = benchmark.random_humans(rng, 500)
    xy = np.array([(h.x, h.y) for h in humans])
    half = benchmark.SQUARE / 2
    assert np.all(np.abs(xy) <= half)
    assert np.min(np.hypot(xy[:, 0], xy[:, 1])) >= benchmark.MIN_CLEARANCE
    assert xy[:, 0].min() < -0.8 * half and xy[:, 0].max() > 0.8 * half
    speeds = np.array([h.speed for h in humans])
    assert np.all((speeds >= 0.3) & (speeds <= 1.2))


@pytest.mark.parametrize('argv,needle', [
    (['--jobs', '0'], '--jobs'),
    (['--compare-scenarios', 'x'], '--compare-scenarios'),
    (['--json', '/no/such/folder/out.json'], '/no/such/folder'),
    (['--fast'], '--fast'),
])
def test_bad_arguments_exit_2(capsys, argv, needle):
    assert run_cli(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and 'Traceback' not in err


def test_benchmark_crowds_walk_with_stamps_and_change_only_between_blocks():
    from friwalk_socnav.cli.benchmark import moving_scenes
    scenes = moving_scenes(np.random.default_rng(3), 5, 120, 0.02, block=50)
    assert [k for k, (new, _r, _h) in enumerate(scenes) if new] == [0, 50, 100]
    for (_n0, r0, h0), (new, r1, h1) in zip(scenes, scenes[1:]):
        if new:
            continue
        assert r1.stamp == pytest.approx(r0.stamp + 0.02) and r1.x == pytest.approx(r0.x + 0.01)
        for a, b in zip(h0, h1):      # the same person, 0.02 s later at its velocity
            assert b.stamp == pytest.approx(a.stamp + 0.02)
            assert (b.x, b.y) == pytest.approx((a.x + 0.02 * a.vx, a.y + 0.02 * a.vy))
