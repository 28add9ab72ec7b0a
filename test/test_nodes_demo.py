"""`make demo`'s script: simulator and planner as two processes, metrics and a plot."""
import json
import os
from pathlib import Path
import subprocess
import sys

import pytest
from test_nodes_support import new_domain

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_demo_runs_two_processes_and_writes_plot(tmp_path):
    env = dict(os.environ, MPLBACKEND='Agg', ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(REPO), env.get('PYTHONPATH')) if p)
    proc = subprocess.run(
        [sys.executable, '-m', 'friwalk_socnav.cli.demo', '--out', str(tmp_path),
         '--real-time-factor', '5', '--domain', str(new_domain())],
        env=env, capture_output=True, text=True, timeout=90)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    result = json.loads((tmp_path / 'metrics.json').read_text())
    assert result['done'] == 'goal reached'
    assert f"min_distance           {result['metrics']['min_distance']:.3f}" in proc.stdout
    assert (tmp_path / 'demo.png').stat().st_size > 10_000
    assert 'planner connected' in (tmp_path / 'simulator.log').read_text()
    assert 'published a zero command' in (tmp_path / 'planner.log').read_text()
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()


def test_demo_unknown_scenario_exits_2(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run([sys.executable, '-m', 'friwalk_socnav.cli.demo', '--scenario',
                           'nowhere', '--out', str(tmp_path)], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2
    assert "scenario 'nowhere' not found" in proc.stderr and 'Traceback' not in proc.stderr


def test_the_demo_draws_the_oval_the_planner_held_from_its_bag():
    from friwalk_socnav.cli.demo import held_oval_in_bag
    bag = Path(__file__).resolve().parents[1] / 'bags' / 'live_head_on'
    xs, ys = held_oval_in_bag(bag, 5.0, 'human1')       # a live run's /planner/ovals
    assert len(xs) == len(ys) > 10 and min(xs) < max(xs) and min(ys) < 0.0 < max(ys)
    assert held_oval_in_bag(bag, 5.0, 'nobody') is None
    assert held_oval_in_bag(bag.parent / 'no_such_bag', 5.0, 'human1') is None
