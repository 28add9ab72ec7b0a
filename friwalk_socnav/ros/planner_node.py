"""
The `planner` node: mocap poses in, FriWalk command out, at a fixed rate.

A thin shell around friwalk_socnav.loop.PlannerLoop, which owns every rule: it subscribes to
the robot's and the humans' geometry_msgs/PoseStamped (vrpn_mocap topics, best-effort
sensor-data QoS by default; humans listed, or discovered on `<mocap_prefix>/<body>/pose`) and
to `goal_pose`, hands each decoded pose to the loop, ticks it from a timer at `rate_hz` and
publishes its command on `cmd_vel` (TwistStamped, or Twist with stamped:=false) while a goal
is active, one zero when it ends, then nothing (loop.command_gate; `command_heartbeat` keeps
a command every tick), the front
`steering_angle` [rad, + left], the controller's internals, the ovals as markers and
/diagnostics. Topic names and types: friwalk_socnav.ros.topics.

Safety (doc/safety.md, 'Safety rules'): every pose subscription takes raw CDR bytes, decoded by
friwalk_socnav.pose_cdr, so a malformed message is counted and dropped; any exception in a
callback or the timer publishes a zero command first, then the process exits with status 1;
on every catchable stop signal (SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1/2, SIGPIPE) the node
publishes a zero command before it exits. A steady-clock watchdog (ros.watchdog) publishes a
zero command whenever no command was decided for stale_timeout, whatever /clock, the timer or
a callback do; a second publisher on the robot pose topic stops the walker until one remains;
a NaN goal_x/goal_y or a message on `goal_cancel` cancels the goal. doc/safety.md lists every
fault and its reaction. `planner --help` prints the parameters.
"""
from collections import deque
import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, Twist, TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import qos_policy_name_from_kind
from rclpy.serialization import deserialize_message
from std_msgs.msg import Empty, Float64, Float64MultiArray, Int8, MultiArrayDimension, String
from visualization_msgs.msg import Marker, MarkerArray

from . import topics
from .common import check_command_line, parameter_help, publisher_nodes, run, Throttle
from .conversions import fill_twist
from .parameters import PlannerParameters, refuse_undeclared_overrides
from .watchdog import SteadyWatchdog
from ..core.controller_base import held_oval
from ..core.kinematics import command_path, FRIWALK_LIMITS
from ..core.oval import boundary, OvalShape
from ..core.scene import in_reach, reach_of
from ..core.types import Command
from ..loop.command_gate import CommandGate, FINAL, SEND
from ..loop.params import NodeParams
from ..loop.planner_loop import clock_hint, explain_skip, PlannerLoop
from ..loop.robot_source import impossible_jump, publisher_conflict
from ..pose_cdr import decode_pose_stamped, PoseDecodeError
from ..pose_filter import taken_at_tick, track_of

NODE_NAME = 'planner'
MARKER_SAMPLES = 24
"""Points per half of an oval marker (the marker has 2 (n + 1))."""
MARKER_PATH_STEP = 0.1
"""Time step [s] of the command path drawn in the markers."""
POSE_QOS_DEPTH = 1
"""The robot's pose queue: only the newest is needed (a second publisher shows as jumps)."""
HUMAN_QOS_DEPTH = 8
"""
A human's pose queue, drained at every tick (human_intake 'tick'): every pose is offered to
the track, so poses from a second publisher interleaved with the person's are all seen (with
depth 1 the newest alone was taken and a ghost publishing right after the person hid them).
Two publishers at 120 Hz give about 5 poses per 50 Hz tick.
"""
LEVELS = {'ok': DiagnosticStatus.OK, 'at_goal': DiagnosticStatus.OK}
WATCHDOG_MIN_PERIOD = 0.005
"""Shortest check period of the steady watchdog [s] (it checks at the control period)."""


def _point(x, y):
    p = Point()
    p.x, p.y = float(x), float(y)
    return p


def receipt_age(info, wall_ns):
    """
    Return how long ago [s] a taken message arrived, within [0, 1] s.

    wall_ns minus its DDS `received_timestamp` (system clock [ns]); 0 when the middleware
    gives none.

    Poses taken together at a tick keep their own arrival times (a repaired stamp falls back
    to it), so two of them never share one time and their differences give the velocity.
    """
    received = info.get('received_timestamp') if isinstance(info, dict) else None
    if not received:
        return 0.0
    return min(max(0.0, (wall_ns - received) * 1e-9), 1.0)


def _marker(frame, stamp, ns, kind, x, y, rgb, size, text, z=0.0):
    """Return a single-point marker (sphere, text) at (x, y, z) [m] of `size` [m]."""
    m = Marker()
    m.header.frame_id, m.header.stamp = frame, stamp
    m.ns, m.id, m.type, m.action = ns, 0, kind, Marker.ADD
    m.pose.position.x, m.pose.position.y, m.pose.position.z = float(x), float(y), float(z)
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = float(size)
    m.color.r, m.color.g, m.color.b = rgb
    m.color.a = 1.0
    m.text = text
    return m


def command_rate(times):
    """(rate [Hz], longest gap [s]) of commands published at steady `times` [s]; NaN: < 2."""
    if len(times) < 2:
        return math.nan, math.nan
    gap = max(b - a for a, b in zip(times, times[1:]))
    return (len(times) - 1) / (times[-1] - times[0]), gap


