"""The generated parameter tables (ros/parameter_tables.py) list what the nodes declare."""
from friwalk_socnav.ros import parameter_tables as pt
from friwalk_socnav.ros.planner_node import PlannerNode
from friwalk_socnav.ros.simulator_node import SimulatorNode
import pytest
from test_nodes_support import RosContext

RCLPY_OWN = {'use_sim_time', 'start_type_description_service'}


def _names(rows):
    return {row.split('`')[1] for row in rows}


def _declared(node):
    return set(node.list_parameters([], 0).names) - RCLPY_OWN


def test_tables_name_every_parameter_the_nodes_declare_and_nothing_else():
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context))
        simulator = ros.add(SimulatorNode(context=ros.context))
        planner_declared, simulator_declared = _declared(planner), _declared(simulator)
    assert _names(pt.planner_rows()) | _names(pt.method_rows()) == planner_declared
    assert not _names(pt.planner_rows()) & _names(pt.method_rows())
    assert _names(pt.simulator_rows()) == simulator_declared


def test_a_row_carries_type_default_unit_range_and_read_only():
    rows = {row.split('`')[1]: row for row in pt.planner_rows()}
    assert rows['rate_hz'].startswith(
        '| `rate_hz` (read-only) | double | 50 | Hz | [1.0, 1000.0] |')
    assert rows['goal_x'].startswith('| `goal_x` | double | NaN | m |')
    sim = {row.split('`')[1]: row for row in pt.simulator_rows()}
    assert sim['mocap_rate_hz'].startswith('| `mocap_rate_hz` | double | 120 | Hz | [1, 2000] |')


def test_update_replaces_only_the_marked_blocks_and_is_idempotent():
    text = ('# x\n<!-- parameters:planner -->\nold table\n<!-- /parameters -->\nkept\n'
            '<!-- parameters:simulator -->\n<!-- /parameters -->\n')
    new = pt.update(text)
    assert new.startswith('# x\n<!-- parameters:planner -->\n' + pt.render('planner'))
    assert 'old table' not in new and '\nkept\n' in new
    assert pt.render('simulator') + '<!-- /parameters -->\n' in new
    assert pt.update(new) == new
    with pytest.raises(ValueError, match="unknown parameter table 'nodes'"):
        pt.update('<!-- parameters:nodes -->\n<!-- /parameters -->\n')
    with pytest.raises(ValueError, match='has no'):
        pt.update('<!-- parameters:planner -->\n')


def test_the_readme_tables_are_the_generated_ones():
    from pathlib import Path
    readme = (Path(__file__).resolve().parents[1] / 'README.md').read_text(encoding='utf-8')
    for table in pt.TABLES:
        assert f'<!-- parameters:{table} -->\n' in readme, table
    assert pt.update(readme) == readme, 'README parameter tables are stale: run make readme'


def test_the_readme_is_a_reference_not_a_notebook():
    from pathlib import Path
    lines = (Path(__file__).resolve().parents[1] / 'README.md').read_text(
        encoding='utf-8').splitlines()
    assert len(lines) <= 300, f'README.md has {len(lines)} lines: move the rest to doc/'
    long = [k + 1 for k, line in enumerate(lines) if len(line) > 200]
    assert not long, f'README.md lines over 200 characters: {long}'
    first_screen = '\n'.join(lines[:40])
    assert 'ros2 launch friwalk_socnav robot.launch.py' in first_screen
