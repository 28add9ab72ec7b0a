"""The planner and the simulator in one process, on one executor, over real topics."""
import math
import time

from friwalk_socnav import scenario_files
from friwalk_socnav.core.params import parameter_index, Params
from friwalk_socnav.ros import topics
from friwalk_socnav.ros.planner_node import PlannerNode
from friwalk_socnav.ros.simulator_node import SimulatorNode
from geometry_msgs.msg import PoseStamped, TwistStamped
import pytest
from rclpy.parameter import Parameter
from std_msgs.msg import Float64, Float64MultiArray, String
from test_nodes_support import finite_twist, is_zero, LogRecorder, pose, probe_node, RosContext

RTF = 5.0


def _params(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def _run_scenario(name, timeout=30.0, **sim_params):
    """Run simulator + planner (sim time) on one executor until the simulator is done."""
    sf = scenario_files.load(name)
    with RosContext() as ros:
        sim = ros.add(SimulatorNode(context=ros.context, parameter_overrides=_params(
            scenario=name, real_time_factor=RTF, **sim_params)))
        planner = ros.add(PlannerNode(context=ros.context, parameter_overrides=_params(
            use_sim_time=True, human_bodies=sf.human_bodies + (
                [sf.agent_body] if sf.agent_body else []))))
        got = []
        probe = ros.add(probe_node(ros.context))
        probe.create_subscription(String, '/simulator/metrics', lambda m: got.append(m.data),
                                  topics.latched_qos())
        assert ros.spin_until(lambda: sim.result is not None and got, timeout), \
            f'{name}: simulator not done after {timeout} s wall (sim t = {sim.t:.1f} s)'
        sim.shutdown()    # as the process does on exit: spin a little, finish a bag
        ros.spin_for(0.4)
        sim.finalize()
        return sim.result, got[0], planner


@pytest.mark.parametrize('name', ['head_on', 'crossing',
                                  pytest.param('several_humans', marks=pytest.mark.slow)])
def test_scenario_reaches_goal_over_topics(name):
    import json
    result, text, planner = _run_scenario(name)
    m = result['metrics']
    assert result['done'] == 'goal reached', result['done']
    assert m['reached_goal'] and not m['collision'], m
    assert math.isfinite(m['min_distance'])
    assert m['min_distance'] > 0.4
    published = json.loads(text)
    assert published['metrics']['min_distance'] == pytest.approx(m['min_distance'])
    assert published['scenario'] == name
    assert planner.at_goal
    assert planner.goal == pytest.approx(scenario_files.load(name).scenario.goal)


def _planner_only(ros, **kw):
    """Start a planner on wall time with a goal, and a probe publishing the robot pose."""
    planner = ros.add(PlannerNode(context=ros.context, parameter_overrides=_params(
        goal_x=2.0, goal_y=0.0, **kw)))
    probe = ros.add(probe_node(ros.context))
    pub = probe.create_publisher(PoseStamped, topics.mocap_topic(topics.ROBOT_BODY),
                                 topics.sensor_qos())
    cmds = []
    probe.create_subscription(TwistStamped, topics.CMD_VEL, cmds.append, topics.reliable_qos())
    return planner, probe, pub, cmds


def _now(node):
    return node.get_clock().now().nanoseconds * 1e-9


def test_command_zero_within_two_periods_after_pose_stops():
    rate, stale = 50.0, 0.02
    with RosContext() as ros:
        planner, probe, pub, cmds = _planner_only(ros, rate_hz=rate, stale_timeout=stale)
        end = time.monotonic() + 1.0
        last = None
        while time.monotonic() < end:
            last = _now(probe)
            pub.publish(pose(-1.0, 0.0, 0.0, last))
            ros.spin_for(0.005)
        moving = [c for c in cmds if not is_zero(c.twist)]
        assert moving, 'the planner never drove with a fresh pose'
        ros.spin_for(0.3)
        after = [(c.header.stamp.sec + c.header.stamp.nanosec * 1e-9, c) for c in cmds]
        after = [(t, c) for t, c in after if t > last]
        t_zero = next(t for t, c in after if is_zero(c.twist))
        assert t_zero - last <= stale + 2.0 / rate
        # the planner drives only on a fresh pose: a command decided more than stale_timeout
        # after the last pose's stamp is zero. (A zero may come earlier and a moving command
        # after it: the last pose, delivered late, is fresh for the rest of stale_timeout, and
        # the planner steps on its arrival.)
        late = [t - last for t, c in after if not is_zero(c.twist) and t - last > stale + 1e-3]
        assert not late, f'moving commands {late} s after the last pose'


@pytest.mark.parametrize('bad, reason', [
    (lambda t: pose(math.nan, 0.0, 0.0, t), 'NaN'),
    (lambda t: pose(-1.0, 0.0, 0.0, t, frame='map'), "frame 'map'"),
    ('quaternion', 'not unit'),
    ('backwards', 'not after'),
])
def test_bad_pose_ignored_with_warning(bad, reason):
    with RosContext() as ros:
        planner, probe, pub, cmds = _planner_only(ros)
        rec = LogRecorder(planner.throttle.logger)
        planner.throttle.logger = rec
        t0 = _now(probe)
        pub.publish(pose(-1.0, 0.0, 0.0, t0))
        assert ros.spin_until(lambda: planner.loop.robot.state is not None, 5.0)
        good = planner.loop.robot.state
        t1 = _now(probe)
        if bad == 'quaternion':
            msg = pose(5.0, 5.0, 0.0, t1)
            msg.pose.orientation.w = 0.9
        elif bad == 'backwards':
            msg = pose(5.0, 5.0, 0.0, t0 - 0.05)
        else:
            msg = bad(t1)
        pub.publish(msg)
        assert ros.spin_until(lambda: planner.loop.robot.rejected == 1, 5.0)
        assert planner.loop.robot.state == good
        assert any(reason in t and "'friwalk'" in t for t in rec.texts()), rec.texts()
        ros.spin_for(0.1)
        assert cmds and all(finite_twist(c.twist) for c in cmds)


def test_stale_stream_gives_zero_command_and_warning():
    with RosContext() as ros:
        planner, probe, pub, cmds = _planner_only(ros, stale_timeout=0.2)
        rec = LogRecorder(planner.throttle.logger)
        planner.throttle.logger = rec
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            pub.publish(pose(-1.0, 0.0, 0.0, _now(probe) - 1.0))   # 1 s old on arrival
            ros.spin_for(0.01)
        assert planner.loop.robot.state is not None and planner.loop.robot.rejected == 0
        assert cmds and all(is_zero(c.twist) for c in cmds)
        assert any('stale' in t for t in rec.texts())
        # throttled: far fewer warnings than zero commands
        assert len(rec.texts()) < len(cmds) / 5


def test_human_dropped_after_timeout():
    with RosContext() as ros:
        planner, probe, pub, cmds = _planner_only(ros, human_bodies=['h1'], human_timeout=0.3)
        hpub = probe.create_publisher(PoseStamped, topics.mocap_topic('h1'),
                                      topics.sensor_qos())
        rho = []
        probe.create_subscription(Float64, '/planner/opinion', lambda m: None, 10)
        probe.create_subscription(Float64MultiArray, '/planner/rho', rho.append, 10)
        end = time.monotonic() + 0.4
        while time.monotonic() < end:
            t = _now(probe)
            pub.publish(pose(-1.0, 0.0, 0.0, t))
            hpub.publish(pose(0.5, 0.0, math.pi, t))
            ros.spin_for(0.01)
        assert rho and rho[-1].layout.dim[0].label == 'h1' and len(rho[-1].data) == 1
        end = time.monotonic() + 0.6
        while time.monotonic() < end:
            pub.publish(pose(-1.0, 0.0, 0.0, _now(probe)))
            ros.spin_for(0.01)
        assert not planner.present_names
        assert rho[-1].layout.dim[0].label == '' and len(rho[-1].data) == 0


def test_every_core_parameter_declared_with_descriptor():
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context))
        for name, (_group, f) in parameter_index().items():
            assert planner.has_parameter(name), name
            d = planner.describe_parameter(name)
            assert f.metadata['description'] in d.description
            assert planner.get_parameter(name).value == Params().flat()[name]
            if f.metadata.get('choices'):
                assert all(c in d.additional_constraints for c in f.metadata['choices'])
            elif f.metadata.get('low') is not None and isinstance(f.default, float) \
                    and not isinstance(f.default, bool):
                assert d.floating_point_range[0].from_value == f.metadata['low']


