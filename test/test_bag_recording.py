"""Recording a live run: the simulator's bag_path (bagio.recorder.NodeRecorder) over DDS."""
import json
from pathlib import Path

from friwalk_socnav import scenario_files
from friwalk_socnav.bagio import messages as m
from friwalk_socnav.bagio.reader import Bag
from friwalk_socnav.cli.replay import main as replay_main
import pytest
import yaml

rclpy = pytest.importorskip('rclpy')


def _params(**kw):
    from rclpy.parameter import Parameter
    return [Parameter(k, value=v) for k, v in kw.items()]


def record_live(path, name='head_on', rtf=5.0, mocap_rate_hz=50.0, timeout=40.0):
    """Run simulator + planner (sim time) until done, recording into `path`; returns result."""
    from friwalk_socnav.ros.planner_node import PlannerNode
    from friwalk_socnav.ros.simulator_node import SimulatorNode
    from test_nodes_support import RosContext
    path = Path(path)
    sf = scenario_files.load(name)
    with RosContext() as ros:
        sim = ros.add(SimulatorNode(context=ros.context, parameter_overrides=_params(
            scenario=name, real_time_factor=rtf, bag_path=str(path),
            mocap_rate_hz=mocap_rate_hz)))
        ros.add(PlannerNode(context=ros.context, parameter_overrides=_params(
            use_sim_time=True, human_bodies=sf.human_bodies)))
        assert ros.spin_until(lambda: sim.result is not None, timeout), 'simulator not done'
        # the bag is finished shortly after the run, once the last messages have arrived
        assert ros.spin_until(lambda: (path / 'metadata.yaml').exists(), 5.0), 'bag not closed'
        return sim.result, sf


@pytest.mark.slow
def test_live_run_is_recorded_and_replays(tmp_path):
    bag = tmp_path / 'live'
    # at 2x real time the planner keeps its 50 Hz grid of simulated time (at 5x it misses
    # ticks here); replay ticks on that grid, and a held oval depends on the tick the robot
    # entered it, so the recomputed commands only agree when the live ticks were regular
    result, sf = record_live(bag, rtf=2.0)
    assert result['done'] == 'goal reached'
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    human = m.mocap_topic(sf.human_bodies[0])
    for name in (m.ROBOT_TOPIC, human, m.GOAL_TOPIC, m.CMD_TOPIC, '/clock'):
        assert topics[name]['message_count'] > 0, name
    qos = topics[m.ROBOT_TOPIC]['topic_metadata']['offered_qos_profiles'][0]
    assert qos['reliability'] == 'best_effort'          # the simulator's mocap QoS
    goal_qos = topics[m.GOAL_TOPIC]['topic_metadata']['offered_qos_profiles'][0]
    assert goal_qos['durability'] == 'transient_local'
    # bag time is simulated time, from 0: the recording spans the whole simulated run
    assert info['starting_time']['nanoseconds_since_epoch'] < 100_000_000
    assert info['duration']['nanoseconds'] * 1e-9 == pytest.approx(result['sim_time'], abs=0.1)
    with Bag(bag) as b:
        assert b.topics[m.CMD_TOPIC][0] == m.TWIST_STAMPED
    out = tmp_path / 'out'
    assert replay_main([str(bag), '--out', str(out), '--no-plot']) == 0
    doc = json.loads((out / 'metrics.json').read_text())
    assert doc['metrics']['reached_goal']
    assert doc['metrics']['min_distance'] == pytest.approx(
        result['metrics']['min_distance'], abs=0.05)
    diff = doc['command_difference']
    assert diff['compared'] > 100
    # the live planner ran on the same poses: recomputed commands agree on average
    assert diff['v']['mean_abs'] < 0.02 and diff['omega']['mean_abs'] < 0.05


def test_node_recorder_records_extra_topics_with_the_offered_qos(tmp_path):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64, Int8
    from test_nodes_support import RosContext
    from friwalk_socnav.bagio.recorder import NodeRecorder
    best_effort = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    with RosContext() as ros:
        node = ros.add(rclpy.create_node('recorded', context=ros.context))
        other = ros.add(rclpy.create_node('other', context=ros.context))
        own = node.create_publisher(Float64, '/own', best_effort)
        theirs = other.create_publisher(Int8, '/planner/rotation_sense', reliable)
        rec = NodeRecorder(node, tmp_path / 'rec', linger=0.0,
                           extra=[('/planner/rotation_sense', Int8, reliable)])
        ros.spin_until(lambda: theirs.get_subscription_count() > 0
                       and own.get_subscription_count() > 0, 5.0)
        for k in range(5):
            own.publish(Float64(data=float(k)))
            theirs.publish(Int8(data=-1))
            ros.spin_for(0.05)
        ros.spin_until(lambda: sum(rec.bag.counts.values()) >= 10, 5.0)
        rec.close()
    info = yaml.safe_load((tmp_path / 'rec' / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert topics['/own']['message_count'] == 5
    assert topics['/planner/rotation_sense']['message_count'] == 5
    assert topics['/planner/rotation_sense']['topic_metadata']['type'] == m.INT8
    own_qos = topics['/own']['topic_metadata']['offered_qos_profiles'][0]
    their_qos = topics['/planner/rotation_sense']['topic_metadata']['offered_qos_profiles'][0]
    assert own_qos['reliability'] == 'best_effort' and their_qos['reliability'] == 'reliable'
    with Bag(tmp_path / 'rec') as b:
        values = [m.read_scalar(d, m.FLOAT64) for _t, _ns, d in b.messages(['/own'])]
    assert values == [0.0, 1.0, 2.0, 3.0, 4.0]
