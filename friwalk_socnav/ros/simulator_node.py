"""
The `simulator` node: a stand-in for OptiTrack (vrpn_mocap) and the FriWalk.

Integrates the walker's kinematics (speed, acceleration, turn-rate and steering limits, core
kinematics) from `cmd_vel`, moves the humans of a scenario file (core human models) and
publishes every body's PoseStamped on the vrpn_mocap topics with the mocap's QoS, at
`mocap_rate_hz`, with optional noise (white, and the humans' gait sway of
core.tracking_noise), dropouts, latency and lost-tracking windows. Publishes the scenario's
goal on `goal_pose` (transient local), again to each new subscriber. On simulated time
(default) it is the clock: it publishes /clock and advances it at `real_time_factor` times
the wall clock.

At the end (goal reached and stopped, or the scenario's duration) it computes the core's
metrics, publishes them as strict JSON (null, never NaN) on `/simulator/metrics` (transient
local), writes them to `metrics_file` if set, and exits when `exit_on_done` is true.
"""
import inspect
import math
import os
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
import numpy as np
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, Float64MultiArray, Int8, String
from visualization_msgs.msg import MarkerArray

from . import topics
from .common import check_command_line, run, string_list, Throttle
from .conversions import fill_pose, sec_to_stamp, twist_to_v_omega
from .parameters import declare_strict, refuse_undeclared_overrides
from .. import jsonio, scenario_files
from ..core.controller import make_controller
from ..core.humans import make_human
from ..core.kinematics import FRIWALK_LIMITS, KinematicLimits, unicycle_step
from ..core.metrics import evaluate_run
from ..core.params import ControllerParams, Params
from ..core.simulation import _two_agent_params
from ..core.tracking_noise import NoisyTracker, TrackingNoise
from ..core.types import BodyState, Command
from ..core.world import step_world
from ..loop.params import PHYSICAL_CAPS

NODE_NAME = 'simulator'


def _range(low, high):
    return [FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]


def parse_lost_tracking(items):
    """{body: [(t_start, t_end), ...]} from strings 'body:t_start:t_end' [s]."""
    out = {}
    for item in items:
        parts = item.rsplit(':', 2)
        try:
            body, t0, t1 = parts[0], float(parts[1]), float(parts[2])
        except (IndexError, ValueError):
            raise ValueError(f"parameter 'lost_tracking': {item!r} is not 'body:t_start:t_end'"
                             ) from None
        if not (math.isfinite(t0) and math.isfinite(t1)) or t1 < t0 or not body:
            raise ValueError(f"parameter 'lost_tracking': {item!r} needs a body and "
                             't_start <= t_end')
        out.setdefault(body, []).append((t0, t1))
    return out