def test_bad_parameter_refused_and_old_value_kept():
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context))
        b1 = planner.get_parameter('b1').value
        x_t_bad = b1 + 1.0          # the core requires x_t < b1
        before = planner.get_parameter('x_t').value
        res = planner.set_parameters([Parameter('x_t', value=x_t_bad)])[0]
        assert not res.successful and 'x_t' in res.reason
        assert planner.get_parameter('x_t').value == before
        assert planner.parameters.params.oval.x_t == before
        res = planner.set_parameters([Parameter('method', value='teleport')])[0]
        assert not res.successful and 'method' in res.reason
        assert planner.get_parameter('method').value == Params().controller.method
        res = planner.set_parameters([Parameter('method', value='ovals')])[0]
        assert res.successful
        assert planner.loop.controller.method == 'ovals'


@pytest.mark.parametrize('overrides, named', [
    ({'x_t': Params().oval.b1 + 1.0}, "'x_t'"),
    ({'k_theta': -1.0}, "'k_theta'"),
    ({'human_timeout': 'abc'}, "'human_timeout'"),
    ({'discover_humans': 'false'}, "'discover_humans'"),
    ({'executor': 'bogus'}, "'executor'"),
    ({'v_max': 100.0}, 'physical limit'),
    ({'humann_timeout': 1.0}, "did you mean 'human_timeout'"),
])
def test_bad_parameter_at_start_refuses_to_build_the_node(overrides, named):
    """A start-up value of the wrong type, out of range or misspelt: no node, a named error."""
    from friwalk_socnav.core.params import ParameterError
    with RosContext() as ros:
        with pytest.raises(ParameterError, match=named):
            PlannerNode(context=ros.context, parameter_overrides=_params(**overrides))


