"""
Fail-safe reactions of the planner node (issue 28): clock, goals, robot source, QoS.

In one process, over real topics. Times are measured on the steady clock at the probe's
receipt of each cmd_vel message; the tests wait on conditions, never on fixed sleeps alone.
"""
import math
import time

from friwalk_socnav.ros import topics
from friwalk_socnav.ros.planner_node import PlannerNode
from geometry_msgs.msg import PoseStamped
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Empty
from test_nodes_support import is_zero, planner_with_probe, pose, probe_node, RosContext

REACTION = {}
"""Measured reaction times [s] by fault (printed with -s; the report quotes them)."""


def _params(**kw):
    return [Parameter(k, value=v) for k, v in kw.items()]


def _setup(ros, **kw):
    """Start a planner with a goal ahead, and a probe: robot pose publisher, timed cmd_vel."""
    kw.setdefault('goal_x', 5.0)
    kw.setdefault('goal_y', 0.0)
    return planner_with_probe(ros, **kw)


def _moving(cmds):
    return sum(not is_zero(c) for _t, c in cmds)


def _drive(ros, probe, pub, cmds, x=-1.0, clock=None, t0=100.0, until=None, seconds=10.0):
    """Publish robot poses (and /clock, simulated from t0) every ~10 ms until until()."""
    until = until or (lambda: _moving(cmds) >= 10)
    end, k = time.monotonic() + seconds, 0
    while time.monotonic() < end and not until():
        if clock is not None:
            t = t0 + 0.01 * k
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = int(t), int(round((t % 1.0) * 1e9))
            clock.publish(msg)
        else:
            t = probe.get_clock().now().nanoseconds * 1e-9
        pub.publish(pose(x, 0.0, 0.0, t))
        ros.spin_for(0.01)
        k += 1
    return until()


def test_clock_stops_while_driving_watchdog_zeroes_on_steady_time():
    stale, rate = 0.2, 50.0
    with RosContext() as ros:
        planner, probe, pub, cmds, rec = _setup(ros, use_sim_time=True, stale_timeout=stale,
                                                rate_hz=rate)
        clock = probe.create_publisher(Clock, topics.CLOCK, 10)
        assert _drive(ros, probe, pub, cmds, clock=clock), 'never drove on simulated time'
        # /clock stops (the simulator died): no clock, no pose; the control timer stops too
        assert ros.spin_until(lambda: cmds and is_zero(cmds[-1][1]), 2.0)
        last_moving = max(t for t, c in cmds if not is_zero(c))
        first_zero = min(t for t, c in cmds if is_zero(c) and t > last_moving)
        ros.spin_for(0.1)
    reaction = first_zero - last_moving
    REACTION['clock_stops'] = reaction
    print(f'/clock stops: zero {reaction:.3f} s (steady) after the last moving command')
    assert reaction <= stale + 1.0 / rate + 0.05
    assert all(is_zero(c) for t, c in cmds if t >= first_zero)
    assert any('is /clock running' in t for t in rec.texts())


def test_use_sim_time_is_read_only_after_start():
    with RosContext() as ros:
        planner = ros.add(PlannerNode(context=ros.context))
        res = planner.set_parameters([Parameter('use_sim_time', value=True)])[0]
        assert not res.successful and "'use_sim_time' is read-only" in res.reason
        assert planner.get_parameter('use_sim_time').value is False
        assert not planner.get_clock().ros_time_is_active
        assert planner.set_parameters([Parameter('use_sim_time', value=False)])[0].successful


def _cancelled(ros, probe, pub, cmds, planner, cancel):
    assert _drive(ros, probe, pub, cmds), 'never drove'
    n = len(cmds)
    t_cancel = time.monotonic()
    cancel()
    assert _drive(ros, probe, pub, cmds, until=lambda: any(is_zero(c) for _t, c in cmds[n:]))
    # the robot poses go on for 0.5 s (25 ticks): the cancel's zero stays the last command
    _drive(ros, probe, pub, cmds, until=lambda: False, seconds=0.5)
    after = [c for _t, c in cmds[n:]]
    first_zero = next(k for k, c in enumerate(after) if is_zero(c))
    t_zero = cmds[n + first_zero][0]
    assert all(is_zero(c) for c in after[first_zero:]), 'drove again after the cancel'
    assert len(after) - first_zero == 1, 'more than one zero after the cancel: not idle'
    assert planner.goal is None and planner._last_tick.reason == 'no_goal'
    return t_zero - t_cancel


