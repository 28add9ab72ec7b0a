"""
Commands and goals like nav2 (issue 27, item 4): the gate alone, then the planner over topics.

Commands at the rate while a goal is active (zeros included: stale data, a person in the
way); exactly one zero when the goal is reached, cancelled or refused, then silence;
`command_heartbeat` keeps a command every tick. One goal subscription takes volatile and
transient-local publishers without a QoS warning, and goals in `goal_frames`.
"""
import time

from friwalk_socnav.loop.command_gate import CommandGate, FINAL, QUIET, SEND
from friwalk_socnav.ros import topics
from geometry_msgs.msg import PoseStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from test_nodes_support import is_zero, planner_with_probe, pose, probe_node, RosContext


def test_gate_streams_while_active_then_one_final_zero_then_quiet():
    gate = CommandGate()
    assert gate.decide(False) == QUIET                  # start, no goal: nothing
    gate.goal_set()
    assert [gate.decide(True) for _ in range(3)] == [SEND] * 3
    assert [gate.decide(False) for _ in range(3)] == [FINAL, QUIET, QUIET]


def test_gate_owes_a_zero_to_a_goal_reached_at_once_and_none_after_a_cancel():
    gate = CommandGate()
    gate.goal_set()
    assert gate.decide(False) == FINAL                   # at the goal on its first tick
    gate.goal_set()
    assert gate.decide(True) == SEND
    gate.zero_sent()                                     # the cancel published its zero
    assert gate.decide(False) == QUIET


def test_gate_heartbeat_sends_every_tick():
    gate = CommandGate(heartbeat=True)
    assert [gate.decide(a) for a in (False, True, False, False)] == [SEND] * 4


def _setup(ros, **kw):
    planner, probe, pub, cmds, rec = planner_with_probe(ros, **kw)
    assert ros.spin_until(lambda: planner.count_subscribers(topics.CMD_VEL) > 0
                          and pub.get_subscription_count() > 0, 5.0)
    return planner, probe, pub, cmds, rec


def _feed(ros, probe, pub, seconds, x=0.0, until=lambda: False):
    """Publish robot poses at (x, 0) every ~10 ms for `seconds` or until until()."""
    end = time.monotonic() + seconds
    while time.monotonic() < end and not until():
        pub.publish(pose(x, 0.0, 0.0, probe.get_clock().now().nanoseconds * 1e-9))
        ros.spin_for(0.01)
    return until()


def _moving(cmds):
    return sum(not is_zero(c) for _t, c in cmds)


def test_no_goal_no_command_and_heartbeat_keeps_the_stream():
    with RosContext() as ros:
        _planner, probe, pub, cmds, _rec = _setup(ros)
        _feed(ros, probe, pub, 0.6)
        quiet = len(cmds)
    with RosContext() as ros:
        _planner, probe, pub, cmds, _rec = _setup(ros, command_heartbeat=True)
        assert _feed(ros, probe, pub, 5.0, until=lambda: len(cmds) >= 20)
    assert quiet == 0, 'commands without a goal would fight teleop'
    assert all(is_zero(c) for _t, c in cmds)


def test_goal_streams_at_the_rate_then_one_zero_at_the_goal_then_silence():
    with RosContext() as ros:
        planner, probe, pub, cmds, _rec = _setup(ros, goal_x=3.0, goal_y=0.0)
        assert _feed(ros, probe, pub, 10.0, until=lambda: _moving(cmds) >= 5), 'never drove'
        n = len(cmds)
        _feed(ros, probe, pub, 0.5)
        assert len(cmds) - n >= 15, 'not at the rate (50 Hz) while the goal is active'
        assert all(not is_zero(c) for _t, c in cmds[n:])
        n = len(cmds)
        assert _feed(ros, probe, pub, 5.0, x=3.0, until=lambda: planner.at_goal)
        _feed(ros, probe, pub, 0.5, x=3.0)      # at the goal: poses go on, commands do not
        after = [c for _t, c in cmds[n:]]
    first_zero = next(k for k, c in enumerate(after) if is_zero(c))
    assert len(after) - first_zero == 1 and is_zero(after[-1]), after[first_zero:]