def test_integer_for_a_float_parameter_is_taken():
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context, parameter_overrides=_params(n=7)))
        assert planner.parameters.params.opinion.n == 7.0


def test_goal_from_goal_pose_and_wrong_frame_refused():
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context))
        probe = ros.add(probe_node(ros.context))
        pub = probe.create_publisher(PoseStamped, topics.GOAL, topics.reliable_qos())
        ros.spin_until(lambda: pub.get_subscription_count() > 0, 5.0)
        pub.publish(pose(1.0, 2.0, 0.0, _now(probe), frame='odom'))
        ros.spin_for(0.2)
        assert planner.goal is None
        pub.publish(pose(1.0, 2.0, 0.0, _now(probe)))
        assert ros.spin_until(lambda: planner.goal is not None, 5.0)
        assert planner.goal == (1.0, 2.0)
        pub.publish(pose(3.0, 2.0, 0.0, _now(probe), frame='map'))    # in goal_frames
        assert ros.spin_until(lambda: planner.goal == (3.0, 2.0), 5.0)


def test_simulator_records_bag_through_hook(tmp_path):
    import yaml
    bag = tmp_path / 'run'
    result, _, _ = _run_scenario('crossing', bag_path=str(bag))
    assert result['done'] == 'goal reached'
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    for topic in (topics.mocap_topic('friwalk'), topics.mocap_topic('human1'), '/cmd_vel',
                  '/planner/opinion', '/planner/attention', '/planner/rho', '/clock',
                  '/steering_angle', '/planner/rotation_sense', '/planner/attended',
                  '/planner/k_rep', '/goal_pose', '/planner/ovals', '/planner/reason'):
        assert counts.get(topic, 0) > 0, (topic, counts)


def test_simulator_refuses_existing_bag_path(tmp_path):
    with RosContext() as ros:
        with pytest.raises(ValueError, match="'bag_path'"):
            SimulatorNode(context=ros.context, parameter_overrides=_params(
                scenario='head_on', bag_path=str(tmp_path)))


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_lost_robot_tracking_stops_walker_then_resumes():
    rate, stale = 50.0, 0.1
    lost = (3.0, 4.5)
    with RosContext() as ros:
        sim = ros.add(SimulatorNode(context=ros.context, parameter_overrides=_params(
            scenario='head_on', real_time_factor=RTF,
            lost_tracking=[f'friwalk:{lost[0]}:{lost[1]}'])))
        ros.add(PlannerNode(context=ros.context, parameter_overrides=_params(
            use_sim_time=True, human_bodies=['human1'], rate_hz=rate, stale_timeout=stale)))
        probe = ros.add(probe_node(ros.context))
        cmds = []
        probe.create_subscription(TwistStamped, topics.CMD_VEL, cmds.append,
                                  topics.reliable_qos())
        assert ros.spin_until(lambda: sim.t > lost[1] + 1.0, 30.0)
    before = [c for c in cmds if 1.0 < _stamp(c) < lost[0]]
    # stamps are the planner's clock, which may lag the simulator's by a few mocap periods
    # when the poses come back: the window ends 0.1 s early
    during = [c for c in cmds if lost[0] + stale + 2.0 / rate <= _stamp(c) <= lost[1] - 0.1]
    after = [c for c in cmds if lost[1] + 0.1 < _stamp(c) < lost[1] + 1.0]
    assert before and all(not is_zero(c.twist) for c in before)
    assert during and all(is_zero(c.twist) for c in during), \
        [(_stamp(c), c.twist.linear.x) for c in during if not is_zero(c.twist)]
    assert after and all(not is_zero(c.twist) for c in after)


