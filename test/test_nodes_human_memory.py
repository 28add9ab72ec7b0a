"""The planner node keeps stopping for a person it stops seeing (issue 28), over real topics."""
import time

from friwalk_socnav.ros import topics
from geometry_msgs.msg import PoseStamped
from test_nodes_inprocess import _now, _planner_only
from test_nodes_support import is_zero, LogRecorder, pose, probe_node, RosContext

DAYS = 3 * 86400.0


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _publish_for(ros, probe, pub, seconds, human=None, age=0.0):
    """Publish the robot at (-1, 0) heading +x (and the human at x, y, stamped age [s] old)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        t = _now(probe)
        pub.publish(pose(-1.0, 0.0, 0.0, t))
        if human is not None:
            human[0].publish(pose(human[1], human[2], 3.14, t - age))
        ros.spin_for(0.01)


def _with_human(ros, **kw):
    planner, probe, pub, cmds = _planner_only(ros, human_bodies=['h1'], **kw)
    hpub = probe.create_publisher(PoseStamped, topics.mocap_topic('h1'), topics.sensor_qos())
    rec = LogRecorder(planner.throttle.logger)
    planner.throttle.logger = rec
    return planner, probe, pub, hpub, cmds, rec


def test_a_person_who_stops_publishing_close_ahead_is_still_stopped_for():
    with RosContext() as ros:
        planner, probe, pub, hpub, cmds, rec = _with_human(ros, human_timeout=0.5)
        _publish_for(ros, probe, pub, 0.3, (hpub, -0.6, 0.0))      # 0.4 m ahead
        assert planner.loop.humans['h1'].hypotheses, 'the human was never taken'
        last_seen = _now(probe)
        _publish_for(ros, probe, pub, 1.5)                            # 3x human_timeout
        after = [c for c in cmds if _stamp(c) > last_seen]
        assert len(after) > 40 and all(is_zero(c.twist) for c in after)
        assert 'last seen' in planner.status and planner.present_names == ('h1',)


def test_a_person_stamped_days_ago_is_a_person_now():
    with RosContext() as ros:
        planner, probe, pub, hpub, cmds, rec = _with_human(ros)
        _publish_for(ros, probe, pub, 0.2, (hpub, -0.6, 0.0), age=DAYS)
        assert planner.loop.humans['h1'].hypotheses, 'the human was never taken'
        t = _now(probe)
        _publish_for(ros, probe, pub, 0.5, (hpub, -0.6, 0.0), age=DAYS)
        after = [c for c in cmds if _stamp(c) > t]
        assert len(after) > 10 and all(is_zero(c.twist) for c in after)
        warned = [w for w in rec.texts() if 'old on arrival' in w]
        assert len(warned) == 1 and topics.mocap_topic('h1') in warned[0]
        assert 'use_sim_time' in warned[0]
        assert planner.loop.repaired()['h1']['stale_stamp'] > 10


def test_a_second_publisher_on_a_human_topic_is_named_once():
    with RosContext() as ros:
        planner, probe, pub, hpub, cmds, rec = _with_human(ros)
        other = ros.add(probe_node(ros.context, 'ghost_source'))
        gpub = other.create_publisher(PoseStamped, topics.mocap_topic('h1'), topics.sensor_qos())
        end = time.monotonic() + 2.5            # the check runs with /diagnostics, at 1 Hz
        while time.monotonic() < end:
            t = _now(probe)
            pub.publish(pose(-1.0, 0.0, 0.0, t))
            hpub.publish(pose(-0.6, 0.0, 0.0, t))
            gpub.publish(pose(4.0, 4.0, 0.0, t))
            ros.spin_for(0.01)
        warned = [w for w in rec.texts() if 'publishers on' in w]
        assert len(warned) == 1 and 'ghost_source' in warned[0], rec.texts()
        assert planner.human_publishers[topics.mocap_topic('h1')] == 2
        # both places are kept as obstacles, under one person's name
        assert len(planner.loop.humans['h1'].hypotheses) == 2
        assert planner.present_names == ('h1',)
