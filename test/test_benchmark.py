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