def test_noisy_mocap_with_dropouts_and_latency_still_reaches_goal():
    result, _, planner = _run_scenario('head_on', noise_std=0.01, yaw_noise_std=0.01,
                                       dropout_prob=0.2, latency=0.05)
    assert result['done'] == 'goal reached'
    assert not result['metrics']['collision']


def test_simulator_pose_latency_and_noise():
    latency = 0.1
    with RosContext() as ros:
        sim = ros.add(SimulatorNode(context=ros.context, parameter_overrides=_params(
            scenario='head_on', latency=latency, noise_std=0.02, wait_for_planner=False)))
        got = []
        human = sim.humans[0]
        human.publisher.publish = lambda m: got.append((sim.t, _stamp(m), m.pose.position.y))
        for _ in range(300):        # stepped by hand: what is published, and when
            sim._step()
    lag = [t_sim - stamp for t_sim, stamp, _ in got]
    assert len(got) >= 300 - int(latency / sim.dt) - 1
    assert min(lag) >= latency - 1e-9
    assert max(lag) < latency + sim.dt
    ys = [y for _, _, y in got]    # the human walks along y = 0: the spread is the noise
    assert 0.015 < (sum(y * y for y in ys) / len(ys)) ** 0.5 < 0.025


def test_simulator_gait_sway_moves_humans_across_their_walk_only():
    with RosContext() as ros:
        sim = ros.add(SimulatorNode(context=ros.context, parameter_overrides=_params(
            scenario='head_on', sway_amplitude=0.03, sway_frequency=1.0,
            wait_for_planner=False)))
        seen = {'human': [], 'robot': []}
        sim.humans[0].publisher.publish = lambda m: seen['human'].append(
            (m.pose.position.y, sim.humans[0].state.y))
        sim.robot.publisher.publish = lambda m: seen['robot'].append(
            (m.pose.position.y, sim.robot.state.y))
        for _ in range(240):        # 2 s at 120 Hz: two strides
            sim._step()
    sway = [abs(y - true) for y, true in seen['human']]    # the human walks along x
    assert 0.029 < max(sway) <= 0.03 + 1e-9
    assert max(abs(y - true) for y, true in seen['robot']) == 0.0


@pytest.mark.parametrize('name', [pytest.param('indecisive', marks=pytest.mark.slow)])
def test_other_paper_scenarios_over_topics(name):
    result, _, _ = _run_scenario(name)
    assert result['done'] == 'goal reached'
    assert not result['metrics']['collision']
    assert math.isfinite(result['metrics']['min_distance'])


