"""
Parameters of the planner loop and node, validated like the core's, and the physical caps.

`NodeParams` holds the node-only keys (topics, rate, timeouts, executor, safety distances) in
the core's dataclass style (core/params.py: `_p` metadata with description, unit, range,
choices), so the planner node declares them with descriptors and `replay --params` checks a
YAML file through the same code: `node_and_core_params(values)` is the one validation path
for a `planner: ros__parameters:` mapping, whatever its source.

The FriWalk's physical caps (`PHYSICAL_CAPS`) bound v_max, omega_max and steering_max: no
parameter can exceed them, and the loop clips every command to them as well.
"""
from dataclasses import dataclass, fields, replace
import difflib
import math

from ..core.params import (_check_field, _p, _Validated, parameter_index, ParameterError, Params,
                           RETIRED, unknown_reason)

PHYSICAL_CAPS = {
    'v_max': 1.0,         # m/s: brisk adult walking pace; the walker is pushed by its user
    'omega_max': 1.5,     # rad/s: a full turn in 4.2 s, beyond what a user walking in it follows
    'steering_max': 1.2,  # rad (69 deg): the front wheels' mechanical steering stop
}
"""Hard limits of the FriWalk [SI]; see doc/safety.md, 'Safety rules'."""

PRE_DECLARED = ('use_sim_time', 'start_type_description_service')
"""Parameters every rclpy node declares itself (so `ros2 param dump` writes them); allowed in a
parameter file and left to rclpy."""


@dataclass(frozen=True)
class NodeParams(_Validated):
    """The planner's own parameters (not the method's): inputs, rate, timeouts, safety."""

    robot_body: str = _p('friwalk', 'mocap body name of the walker')
    robot_topic: str = _p('', "robot PoseStamped topic ('' = <mocap_prefix>/<robot_body>/pose)")
    mocap_prefix: str = _p('/vrpn_mocap', 'prefix of the vrpn_mocap topics')
    human_bodies: tuple = _p((), 'mocap body names of the humans (topics '
                             '<mocap_prefix>/<body>/pose)')
    human_topics: tuple = _p((), 'further human PoseStamped topics (body name = the topic)')
    discover_humans: bool = _p(True, 'also track every other body that appears as '
                               '<mocap_prefix>/<body>/pose (checked once a second)')
    ignore_bodies: tuple = _p((), 'mocap bodies discovery never takes as humans (props, '
                              "other robots; the robot's own body is always excluded)")
    agent_bodies: tuple = _p((), 'tracked bodies that are agents sharing their opinion z on '
                             'agent_opinion_topic (two-agent mode)')
    agent_opinion_topic: str = _p('/{body}/opinion', "std_msgs/Float64 topic of an agent's "
                                  'opinion ({body}: its body name)')
    frame_id: str = _p('world', "frame of the poses and the goal ('' accepts any)")
    goal_frames: tuple = _p(('world', 'map'), 'further frames a goal_pose may be in, taken as '
                                              "frame_id (RViz's 2D Goal Pose: 'map')")
    base_frame: str = _p('base_link', 'frame_id of the TwistStamped command')
    mocap_qos: str = _p('sensor_data', "QoS of the pose subscriptions: 'sensor_data' (best "
                        "effort, as vrpn_mocap) or 'reliable'",
                        choices=('sensor_data', 'reliable'))
    rate_hz: float = _p(50.0, 'control rate', 'Hz', 1.0, 1000.0)
    trigger: str = _p('timer', "'timer': step at rate_hz; 'pose': step on each robot pose "
                      '(the timer still zeroes a stale command)', choices=('timer', 'pose'))
    goal_x: float = _p(math.nan, 'goal x in the mocap frame (NaN: wait for goal_pose)', 'm')
    goal_y: float = _p(math.nan, 'goal y in the mocap frame (NaN: wait for goal_pose)', 'm')
    stamped: bool = _p(True, 'publish cmd_vel as TwistStamped (else Twist)')
    command_heartbeat: bool = _p(False, 'publish a command every tick, goal or not; false: '
                                        'while a goal is active, one zero after')
    stale_timeout: float = _p(0.2, 'robot pose older than this is not used; a human seen '
                              'longer ago is remembered standing', 's', 0.001, 10.0)
    human_timeout: float = _p(1.0, 'a human not seen for this long is dropped once its '
                              'memory disc is clear of the stop zone (a near one is kept)', 's',
                              0.001, 60.0)
    human_memory_speed: float = _p(1.5, 'walking-speed bound: a human not seen is remembered '
                                   'within a disc growing at this speed', 'm/s', 0.1, 10.0)
    human_max_speed: float = _p(3.0, 'a human pose farther from the last than this speed '
                                'allows is a second place the body may be (both kept)', 'm/s',
                                0.5, 50.0)
    future_tolerance: float = _p(0.5, 'a pose stamped more than this after the node clock '
                                 'is rejected (and does not block the poses that follow)',
                                 's', 0.0, 5.0)
    stop_distance: float = _p(0.5, 'a tracked human closer than this ahead of the robot (or '
                              'at its position) stops it', 'm', 0.3, 5.0)
    warn_period: float = _p(2.0, 'at most one warning of a kind per period', 's', 0.0, 3600.0)
    marker_rate_hz: float = _p(5.0, 'rate of the oval markers (0: off)', 'Hz', 0.0, 1000.0)
    max_dt: float = _p(0.2, 'longest controller step after a pause', 's', 0.001, 10.0)
    executor: str = _p('events', "executor of the process: 'single' (SingleThreadedExecutor) or "
                                 "'events' (EventsExecutor, cheaper)",
                       choices=('single', 'events'))
    human_intake: str = _p('tick', "'tick': each tick takes the poses waiting for each human; "
                                   "'callback': one callback per pose",
                           choices=('tick', 'callback'))

    READ_ONLY = ('robot_body', 'robot_topic', 'mocap_prefix', 'human_bodies', 'human_topics',
                 'discover_humans', 'ignore_bodies', 'agent_bodies', 'agent_opinion_topic',
                 'frame_id', 'base_frame', 'mocap_qos', 'rate_hz', 'trigger', 'stamped',
                 'marker_rate_hz', 'executor', 'human_intake')
    """Fixed once the node runs (they shape subscriptions and timers)."""

    def __post_init__(self):
        for f in fields(self):
            check_node_field(f, getattr(self, f.name))
        self._check()

    def _check(self):
        names = [self.robot_body] + list(self.human_bodies) + list(self.human_topics)
        if len(set(names)) != len(names):
            raise ParameterError('human_bodies', list(self.human_bodies),
                                 f'a body is listed twice (robot, human_bodies, human_topics: '
                                 f'{names})')
        tracked = set(self.human_bodies) | set(self.human_topics)
        for body in self.agent_bodies:
            if body not in tracked:
                raise ParameterError('agent_bodies', list(self.agent_bodies),
                                     f"'{body}' is not a tracked human (list it in "
                                     'human_bodies too)')

    @property
    def has_human_source(self):
        """Say whether any human can ever be tracked (listed bodies/topics or discovery)."""
        return bool(self.human_bodies or self.human_topics or self.discover_humans)


