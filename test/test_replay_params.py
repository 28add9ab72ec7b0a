"""`replay --params` goes through the planner node's own checks: one line and exit 2."""
from pathlib import Path

from friwalk_socnav.cli.replay import main
import pytest
import yaml

BAG = Path(__file__).resolve().parent.parent / 'bags' / 'sim_head_on'


@pytest.mark.parametrize('values, named', [
    ({'rate_hz': 1e9}, "'rate_hz'"),
    ({'max_dt': -1}, "'max_dt'"),
    ({'human_timeout': 'abc'}, "'human_timeout'"),
    ({'v_max': 100.0}, 'physical limit'),
    ({'stale_timeot': 0.2}, "did you mean 'stale_timeout'"),
    ({'discover_humans': 'false'}, "'discover_humans'"),
    ({'guard_radius': 0.7}, "renamed: use 'safety_clearance'"),     # a retired name says
    ({'conflict_horizon': 4.0}, "merged: use 'plan_horizon'"),     # what it became
    ({'k_rep_ovals': 1.0}, 'retired: '),
])
def test_bad_params_file_is_one_line_and_exit_2(values, named, tmp_path, capsys):
    path = tmp_path / 'p.yaml'
    path.write_text(yaml.safe_dump({'planner': {'ros__parameters': values}}))
    assert main([str(BAG), '--out', str(tmp_path / 'out'), '--params', str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and named in err[0] and str(path) in err[0], err
    assert not (tmp_path / 'out' / 'metrics.json').exists()


def test_the_shipped_planner_yaml_is_a_valid_params_file(tmp_path):
    shipped = Path(__file__).resolve().parent.parent / 'config' / 'planner.yaml'
    assert main([str(BAG), '--out', str(tmp_path / 'out'), '--params', str(shipped),
                 '--no-plot']) == 0