def test_outputs_markers_steering_diagnostics_and_plain_twist():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from geometry_msgs.msg import Twist
    from std_msgs.msg import Int8
    from visualization_msgs.msg import Marker, MarkerArray
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context, parameter_overrides=_params(
            goal_x=3.0, goal_y=0.0, stamped=False, human_bodies=['h1', 'h2', 'h3'],
            marker_rate_hz=20.0)))
        probe = ros.add(probe_node(ros.context))
        qos = topics.sensor_qos()
        pubs = {b: probe.create_publisher(PoseStamped, topics.mocap_topic(b), qos)
                for b in ('friwalk', 'h1', 'h2', 'h3')}
        got = {k: [] for k in ('twist', 'steer', 'markers', 'diag', 'gamma', 'attended',
                               'reason')}
        rel = topics.reliable_qos()
        probe.create_subscription(Twist, topics.CMD_VEL, got['twist'].append, rel)
        probe.create_subscription(Float64, topics.STEERING, got['steer'].append, rel)
        probe.create_subscription(MarkerArray, '/planner/ovals', got['markers'].append, rel)
        probe.create_subscription(DiagnosticArray, '/diagnostics', got['diag'].append, rel)
        probe.create_subscription(Int8, '/planner/rotation_sense', got['gamma'].append, rel)
        probe.create_subscription(String, '/planner/attended', got['attended'].append, rel)
        probe.create_subscription(String, '/planner/reason', got['reason'].append, rel)
        assert ros.spin_until(lambda: got['diag'], 3.0)
        idle = got['diag'][-1].status[0]
        assert idle.level == DiagnosticStatus.WARN and 'no valid robot pose' in idle.message
        # feed for at least 1.5 s and until a diagnostic (1 Hz) says 'driving' (and which
        # stage decided the last command sent, and why): the poses must
        # still arrive when it is sent, or the robot pose is stale by then (not 'driving')
        start, driving = time.monotonic(), False
        while time.monotonic() < start + 10.0 and not (
                driving and time.monotonic() > start + 1.5):
            t = _now(probe)
            pubs['friwalk'].publish(pose(-1.0, 0.0, 0.0, t))
            pubs['h1'].publish(pose(0.5, 0.2, math.pi, t))      # ahead, close: attended
            pubs['h2'].publish(pose(-1.0, 4.0, 0.0, t))         # 4 m to the left
            pubs['h3'].publish(pose(30.0, 30.0, 0.0, t))        # standing out of every reach
            ros.spin_for(0.01)
            driving = got['diag'][-1].status[0].message.startswith('driving: ')
        assert driving, got['diag'][-1].status[0].message
        message = got['diag'][-1].status[0].message
    values = {kv.key: kv.value for kv in got['diag'][-1].status[0].values}
    assert values['humans_tracked'] == 'h1,h2,h3' and values['method'] == 'proposed'
    # commands went out over the last window: a rate up to the nominal 50 Hz, a gap >= 20 ms
    assert 0.0 < float(values['command_rate_hz']) <= 50.0 * 1.05
    assert float(values['command_gap_max_ms']) >= 19.0
    assert any(not is_zero(m) for m in got['twist'])
    assert all(math.isfinite(m.data) and abs(m.data) <= planner.parameters.params.controller
               .steering_max for m in got['steer'])
    assert got['attended'][-1].data == 'h1' and got['gamma'][-1].data in (-1, 1)
    last = got['markers'][-1].markers
    assert last[0].action == Marker.DELETEALL
    ovals = [m for m in last[1:] if m.ns == 'ovals']
    # an oval for each person within the controller's reach, a sphere for every person
    assert [m.text for m in ovals] == ['h1', 'h2']
    (people,) = [m for m in last if m.ns == 'people']
    assert people.type == Marker.SPHERE_LIST
    assert sorted((round(p.x, 3), round(p.y, 3)) for p in people.points) == [
        (-1.0, 4.0), (0.5, 0.2), (30.0, 30.0)]
    # the attended person marked by a sphere on it, the command's reason above the walker
    (attended,) = [m for m in last if m.ns == 'attended']
    assert attended.type == Marker.SPHERE and attended.text == 'h1'
    assert (attended.pose.position.x, attended.pose.position.y) == pytest.approx((0.5, 0.2))
    (reason,) = [m for m in last if m.ns == 'reason']
    # every tick says which stage decided it: on /planner/reason, above the walker and, per
    # stage, in the diagnostics' ticks of the last window
    decided = {m.data for m in got['reason']}
    assert decided and all(d == 'field' or d.startswith(('side:', 'filter:', 'loop:'))
                           for d in decided)
    label, why = reason.text.split('\n')
    assert reason.type == Marker.TEXT_VIEW_FACING and label in decided and why
    # the diagnostics' message: the stage of the last command sent and what it acted on
    stage, because = message[len('driving: '):].split(': ', 1)
    assert stage in decided and because
    if stage.startswith('side:'):
        assert "'h1'" in because or "'h2'" in because
    # the command's path over the safety horizon, from the walker, coloured by its stage
    (path,) = [m for m in last if m.ns == 'command_path']
    assert path.type == Marker.LINE_STRIP and path.text == label and len(path.points) > 10
    assert (path.points[0].x, path.points[0].y) == pytest.approx((-1.0, 0.0))
    colour = (path.color.r, path.color.g, path.color.b)
    assert colour == pytest.approx((1.0, 0.2, 0.2) if label.startswith('loop:') else
                                   (1.0, 0.6, 0.0) if label.startswith('filter:') else
                                   (0.2, 0.9, 0.3))
    shares = dict(kv.rsplit(':', 1) for kv in values['decided_by'].split(','))
    assert set(shares) <= decided | {'loop:no_robot_pose', 'loop:no_goal'}
    assert all(int(n) > 0 for n in shares.values())
    assert all(m.header.frame_id == 'world' and m.type == Marker.LINE_STRIP and
               len(m.points) > 10 for m in ovals)
    # the limit cycle surrounds its human: h1 lies inside the span of its own oval's points
    xs = [p.x for p in ovals[0].points]
    ys = [p.y for p in ovals[0].points]
    assert min(xs) < 0.5 < max(xs) and min(ys) < 0.2 < max(ys)