def simulator_parameters():
    """
    Every parameter of the simulator: [(name, default, description, descriptor options)].

    Data, not code, so that `simulator --help` lists them without starting a node.
    """
    lim = FRIWALK_LIMITS
    return [
        _entry('scenario', 'head_on', 'scenario: a file name from config/scenarios '
               '(with or without .yaml) or a path'),
        _entry('mocap_prefix', topics.MOCAP_PREFIX, 'prefix of the mocap topics'),
        _entry('frame_id', topics.MOCAP_FRAME, 'frame_id of the published poses'),
        _entry('mocap_qos', 'sensor_data', 'QoS of the pose publishers: '
               "'sensor_data' (as vrpn_mocap) or 'reliable'",
               choices=('sensor_data', 'reliable')),
        _entry('mocap_rate_hz', 120.0, 'mocap rate = simulation step rate [Hz]',
               floating_point_range=_range(1.0, 2000.0)),
        _entry('real_time_factor', 1.0, 'simulated seconds per wall-clock second',
               floating_point_range=_range(0.01, 100.0)),
        _entry('publish_clock', True, 'run on simulated time and publish /clock (else '
               'stamp with the wall clock)'),
        _entry('noise_std', 0.0, 'std of the position noise of the poses [m]',
               floating_point_range=_range(0.0, 1.0)),
        _entry('sway_amplitude', 0.0, "amplitude of each human's gait sway across its "
               'walking direction (core.tracking_noise) [m]',
               floating_point_range=_range(0.0, 1.0)),
        _entry('sway_frequency', 0.9, 'stride frequency of the gait sway [Hz]',
               floating_point_range=_range(0.01, 10.0)),
        _entry('yaw_noise_std', 0.0, 'std of the heading noise of the poses [rad]',
               floating_point_range=_range(0.0, 1.0)),
        _entry('dropout_prob', 0.0, 'probability that a pose message is not published',
               floating_point_range=_range(0.0, 1.0)),
        _entry('latency', 0.0, 'delay between the measurement (stamp) and the '
               'publication of a pose [s]', floating_point_range=_range(0.0, 5.0)),
        _entry('lost_tracking', [], "lost-tracking windows 'body:t_start:t_end' [s], "
               "added to the scenario file's"),
        _entry('seed', 0, 'seed of the noise and dropouts'),
        _entry('cmd_stamped', True, 'cmd_vel is TwistStamped (else Twist)'),
        _entry('cmd_timeout', 0.5, 'a command older than this counts as zero '
               '[simulated s]', floating_point_range=_range(0.001, 10.0)),
        _entry('v_max', lim.v_max, 'walker speed limit [m/s]',
               floating_point_range=_range(0.0, PHYSICAL_CAPS['v_max'])),
        _entry('accel_max', lim.accel_max, 'walker |acceleration| limit [m/s^2]',
               floating_point_range=_range(0.001, 20.0)),
        _entry('omega_max', lim.omega_max, 'walker turn-rate limit [rad/s]',
               floating_point_range=_range(0.001, PHYSICAL_CAPS['omega_max'])),
        _entry('steering_max', lim.steering_max, 'front steering angle limit [rad]',
               floating_point_range=_range(0.01, PHYSICAL_CAPS['steering_max'])),
        _entry('bicycle_turn_limit', lim.steering_limited, 'limit the turn rate by the '
               'steering angle, |omega| <= |v| tan(steering_max) / wheelbase (the FriWalk)'),
        _entry('wheelbase', lim.wheelbase, 'walker wheelbase [m]',
               floating_point_range=_range(0.01, 5.0)),
        _entry('goal_tolerance', ControllerParams().goal_tolerance + 0.05,
               'done when the walker is this close to the goal and stopped [m]',
               floating_point_range=_range(0.001, 10.0)),
        _entry('collision_radius',
               inspect.signature(evaluate_run).parameters['collision_radius'].default,
               'collision when a centre distance is below this [m]',
               floating_point_range=_range(0.0, 10.0)),
        _entry('duration', 0.0, "time limit [simulated s] (0: the scenario's)",
               floating_point_range=_range(0.0, 3600.0)),
        _entry('wait_for_planner', True, 'hold the time at 0 until a node subscribes to '
               'the robot pose and the goal and publishes cmd_vel'),
        _entry('wait_timeout', 30.0, 'start anyway after waiting this long [wall s]',
               floating_point_range=_range(0.0, 3600.0)),
        _entry('exit_on_done', False, 'exit the process when the run is over'),
        _entry('metrics_file', '', 'write the metrics (and trajectory) as JSON here'),
        _entry('bag_path', '', 'record a bag here (needs friwalk_socnav.bagio)'),
        _entry('executor', 'events', "executor of the process: 'single' or 'events' "
               "(rclpy's experimental EventsExecutor, cheaper per message)",
               choices=('single', 'events')),
    ]


def _entry(name, default, description, **options):
    return name, default, description, options


class Body:
    """One simulated mocap body: its true state and its publisher."""

    def __init__(self, name, publisher, model=None, state=None):
        """Publish a body `name` with `publisher`; humans have a core `model`."""
        self.name, self.publisher, self.model = name, publisher, model
        self.state = state if state is not None else model.start()
        self.lost = []

    def present(self, t):
        """Say whether the body is in the capture volume at t [s] (replayed humans may not be)."""
        return getattr(self.model, 'present', lambda _t: True)(t)


