"""
The `planner` node: mocap poses in, FriWalk command out, at a fixed rate.

Subscribes to geometry_msgs/PoseStamped of the robot and of each human (vrpn_mocap topics,
best-effort sensor-data QoS by default) and to `goal_pose`; runs the core controller from a
timer at `rate_hz`; publishes `cmd_vel` (TwistStamped, or Twist with stamped:=false), the
front `steering_angle` [rad, + left], the controller's internals, the ovals as markers and
/diagnostics. Topic names and types: friwalk_socnav.ros.topics.

Safety: a robot pose that is stale, not finite, not a unit quaternion, in another frame or
going back in time never reaches the controller; without a valid robot pose, or without a
goal, or at the goal, the command is zero. A human not seen for `human_timeout` is dropped.
On SIGINT/SIGTERM the node publishes a zero command before it exits.
"""
from collections import deque
import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, Twist, TwistStamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64, Float64MultiArray, Int8, MultiArrayDimension, String
from visualization_msgs.msg import Marker, MarkerArray

from . import topics
from .common import string_list, Throttle
from .conversions import check_pose, check_values, fill_twist, parse_pose_cdr, pose_values
from .conversions import values_to_state, VelocityEstimator
from .parameters import CoreParameters, declare_checked
from .. import pose_filter
from ..core.controller import make_controller
from ..core.oval import boundary, OvalShape
from ..core.types import Command

NODE_NAME = 'planner'
MARKER_SAMPLES = 24
"""Points per half of an oval marker (the marker has 2 (n + 1))."""


def _point(x, y):
    p = Point()
    p.x, p.y = float(x), float(y)
    return p


class Track:
    """Latest valid pose of one mocap body, with its velocity estimate and rejection count."""

    def __init__(self, name, topic):
        """Track a body `name` on `topic`."""
        self.name, self.topic = name, topic
        self.state = None          # BodyState of the last valid pose
        self.last_stamp = None     # its header stamp [s]
        self.arrival = None        # perf_counter() when it arrived [s]
        self.estimator = VelocityEstimator()
        self.rejected = 0
        self.present = False       # currently used by the controller (humans)

    def reset(self):
        """Forget the body (e.g. after the clock went backwards)."""
        self.state = self.last_stamp = self.arrival = None
        self.estimator.reset()
        self.present = False


def _range(low, high):
    return [FloatingPointRange(from_value=low, to_value=high, step=0.0)]