def test_command_rate_is_commands_per_second_and_the_longest_gap():
    from friwalk_socnav.ros.planner_node import command_rate
    assert all(math.isnan(v) for v in command_rate([]) + command_rate([3.0]))
    rate, gap = command_rate([0.0, 0.02, 0.04, 0.10, 0.12])
    assert rate == pytest.approx(4 / 0.12) and gap == pytest.approx(0.06)


def test_receipt_age_is_the_time_since_dds_received_the_message():
    from friwalk_socnav.ros.planner_node import receipt_age
    wall = 1_798_000_000_000_000_000
    assert receipt_age({'received_timestamp': wall - 12_000_000}, wall) == pytest.approx(0.012)
    assert receipt_age({'received_timestamp': 0}, wall) == 0.0            # not given
    assert receipt_age({'received_timestamp': wall + 5}, wall) == 0.0     # clock skew
    assert receipt_age({'received_timestamp': wall - 10**12}, wall) == 1.0
    assert receipt_age(None, wall) == 0.0


def test_clock_going_back_forgets_poses():
    from rosgraph_msgs.msg import Clock
    from friwalk_socnav.ros.conversions import sec_to_stamp
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context, parameter_overrides=_params(
            use_sim_time=True, goal_x=3.0, goal_y=0.0)))
        rec = LogRecorder(planner.throttle.logger)
        planner.throttle.logger = rec
        probe = ros.add(probe_node(ros.context))
        clock = probe.create_publisher(Clock, '/clock', 10)
        pub = probe.create_publisher(PoseStamped, topics.mocap_topic('friwalk'),
                                     topics.sensor_qos())
        cmds = []
        probe.create_subscription(TwistStamped, topics.CMD_VEL, cmds.append,
                                  topics.reliable_qos())

        def run(t0, seconds):
            for k in range(int(seconds * 100)):
                t = t0 + k * 0.01
                msg = Clock()
                sec_to_stamp(t, msg.clock)
                clock.publish(msg)
                pub.publish(pose(-1.0, 0.0, 0.0, t))
                ros.spin_for(0.005)
        run(10.0, 0.5)
        assert planner.loop.robot.state is not None and any(not is_zero(c.twist) for c in cmds)
        # the simulation restarted: stamps from 1 s again. The clock goes back first: a pose
        # stamped 1 s that the executor delivers before the clock message is rightly refused
        # as older than the last one (the clock still reads 10.5 s), and the two topics keep
        # no order between them, so the test waits for the planner's clock to have gone back
        restart = Clock()
        sec_to_stamp(1.0, restart.clock)
        clock.publish(restart)
        assert ros.spin_until(lambda: planner.get_clock().now().nanoseconds < 5e9, 5.0)
        run(1.0, 0.5)
    assert any('clock went back' in t for t in rec.texts())
    # the new stream is accepted (not refused as going backwards) and drives again
    assert planner.loop.robot.rejected == 0
    assert not is_zero(cmds[-1].twist) and _stamp(cmds[-1]) < 2.0