class SimulatorNode(Node):
    """Mocap and FriWalk stand-in driven by a scenario file."""

    def __init__(self, **kwargs):
        """Load the scenario, declare parameters, publishers and the stepping timer."""
        super().__init__(NODE_NAME, **kwargs)
        self.done, self.exit_code, self.result = False, 0, None
        lim = FRIWALK_LIMITS
        for name, default, text, options in simulator_parameters():
            self._declare(name, default, text, **options)
        refuse_undeclared_overrides(self)
        self.executor_kind = self._p('executor')
        self.throttle = Throttle(self.get_logger())
        self.file = scenario_files.load(self._p('scenario'))
        sc = self.file.scenario
        self.limits = KinematicLimits(v_max=self._p('v_max'), v_min=lim.v_min,
                                      accel_max=self._p('accel_max'),
                                      omega_max=self._p('omega_max'),
                                      steering_max=self._p('steering_max'),
                                      wheelbase=self._p('wheelbase'),
                                      steering_limited=self._p('bicycle_turn_limit'))
        self.dt = 1.0 / self._p('mocap_rate_hz')
        self.rtf = self._p('real_time_factor')
        self.sim_clock = self._p('publish_clock')
        self.frame_id = self._p('frame_id')
        self.duration = self._p('duration') or sc.duration
        self.latency = self._p('latency')
        self.rng = np.random.default_rng(self._p('seed'))
        self.sway = NoisyTracker(TrackingNoise(sway=self._p('sway_amplitude'),
                                               frequency=self._p('sway_frequency'),
                                               sigma=0.0, seed=self._p('seed')), sc.name)
        qos_kind = self._p('mocap_qos')
        qos = topics.mocap_qos(qos_kind)
        prefix = self._p('mocap_prefix')

        def pub(body):
            return self.create_publisher(PoseStamped, topics.mocap_topic(body, prefix), qos)
        self.robot = Body(self.file.robot_body, pub(self.file.robot_body),
                          state=BodyState(*sc.robot_start))
        self.humans = [Body(b, pub(b), model=make_human(h))
                       for b, h in zip(self.file.human_bodies, sc.humans)]
        self.agent = None
        if sc.second_agent is not None:
            self.agent = Body(self.file.agent_body, pub(self.file.agent_body),
                              state=BodyState(*sc.second_agent['start']))
            self.agent_goal = tuple(sc.second_agent['goal'])
            self.agent_ctrl = make_controller(_two_agent_params(Params()))
            self.agent_v = 0.0
            self.pub_agent_z = self.create_publisher(Float64, f'/{self.agent.name}/opinion',
                                                     topics.reliable_qos())
        # the planner's internals, recorded with the trajectory (and the agent's coupling)
        self.planner_opinion, self.planner_attention, self.planner_inside = None, None, False
        rel = topics.reliable_qos()
        self.create_subscription(Float64, topics.resolved(topics.OPINION, 'planner'),
                                 self._on_opinion, rel)
        self.create_subscription(Float64, topics.resolved(topics.ATTENTION, 'planner'),
                                 self._on_attention, rel)
        self.create_subscription(Float64MultiArray, topics.resolved(topics.RHO, 'planner'),
                                 self._on_rho, rel)
        self.bodies = [self.robot] + ([self.agent] if self.agent else []) + self.humans
        lost = {b: [w] for b, w in self.file.lost_tracking.items()}
        for b, ws in parse_lost_tracking(string_list(self, 'lost_tracking')).items():
            lost.setdefault(b, []).extend(ws)
        names = {b.name for b in self.bodies}
        for b, ws in lost.items():
            if b not in names:
                raise ValueError(f"lost_tracking: no body '{b}' in scenario {self.file.path} "
                                 f"(bodies: {', '.join(sorted(names))})")
        for b in self.bodies:
            b.lost = lost.get(b.name, [])
        self.create_subscription(TwistStamped if self._p('cmd_stamped') else Twist,
                                 topics.CMD_VEL, self._on_cmd, topics.reliable_qos())
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, 10)
        self.pub_goal = self.create_publisher(PoseStamped, topics.GOAL, topics.latched_qos())
        self.pub_metrics = self.create_publisher(String, topics.SIM_METRICS, topics.latched_qos())
        self.t = 0.0
        self.v = 0.0
        self.cmd, self.cmd_t = (0.0, 0.0), -math.inf
        self.queue = []            # (release time [s], publisher, message): latency
        self.reached, self.t_goal = False, math.nan
        self.log_t, self.log_robot, self.log_humans = [], [], []
        self.log_internals = []      # (z, u, inside) of the planner, as last received
        self._record()
        self.recorder = self._open_recorder(self._p('bag_path'))
        self._publish_clock()
        self.goal_msg = fill_pose(PoseStamped(), sc.goal[0], sc.goal[1], 0.0, self._now(),
                                  self.frame_id)
        self.pub_goal.publish(self.goal_msg)
        self.goal_readers = 0        # subscriptions on goal_pose when last looked
        self._publish_poses()
        self.wall_start = time.monotonic()
        self.waiting = self._p('wait_for_planner')
        period = max(self.dt / self.rtf, 0.001)
        self.timer = self.create_timer(period, self._on_timer)
        self.get_logger().info(
            f"simulator: scenario '{sc.name}' ({self.file.path}), bodies "
            f"{', '.join(b.name for b in self.bodies)}, {1.0 / self.dt:g} Hz, "
            f"{'simulated time x' + format(self.rtf, 'g') if self.sim_clock else 'wall time'}, "
            f'goal ({sc.goal[0]:g}, {sc.goal[1]:g}), {self.duration:g} s')

    def _declare(self, name, default, description, choices=None, **descriptor):
        """Declare a read-only parameter; a bad start-up value raises ParameterError."""
        declare_strict(self, name, default, ParameterDescriptor(
            description=description, read_only=True, **descriptor), choices)

    def _p(self, name):
        return self.get_parameter(name).value

    @staticmethod
    def help_lines():
        """Lines of `simulator --help`: each parameter with its default and description."""
        lines = []
        for name, default, text, options in simulator_parameters():
            allowed = ''
            if options.get('choices'):
                allowed = ' {' + '|'.join(options['choices']) + '}'
            for r in options.get('floating_point_range', ()):
                allowed = f' in [{r.from_value:g}, {r.to_value:g}]'
            lines.append(f'  {name} = {default!r}{allowed}: {text}')
        return lines

    def _open_recorder(self, path):
        if not path:
            return None
        try:
            from ..bagio import recorder
        except ImportError as exc:
            self.get_logger().error(f"bag_path '{path}' set, but no bag recorder ({exc})")
            return None
        rel = topics.reliable_qos()
        # the planner's outputs the simulator does not take itself; the markers too (held
        # ovals, attended person, reason), so a bag opened in Foxglove or RViz shows them
        planner = [(topics.resolved(t, 'planner'), cls, rel) for t, cls in (
            (topics.STEERING, Float64), (topics.ROTATION_SENSE, Int8),
            (topics.ATTENDED, String), (topics.K_REP, Float64), (topics.REASON, String),
            (topics.DIAGNOSTICS, DiagnosticArray), (topics.OVALS, MarkerArray))]
        try:
            return recorder.open_recorder(self, path, extra=planner)
        except (RuntimeError, ValueError, OSError) as exc:
            raise ValueError(f"parameter 'bag_path' = {path!r}: {exc}") from None

    # --- inputs -----------------------------------------------------------------------------
    def _on_cmd(self, msg):
        twist = msg.twist if isinstance(msg, TwistStamped) else msg
        try:
            self.cmd = twist_to_v_omega(twist)
        except ValueError as exc:
            self.throttle.warn('cmd', f'ignoring {topics.CMD_VEL}: {exc}')
            return
        self.cmd_t = self.t

    def _on_opinion(self, msg):
        self.planner_opinion = msg.data if math.isfinite(msg.data) else None

    def _on_attention(self, msg):
        self.planner_attention = msg.data if math.isfinite(msg.data) else None

    def _on_rho(self, msg):
        self.planner_inside = any(v > 0.0 for v in msg.data)

    # --- time -------------------------------------------------------------------------------
    def _now(self):
        """Stamp time [s]: simulated, or wall clock when not on simulated time."""
        if self.sim_clock:
            return self.t
        return self.get_clock().now().nanoseconds * 1e-9

    def _publish_clock(self):
        if self.sim_clock:
            c = Clock()
            sec_to_stamp(self.t, c.clock)
            self.pub_clock.publish(c)

    def _planner_connected(self):
        return (self.robot.publisher.get_subscription_count() > 0
                and self.pub_goal.get_subscription_count() > 0
                and self.count_publishers(topics.CMD_VEL) > 0)

    def _on_timer(self):
        if self.done:
            return
        # a volatile subscriber (the planner's) gets no latched message: each new one is sent
        # the goal again once it is matched
        readers = self.pub_goal.get_subscription_count()
        if readers > self.goal_readers:
            self.pub_goal.publish(self.goal_msg)
        self.goal_readers = readers
        if self.waiting:
            waited = time.monotonic() - self.wall_start
            if self._planner_connected():
                self.get_logger().info(f'planner connected after {waited:.2f} s: starting')
            elif waited > self._p('wait_timeout'):
                self.get_logger().warning(f'no planner after {waited:.1f} s: starting anyway')
            else:
                return
            self.waiting = False
            self.wall_start = time.monotonic()
        target = (time.monotonic() - self.wall_start) * self.rtf
        for _ in range(10):       # catch up at most 10 steps per tick (no spiral)
            if self.t + self.dt > target + 1e-9 or self.done:
                break
            self._step()

    def _step(self):
        dt, t = self.dt, self.t
        robot = self.robot.state
        if self.agent is not None:
            op = [self.planner_opinion]
            c2, _ = self.agent_ctrl.step(self.agent.state, [robot], self.agent_goal, dt,
                                         ids=['robot'], opinions=op)
            self.agent.state = unicycle_step(self.agent.state, c2.v, c2.omega, dt, self.limits,
                                             self.agent_v)
            self.agent_v = self.agent.state.speed
            z = getattr(getattr(self.agent_ctrl, 'opinion', None), 'z', None)
            if z is not None:
                self.pub_agent_z.publish(Float64(data=float(z)))
        v_cmd, w_cmd = self.cmd if t - self.cmd_t <= self._p('cmd_timeout') else (0.0, 0.0)
        self.robot.state, states = step_world(robot, Command(v_cmd, w_cmd), [
            h.model for h in self.humans], [h.state for h in self.humans], t, dt, self.limits,
            self.v)
        for h, state in zip(self.humans, states):
            h.state = state
        self.v = self.robot.state.speed
        self.t = t + dt
        self._record()
        self._publish_clock()
        self._publish_poses()
        self._check_done()

    def _record(self):
        r = self.robot.state
        self.log_t.append(self.t)
        self.log_robot.append((r.x, r.y, r.yaw, self.v))
        nan = math.nan
        self.log_internals.append((
            nan if self.planner_opinion is None else self.planner_opinion,
            nan if self.planner_attention is None else self.planner_attention,
            self.planner_inside))
        others = ([self.agent] if self.agent else []) + self.humans
        self.log_humans.append([(b.state.x, b.state.y) if b.present(self.t) else
                                (math.nan, math.nan) for b in others])

    # --- mocap ------------------------------------------------------------------------------
    def _publish_poses(self):
        t = self.t
        now = self._now()
        sn, yn = self._p('noise_std'), self._p('yaw_noise_std')
        drop = self._p('dropout_prob')
        for b in self.bodies:
            if not b.present(t) or any(t0 <= t <= t1 for t0, t1 in b.lost):
                continue
            if drop > 0.0 and self.rng.random() < drop:
                continue
            s = b.state if b.model is None else self.sway.seen(b.name, b.state, t)
            x, y, yaw = s.x, s.y, s.yaw
            if sn > 0.0:
                x, y = x + self.rng.normal(0.0, sn), y + self.rng.normal(0.0, sn)
            if yn > 0.0:
                yaw += self.rng.normal(0.0, yn)
            msg = fill_pose(PoseStamped(), x, y, yaw, now, self.frame_id)
            if self.latency > 0.0:
                self.queue.append((t + self.latency, b.publisher, msg))
            else:
                b.publisher.publish(msg)
        if self.queue:
            due = [q for q in self.queue if q[0] <= t + 1e-9]
            self.queue = [q for q in self.queue if q[0] > t + 1e-9]
            for _, publisher, msg in due:
                publisher.publish(msg)

    # --- the end ----------------------------------------------------------------------------
    def _check_done(self):
        goal = self.file.scenario.goal
        r = self.robot.state
        if not self.reached and math.hypot(goal[0] - r.x, goal[1] - r.y) < \
                self._p('goal_tolerance') and self.v < 0.02:
            self.reached, self.t_goal = True, self.t
            self._finish('goal reached')
        elif self.t >= self.duration:
            self._finish('time limit')

    def metrics(self):
        """Return the measures of the run so far (core.metrics), as plain values."""
        sc = self.file.scenario
        t = np.asarray(self.log_t)
        rob = np.asarray(self.log_robot)
        hum = np.asarray(self.log_humans, dtype=float).reshape(len(t), -1, 2)
        return evaluate_run(t, rob[:, :2], rob[:, 2], hum, sc.robot_start[:2], sc.goal,
                            self.reached, self.t_goal, self._p('collision_radius'))

    def _finish(self, reason):
        if self.result is not None:
            return
        m = self.metrics()
        others = ([self.agent] if self.agent else []) + self.humans
        step = max(1, int(round(0.05 / self.dt)))
        self.result = {
            'scenario': self.file.scenario.name, 'scenario_file': self.file.path,
            'done': reason, 'sim_time': self.t, 'metrics': m,
            'bodies': [b.name for b in others],
            'trajectory': {'t': self.log_t[::step], 'robot': self.log_robot[::step],
                           'humans': self.log_humans[::step],
                           'planner_z_u_inside': self.log_internals[::step]},
        }
        text = jsonio.dumps({k: v for k, v in self.result.items() if k != 'trajectory'})
        self.pub_metrics.publish(String(data=text))
        md = m['min_distance']
        self.get_logger().info(
            f"done ({reason}) at t = {self.t:.2f} s: reached_goal={m['reached_goal']}, "
            f"collision={m['collision']}, min_distance={md:.3f} m, "
            f"path_increase={m['path_increase_pct']:.2f} %")
        path = self._p('metrics_file')
        if path:
            try:
                os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
                with open(path, 'w', encoding='utf-8') as fh:
                    fh.write(jsonio.dumps(self.result))
            except OSError as exc:
                self.get_logger().error(f'cannot write metrics_file {path}: {exc.strerror}')
                self.exit_code = 1
        if self.recorder is not None:
            self.recorder.close()      # finishes the bag soon; shutdown() at once
        self.timer.cancel()
        if self._p('exit_on_done'):
            self.done = True

    def shutdown(self):
        """
        Stop stepping.

        The process then spins a little, so that a bag gets the last messages, and calls
        finalize().
        """
        self.timer.cancel()

    def finalize(self):
        """Finish the bag being recorded, if any (metadata.yaml, final name), at once."""
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None


USAGE = """usage: simulator [-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE] ...]

The friwalk_socnav simulator node: a stand-in for the mocap (vrpn_mocap topics) and the
FriWalk, driven by a scenario file (config/scenarios). A wrong type, a value out of range or
an unknown parameter name stops it at start with one line and exit status 2. Parameters:
"""


def main(args=None):
    """Entry point of `ros2 run friwalk_socnav simulator`."""
    check_command_line(sys.argv if args is None else args, 'simulator',
                       USAGE + '\n'.join(SimulatorNode.help_lines()))
    sys.exit(run(lambda: SimulatorNode(), args=args, flush=0.5))


if __name__ == '__main__':
    main()
