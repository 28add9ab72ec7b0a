"""Helpers of the node tests (no tests here): ROS domains, contexts, spinning, probes."""
import itertools
import math
import os
import time

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

_COUNTER = itertools.count()
_BASE = 40 + (os.getpid() % 6) * 10


def new_domain():
    """Return a ROS_DOMAIN_ID for one test: 40-99, 10 per pytest process (by pid), cycling."""
    return _BASE + next(_COUNTER) % 10


class RosContext:
    """rclpy context of its own, on a domain of its own, with an executor; use with `with`."""

    def __init__(self, domain=None):
        """Create and init the context (rclpy signal handlers off)."""
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        self.domain = new_domain() if domain is None else domain
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=self.domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes = []

    def add(self, node):
        """Spin `node` on this context's executor; returns it."""
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate, timeout, step=0.01):
        """Spin until predicate() is true or `timeout` [s] of wall time; returns predicate()."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=step)
        return predicate()

    def spin_for(self, seconds):
        """Spin for a wall-clock duration [s]."""
        self.spin_until(lambda: False, seconds)

    def __enter__(self):
        """Return self."""
        return self

    def __exit__(self, *exc):
        """Destroy the nodes and shut the context down."""
        import rclpy
        for n in self.nodes:
            self.executor.remove_node(n)
            n.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)
        return False


def probe_node(context, name='probe'):
    """Create a plain node on `context` (publishers/subscribers of a test)."""
    from rclpy.node import Node
    return Node(name, context=context)


def pose(x, y, yaw, t, frame='world'):
    """Build a PoseStamped of a planar pose stamped at t [s]."""
    from geometry_msgs.msg import PoseStamped
    from friwalk_socnav.ros.conversions import fill_pose
    return fill_pose(PoseStamped(), x, y, yaw, t, frame)


def is_zero(twist):
    """Say whether the twist commands standstill (v = 0, omega = 0)."""
    return twist.linear.x == 0.0 and twist.angular.z == 0.0


def finite_twist(twist):
    """Say whether every component of the twist is finite."""
    return all(math.isfinite(v) for v in (twist.linear.x, twist.linear.y, twist.linear.z,
                                          twist.angular.x, twist.angular.y, twist.angular.z))


class LogRecorder:
    """Stands in for a node logger: keeps (level, text) and forwards to the real one."""

    def __init__(self, logger):
        """Wrap `logger`."""
        self.logger, self.records = logger, []

    def warning(self, text, **kw):
        """Record and forward a warning."""
        self.records.append(('warning', text))
        return self.logger.warning(text, **kw)

    def texts(self):
        """All recorded warning texts."""
        return [t for _, t in self.records]
