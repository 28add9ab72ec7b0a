"""The shipped RViz config and Foxglove layout show what the nodes publish, in their frame."""
import json
from pathlib import Path

from friwalk_socnav.ros import topics
import yaml

CONFIG = Path(__file__).resolve().parent.parent / 'config'
OVALS = topics.resolved(topics.OVALS, 'planner')
ROBOT = topics.mocap_topic(topics.ROBOT_BODY)
GOAL = topics.resolved(topics.GOAL, 'planner')
PLANNER_OUT = {topics.resolved(t, 'planner') for t in (
    topics.OPINION, topics.ATTENTION, topics.ATTENDED, topics.CMD_VEL, topics.STEERING,
    topics.DIAGNOSTICS, topics.REASON)}


def _displays(rviz):
    return {d['Class']: d for d in rviz['Visualization Manager']['Displays']} | {
        d['Topic']['Value']: d for d in rviz['Visualization Manager']['Displays'] if 'Topic' in d}


def test_rviz_config_shows_markers_walker_goal_in_the_mocap_frame_and_sends_goals():
    rviz = yaml.safe_load((CONFIG / 'friwalk_socnav.rviz').read_text())
    manager = rviz['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == topics.MOCAP_FRAME
    shown = _displays(rviz)
    assert shown[OVALS]['Class'] == 'rviz_default_plugins/MarkerArray'
    assert shown[ROBOT]['Topic']['Reliability Policy'] == 'Best Effort'   # as vrpn_mocap
    assert GOAL in shown
    (goal_tool,) = [t for t in manager['Tools'] if t['Class'] == 'rviz_default_plugins/SetGoal']
    assert goal_tool['Topic']['Value'] == GOAL
    assert goal_tool['Topic']['Durability Policy'] == 'Volatile'   # the planner's goal QoS


def test_foxglove_layout_shows_markers_and_plots_the_planner_outputs():
    layout = json.loads((CONFIG / 'foxglove_layout.json').read_text())
    panels = layout['configById']
    three_d = panels['3D!friwalk']
    assert three_d['followTf'] == topics.MOCAP_FRAME
    assert three_d['topics'][OVALS]['visible'] and three_d['topics'][ROBOT]['visible']
    assert three_d['publish']['poseTopic'] == GOAL
    plotted = {p['value'].split('.')[0] for k, v in panels.items() if k.startswith('Plot!')
               for p in v['paths']}
    raw = {v['topicPath'].split('.')[0] for k, v in panels.items()
           if k.startswith('RawMessages!')}
    assert plotted | raw <= PLANNER_OUT, (plotted | raw) - PLANNER_OUT
    assert topics.resolved(topics.REASON, 'planner') in raw      # which stage decided

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(
            node['second'])
    assert sorted(leaves(layout['layout'])) == sorted(panels)
