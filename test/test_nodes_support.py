"""Helpers of the node tests (no tests here): ROS domains, contexts, spinning, probes."""
import fcntl
import math
import os
from pathlib import Path
import tempfile
import time

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

DOMAINS = range(1, 102)
"""ROS_DOMAIN_IDs the tests may take: 1-101, the ids whose DDS ports stay below Linux's
ephemeral range (domain 0, every ROS user's default, is left alone)."""
POOL = 8
"""Domains one test process holds at most: each test takes the next, cycling, so that a
process a previous test left shutting down is not on the next test's domain."""
LOCK_DIR = Path(tempfile.gettempdir()) / 'friwalk_socnav_ros_domains'
_held = []      # (domain, open lock file) of this process, in the order taken
_next = 0


def _try_lock(domain):
    """Return the lock file of `domain`, held by this process, or None if another holds it."""
    LOCK_DIR.mkdir(exist_ok=True)
    f = open(LOCK_DIR / f'{domain}.lock', 'a')
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.close()
        return None
    f.truncate(0)
    f.write(f'{os.getpid()}\n')
    f.flush()
    return f


def new_domain():
    """
    Return a ROS_DOMAIN_ID for one test that no other live process on the machine holds.

    A domain is held with an exclusive flock on LOCK_DIR/<id>.lock for the life of this test
    process (the kernel releases it when the process ends, however it ends), so any number
    of suites can run at once without seeing each other's topics. A process takes up to POOL
    domains and then cycles through them; children it starts inherit no lock and need none.
    """
    global _next
    if len(_held) < POOL:
        for domain in DOMAINS:
            if domain in (d for d, _ in _held):
                continue
            f = _try_lock(domain)
            if f is not None:
                _held.append((domain, f))
                return domain
        if not _held:
            raise RuntimeError(f'every ROS domain in {DOMAINS} is held by another process '
                               f'(locks in {LOCK_DIR})')
    domain = _held[_next % len(_held)][0]
    _next += 1
    return domain


UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'
"""What rmw calls the node of an endpoint whose node has not been discovered yet."""


def duplicate_publishers(node, topics):
    """
    Say which of `topics` have two publishers from nodes of the same name: a foreign process.

    A test starts one node of each name, so a second '/planner' publishing cmd_vel on the
    test's domain is another suite's or a previous test's. node: any rclpy node on the
    domain; returns lines 'topic: N publishers of node /ns/name'.
    """
    out = []
    for topic in sorted(topics):
        count = {}
        for info in node.get_publishers_info_by_topic(topic):
            key = f'{info.node_namespace.rstrip("/")}/{info.node_name}'
            count[key] = count.get(key, 0) + 1
        out += [f'{topic}: {n} publishers of node {key}' for key, n in count.items()
                if n > 1 or UNKNOWN_NODE in key]
    return out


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

    def foreign_publishers(self, settle=2.0):
        """
        Duplicate-named publishers on the topics this context's nodes subscribe to.

        A publisher's node name reaches the graph after its endpoint: spin up to `settle` [s]
        until every publisher has its name (one that never gets one is reported as unknown).
        """
        topics = {sub.topic_name for n in self.nodes for sub in n.subscriptions}
        if not self.nodes or not topics:
            return []
        node = self.nodes[0]

        def named():
            return all(i.node_name != UNKNOWN_NODE for t in topics
                       for i in node.get_publishers_info_by_topic(t))
        self.spin_until(named, settle)
        return duplicate_publishers(node, topics)

    def __exit__(self, exc_type, *exc):
        """Check that no foreign process published to the test, destroy the nodes, shut down."""
        import rclpy
        foreign = self.foreign_publishers() if exc_type is None else []
        for n in self.nodes:
            self.executor.remove_node(n)
            n.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)
        assert not foreign, (f'publishers from outside the test on domain {self.domain}: '
                             f'{foreign}')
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


def planner_with_probe(ros, **params):
    """
    Start a planner (parameter overrides `params`) and a probe on `ros`.

    Returns (planner, probe, robot pose publisher, cmds, log recorder); cmds collects
    (steady receipt time [s], Twist) of every cmd_vel.
    """
    from friwalk_socnav.ros import topics
    from friwalk_socnav.ros.planner_node import PlannerNode
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from rclpy.parameter import Parameter
    planner = ros.add(PlannerNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    rec = LogRecorder(planner.throttle.logger)
    planner.throttle.logger = rec
    probe = ros.add(probe_node(ros.context))
    pub = probe.create_publisher(PoseStamped, topics.mocap_topic(topics.ROBOT_BODY),
                                 topics.sensor_qos())
    cmds = []
    probe.create_subscription(TwistStamped, topics.CMD_VEL,
                              lambda m: cmds.append((time.monotonic(), m.twist)),
                              topics.reliable_qos())
    return planner, probe, pub, cmds, rec