def check_node_field(f, value):
    """
    Check one NodeParams value against its field: type, range, choices.

    Strings must be str, lists tuples/lists of non-empty str, a NaN default accepts NaN;
    everything else is the core's check (ParameterError naming the parameter).
    """
    default = f.default
    if f.metadata.get('choices') is None and isinstance(default, str):
        if not isinstance(value, str):
            raise ParameterError(f.name, value, 'must be a string')
        return
    if isinstance(default, tuple):
        if not isinstance(value, (tuple, list)) or not all(
                isinstance(v, str) and v for v in value):
            raise ParameterError(f.name, value, 'must be a list of non-empty strings')
        return
    if isinstance(default, float) and math.isnan(default) and isinstance(value, float) \
            and math.isnan(value):
        return
    _check_field(f, value)


def _coerce(f, value):
    """Take an int as the float a float field wants (YAML `rate_hz: 50`), a list as a tuple."""
    if isinstance(f.default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(f.default, tuple) and isinstance(value, list):
        return tuple(value)
    return value


def field_bounds(f):
    """
    Range of a numeric field as its ROS descriptor states it: (low, high, '[' or '(', ']' or ')').

    None for a field without a range (strings, lists, booleans, choices). The physical caps
    (PHYSICAL_CAPS) bound v_max, omega_max and steering_max from above, inclusive; a missing
    bound is infinite. `planner --help` and the descriptors both show this.
    """
    m, default = f.metadata, f.default
    if m.get('choices') is not None or isinstance(default, bool) or \
            not isinstance(default, (int, float)):
        return None
    capped = f.name in PHYSICAL_CAPS
    if m.get('low') is None and m.get('high') is None and not capped:
        return None
    low = -math.inf if m.get('low') is None else m['low']
    high = math.inf if m.get('high') is None else m['high']
    if capped:
        high = min(high, PHYSICAL_CAPS[f.name])
    lo = '(' if m.get('low_open') else '['
    hi = ')' if m.get('high_open') and not capped else ']'
    return low, high, lo, hi


def node_field_index():
    """{name: dataclass field} of NodeParams."""
    return {f.name: f for f in fields(NodeParams)}


def check_caps(params):
    """Raise ParameterError when the core Params exceed PHYSICAL_CAPS; returns params."""
    c = params.controller
    for name, cap in PHYSICAL_CAPS.items():
        value = getattr(c, name)
        if value > cap:
            raise ParameterError(name, value, f"must be <= {cap:g}, the FriWalk's physical "
                                 'limit (doc/safety.md, Safety rules)')
    return params


def node_and_core_params(values, where=''):
    """
    Validate a `ros__parameters` mapping: returns (NodeParams, Params).

    Every key must be a node parameter, a core parameter or one rclpy declares itself
    (use_sim_time); types, ranges, choices, cross-field constraints and the physical caps are
    checked. Raises ParameterError (a ValueError) naming the parameter, prefixed by `where`.
    """
    nodes, core = node_field_index(), parameter_index()
    node_values, core_values = {}, {}
    try:
        for name, value in values.items():
            if name in nodes:
                node_values[name] = _coerce(nodes[name], value)
            elif name in core:
                core_values[name] = value
            elif name not in PRE_DECLARED:
                raise ParameterError(name, value, unknown_reason(name) + _did_you_mean(name))
        node = NodeParams(**node_values)
        params = check_caps(Params().with_values(core_values))
    except ParameterError as exc:
        if not where:
            raise
        raise ParameterError(exc.name, exc.value, f'{exc.reason} ({where})') from None
    return node, params


def with_node_values(node, changes):
    """Return a validated copy of NodeParams `node` with some fields changed."""
    fs = node_field_index()
    return replace(node, **{k: _coerce(fs[k], v) for k, v in changes.items()})


def _did_you_mean(name):
    if name in RETIRED:             # unknown_reason already says what it became
        return ''
    known = list(node_field_index()) + list(parameter_index())
    close = difflib.get_close_matches(name, known, n=1)
    return f' (did you mean {close[0]!r}?)' if close else ''