class PlannerNode(Node):
    """Socially-aware planner: opinion dynamics choose the side, ovals make the path."""

    def __init__(self, **kwargs):
        """Declare parameters, subscriptions, publishers and the control timer."""
        super().__init__(NODE_NAME, **kwargs)
        self.done = False
        self._stopped = False
        ro = {'read_only': True}
        self._declare('robot_body', topics.ROBOT_BODY, 'mocap body name of the walker', **ro)
        self._declare('robot_topic', '', "robot PoseStamped topic ('' = "
                      '<mocap_prefix>/<robot_body>/pose)', **ro)
        self._declare('mocap_prefix', topics.MOCAP_PREFIX, 'prefix of the vrpn_mocap topics',
                      **ro)
        self.declare_parameter('human_bodies', Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            description='mocap body names of the humans (topics <mocap_prefix>/<body>/pose)',
            read_only=True))
        self.declare_parameter('human_topics', Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            description='further human PoseStamped topics (body name = the topic)',
            read_only=True))
        self.declare_parameter('agent_bodies', Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            description='tracked bodies that are agents sharing their opinion z on '
                        'agent_opinion_topic (two-agent mode, SPEC 5)', read_only=True))
        self._declare('agent_opinion_topic', '/{body}/opinion', 'std_msgs/Float64 topic of an '
                      "agent's opinion ({body}: its body name)", **ro)
        self._declare('discover_humans', False, 'also track every other body that appears as '
                      '<mocap_prefix>/<body>/pose (checked once a second)', **ro)
        self._declare('frame_id', topics.MOCAP_FRAME, "frame of the poses and the goal ('' "
                      'accepts any)', **ro)
        self._declare('base_frame', 'base_link', 'frame_id of the TwistStamped command', **ro)
        self._declare('mocap_qos', 'sensor_data', 'QoS of the pose subscriptions: '
                      "'sensor_data' (best effort, as vrpn_mocap) or 'reliable'",
                      additional_constraints='one of: sensor_data, reliable', **ro)
        self._declare('rate_hz', 50.0, 'control rate [Hz]', floating_point_range=_range(
            1.0, 1000.0), **ro)
        self._declare('trigger', 'timer', "'timer': step at rate_hz; 'pose': step on each "
                      'robot pose (the timer still zeroes a stale command)',
                      additional_constraints='one of: timer, pose', **ro)
        self._declare('goal_x', math.nan, 'goal x in the mocap frame [m] (NaN: wait for '
                      'goal_pose)')
        self._declare('goal_y', math.nan, 'goal y in the mocap frame [m] (NaN: wait for '
                      'goal_pose)')
        self._declare('stamped', True, 'publish cmd_vel as TwistStamped (else Twist)', **ro)
        self._declare('stale_timeout', 0.2, 'robot pose older than this is not used [s]',
                      floating_point_range=_range(0.001, 10.0))
        self._declare('human_timeout', 1.0, 'a human not seen for this long is dropped [s]',
                      floating_point_range=_range(0.001, 60.0))
        self._declare('warn_period', 2.0, 'at most one warning of a kind per period [s]',
                      floating_point_range=_range(0.0, 3600.0))
        self._declare('marker_rate_hz', 5.0, 'rate of the oval markers [Hz] (0: off)',
                      floating_point_range=_range(0.0, 1000.0), **ro)
        self._declare('max_dt', 0.2, 'longest controller step after a pause [s]',
                      floating_point_range=_range(0.001, 10.0))
        self._declare('executor', 'events', "executor of the process: 'single' (rclpy's "
                      "SingleThreadedExecutor) or 'events' (rclpy's experimental "
                      'EventsExecutor, cheaper per message)',
                      additional_constraints='one of: single, events', **ro)
        self.executor_kind = self._p('executor')
        self.throttle = Throttle(self.get_logger(), self._p('warn_period'))
        mocap_qos = self._p('mocap_qos')
        if mocap_qos not in ('sensor_data', 'reliable'):
            raise ValueError(f"parameter 'mocap_qos' = {mocap_qos!r}: must be 'sensor_data' "
                             "or 'reliable'")
        self.trigger = self._p('trigger')
        if self.trigger not in ('timer', 'pose'):
            raise ValueError(f"parameter 'trigger' = {self.trigger!r}: must be 'timer' or "
                             "'pose'")
        self.core = CoreParameters(self, on_change=self._params_changed)
        self.controller = make_controller(self.core.params)
        self.frame_id = self._p('frame_id')
        prefix = self._p('mocap_prefix')
        robot_topic = self._p('robot_topic') or topics.mocap_topic(self._p('robot_body'), prefix)
        self.robot = Track(self._p('robot_body'), robot_topic)
        self.humans = [Track(b, topics.mocap_topic(b, prefix))
                       for b in string_list(self, 'human_bodies')]
        self.humans += [Track(t, t) for t in string_list(self, 'human_topics')]
        names = [self.robot.name] + [h.name for h in self.humans]
        if len(set(names)) != len(names):
            raise ValueError('parameter human_bodies/human_topics: a body is listed twice '
                             f'({names})')
        self.mocap_prefix = prefix.rstrip('/')
        self.pose_qos = topics.mocap_qos(mocap_qos)
        # raw: the CDR bytes are parsed here, several times cheaper than message objects
        self.create_subscription(PoseStamped, self.robot.topic,
                                 lambda m: self._on_pose(self.robot, m), self.pose_qos, raw=True)
        for h in self.humans:
            self._subscribe_human(h)
        self.agent_opinions = {}       # body -> (z, receipt time on the node clock [s])
        tracked = {h.name for h in self.humans}
        for body in string_list(self, 'agent_bodies'):
            if body not in tracked:
                raise ValueError(f"parameter 'agent_bodies': '{body}' is not a tracked human "
                                 '(list it in human_bodies too)')
            topic = self._p('agent_opinion_topic').replace('{body}', body)
            self.create_subscription(Float64, topic, lambda m, b=body: self._on_opinion(b, m),
                                     topics.reliable_qos())
        self.create_subscription(PoseStamped, topics.GOAL, self._on_goal,
                                 topics.latched_qos())
        self.create_subscription(PoseStamped, topics.GOAL, self._on_goal,
                                 topics.reliable_qos())
        self.stamped = self._p('stamped')
        rel = topics.reliable_qos()
        self.pub_cmd = self.create_publisher(TwistStamped if self.stamped else Twist,
                                             topics.CMD_VEL, rel)
        self.pub_steer = self.create_publisher(Float64, topics.STEERING, rel)
        self.pub_z = self.create_publisher(Float64, topics.OPINION, rel)
        self.pub_u = self.create_publisher(Float64, topics.ATTENTION, rel)
        self.pub_gamma = self.create_publisher(Int8, topics.ROTATION_SENSE, rel)
        self.pub_att = self.create_publisher(String, topics.ATTENDED, rel)
        self.pub_rho = self.create_publisher(Float64MultiArray, topics.RHO, rel)
        self.pub_krep = self.create_publisher(Float64, topics.K_REP, rel)
        self.pub_markers = self.create_publisher(MarkerArray, topics.OVALS, rel)
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, rel)
        self.goal = None
        self.goal_source = ''
        self._goal_from_params()
        self.add_post_set_parameters_callback(self._node_params_changed)
        self.status, self.status_level = 'starting', DiagnosticStatus.WARN
        self.at_goal = False
        self.last_command = Command()
        self.steps = 0
        self._last_now = None
        self._last_marker = -math.inf
        self.latency = deque(maxlen=2000)     # newest robot pose arrival -> command out [s]
        self.step_time = deque(maxlen=2000)   # step start -> command out [s]
        self.timer = self.create_timer(1.0 / self._p('rate_hz'), self._on_timer)
        self.diag_timer = self.create_timer(1.0, self._publish_diagnostics)
        if self._p('discover_humans'):
            self.discover_timer = self.create_timer(1.0, self._discover_humans)
        self.get_logger().info(
            f"planner: method '{self.core.params.controller.method}', robot '{self.robot.name}'"
            f' on {self.robot.topic}, {len(self.humans)} human(s) '
            f"[{', '.join(h.name for h in self.humans)}], {self._p('rate_hz'):g} Hz, "
            f'goal {self.goal if self.goal else "from goal_pose"}')

    # --- parameters -------------------------------------------------------------------------
    def _declare(self, name, default, description, read_only=False, **descriptor):
        d = ParameterDescriptor(description=description, read_only=read_only, **descriptor)
        declare_checked(self, name, default, d)

    def _p(self, name):
        return self.get_parameter(name).value

    def _params_changed(self, params):
        """Rebuild the controller after a core parameter changed (z and u start afresh)."""
        self.controller = make_controller(params)

    def _node_params_changed(self, parameters):
        names = {p.name for p in parameters}
        if names & {'goal_x', 'goal_y'}:
            self._goal_from_params()
        if 'warn_period' in names:
            self.throttle.period = self._p('warn_period')

    def _goal_from_params(self):
        gx, gy = self._p('goal_x'), self._p('goal_y')
        if math.isfinite(gx) and math.isfinite(gy):
            self._set_goal((gx, gy), 'parameters')

    def _set_goal(self, goal, source):
        if self.goal != goal:
            self.get_logger().info(f'new goal ({goal[0]:.3f}, {goal[1]:.3f}) m from {source}')
            self.controller.reset()
        self.goal, self.goal_source = goal, source
        self.at_goal = False

    # --- inputs -----------------------------------------------------------------------------
    def _subscribe_human(self, track):
        self.create_subscription(PoseStamped, track.topic,
                                 lambda m, h=track: self._on_pose(h, m), self.pose_qos,
                                 raw=True)

    def _discover_humans(self):
        """Track bodies that appeared on the mocap topics (discover_humans)."""
        known = {self.robot.topic} | {h.topic for h in self.humans}
        head = self.mocap_prefix + '/'
        for name, types in self.get_topic_names_and_types():
            if name in known or not name.startswith(head) or not name.endswith('/pose'):
                continue
            body = name[len(head):-len('/pose')]
            if '/' in body or 'geometry_msgs/msg/PoseStamped' not in types:
                continue
            track = Track(body, name)
            self.humans.append(track)
            self._subscribe_human(track)
            self.get_logger().info(f"discovered human '{body}' on {name}")

    def _on_pose(self, track, msg):
        """Take a pose (PoseStamped, or its CDR bytes from a raw subscription)."""
        arrival = time.perf_counter()
        if isinstance(msg, PoseStamped):
            values = pose_values(msg)
        else:
            try:
                values = parse_pose_cdr(msg)
            except ValueError:
                values = pose_values(deserialize_message(msg, PoseStamped))
        t, frame, position, quaternion = values
        if track.last_stamp is not None and t <= track.last_stamp:
            self._check_clock(self.get_clock().now().nanoseconds * 1e-9)
        reason = check_values(t, frame, position, quaternion, self.frame_id, track.last_stamp)
        if reason is not None:
            track.rejected += 1
            self.throttle.warn(f'pose:{track.name}',
                               f"ignoring pose of '{track.name}' on {track.topic}: {reason}")
            return
        vx, vy = track.estimator.update(position[0], position[1], t)
        track.state = values_to_state(t, position, quaternion, vx, vy)
        track.last_stamp, track.arrival = t, arrival
        if self.trigger == 'pose' and track is self.robot:
            self._step(arrival)

    def _on_opinion(self, body, msg):
        if not math.isfinite(msg.data):
            self.throttle.warn(f'opinion:{body}', f"ignoring opinion of '{body}': {msg.data}")
            return
        self.agent_opinions[body] = (msg.data, self.get_clock().now().nanoseconds * 1e-9)

    def _opinions(self, names, now):
        """Return the agents' recent opinions aligned with `names` (None: no agent), or None."""
        if not self.agent_opinions:
            return None
        timeout = self._p('human_timeout')
        out = []
        for n in names:
            z = self.agent_opinions.get(n)
            out.append(z[0] if z is not None and now - z[1] <= timeout else None)
        return out if any(v is not None for v in out) else None

    def _on_goal(self, msg):
        reason = check_pose(msg, self.frame_id)
        if reason is not None:
            self.throttle.warn('goal', f'ignoring goal on {topics.GOAL}: {reason}')
            return
        self._set_goal((msg.pose.position.x, msg.pose.position.y), topics.GOAL)

    # --- control ----------------------------------------------------------------------------
    def _on_timer(self):
        if self.trigger == 'pose':
            self._watchdog()
        else:
            self._step(None)

    def _robot_problem(self, now):
        """Why the robot pose cannot be used now, or None."""
        r = self.robot
        if r.state is None:
            return f'no valid robot pose on {r.topic} yet'
        age = now - r.last_stamp
        timeout = self._p('stale_timeout')
        problem = pose_filter.age_problem(now, r.last_stamp, timeout)   # the rule replay uses
        if problem == 'stale':
            return f'robot pose on {r.topic} is stale ({age:.3f} s > stale_timeout {timeout:g} s)'
        if problem == 'future':
            return f'robot pose on {r.topic} is stamped {-age:.3f} s in the future'
        return None

    def _watchdog(self):
        """Pose-triggered mode: zero the command when the robot pose goes stale."""
        now = self.get_clock().now().nanoseconds * 1e-9
        problem = self._robot_problem(now)
        if problem is not None:
            self._hold(problem, 'robot')

    def _hold(self, reason, key):
        """Zero command, with a throttled warning saying why."""
        if self.status != reason:
            self.status, self.status_level = reason, DiagnosticStatus.WARN
        self.throttle.warn(key, f'zero command: {reason}')
        self._publish_command(Command(0.0, 0.0, self.controller.steering))

    def _check_clock(self, now):
        """Forget every pose and the controller's state when the clock went back."""
        if self._last_now is not None and now < self._last_now:
            self.throttle.warn('clock', f'clock went back from {self._last_now:.3f} s to '
                               f'{now:.3f} s: forgetting all poses')
            for tr in [self.robot] + self.humans:
                tr.reset()
            self.controller.reset()
            self.agent_opinions.clear()
            self._last_now = None

    def _step(self, arrival):
        if self._stopped:
            return
        start = time.perf_counter()
        now = self.get_clock().now().nanoseconds * 1e-9
        self._check_clock(now)
        if self._last_now is not None and now == self._last_now and self.trigger == 'timer':
            return   # simulated time has not advanced: nothing new to compute
        dt = (1.0 / self._p('rate_hz')) if self._last_now is None else now - self._last_now
        dt = min(max(dt, 1e-4), self._p('max_dt'))
        self._last_now = now
        problem = self._robot_problem(now)
        if problem is not None:
            self._hold(problem, 'robot')
            return
        if self.goal is None:
            self._hold(f'no goal: set goal_x/goal_y or publish on {topics.GOAL}', 'goal')
            return
        humans, names = [], []
        timeout = self._p('human_timeout')
        for h in self.humans:
            ok = h.state is not None and now - h.last_stamp <= timeout
            if ok != h.present and h.state is not None:
                if ok:
                    self.get_logger().info(f"human '{h.name}' tracked")
                else:
                    self.get_logger().info(f"human '{h.name}' dropped: not seen for "
                                           f'{now - h.last_stamp:.2f} s')
            h.present = ok
            if ok:
                humans.append(h.state)
                names.append(h.name)
        try:
            command, internals = self.controller.step(self.robot.state, humans, self.goal, dt,
                                                      ids=names,
                                                      opinions=self._opinions(names, now))
        except Exception as exc:  # noqa: B902 - never let a core fault move the motors
            self.throttle.warn('controller', f'controller failed ({type(exc).__name__}: '
                               f'{exc}); zero command')
            self._publish_command(Command())
            return
        if not all(math.isfinite(v) for v in (command.v, command.omega, command.steering)):
            self._hold(f'controller gave a non-finite command {command}', 'nonfinite')
            return
        if internals.at_goal:
            if not self.at_goal:
                self.get_logger().info(f'goal ({self.goal[0]:.3f}, {self.goal[1]:.3f}) m '
                                       'reached: stopping')
            self.at_goal = True
            command = Command(0.0, 0.0, command.steering)
            self.status, self.status_level = 'at goal: stopped', DiagnosticStatus.OK
        else:
            self.at_goal = False
            self.status, self.status_level = 'driving', DiagnosticStatus.OK
        self._publish_command(command)
        out = time.perf_counter()
        self.latency.append(out - (self.robot.arrival if arrival is None else arrival))
        self.step_time.append(out - start)
        self.steps += 1
        self._publish_internals(internals, names)
        if self._p('marker_rate_hz') > 0 and \
                start - self._last_marker >= 1.0 / self._p('marker_rate_hz'):
            self._last_marker = start
            self._publish_markers(humans, names, internals)

    # --- outputs ----------------------------------------------------------------------------
    def _publish_command(self, command):
        self.last_command = command
        if self.stamped:
            msg = TwistStamped()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = self._p('base_frame')
            fill_twist(msg.twist, command)
        else:
            msg = fill_twist(Twist(), command)
        self.pub_cmd.publish(msg)
        self.pub_steer.publish(Float64(data=float(command.steering)))

    def _publish_internals(self, internals, names):
        self.pub_z.publish(Float64(data=float(internals.z)))
        self.pub_u.publish(Float64(data=float(internals.u)))
        self.pub_gamma.publish(Int8(data=int(internals.gamma)))
        a = internals.attended
        self.pub_att.publish(String(data=names[a] if 0 <= a < len(names) else ''))
        rho = Float64MultiArray()
        rho.layout.dim = [MultiArrayDimension(label=','.join(names), size=len(names),
                                              stride=len(names))]
        rho.data = [float(v) for v in internals.rho]
        self.pub_rho.publish(rho)
        self.pub_krep.publish(Float64(data=float(internals.k_rep)))

    def _publish_markers(self, humans, names, internals):
        shape_of = getattr(self.controller, 'shape', None)
        shape = shape_of() if callable(shape_of) else OvalShape.from_params(
            self.controller.params.oval)
        stamp = self.get_clock().now().to_msg()
        arr = MarkerArray()
        clear = Marker()
        clear.action = Marker.DELETEALL
        arr.markers.append(clear)
        r = self.robot.state
        for k, (h, name) in enumerate(zip(humans, names)):
            m = Marker()
            m.header.frame_id = self.frame_id or topics.MOCAP_FRAME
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
            axis = math.atan2(r.y - h.y, r.x - h.x)
            xs, ys = boundary(h.x, h.y, axis, shape, samples=MARKER_SAMPLES)
            m.points = [_point(x, y) for x, y in zip(xs, ys)]
            arr.markers.append(m)
        self.pub_markers.publish(arr)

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
        now = self.get_clock().now()
        st = DiagnosticStatus(level=self.status_level, name='planner',
                              message=self.status, hardware_id=self.robot.name)
        t = now.nanoseconds * 1e-9
        age = math.nan if self.robot.last_stamp is None else t - self.robot.last_stamp
        values = {
            'method': self.core.params.controller.method,
            'robot_pose_age_s': f'{age:.3f}',
            'humans_tracked': ','.join(h.name for h in self.humans if h.present),
            'goal': '' if self.goal is None else f'{self.goal[0]:.3f},{self.goal[1]:.3f}',
            'at_goal': str(self.at_goal),
            'rejected_poses': str(sum(tr.rejected for tr in [self.robot] + self.humans)),
            'steps': str(self.steps),
        }
        for k, v in self.stats().items():
            if k != 'steps':
                values[k + '_ms'] = f'{1e3 * v:.3f}'
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[st])
        msg.header.stamp = now.to_msg()
        self.pub_diag.publish(msg)

    def shutdown(self):
        """Stop the control timer and publish a zero command (the last one)."""
        if self._stopped:
            return
        self._stopped = True
        self.timer.cancel()
        self._publish_command(Command(0.0, 0.0, self.controller.steering))
        self.get_logger().info('shutting down: published a zero command')
        try:
            self.pub_cmd.wait_for_all_acked(Duration(seconds=0.5))
        except Exception:  # noqa: B902 - best effort: no subscriber, or rmw without acks
            pass


def main(args=None):
    """Entry point of `ros2 run friwalk_socnav planner`."""
    import sys
    from .common import run
    sys.exit(run(lambda: PlannerNode(), args=args))


if __name__ == '__main__':
    main()