def test_planner_yaml_loads_in_the_node_and_node_section_is_current():
    import os
    import yaml
    from friwalk_socnav.ros import planner_yaml
    path = os.path.join(os.path.dirname(__file__), '..', 'config', 'planner.yaml')
    values = yaml.safe_load(open(path))['planner']['ros__parameters']
    with RosContext() as ros:
        defaults = ros.add(PlannerNode(context=ros.context))
        loaded = ros.add(PlannerNode(context=ros.context,
                                     cli_args=['--ros-args', '--params-file', path]))
        index = parameter_index()
        for name, value in values.items():
            assert loaded.get_parameter(name).value == value, name
            if name not in index and name not in planner_yaml.SHIPPED:
                # node section: the node's own defaults
                assert defaults.get_parameter(name).value == value, name
        assert loaded.get_parameter('discover_humans').value is True   # humans out of the box
        assert loaded.parameters.params == Params().with_values(
            {k: v for k, v in values.items() if k in index})
    assert yaml.safe_load(planner_yaml.text()) == {'planner': {'ros__parameters': {
        **{k: v for k, v in values.items() if k not in index}, **Params().flat()}}}


def test_planner_yaml_comments_keep_their_unit_and_whole_words_within_the_width():
    from friwalk_socnav.ros import planner_yaml
    lines = planner_yaml.text().splitlines()
    assert all(len(line) <= 99 for line in lines)
    cut = [line for line in lines if '...' in line and line.lstrip().startswith(
        ('future_tolerance:', 'stop_distance:'))]
    assert len(cut) == 2 and all(line.endswith('... [s]') or line.endswith('... [m]')
                                 for line in cut), cut
    assert planner_yaml._comment('a description of the gain', ' [m]', 22) == \
        'a description... [m]'
    assert planner_yaml._comment('short', ' [m]', 22) == 'short [m]'
    assert planner_yaml._comment('anything', ' [m/s]', 4) == '[m/s]'


def test_discover_humans_tracks_new_mocap_bodies():
    with RosContext() as ros:
        planner, probe, pub, cmds = _planner_only(ros, discover_humans=True)
        other = probe.create_publisher(PoseStamped, topics.mocap_topic('visitor'),
                                       topics.sensor_qos())
        probe.create_publisher(PoseStamped, '/elsewhere/thing/pose', topics.sensor_qos())

        def feed():
            t = _now(probe)
            pub.publish(pose(-1.0, 0.0, 0.0, t))
            other.publish(pose(0.5, 0.0, math.pi, t))
            return list(planner.loop.humans) == ['visitor'] and 'visitor' in planner.present_names
        assert ros.spin_until(feed, 5.0), list(planner.loop.humans)


def test_two_agents_share_opinions_over_topics():
    with RosContext() as ros:
        sim = ros.add(SimulatorNode(context=ros.context, parameter_overrides=_params(
            scenario='two_agents', real_time_factor=RTF)))
        planner = ros.add(PlannerNode(context=ros.context, parameter_overrides=_params(
            use_sim_time=True, human_bodies=['agent'], agent_bodies=['agent'],
            size_from_attention=True)))
        probe = ros.add(probe_node(ros.context))
        z_robot, z_agent = [], []
        probe.create_subscription(Float64, '/planner/opinion',
                                  lambda m: z_robot.append((sim.t, m.data)), 10)
        probe.create_subscription(Float64, '/agent/opinion',
                                  lambda m: z_agent.append((sim.t, m.data)), 10)
        assert ros.spin_until(lambda: sim.result is not None, 30.0)
        assert 'agent' in planner.agent_opinions
    m = sim.result['metrics']
    assert sim.result['done'] == 'goal reached' and not m['collision']
    # Fig. 5: coupled opinions agree in sign while the two approach, so the two vortices turn
    # the same way. Once they have passed, each opinion relaxes to 0 on its own and may cross
    # it a moment apart from the other: that release is not a disagreement about the pass.
    log = sim.result['trajectory']
    gaps = [math.dist(r[:2], h[0][:2]) for r, h in zip(log['robot'], log['humans'])]
    passed_at = log['t'][gaps.index(min(gaps))]
    pairs = [(zr, min(z_agent, key=lambda a: abs(a[0] - t))[1])
             for t, zr in z_robot if t <= passed_at]
    committed = [(a, b) for a, b in pairs if abs(a) > 0.05 and abs(b) > 0.05]
    assert committed, 'the two agents never committed to a side'
    assert all((a > 0) == (b > 0) for a, b in committed)