def test_stale_robot_pose_while_a_goal_is_active_gives_zeros_at_the_rate():
    with RosContext() as ros:
        planner, probe, pub, cmds, _rec = _setup(ros, goal_x=3.0, goal_y=0.0)
        assert _feed(ros, probe, pub, 10.0, until=lambda: _moving(cmds) >= 5), 'never drove'
        n = len(cmds)
        ros.spin_for(0.8)                      # mocap lost the walker: no pose at all
        after = [c for _t, c in cmds[n:]]
        reason = planner._last_tick.reason
    first_zero = next(k for k, c in enumerate(after) if is_zero(c))
    zeros = after[first_zero:]
    assert reason == 'robot_stale' and all(is_zero(c) for c in zeros)
    assert len(zeros) >= 15, f'{len(zeros)} zeros in 0.8 s: the base needs them at the rate'


def test_refused_goal_with_none_active_is_one_zero_and_a_map_goal_is_taken():
    with RosContext() as ros:
        planner, probe, pub, cmds, rec = _setup(ros)
        goals = probe.create_publisher(PoseStamped, topics.GOAL, topics.reliable_qos())
        assert ros.spin_until(lambda: goals.get_subscription_count() > 0, 5.0)
        goals.publish(pose(1.0, 0.0, 0.0, 0.0, frame='odom'))
        assert _feed(ros, probe, pub, 5.0, until=lambda: len(cmds) >= 1)
        _feed(ros, probe, pub, 0.4)
        refused = list(cmds)
        goals.publish(pose(2.0, 0.0, 0.0, 0.0, frame='map'))
        assert _feed(ros, probe, pub, 10.0, until=lambda: _moving(cmds) >= 5)
        goal = planner.goal
    assert len(refused) == 1 and is_zero(refused[0][1])
    assert any("frame 'odom' is not one of ['world', 'map']" in t for t in rec.texts())
    assert goal == (2.0, 0.0)


def test_one_goal_subscription_takes_volatile_and_transient_local_publishers():
    """Volatile (RViz) and transient-local (the simulator) goals both arrive, no warning."""
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    with RosContext() as ros:
        planner, _probe, _pub, _cmds, rec = _setup(ros)
        assert len(planner.get_subscriptions_info_by_topic(topics.GOAL)) == 1
        for k, qos in enumerate((topics.reliable_qos(), latched)):
            goals = ros.add(probe_node(ros.context, name=f'goal_source_{k}')).create_publisher(
                PoseStamped, topics.GOAL, qos)
            assert ros.spin_until(lambda g=goals: g.get_subscription_count() > 0, 5.0)
            goals.publish(pose(1.0 + k, 0.0, 0.0, 0.0))
            assert ros.spin_until(lambda k=k: planner.goal == (1.0 + k, 0.0), 5.0), qos
            ros.spin_for(0.2)
        assert not [t for t in rec.texts() if 'incompatible' in t]
        ros.add(probe_node(ros.context, name='goal_source_be')).create_publisher(
            PoseStamped, topics.GOAL, best_effort)
        assert ros.spin_until(lambda: any('incompatible' in t and topics.GOAL in t
                                          for t in rec.texts()), 5.0), rec.texts()


def test_the_watchdog_is_silent_while_no_goal_is_driven_and_zeroes_while_one_is():
    # the watchdog fires when the timer stalls (a loaded machine, /clock stopped): without a
    # goal the base's last command from us is a zero already, so it must not start a stream
    with RosContext() as ros:
        planner, probe, pub, cmds, _rec = _setup(ros)
        planner._on_stale_command(0.3)
        ros.spin_for(0.3)
        silent = len(cmds)
        planner.gate.goal_set()                 # a goal being driven: the zero must go out
        planner._on_stale_command(0.3)
        assert ros.spin_until(lambda: len(cmds) > silent, 2.0)
    assert silent == 0 and is_zero(cmds[-1][1])
