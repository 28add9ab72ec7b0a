"""
Tests of the `evaluate` CLI: compare (Table I protocol) and scenario (the paper's scenarios).

The CLI runs in-process through main(argv) (fast); one test runs it as a process and one the
colcon-installed executable. Expected numbers come from the core, never from this file.
"""

import json
import math
import os
from pathlib import Path
import subprocess
import sys

from friwalk_socnav.cli import evaluate
from friwalk_socnav.core.metrics import summarize
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import paper_scenarios, random_scenarios
from friwalk_socnav.core.simulation import simulate, with_method
import pytest

REPO = Path(__file__).resolve().parent.parent
METHODS = ('opinion', 'ovals', 'proposed')
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
SUMMARY_KEYS = {'runs', 'successes', 'collisions', 'path_increase_pct_mean',
                'min_distance_mean'}


def run_cli(argv):
    """Run evaluate.main(argv); return its exit status (argparse's SystemExit included)."""
    try:
        return evaluate.main([str(a) for a in argv])
    except SystemExit as exc:
        return exc.code


def assert_png(path):
    data = Path(path).read_bytes()
    assert data[:8] == PNG_MAGIC, f'{path} is not a PNG'
    assert len(data) > 5000, f'{path} looks empty ({len(data)} bytes)'


def close(a, b, tol=2e-6):
    """Equal up to the CLI's rounding (None for NaN/missing on both sides)."""
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= tol * max(1.0, abs(b))


@pytest.fixture(scope='module')
def compare_out(tmp_path_factory):
    out = tmp_path_factory.mktemp('compare')
    assert run_cli(['compare', '--scenarios', 6, '--seed', 3, '--out', out, '--jobs', 1]) == 0
    return out


def test_compare_writes_table_results_and_plot(compare_out):
    for name in ('table.md', 'results.json', 'comparison.png'):
        assert (compare_out / name).is_file(), name
    assert_png(compare_out / 'comparison.png')
    doc = json.loads((compare_out / 'results.json').read_text())
    assert doc['seed'] == 3 and doc['n'] == 6
    assert set(doc['parameters']) == set(Params().flat())
    assert isinstance(doc['package_version'], str) and doc['package_version']
    assert set(doc['methods']) == set(METHODS)
    for m in METHODS:
        assert SUMMARY_KEYS <= set(doc['methods'][m]), m
        assert doc['methods'][m]['runs'] == 6
    assert len(doc['scenarios']) == 6


def test_compare_results_are_the_cores_runs(compare_out):
    """Per-scenario entries are the core's scenarios and metrics; summaries aggregate them."""
    doc = json.loads((compare_out / 'results.json').read_text())
    expected = random_scenarios(6, 3)
    assert [s['name'] for s in doc['scenarios']] == [s.name for s in expected]
    assert [s['description'] for s in doc['scenarios']] == [s.description for s in expected]
    first = simulate(expected[0], with_method(Params(), 'proposed')).metrics
    got = doc['scenarios'][0]['methods']['proposed']
    assert got['success'] == first['success']
    assert close(got['path_increase_pct'], first['path_increase_pct'])
    for m in METHODS:
        runs = [s['methods'][m] for s in doc['scenarios']]
        summary = doc['methods'][m]
        assert summary['successes'] == sum(r['success'] for r in runs)
        assert summary['collisions'] == sum(r['collision'] for r in runs)
        ours = summarize([{k: (math.nan if v is None else v) for k, v in r.items()}
                          for r in runs])
        assert close(summary['path_increase_pct_mean'], ours['path_increase_pct_mean'], 1e-5)
        assert close(summary['min_distance_mean'], ours['min_distance_mean'], 1e-5)


def test_compare_table_has_ours_beside_the_papers(compare_out):
    doc = json.loads((compare_out / 'results.json').read_text())
    table = (compare_out / 'table.md').read_text()
    for m in METHODS:
        paper = evaluate.PAPER_TABLE[m]
        ours = doc['methods'][m]
        row = next(line for line in table.splitlines()
                   if line.startswith(f'| {evaluate.METHOD_NAMES[m]} |'))
        assert f"{paper['path_increase_pct_mean']:.4f}" in row
        assert f"{paper['min_distance_mean']:.4f}" in row
        assert f"{ours['path_increase_pct_mean']:.4f}" in row
        assert f"{ours['min_distance_mean']:.4f}" in row
    assert evaluate.PAPER_TABLE['opinion']['path_increase_pct_mean'] == 2.9294
    assert evaluate.PAPER_TABLE['proposed']['min_distance_mean'] == 0.6117