@pytest.mark.parametrize('make', ['planner', 'simulator'])
def test_get_parameters_answers_for_every_parameter(make):
    """What `ros2 param dump` asks: list_parameters, then get_parameters of all of them."""
    from rcl_interfaces.srv import GetParameters, ListParameters
    with RosContext() as ros:
        if make == 'planner':
            node = ros.add(PlannerNode(context=ros.context))
        else:
            node = ros.add(SimulatorNode(context=ros.context, parameter_overrides=_params(
                wait_for_planner=False)))
        probe = ros.add(probe_node(ros.context))
        lister = probe.create_client(ListParameters, f'/{make}/list_parameters')
        getter = probe.create_client(GetParameters, f'/{make}/get_parameters')
        assert ros.spin_until(lambda: lister.service_is_ready() and getter.service_is_ready(),
                              10.0)
        listed = lister.call_async(ListParameters.Request())
        assert ros.spin_until(listed.done, 10.0)
        names = list(listed.result().result.names)
        got = getter.call_async(GetParameters.Request(names=names))
        assert ros.spin_until(got.done, 10.0)
        values = got.result().values
    assert len(names) == len(node._parameters) and len(values) == len(names)
    assert all(v.type != 0 for v in values), [n for n, v in zip(names, values) if v.type == 0]
    lists = {'planner': ('human_bodies', 'human_topics', 'agent_bodies', 'ignore_bodies'),
             'simulator': ('lost_tracking',)}[make]
    for name in lists:
        assert values[names.index(name)].type == Parameter.Type.STRING_ARRAY.value


def test_read_only_list_and_capped_speed_refused_at_run_time():
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context))
        res = planner.set_parameters([Parameter('human_bodies', value=['intruder'])])[0]
        assert not res.successful and 'read-only' in res.reason
        res = planner.set_parameters([Parameter('v_max', value=100.0)])[0]
        assert not res.successful
        assert planner.parameters.params.controller.v_max == Params().controller.v_max
        res = planner.set_parameters([Parameter('stop_distance', value=0.8)])[0]
        assert res.successful and planner.loop.node.stop_distance == 0.8


@pytest.mark.parametrize('body', ['robot', 'human'])
def test_one_future_stamped_pose_does_not_blind_the_planner(body):
    """A pose stamped 1e6 s ahead: rejected (robot) or taken now (human), the stream used."""
    with RosContext() as ros:
        planner, probe, pub, cmds = _planner_only(ros, human_bodies=['h1'],
                                                  discover_humans=False)
        rec = LogRecorder(planner.throttle.logger)
        planner.throttle.logger = rec
        human = probe.create_publisher(PoseStamped, topics.mocap_topic('h1'),
                                       topics.sensor_qos())

        def feed(seconds, human_x, until):
            end = time.monotonic() + seconds
            while time.monotonic() < end and not until():
                t = _now(probe)
                pub.publish(pose(-1.0, 0.0, 0.0, t))
                human.publish(pose(human_x, 0.0, math.pi, t))
                ros.spin_for(0.01)
            return until()
        assert feed(5.0, 5.0, lambda: sum(not is_zero(c.twist) for c in cmds) > 5)
        outlier = pose(-1.0, 0.0, 0.0, _now(probe) + 1e6) if body == 'robot' else \
            pose(5.0, 0.0, math.pi, _now(probe) + 1e6)
        (pub if body == 'robot' else human).publish(outlier)
        ros.spin_for(0.05)
        n = len(cmds)
        # the human now stands 0.3 m ahead: the planner must see them and stop
        assert feed(5.0, -0.7, lambda: len(cmds) > n + 10 and is_zero(cmds[-1].twist)
                    and planner._last_tick.reason == 'human_too_close')
        track = planner.loop.robot if body == 'robot' else planner.loop.humans['h1']
        # a robot pose is rejected; a human one is still a person, taken at its arrival
        counts = track.skipped if body == 'robot' else track.repaired
        assert counts['future' if body == 'robot' else 'future_stamp'] == 1
        assert track.state.stamp < _now(probe) + 1.0
    assert any('future' in t for t in rec.texts())


def test_planner_yaml_command_line_refuses_options_instead_of_writing_a_file_named_so(
        tmp_path, capsys, monkeypatch):
    from friwalk_socnav.ros import planner_yaml
    monkeypatch.chdir(tmp_path)
    assert planner_yaml.main(['--help']) == 0
    assert 'usage' in capsys.readouterr().out
    assert planner_yaml.main(['--out', 'x.yaml']) == 2
    assert 'unexpected arguments' in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    out = tmp_path / 'p.yaml'
    assert planner_yaml.main([str(out)]) == 0
    assert out.read_text(encoding='utf-8') == planner_yaml.text()