class PlannerNode(Node):
    """Socially-aware planner: opinion dynamics choose the side, ovals make the path."""

    def __init__(self, **kwargs):
        """Check and declare the parameters, then wire subscriptions, publishers, timers."""
        super().__init__(NODE_NAME, **kwargs)
        self.done, self.exit_code = False, 0
        self._stopped = False
        self.parameters = PlannerParameters(self, on_change=self._params_changed)
        refuse_undeclared_overrides(self)
        node = self.parameters.node_params
        self.executor_kind = node.executor
        self.throttle = Throttle(self.get_logger(), node.warn_period)
        self.info_throttle = Throttle(self.get_logger(), node.warn_period)   # goal changes
        prefix = node.mocap_prefix.rstrip('/')
        self.mocap_prefix = prefix
        self.robot_topic = node.robot_topic or topics.mocap_topic(node.robot_body, prefix)
        self.topics = {}              # human name -> topic
        for b in node.human_bodies:
            self.topics[b] = topics.mocap_topic(b, prefix)
        for t in node.human_topics:
            self.topics[t] = t
        self.loop = PlannerLoop(self.parameters.params, node, humans=list(self.topics))
        self.gate = CommandGate(node.command_heartbeat)
        self.pose_qos = topics.mocap_qos(node.mocap_qos, depth=POSE_QOS_DEPTH)
        self.human_qos = topics.mocap_qos(node.mocap_qos, depth=HUMAN_QOS_DEPTH)
        self._sim_time = self.get_parameter('use_sim_time').value
        # runs before rclpy's TimeSource callback (rclpy calls the newest first)
        self.add_on_set_parameters_callback(self._refuse_use_sim_time)
        self.robot_conflict = None    # text naming the robot topic's publishers, or None
        self._robot_prev = None       # (stamp [s], x [m], y [m]) of the last accepted pose
        # human_intake 'tick': the human subscriptions live on a hidden node that no executor
        # spins; each tick takes the newest pose of each (depth 1), so DDS drops the rest in C++
        # and no Python callback runs per human message
        self.intake = {}              # human name -> its subscription, taken at each tick
        self.intake_node = None
        if node.human_intake == 'tick':
            # its own name even under `-r __node:=planner` (ros2 launch passes one to the whole
            # process): a local remap wins over the global one, so /planner stays one node and
            # `ros2 param` reaches the planner; namespace and topic remaps still apply to it
            hidden = f'_{self.get_name()}_humans'
            self.intake_node = Node(hidden, context=self.context,
                                    cli_args=['--ros-args', '-r', f'__node:={hidden}'],
                                    start_parameter_services=False)
        self._subscribe(node)
        self._advertise(node)
        self.goal_source = ''
        self._goal_from_params()
        self.status, self.status_level = 'starting', DiagnosticStatus.WARN
        self._repairs_warned, self._publishers_warned = set(), {}
        self.human_publishers = {}    # human topic -> its publisher count (checked at 1 Hz)
        self.at_goal = False
        self.present_names = ()
        self.last_command = Command()
        self.steps = 0
        self.guarded_steps = 0        # steps whose command the clearance guard replaced
        self._reasons = {}            # decided_by -> ticks since the last diagnostics
        self.robot_arrival = None
        self._last_marker = -math.inf
        self.latency = deque(maxlen=2000)     # newest robot pose arrival -> command out [s]
        self.step_time = deque(maxlen=2000)   # step start -> command out [s]
        # steady times [s] of the commands published since the last diagnostics, after the
        # last one before them: the command rate and its longest gap, reported at 1 Hz
        self._command_times = []
        self._start_timers(node)
        sources = ', '.join(self.topics) or 'none listed'
        self.get_logger().info(
            f"planner: method '{self.parameters.params.controller.method}', robot "
            f"'{node.robot_body}' on {self.robot_topic}, {len(self.topics)} human(s) "
            f"[{sources}]{', discovering more' if node.discover_humans else ''}, "
            f'{node.rate_hz:g} Hz, goal {self.loop.goal if self.loop.goal else "from goal_pose"}')
        if not node.has_human_source:
            self.get_logger().error(
                'no human source (human_bodies and human_topics empty, discover_humans '
                'false): the planner will not drive')

    def _subscribe(self, node):
        """Subscribe to the robot, the humans, the agents' opinions and the goal."""
        # raw: the CDR bytes are decoded here (pose_cdr), never by rclpy, so bad bytes are
        # counted and dropped instead of raising inside the executor
        self.create_subscription(PoseStamped, self.robot_topic, self._on_robot_pose,
                                 self.pose_qos, raw=True,
                                 event_callbacks=self._qos_events(self.robot_topic))
        for name, topic in self.topics.items():
            self._subscribe_human(name, topic)
        self.agent_opinions = {}       # body -> (z, receipt time on the node clock [s])
        for body in node.agent_bodies:
            topic = node.agent_opinion_topic.replace('{body}', body)
            self.create_subscription(Float64, topic, lambda m, b=body: self._on_opinion(b, m),
                                     topics.reliable_qos(), raw=True,
                                     event_callbacks=self._qos_events(topic))
        # reliable and volatile: matches volatile (RViz) and transient-local (the simulator)
        # publishers alike, so one subscription takes every goal without a QoS warning
        self.create_subscription(PoseStamped, topics.GOAL, self._on_goal,
                                 topics.reliable_qos(), raw=True,
                                 event_callbacks=self._qos_events(topics.GOAL))
        self.create_subscription(Empty, topics.GOAL_CANCEL,
                                 lambda _m: self._cancel_goal(f'message on {topics.GOAL_CANCEL}'),
                                 topics.reliable_qos(), raw=True)

    def _qos_events(self, topic):
        """Event callbacks of a subscription on `topic`: warn about incompatible publishers."""
        return SubscriptionEventCallbacks(
            incompatible_qos=lambda event, t=topic: self._incompatible_qos(t, event))

    def _incompatible_qos(self, topic, event):
        policy = qos_policy_name_from_kind(event.last_policy_kind)
        self.throttle.warn(f'qos:{topic}', f'a publisher on {topic} offers a QoS incompatible '
                           f'with this subscription (policy {policy}; mocap_qos '
                           f"'{self.node_params.mocap_qos}' for poses): none of its messages "
                           f'arrive ({event.total_count} such publisher(s) so far)')

    def _advertise(self, node):
        """Create the publishers: command, steering, internals, ovals, diagnostics."""
        self.stamped = node.stamped
        rel = topics.reliable_qos()
        self.pub_cmd = self.create_publisher(TwistStamped if self.stamped else Twist,
                                             topics.CMD_VEL, rel)
        self.pub_steer = self.create_publisher(Float64, topics.STEERING, rel)
        self.pub_z = self.create_publisher(Float64, topics.OPINION, rel)
        self.pub_u = self.create_publisher(Float64, topics.ATTENTION, rel)
        self.pub_gamma = self.create_publisher(Int8, topics.ROTATION_SENSE, rel)
        self.pub_att = self.create_publisher(String, topics.ATTENDED, rel)
        self.pub_reason = self.create_publisher(String, topics.REASON, rel)
        self.pub_rho = self.create_publisher(Float64MultiArray, topics.RHO, rel)
        self.pub_krep = self.create_publisher(Float64, topics.K_REP, rel)
        self.pub_markers = self.create_publisher(MarkerArray, topics.OVALS, rel)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, rel)

    def _start_timers(self, node):
        """Start the control timer, the steady watchdog, diagnostics and human discovery."""
        self.timer = self.create_timer(1.0 / node.rate_hz, self._on_timer)
        # steady clock: diagnostics, the robot publisher check and discovery go on when
        # /clock stops (the control timer is on the node clock, simulated time included)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.diag_timer = self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        if node.discover_humans:
            self.discover_timer = self.create_timer(1.0, self._discover_humans, clock=steady)
        self.watchdog = SteadyWatchdog(max(WATCHDOG_MIN_PERIOD, 1.0 / node.rate_hz),
                                       lambda: self.node_params.stale_timeout,
                                       self._on_stale_command).start()

    # --- parameters -------------------------------------------------------------------------
    @property
    def node_params(self):
        """Return the NodeParams in force."""
        return self.parameters.node_params

    @property
    def goal(self):
        """Goal in force, (x, y) [m], or None."""
        return self.loop.goal

    def _params_changed(self, node, params, names):
        """Hand accepted changes to the loop (new core params restart the controller)."""
        if params is not None:
            self.loop.set_params(params)
        self.loop.set_node_params(node)
        if names & {'goal_x', 'goal_y'}:
            self._goal_from_params(names & {'goal_x', 'goal_y'})
        if 'warn_period' in names:
            self.throttle.period = self.info_throttle.period = node.warn_period
        self.gate.heartbeat = node.command_heartbeat

    def _goal_from_params(self, changed=()):
        """Take goal_x/goal_y; `changed` (names set at run time) set to NaN cancels the goal."""
        gx, gy = self.node_params.goal_x, self.node_params.goal_y
        if math.isfinite(gx) and math.isfinite(gy):
            self._set_goal((gx, gy), 'parameters')
            return
        nan = sorted(n for n in changed if not math.isfinite(getattr(self.node_params, n)))
        if nan:
            self._cancel_goal(f"{' and '.join(nan)} set to NaN")

    def _set_goal(self, goal, source):
        if self.loop.set_goal(goal):
            self.gate.goal_set()
            self.info_throttle.info('goal', f'new goal ({goal[0]:.3f}, {goal[1]:.3f}) m from '
                                    f'{source}')
        self.goal_source = source
        self.at_goal = False

    def _cancel_goal(self, why):
        """Cancel the goal: a zero command now, then the ticks hold 'no_goal' (idle)."""
        had = self.loop.clear_goal()
        self.goal_source = ''
        self.at_goal = False
        if not self._stopped:
            self._publish_command(Command(0.0, 0.0, self.last_command.steering))
            self.gate.zero_sent()
        self.status, self.status_level = f'no goal: cancelled ({why})', DiagnosticStatus.WARN
        self._status_tick = None
        text = (f'goal cancelled ({why}): zero command, idle until a new goal' if had
                else f'cancel ({why}): no goal was set; zero command')
        self.info_throttle.info('goal_cancel', text)

    def _refuse_use_sim_time(self, parameters):
        """use_sim_time is read-only after start: the timers and pose clocks are built on it."""
        for p in parameters:
            if p.name == 'use_sim_time' and p.value != self._sim_time:
                reason = (f"parameter 'use_sim_time' is read-only: it is fixed at start-up "
                          f'({self._sim_time}; the control timer and the pose ages are built '
                          'on it); restart the planner to change it')
                self.get_logger().warning(f'refused: {reason}')
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    # --- inputs -----------------------------------------------------------------------------
    def _now(self):
        """Node clock [s]; off simulated time that is the system clock, read directly."""
        if self._sim_time:
            return self.get_clock().now().nanoseconds * 1e-9
        return time.time_ns() * 1e-9

    def _subscribe_human(self, name, topic):
        if self.intake_node is not None:
            sub = self.intake[name] = self.intake_node.create_subscription(
                PoseStamped, topic, lambda _m: None, self.human_qos, raw=True,
                callback_group=self.default_callback_group,
                event_callbacks=self._qos_events(topic))
            # no executor spins the intake node: its QoS events are waited on by this one
            for handler in sub.event_handlers:
                self.add_waitable(handler)
            return
        self.create_subscription(PoseStamped, topic, lambda m, n=name: self._on_human_pose(n, m),
                                 self.human_qos, raw=True, event_callbacks=self._qos_events(topic))

    def _take_humans(self):
        """
        human_intake 'tick': take every waiting pose of each human, offer those that matter.

        Oldest first, each at its DDS receipt time. The newest is always offered; an earlier
        one only if the newest does not explain it (pose_filter.taken_at_tick: another place,
        a ghost or a marker swap), so a second publisher is always seen while one body's
        2-3 poses a tick cost one offer. Replay takes them the same way.
        """
        now, wall = self._now(), time.time_ns()
        # never before the last tick: an earlier time would read as the clock going back
        # (every pose forgotten), as on simulated time, whose clock moves in /clock steps
        floor = -math.inf if self.loop.last_now is None else self.loop.last_now
        rules, topics_of, depth = self.loop.rules, self.topics, HUMAN_QOS_DEPTH
        for name, sub in self.intake.items():
            handle, msg_type = sub.handle, sub.msg_type
            with handle:                            # one hold of the handle for its takes
                msg = handle.take_message(msg_type, True)
                if msg is None:
                    continue
                taken = [msg]
                for _ in range(depth - 1):          # bounded: poses keep arriving meanwhile
                    msg = handle.take_message(msg_type, True)
                    if msg is None:
                        break
                    taken.append(msg)
            topic = topics_of[name]
            poses = []
            for data, info in taken:
                values = self._decode(name, topic, data)
                if values is not None:
                    poses.append((values, max(floor, now - receipt_age(info, wall))))
            if len(poses) == 1:
                self._offer_human(name, topic, *poses[0])
                continue
            for k in taken_at_tick(rules, [(t, v[1], v[2]) for v, t in poses]):
                self._offer_human(name, topic, *poses[k])

    def _discover_humans(self):
        """Track bodies that appeared on the mocap topics (discover_humans)."""
        node = self.node_params
        known = {self.robot_topic} | set(self.topics.values())
        ignored = set(node.ignore_bodies) | {node.robot_body}
        head = self.mocap_prefix + '/'
        for name, types in self.get_topic_names_and_types():
            if name in known or not name.startswith(head) or not name.endswith('/pose'):
                continue
            body = name[len(head):-len('/pose')]
            if '/' in body or body in ignored or 'geometry_msgs/msg/PoseStamped' not in types:
                continue
            self.topics[body] = name
            self.loop.add_human(body)
            self._subscribe_human(body, name)
            self.get_logger().info(f"discovered human '{body}' on {name}")

    def _decode(self, name, topic, data):
        """Return (stamp [s], frame, position, quaternion), or None when undecodable (counted)."""
        try:
            ns, frame, position, quaternion = decode_pose_stamped(data)
        except PoseDecodeError as exc:
            self.loop.undecodable(name)
            self.throttle.warn(f'decode:{name}', f"dropping a message of '{name}' on {topic}: "
                               f'{exc}')
            return None
        return ns * 1e-9, frame, position, quaternion

    def _rejected(self, name, topic, reason, values, now, track):
        stamp, frame, _position, quaternion = values
        text = explain_skip(reason, stamp, now, quaternion, frame, self.loop.rules.frame_id,
                            track.last_stamp)
        self.throttle.warn(f'pose:{name}:{reason}',
                           f"ignoring pose of '{name}' on {topic}: {text}")

    def _repaired(self, name, topic, values, now, kinds):
        """Warn once per human and kind of repair (then counted in /diagnostics only)."""
        stamp = values[0]
        for kind in kinds:
            if (name, kind) in self._repairs_warned:
                continue
            self._repairs_warned.add((name, kind))
            if kind == 'orientation':
                why = 'its orientation quaternion is not finite or not unit (position used)'
            elif kind == 'frozen_stamp':
                why = f'its stamp {stamp:.3f} s does not advance: frozen or repeated'
            elif kind == 'future_stamp':
                why = (f'its stamp is {stamp - now:.3f} s after the clock (more than '
                       f'future_tolerance){clock_hint(stamp - now)}')
            else:
                why = (f'its stamp is {now - stamp:.3f} s old on arrival (more than '
                       f'human_timeout){clock_hint(stamp - now)}')
            tail = ('' if kind == 'orientation' else ': taken at its arrival time')
            self.throttle.logger.warning(
                f"human '{name}' on {topic}: {why}{tail}; still a person, further such poses "
                'are counted in /diagnostics (repaired_poses)')

    def _check_human_publishers(self):
        """Warn when a human topic has more than one publisher (a ghost source)."""
        for name, topic in self.topics.items():
            # count first (~10 us a topic), name the publishers only when there are several:
            # listing them for every topic took 13 ms of the executor at 200 humans
            count = self.count_publishers(topic)
            nodes = publisher_nodes(self, topic) if count > 1 else []
            if len(nodes) > 1 and self._publishers_warned.get(topic) != nodes:
                self.throttle.logger.warning(
                    f"human '{name}': {len(nodes)} publishers on {topic} ({', '.join(nodes)}): "
                    'poses from two places are both kept as obstacles')
            self._publishers_warned[topic] = nodes if len(nodes) > 1 else None
            self.human_publishers[topic] = max(count, len(nodes))

    def _on_robot_pose(self, data):
        arrival = time.perf_counter()
        values = self._decode('robot', self.robot_topic, data)
        if values is None:
            return
        now = self._now()
        reason = self.loop.robot_pose(now, *values)
        if reason is not None:
            self._rejected(self.node_params.robot_body, self.robot_topic, reason, values, now,
                           self.loop.robot)
            return
        self.robot_arrival = arrival
        state = self.loop.robot.state
        jump = impossible_jump(self._robot_prev, (state.stamp, state.x, state.y))
        self._robot_prev = (state.stamp, state.x, state.y)
        if jump is not None:
            self._check_robot_publishers(jump)
        if self.node_params.trigger == 'pose':
            self._step(arrival)

    def _on_human_pose(self, name, data, now=None):
        """Take a human pose's CDR bytes, arrived at `now` [s] (default: the clock now)."""
        topic = self.topics[name]
        values = self._decode(name, topic, data)
        if values is None:
            return
        self._offer_human(name, topic, values, self._now() if now is None else now)

    def _offer_human(self, name, topic, values, now):
        """Offer a decoded human pose (stamp, frame, position, quaternion) arrived at `now`."""
        reason = self.loop.human_pose(name, now, *values)
        if reason is not None:
            self._rejected(name, topic, reason, values, now, self.loop.humans[name])
        elif self.loop.humans[name].last_repairs:
            self._repaired(name, topic, values, now, self.loop.humans[name].last_repairs)

    def _check_robot_publishers(self, symptom=None):
        """
        Stop while the robot pose topic has more than one publisher; resume when one remains.

        Called at 1 Hz (with the diagnostics) and on an impossible jump (`symptom`).
        """
        conflict = publisher_conflict(self.robot_topic, publisher_nodes(self, self.robot_topic))
        if conflict is not None and conflict != self.robot_conflict:
            self.get_logger().error(f'zero command: {conflict}'
                                    + (f' ({symptom})' if symptom else ''))
        elif conflict is None and self.robot_conflict is not None:
            self.get_logger().info(f'one publisher left on {self.robot_topic}: resuming')
        elif conflict is None and symptom:
            self.throttle.warn('robot_jump', f'{symptom}, with one publisher on '
                               f'{self.robot_topic}')
        new = conflict is not None and self.robot_conflict is None
        self.robot_conflict = conflict
        if new and not self._stopped:
            self._publish_command(Command(0.0, 0.0, self.last_command.steering))

    def _on_stale_command(self, age):
        """Steady watchdog (its own thread): no command decided for `age` [s]: zero."""
        if self._stopped or not self.context.ok():
            return
        last = self.last_command
        if not (self.gate.streaming or self.gate.heartbeat) and last.v == 0.0 \
                and last.omega == 0.0:
            return      # no goal is driven and the base's last command is a zero: stay silent
        self._publish_command(Command(0.0, 0.0, self.last_command.steering))
        why = ('is /clock running? (use_sim_time is true)' if self._sim_time else
               'the control timer or a callback is stuck?')
        self.status = (f'no command decided for {age:.3f} s of steady time (stale_timeout '
                       f'{self.node_params.stale_timeout:g} s): {why}')
        self.status_level = DiagnosticStatus.ERROR
        self._status_tick = None
        self.throttle.warn('watchdog', f'zero command: {self.status}')

    def _on_opinion(self, body, data):
        try:
            z = deserialize_message(data, Float64).data
        except Exception as exc:  # noqa: B902 - rclpy raises its own errors for bad bytes
            self.throttle.warn(f'opinion:{body}', f"dropping an opinion of '{body}': {exc}")
            return
        if not math.isfinite(z):
            self.throttle.warn(f'opinion:{body}', f"ignoring opinion of '{body}': {z}")
            return
        self.agent_opinions[body] = (z, self._now())

    def _opinions(self, now):
        """{body: z} of the agents heard within human_timeout, or None."""
        if not self.agent_opinions:
            return None
        timeout = self.node_params.human_timeout
        return {b: z for b, (z, t) in self.agent_opinions.items() if now - t <= timeout}

    def _on_goal(self, data):
        try:
            _ns, frame, position, _q = decode_pose_stamped(data)
        except PoseDecodeError as exc:
            self.throttle.warn('goal', f'dropping a message on {topics.GOAL}: {exc}')
            return
        expected = self.loop.rules.frame_id
        frames = (expected,) + tuple(f for f in self.node_params.goal_frames if f != expected)
        if not all(math.isfinite(v) for v in position[:2]):
            self._refuse_goal('position is NaN or infinite')
        elif expected and frame not in frames:
            self._refuse_goal(f"frame '{frame}' is not one of {list(frames)} (frame_id and "
                              'goal_frames)')
        else:
            self._set_goal((position[0], position[1]), topics.GOAL)

    def _refuse_goal(self, why):
        """Warn; with no goal being driven, one zero command says it was heard, not taken."""
        driving = self.gate.streaming
        self.throttle.warn('goal', f'ignoring goal on {topics.GOAL}: {why}'
                           + ('' if driving else '; zero command'))
        if not driving and not self._stopped:
            self._publish_command(Command(0.0, 0.0, self.last_command.steering))

    # --- control ----------------------------------------------------------------------------
    def _on_timer(self):
        if self.node_params.trigger == 'pose':
            self._watchdog()
        else:
            self._step(None)

    def _watchdog(self):
        """Pose-triggered mode: zero the command when the robot pose goes stale."""
        robot = self.loop.robot.state
        now = self._now()
        if robot is None or now - robot.stamp > self.node_params.stale_timeout:
            self._step(None)

    def _step(self, arrival):
        if self._stopped:
            return
        start = time.perf_counter()
        pose_triggered = arrival is not None
        if self.intake and not pose_triggered:
            self._take_humans()
        now = self._now()
        tick = self.loop.tick(now, self._opinions(now))
        if self.loop.clock_resets != self._clock_resets:
            self._clock_resets = self.loop.clock_resets
            self.throttle.warn('clock', f'clock went back to {now:.3f} s: forgetting all poses')
            self.agent_opinions.clear()
        if tick is self._last_tick:
            return        # simulated time has not advanced: nothing new to compute
        self._last_tick = tick
        self._report(tick)
        decided = tick.decided_by
        self._reasons[decided] = self._reasons.get(decided, 0) + 1
        if self.pub_reason.get_subscription_count():
            self.pub_reason.publish(String(data=decided))
        command, conflict = tick.command, self.robot_conflict
        if conflict is not None:
            command = Command(0.0, 0.0, command.steering)
            self.status, self.status_level = f'robot_publishers: {conflict}', \
                DiagnosticStatus.ERROR
            self._status_tick = None
            self.throttle.warn('robot_publishers', f'zero command: {conflict}')
        verdict = self.gate.decide(self.loop.goal is not None and tick.reason != 'at_goal')
        if verdict == SEND:
            self._publish_command(command)
        elif verdict == FINAL:       # the goal ended: one zero, then silence
            self._publish_command(Command(0.0, 0.0, command.steering))
        self.watchdog.feed()
        if conflict is None and tick.reason in ('ok', 'at_goal', 'human_too_close'):
            out = time.perf_counter()
            newest = self.robot_arrival if arrival is None else arrival
            if newest is not None:
                self.latency.append(out - newest)
            self.step_time.append(out - start)
            self.steps += 1
        if self.intake and pose_triggered:
            self._take_humans()     # after the command: off the pose-to-command path
        if tick.internals is not None:
            self.guarded_steps += tick.internals.guarded
            self._publish_internals(tick.internals, tick.names)
            rate = self.node_params.marker_rate_hz
            if rate > 0 and start - self._last_marker >= 1.0 / rate \
                    and self.pub_markers.get_subscription_count():
                self._last_marker = start
                self._publish_markers(tick.humans, tick.names, tick.internals, decided, command,
                                      tick.why(self.parameters.params))

    _last_tick = None
    _status_tick = None
    _clock_resets = 0

    def _report(self, tick):
        """Status, log lines and throttled warnings of a tick."""
        if tick.stepped:
            # one line per tick however many appear (a crowd entering the room is one line,
            # not a stall of one log call each); names of humans, not of their hypotheses
            names = tuple(dict.fromkeys(track_of(i) for i in tick.names))
            if names != self.present_names:
                before, now = set(self.present_names), set(names)
                new = [n for n in names if n not in before]
                gone = [n for n in self.present_names if n not in now]
            else:
                new = gone = ()
            if new:
                self.get_logger().info(f"tracking human{'s' if len(new) > 1 else ''} "
                                       f"{', '.join(repr(n) for n in new)}")
            if gone:
                self.get_logger().info(
                    f"dropped human{'s' if len(gone) > 1 else ''} "
                    f"{', '.join(repr(n) for n in gone)}: not seen for more than "
                    f'{self.node_params.human_timeout:g} s and out of reach')
            self.present_names = names
        was_at_goal = self.at_goal
        self.at_goal = tick.reason == 'at_goal'
        if self.at_goal and not was_at_goal:
            g = self.loop.goal
            self.get_logger().info(f'goal ({g[0]:.3f}, {g[1]:.3f}) m reached: stopping')
        detail = tick.detail
        if tick.reason in ('no_robot_pose', 'robot_stale', 'robot_future'):
            detail = f'{detail} (topic {self.robot_topic})'
        self.status = detail
        self._status_tick = tick if tick.reason == 'ok' else None   # its why: at diagnostics
        self.status_level = LEVELS.get(tick.reason, DiagnosticStatus.WARN)
        if tick.reason not in LEVELS:
            self.throttle.warn(tick.reason, f'zero command: {detail}')

    # --- outputs ----------------------------------------------------------------------------
    def _publish_command(self, command):
        self.last_command = command
        self._command_times.append(time.monotonic())
        if self.stamped:
            msg = TwistStamped()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self.node_params.base_frame
            fill_twist(msg.twist, command)
        else:
            msg = fill_twist(Twist(), command)
        self.pub_cmd.publish(msg)
        self.pub_steer.publish(Float64(data=float(command.steering)))

    def _publish_internals(self, internals, names):
        """Publish the internals, each only while subscribed (asking: 2 us, sending: 12 us)."""
        if self.pub_z.get_subscription_count():
            self.pub_z.publish(Float64(data=float(internals.z)))
        if self.pub_u.get_subscription_count():
            self.pub_u.publish(Float64(data=float(internals.u)))
        if self.pub_gamma.get_subscription_count():
            self.pub_gamma.publish(Int8(data=int(internals.gamma)))
        if self.pub_att.get_subscription_count():
            a = internals.attended
            self.pub_att.publish(String(data=names[a] if 0 <= a < len(names) else ''))
        if self.pub_rho.get_subscription_count():
            rho = Float64MultiArray()
            rho.layout.dim = [MultiArrayDimension(label=','.join(names), size=len(names),
                                                  stride=len(names))]
            rho.data = [float(v) for v in internals.rho]
            self.pub_rho.publish(rho)
        if self.pub_krep.get_subscription_count():
            self.pub_krep.publish(Float64(data=float(internals.k_rep)))

    def _publish_markers(self, humans, names, internals, reason='field', command=None, why=''):
        """
        Publish the scene as markers, in the mocap frame.

        Every person as a grey sphere; the oval (held or this step's) of each person within
        the controller's reach, red when attended, orange when the walker is inside; a sphere
        on the attended person; the stage that decided the command as text
        above the walker (Tick.decided_by: 'field', 'loop:human_too_close', ...); the path of
        the command sent over the safety horizon.
        """
        controller = self.loop.controller
        shape_of = getattr(controller, 'shape', None)
        shape = shape_of() if callable(shape_of) else OvalShape.from_params(
            controller.params.oval)
        stamp = self.get_clock().now().to_msg()
        arr = MarkerArray()
        clear = Marker()
        clear.action = Marker.DELETEALL
        arr.markers.append(clear)
        r = self.loop.robot.state
        frame = self.node_params.frame_id or topics.MOCAP_FRAME
        # every person as one sphere list; ovals only for those within the controller's reach
        # (core/scene.py): a crowd's 200 ovals cost a quarter of a second to build and send
        people = _marker(frame, stamp, 'people', Marker.SPHERE_LIST, 0.0, 0.0, (0.6, 0.6, 0.6),
                         0.3, '')
        people.points = [_point(h.x, h.y) for h in humans]
        arr.markers.append(people)
        scene = set(in_reach(r, humans, reach_of(controller.params)))
        for k, (h, name) in enumerate(zip(humans, names)):
            if k not in scene:
                continue
            m = Marker()
            m.header.frame_id = frame
            m.header.stamp = stamp
            m.ns, m.id, m.type, m.action = 'ovals', k, Marker.LINE_STRIP, Marker.ADD
            m.scale.x = 0.03
            m.pose.orientation.w = 1.0
            inside = k < len(internals.rho) and internals.rho[k] > 0.0
            attended = k == internals.attended
            m.color.r, m.color.g, m.color.b = ((1.0, 0.2, 0.2) if attended else
                                               (1.0, 0.6, 0.0) if inside else (0.6, 0.6, 0.6))
            m.color.a = 1.0
            m.text = name
            # the held oval where an encounter holds one, else the frame of this step
            held = held_oval(controller, name)
            own = shape
            if held is not None:
                axis, own = held
            elif k < len(internals.axes) and math.isfinite(internals.axes[k]):
                axis = internals.axes[k]
            else:
                axis = math.atan2(r.y - h.y, r.x - h.x)
            xs, ys = boundary(h.x, h.y, axis, own, samples=MARKER_SAMPLES)
            m.points = [_point(x, y) for x, y in zip(xs, ys)]
            arr.markers.append(m)
            if attended:
                arr.markers.append(_marker(frame, stamp, 'attended', Marker.SPHERE, h.x, h.y,
                                           (1.0, 0.2, 0.2), 0.35, name))
        arr.markers.append(_marker(frame, stamp, 'reason', Marker.TEXT_VIEW_FACING, r.x, r.y,
                                   (1.0, 1.0, 1.0), 0.25,
                                   f'{reason}\n{why}' if why else reason, z=1.2))
        if command is not None:
            arr.markers.append(self._command_path_marker(frame, stamp, r, command, reason))
        self.pub_markers.publish(arr)

    def _command_path_marker(self, frame, stamp, robot, command, reason):
        """
        Return the path of the command sent, held for the safety horizon [m].

        core.kinematics.command_path draws it with the simulation's step.
        Green when the field's command went out as it was, orange when the safety stage
        changed it (filter:*), red when the loop held the walker (loop:*).
        """
        controller = self.loop.controller
        c = controller.params.controller
        horizon = c.safety_horizon
        limits = getattr(controller, 'limits', FRIWALK_LIMITS)
        xs, ys = command_path(robot, command.v, command.omega, horizon, MARKER_PATH_STEP, limits)
        m = _marker(frame, stamp, 'command_path', Marker.LINE_STRIP, 0.0, 0.0,
                    (1.0, 0.2, 0.2) if reason.startswith('loop:') else
                    (1.0, 0.6, 0.0) if reason.startswith('filter:') else (0.2, 0.9, 0.3),
                    0.04, reason)
        m.points = [_point(x, y) for x, y in zip(xs, ys)]
        return m

    def stats(self):
        """Latency statistics [s]: {'latency_median', 'latency_p99', 'step_median', ...}."""
        out = {'steps': self.steps}
        for key, values in (('latency', self.latency), ('step', self.step_time)):
            v = sorted(values)
            if v:
                out[f'{key}_median'] = v[len(v) // 2]
                out[f'{key}_p99'] = v[min(len(v) - 1, int(math.ceil(0.99 * len(v))) - 1)]
        return out

    def _publish_diagnostics(self):
        self._check_robot_publishers()
        self._check_human_publishers()
        now = self.get_clock().now()
        message = self.status
        if self._status_tick is not None:
            # the last command sent: which stage decided it, and why (core/reasons.py)
            t = self._status_tick
            message = f'{message}: {t.decided_by}: {t.why(self.parameters.params)}'
        st = DiagnosticStatus(level=self.status_level, name='planner',
                              message=message, hardware_id=self.node_params.robot_body)
        t = now.nanoseconds * 1e-9
        robot = self.loop.robot
        age = math.nan if robot.last_stamp is None else t - robot.last_stamp
        skipped = self.loop.skipped()
        goal = self.loop.goal
        values = {
            'method': self.parameters.params.controller.method,
            'robot_pose_age_s': f'{age:.3f}',
            'humans_tracked': ','.join(self.present_names),
            'humans_known': ','.join(self.loop.humans),
            'goal': '' if goal is None else f'{goal[0]:.3f},{goal[1]:.3f}',
            'at_goal': str(self.at_goal),
            'rejected_poses': str(sum(sum(s.values()) for s in skipped.values())),
            'undecodable_messages': str(sum(self.loop.undecodable_counts.values())),
            'repaired_poses': str(sum(sum(r.values()) for r in self.loop.repaired().values())),
            'humans_multiple_publishers': ','.join(
                t for t, n in self.human_publishers.items() if n > 1),
            'steps': str(self.steps),
            'guarded_steps': str(self.guarded_steps),
            'decided_by': ','.join(f'{k}:{v}' for k, v in sorted(self._reasons.items())),
            'watchdog_zeros': str(self.watchdog.fired),
            'robot_publishers': str(len(self.get_publishers_info_by_topic(self.robot_topic))),
        }
        for k, v in self.stats().items():
            if k != 'steps':
                values[k + '_ms'] = f'{1e3 * v:.3f}'
        rate, gap = command_rate(self._command_times)
        self._command_times = self._command_times[-1:]
        values['command_rate_hz'] = f'{rate:.2f}'
        values['command_gap_max_ms'] = f'{1e3 * gap:.1f}'
        self._reasons = {}
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[st])
        msg.header.stamp = now.to_msg()
        self.pub_diag.publish(msg)

    def destroy_node(self):
        """Stop the watchdog; destroy the hidden intake node too."""
        if getattr(self, 'watchdog', None) is not None:
            self.watchdog.stop()
        if self.intake_node is not None:
            self.intake_node.destroy_node()
            self.intake_node = None
        return super().destroy_node()

    def emergency_stop(self):
        """Publish a zero command now, whatever state the node is in (used after a fault)."""
        self.pub_cmd.publish(TwistStamped() if self.stamped else Twist())
        self.pub_steer.publish(Float64(data=0.0))

    def shutdown(self):
        """Stop the control timer and publish a zero command (the last one)."""
        if self._stopped:
            return
        self._stopped = True
        self.timer.cancel()
        self.watchdog.stop()
        self._publish_command(Command(0.0, 0.0, self.loop.controller.steering))
        self.get_logger().info('shutting down: published a zero command')
        try:
            self.pub_cmd.wait_for_all_acked(Duration(seconds=0.5))
        except Exception:  # noqa: B902 - best effort: no subscriber, or rmw without acks
            pass


USAGE = """usage: planner [-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE] ...]

The friwalk_socnav planner node: mocap poses in, FriWalk command out (doc/safety.md, 'Safety
rules'). Parameters (a wrong type, a value out of range or an unknown name stops the node at
start with one line and exit status 2):
"""


def main(args=None):
    """Entry point of `ros2 run friwalk_socnav planner`."""
    check_command_line(sys.argv if args is None else args, 'planner',
                       USAGE + parameter_help(NodeParams, with_core=True))
    sys.exit(run(lambda: PlannerNode(), args=args))


if __name__ == '__main__':
    main()