@pytest.mark.slow
def test_compare_is_byte_identical_on_a_second_run(compare_out, tmp_path):
    """Same seed: same bytes (no timestamps, no dict-order or float-print drift)."""
    assert run_cli(['compare', '--scenarios', 6, '--seed', 3, '--out', tmp_path,
                    '--jobs', 1]) == 0
    for name in ('results.json', 'table.md'):
        assert (tmp_path / name).read_bytes() == (compare_out / name).read_bytes(), name


@pytest.mark.slow
def test_worker_processes_give_the_same_results_in_order(capsys):
    scenarios = random_scenarios(4, 8)
    serial = evaluate.run_batch(scenarios, Params(), jobs=1)
    parallel = evaluate.run_batch(scenarios, Params(), jobs=2)
    assert 'on 2 processes' in capsys.readouterr().err
    assert evaluate.clean(parallel) == evaluate.clean(serial)
    assert [len(v) for v in parallel.values()] == [4, 4, 4]


def test_small_compare_sets_skip_the_worker_start(tmp_path, capsys):
    assert run_cli(['compare', '--scenarios', 2, '--out', tmp_path, '--jobs', 2]) == 0
    assert 'on 1 process' in capsys.readouterr().err


def test_compare_seed_changes_the_scenarios(compare_out, tmp_path):
    assert run_cli(['compare', '--scenarios', 2, '--seed', 4, '--out', tmp_path,
                    '--jobs', 1]) == 0
    other = json.loads((tmp_path / 'results.json').read_text())
    ours = json.loads((compare_out / 'results.json').read_text())
    assert [s['description'] for s in other['scenarios']] != \
        [s['description'] for s in ours['scenarios'][:2]]


def _write_params(path, values):
    lines = ['planner:', '  ros__parameters:'] + [f'    {k}: {v}' for k, v in values.items()]
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_params_file_is_used(tmp_path):
    """A slower cruise speed from --params shows in the parameters and in the time to goal."""
    defaults = Params().controller
    slow = round(max(defaults.v_min * 1.5, defaults.v_max * 0.6), 3)
    yaml_path = _write_params(tmp_path / 'planner.yaml', {'v_max': slow, 'rate': 50.0})
    fast_dir, slow_dir = tmp_path / 'fast', tmp_path / 'slow'
    args = ['scenario', 'head_on', '--jobs', 1]
    assert run_cli(args + ['--out', fast_dir]) == 0
    assert run_cli(args + ['--out', slow_dir, '--params', yaml_path]) == 0
    fast = json.loads((fast_dir / 'metrics.json').read_text())
    slowed = json.loads((slow_dir / 'metrics.json').read_text())
    assert slowed['parameters']['v_max'] == slow
    assert fast['parameters']['v_max'] == defaults.v_max
    assert slowed['metrics']['time_to_goal'] > fast['metrics']['time_to_goal']


@pytest.mark.parametrize('name,method', [
    ('head_on', 'proposed'), ('crossing', 'ovals'), ('two_agents', 'proposed'),
    ('several_humans', 'opinion')])
def test_scenario_writes_metrics_and_plot(tmp_path, name, method):
    assert run_cli(['scenario', name, '--method', method, '--out', tmp_path]) == 0
    assert_png(tmp_path / 'scenario.png')
    doc = json.loads((tmp_path / 'metrics.json').read_text())
    assert doc['scenario'] == name and doc['method'] == method
    assert doc['parameters']['method'] == method
    core = simulate(paper_scenarios()[name], with_method(Params(), method)).metrics
    assert set(doc['metrics']) == set(core)
    for key, value in core.items():
        if isinstance(value, bool):
            assert doc['metrics'][key] is value, key
        elif isinstance(value, dict):          # reason_shares: {stage: share of the steps}
            assert set(doc['metrics'][key]) == set(value), key
            assert all(close(doc['metrics'][key][k], v) for k, v in value.items()), key
        else:
            assert close(doc['metrics'][key], value if math.isfinite(value) else None), key


