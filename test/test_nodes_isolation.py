"""The test suite's own DDS isolation: domains no other process holds, foreign publishers seen."""
from pathlib import Path
import subprocess
import sys

from geometry_msgs.msg import TwistStamped
import pytest
import test_nodes_support as support
from test_nodes_support import new_domain, RosContext

HERE = Path(__file__).resolve().parent

_OTHER_SUITE = f"""
import sys
sys.path.insert(0, {str(HERE)!r})
import test_nodes_support as s
print(' '.join(str(s.new_domain()) for _ in range(s.POOL)), flush=True)
sys.stdin.read()        # hold the locks until the parent closes stdin
"""


def test_two_processes_never_share_a_domain():
    ours = {new_domain() for _ in range(support.POOL)}
    other = subprocess.Popen([sys.executable, '-c', _OTHER_SUITE], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    try:
        theirs = {int(d) for d in other.stdout.readline().split()}
        assert len(theirs) == support.POOL
        assert not ours & theirs, (ours, theirs)
        # a third process, started while both hold theirs, avoids both
        third = subprocess.run([sys.executable, '-c', _OTHER_SUITE], input='',
                               capture_output=True, text=True, timeout=30)
        assert not {int(d) for d in third.stdout.split()} & (ours | theirs)
    finally:
        other.communicate('', timeout=30)


def test_the_lock_goes_with_the_process():
    taken = subprocess.run([sys.executable, '-c', _OTHER_SUITE], input='', capture_output=True,
                           text=True, timeout=30).stdout.split()
    assert taken
    for domain in map(int, taken):
        f = support._try_lock(domain) if domain not in dict(support._held) else None
        if f is not None:           # free again once that process ended
            f.close()
        assert domain in dict(support._held) or f is not None


def test_a_second_publisher_of_the_same_node_name_is_reported():
    from rclpy.node import Node
    domain = new_domain()
    with RosContext(domain) as ours:
        probe = ours.add(Node('probe', context=ours.context))
        probe.create_subscription(TwistStamped, 'cmd_vel', lambda m: None, 10)
        ours.add(Node('planner', context=ours.context)).create_publisher(
            TwistStamped, 'cmd_vel', 10)
        assert ours.spin_until(lambda: probe.count_publishers('cmd_vel') == 1, 5.0)
        assert ours.foreign_publishers() == []
        with RosContext(domain) as foreign:       # another suite's planner on our domain
            foreign.add(Node('planner', context=foreign.context)).create_publisher(
                TwistStamped, 'cmd_vel', 10)
            assert ours.spin_until(lambda: probe.count_publishers('cmd_vel') == 2, 5.0)
            assert ours.foreign_publishers() == ['/cmd_vel: 2 publishers of node /planner']
            with pytest.raises(AssertionError, match='publishers from outside the test'):
                ours.__exit__(None, None, None)
            ours.nodes.clear()