def test_nan_goal_at_run_time_cancels_zero_then_no_goal():
    with RosContext() as ros:
        planner, probe, pub, cmds, _rec = _setup(ros)
        reaction = _cancelled(ros, probe, pub, cmds, planner, lambda: planner.set_parameters(
            [Parameter('goal_x', value=math.nan)]))
        assert 'goal_x set to NaN' in planner.status or planner.status.startswith('no goal')
    REACTION['nan_goal'] = reaction
    print(f'NaN goal: zero {reaction:.3f} s after the parameter was set')


def test_goal_cancel_topic_zero_then_no_goal_and_a_new_goal_drives_again():
    with RosContext() as ros:
        planner, probe, pub, cmds, _rec = _setup(ros)
        cancel = probe.create_publisher(Empty, topics.GOAL_CANCEL, topics.reliable_qos())
        assert ros.spin_until(lambda: cancel.get_subscription_count() > 0, 5.0)
        reaction = _cancelled(ros, probe, pub, cmds, planner, lambda: cancel.publish(Empty()))
        REACTION['goal_cancel'] = reaction
        print(f'goal_cancel: zero {reaction:.3f} s after the message was published')
        planner.set_parameters([Parameter('goal_x', value=4.0)])
        n = _moving(cmds)
        assert _drive(ros, probe, pub, cmds, until=lambda: _moving(cmds) > n + 5)


def test_second_robot_publisher_stops_and_names_both_until_one_remains():
    with RosContext() as ros:
        planner, probe, pub, cmds, rec = _setup(ros)
        assert _drive(ros, probe, pub, cmds), 'never drove'
        ghost_node = ros.add(probe_node(ros.context, name='ghost_mocap'))
        ghost = ghost_node.create_publisher(PoseStamped, topics.mocap_topic(topics.ROBOT_BODY),
                                            topics.sensor_qos())
        t_ghost = time.monotonic()

        def both():
            now = probe.get_clock().now().nanoseconds * 1e-9
            ghost.publish(pose(0.5, 0.0, 0.0, now))      # 1.5 m ahead of the real robot
            ros.spin_for(0.005)     # (depth 1: the next real pose would replace it unread)
            return planner.robot_conflict is not None
        assert _drive(ros, probe, pub, cmds, until=both, seconds=5.0)
        t_detect = time.monotonic()
        n = len(cmds)
        assert _drive(ros, probe, pub, cmds, until=lambda: (both(), len(cmds) > n + 10)[1])
        first = next(k for k, (t, c) in enumerate(cmds) if t > t_ghost and is_zero(c))
        assert all(is_zero(c) for _t, c in cmds[first:])
        warned = [t for t in rec.texts() if 'publishers on the robot pose topic' in t]
        assert warned and '/ghost_mocap' in warned[0] and '/probe' in warned[0], rec.texts()
        assert 'robot_publishers' in planner.status
        REACTION['robot_publishers'] = cmds[first][0] - t_ghost
        print(f'second robot publisher: zero {cmds[first][0] - t_ghost:.3f} s after it '
              f'started (conflict seen after {t_detect - t_ghost:.3f} s)')
        # the ghost goes away: the check at 1 Hz sees one publisher and the walker resumes
        ghost_node.destroy_publisher(ghost)
        m = _moving(cmds)
        assert _drive(ros, probe, pub, cmds, until=lambda: _moving(cmds) > m + 5, seconds=5.0)
        assert planner.robot_conflict is None


def test_qos_mismatch_on_a_human_topic_warns_with_tick_intake():
    with RosContext() as ros:
        planner, probe, _pub, _cmds, rec = _setup(
            ros, human_intake='tick', mocap_qos='reliable', human_bodies=['alice'])
        best_effort = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
        probe.create_publisher(PoseStamped, topics.mocap_topic('alice'), best_effort)
        alice = topics.mocap_topic('alice')

        def warned():
            return [t for t in rec.texts() if 'incompatible' in t and alice in t]
        assert ros.spin_until(warned, 5.0), rec.texts()
    assert 'RELIABILITY' in warned()[0], warned()
    # the robot's sensor-data publisher of the probe is refused by the reliable robot
    # subscription too, and said so
    assert any(topics.mocap_topic(topics.ROBOT_BODY) in t for t in rec.texts()
               if 'incompatible' in t)