def test_scenario_reports_each_reasons_share_of_the_ticks(tmp_path):
    assert run_cli(['scenario', 'crossing', '--out', tmp_path]) == 0
    doc = json.loads((tmp_path / 'metrics.json').read_text())
    share = doc['metrics']['reason_shares']
    assert sum(share.values()) == pytest.approx(1.0)
    # the crossing human is let through by speed, on the line: no swerve, no vortex
    assert share['field'] > 0.0 and share['filter:slow'] > 0.0
    # and the loop's own reason on its last tick, where it stops at the goal
    assert set(share) <= {'field', 'filter:slow', 'filter:stop', 'loop:at_goal'}
    run = simulate(paper_scenarios()['crossing'], Params())
    slow = sum(r == 'filter:slow' for r in run.reasons) / len(run.reasons)
    assert share['filter:slow'] == pytest.approx(slow, abs=1e-6)


def test_scenario_list_prints_every_name(capsys):
    assert run_cli(['scenario', '--list']) == 0
    out = capsys.readouterr().out
    listed = [line.split(':', 1)[0] for line in out.splitlines()]
    assert listed == list(paper_scenarios())


def test_scenario_default_method_is_proposed(tmp_path):
    assert run_cli(['scenario', 'head_on', '--out', tmp_path]) == 0
    assert json.loads((tmp_path / 'metrics.json').read_text())['method'] == 'proposed'


@pytest.mark.parametrize('argv,needle', [
    (['compare', '--scenarios', '0'], '--scenarios'),
    (['compare', '--scenarios', 'many'], '--scenarios'),
    (['compare', '--seed', 'x'], '--seed'),
    (['compare', '--dt', '-1'], '--dt'),
    (['compare', '--jobs', '0'], '--jobs'),
    (['compare', '--params', 'MISSING'], 'MISSING'),
    (['compare', '--params', 'BADPARAM'], 'b1'),
    (['compare', '--params', 'NOTYAML'], 'NOTYAML'),
    (['scenario', 'no_such_scenario'], 'no_such_scenario'),
    (['scenario', 'head_on', '--method', 'teleport'], '--method'),
    (['scenario'], 'head_on'),
    (['crowd', 'MISSING'], 'MISSING'),
    (['crowd', 'FOLDER'], 'is a directory'),
    (['fly'], 'fly'),
    ([], 'required'),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, argv, needle):
    paths = {'MISSING': str(tmp_path / 'missing.yaml'),
             'BADPARAM': str(_write_params(tmp_path / 'bad.yaml', {'b1': -1.0})),
             'NOTYAML': str(tmp_path / 'notyaml.yaml'), 'FOLDER': str(tmp_path)}
    (tmp_path / 'notyaml.yaml').write_text('planner: [unclosed\n')
    argv = [paths.get(a, a) for a in argv]
    needle = paths.get(needle, needle)
    assert run_cli(argv + ['--out', str(tmp_path / 'out')] if argv and argv[0] in
                   ('compare', 'scenario', 'crowd') else argv) == 2
    err = capsys.readouterr().err
    assert needle in err
    assert 'Traceback' not in err
    assert len(err.strip().splitlines()) == 1, err


def test_unknown_scenario_lists_the_names(capsys):
    assert run_cli(['scenario', 'nope']) == 2
    err = capsys.readouterr().err
    for name in paper_scenarios():
        assert name in err


def test_unwritable_output_exits_2(tmp_path, capsys):
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    assert run_cli(['scenario', 'crossing', '--out', blocker / 'sub']) == 2
    err = capsys.readouterr().err
    assert str(blocker) in err and 'Traceback' not in err


def test_module_entry_exit_status(tmp_path):
    """As a process: exit status 2 and a message, no traceback."""
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    proc = subprocess.run(
        [sys.executable, '-m', 'friwalk_socnav.cli.evaluate', 'compare', '--scenarios', '-3'],
        capture_output=True, text=True, env=env, timeout=60, check=False)
    assert proc.returncode == 2
    assert '--scenarios' in proc.stderr and 'Traceback' not in proc.stderr


def test_progress_start_and_end_lines(tmp_path, capsys):
    assert run_cli(['compare', '--scenarios', 2, '--out', tmp_path, '--jobs', 1]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith('evaluate compare: 6 runs')
    assert 'done' in err[-1]


@pytest.mark.slow
def test_installed_evaluate_runs(colcon_install, tmp_path):
    """The executable colcon installs (what `ros2 run friwalk_socnav evaluate` starts)."""
    proc = colcon_install.run('evaluate', 'scenario', '--list')
    assert proc.returncode == 0, proc.stderr
    assert 'head_on' in proc.stdout
    proc = colcon_install.run('evaluate', 'compare', '--scenarios', 1, '--jobs', 1,
                              '--out', tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / 'results.json').read_text())['methods']['proposed']['runs'] \
        == 1
