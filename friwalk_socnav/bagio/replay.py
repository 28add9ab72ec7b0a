"""
Replay a recorded bag through the core controller, offline (no ROS graph, no rclpy).

- open loop: the recorded robot and human poses go, at the planner's control rate on bag
  time, through the same pose rules (friwalk_socnav.pose_filter) and the same controller as
  the live planner; the recomputed commands and internals are compared with the recorded ones.
- closed loop: the humans come from the bag, the robot is simulated with the core kinematics
  from its recorded start (or a given one) with any method and parameters.

`replay(bag_path, options)` returns a `ReplayResult` (arrays per control tick and the metrics
dict); `write_outputs` writes metrics.json, replay.png and the recomputed bag. All times in
the arrays are seconds since the first control tick; positions in metres in the mocap frame.

Memory follows the messages, not the span: a tick with nothing to act on (no robot pose or
a stale one, no human present; the same hold until the next message) is counted in
held_ticks but neither stored nor stepped one by one, so a sparse bag whose topics span hours
keeps only the ticks near its messages (`ReplayResult.tick` numbers the stored ones).
"""
from dataclasses import dataclass, field, replace
import math
import warnings

import numpy as np

from . import messages, outputs
from .reader import Bag, BagError, read_pose_fast
from .recorder import BagRecorder
from .. import jsonio
from ..core.kinematics import FRIWALK_LIMITS, KinematicLimits
from ..core.metrics import evaluate_run, reason_shares
from ..core.oval import OvalShape
from ..core.params import Params
from ..core.simulation import held_oval_rows
from ..core.types import BodyState
from ..core.world import step_world
from ..loop.params import NodeParams
from ..loop.planner_loop import PlannerLoop
from ..pose_filter import (PoseRules, PoseTrack, quaternion_of_yaw, REASONS, taken_at_tick,
                           track_of)

MODES = ('open-loop', 'closed-loop')
MAX_SPAN = 6 * 3600.0   # longest replayed span of bag time [s]
COMMAND_TYPES = (messages.TWIST_STAMPED, messages.TWIST)


HOLD_KEYS = {'no_robot_pose': 'no_pose', 'robot_stale': 'stale', 'robot_future': 'future'}
"""held_ticks keys of metrics.json for the loop's hold reasons (the others keep their name)."""


def _loop_params(options, rules):
    """Return the NodeParams of the loop: rate, max_dt, timeouts, stop distance of `options`."""
    return NodeParams(rate_hz=options.rate_hz, max_dt=options.max_dt,
                      stale_timeout=rules.stale_timeout, human_timeout=rules.human_timeout,
                      future_tolerance=rules.future_tolerance,
                      human_max_speed=rules.human_max_speed,
                      human_memory_speed=rules.human_memory_speed,
                      stop_distance=options.stop_distance, human_intake=options.human_intake)


@dataclass
class ReplayOptions:
    """
    What to replay and how (the `replay` CLI's options).

    robot_topic: PoseStamped topic of the robot; human_topics: list of PoseStamped topics, or
    None for every other PoseStamped topic in the bag (the goal excepted); goal: (x, y) [m] or
    None for the bag's goal_pose; start: (x, y, yaw) [m, m, rad] of the simulated robot in
    closed loop, or None for its first recorded pose; rate_hz: control rate; max_dt: longest
    controller step [s]; rules: pose checks and up axis (frame_id '' = the bodies' own frame);
    stop_distance: a human closer than this ahead stops the robot [m] (the planner's rule);
    human_intake: 'tick' (the node's default: the human poses logged since the last tick are
    taken together at the tick, pose_filter.taken_at_tick) or 'callback' (each at its log time).
    """

    mode: str = 'open-loop'
    robot_topic: str = messages.ROBOT_TOPIC
    human_topics: list = None
    goal: tuple = None
    start: tuple = None
    params: Params = field(default_factory=Params)
    rate_hz: float = 50.0
    max_dt: float = 0.2
    rules: PoseRules = field(default_factory=lambda: PoseRules(frame_id=''))
    limits: KinematicLimits = FRIWALK_LIMITS
    collision_radius: float = 0.4
    stop_distance: float = NodeParams().stop_distance
    human_intake: str = NodeParams().human_intake

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f'mode {self.mode!r} is not one of {list(MODES)}')
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValueError(f'rate_hz = {self.rate_hz!r}: must be > 0')
        _loop_params(self, self.rules)    # the planner's ranges (ParameterError naming one)


@dataclass
class ReplayResult:
    """Everything replay computed, per control tick k (T ticks)."""

    t: np.ndarray              # (T,) s since the first tick
    t0_ns: int                 # bag time of the first tick [ns]
    robot: np.ndarray          # (T, 4) x, y, yaw, v (NaN before the first robot pose)
    humans: np.ndarray         # (T, N, 3) x, y, yaw; NaN while a human is not tracked
    human_names: list
    command: np.ndarray        # (T, 3) v [m/s], omega [rad/s], steering [rad]
    z: np.ndarray
    u: np.ndarray
    gamma: np.ndarray
    k_rep: np.ndarray
    attended: np.ndarray       # (T,) index into human_names, -1 when none
    rho: np.ndarray            # (T, N) oval level per human, NaN while not tracked
    inside: np.ndarray         # (T,) robot inside some limit cycle
    stepped: np.ndarray        # (T,) the controller ran (else: stop held)
    goal: tuple
    metrics: dict
    frame_id: str = ''
    warnings: list = field(default_factory=list)
    tick: np.ndarray = None    # (T,) control tick number of each stored row (t = tick * period)
    ticks_total: int = 0       # control ticks of the whole span, the unstored idle ones included
    ovals: np.ndarray = None   # (T, N, 3) held oval per human: axis yaw [rad], b1, x_t [m]; NaN
    reasons: list = None       # (T,) the stage that decided each command (Tick.decided_by)


def body_name(topic):
    """Mocap body name of a topic: '/vrpn_mocap/<body>/pose' -> '<body>', else the topic."""
    parts = [p for p in topic.split('/') if p]
    if len(parts) >= 2 and parts[-1] == 'pose':
        return parts[-2]
    return topic.strip('/')


def _pose_topics_text(bag):
    poses = bag.of_type(messages.POSE_STAMPED)
    return ', '.join(poses) if poses else 'none'


@dataclass(frozen=True)
class _Topics:
    """The bag's topics replay reads: each None when the bag does not have it."""

    robot: str          # robot PoseStamped (None in closed loop with --start and no robot)
    humans: list        # human PoseStamped topics, in the order of ReplayResult.human_names
    goal: str           # goal PoseStamped
    cmd: str            # recorded commands (Twist or TwistStamped), compared in open loop
    z: str = None       # recorded opinion z (Float64), compared in open loop

    def bodies(self):
        """Return the PoseStamped body topics: the robot's first."""
        return ([self.robot] if self.robot else []) + list(self.humans)


def _resolve_topics(bag, options):
    """Return the _Topics of the bag; BagError naming the topic when one is missing or wrong."""
    robot = bag.find(options.robot_topic) if options.robot_topic else None
    if robot is not None and bag.topics[robot][0] != messages.POSE_STAMPED:
        raise BagError(f"bag {bag.path}: robot topic '{robot}' is a {bag.topics[robot][0]}, "
                       f'not a PoseStamped; PoseStamped topics in the bag: '
                       f'{_pose_topics_text(bag)}')
    if robot is None and (options.mode == 'open-loop' or options.start is None):
        need = '' if options.mode == 'open-loop' else ' (or pass --start X,Y,YAW)'
        raise BagError(f"bag {bag.path} has no robot topic '{options.robot_topic}'{need}; "
                       f'PoseStamped topics in the bag: {_pose_topics_text(bag)}')
    goal = bag.find(messages.GOAL_TOPIC)
    if goal is not None and bag.topics[goal][0] != messages.POSE_STAMPED:
        goal = None
    if options.human_topics is None:
        humans = [t for t in bag.of_type(messages.POSE_STAMPED) if t not in (robot, goal)]
    else:
        humans = []
        for want in options.human_topics:
            got = bag.find(want)
            if got is None or bag.topics[got][0] != messages.POSE_STAMPED:
                raise BagError(f"bag {bag.path} has no PoseStamped human topic '{want}'; "
                               f'PoseStamped topics in the bag: {_pose_topics_text(bag)}')
            if got in humans or got == robot:
                raise BagError(f"topic '{want}' is given twice (as robot or human)")
            humans.append(got)
    cmd = bag.find(messages.CMD_TOPIC)
    if cmd is not None and bag.topics[cmd][0] not in COMMAND_TYPES:
        cmd = None
    z = bag.find(messages.INTERNAL_TOPICS['z'][0])
    if z is not None and bag.topics[z][0] != messages.FLOAT64:
        z = None
    return _Topics(robot, humans, goal, cmd, z)


def _load(bag, topics):
    """
    Decode the messages of `topics`, sorted by log time: [(ns, topic, payload)].

    Poses become (stamp [ns], frame, position, quaternion); undecodable payloads are counted per
    topic in the returned {topic: n} and skipped.
    """
    out, corrupt = [], {}
    poses = {t for t in topics if bag.topics[t][0] == messages.POSE_STAMPED}
    types = {t: bag.topics[t][0] for t in topics}
    for seq, (topic, ns, data) in enumerate(bag.messages(topics)):
        try:
            if topic in poses:
                payload = read_pose_fast(data)
            elif types[topic] == messages.FLOAT64:
                payload = messages.read_scalar(data, messages.FLOAT64)
            else:
                payload = messages.read_command(data, types[topic])
        except Exception:  # noqa: B902 - any malformed payload is skipped and counted
            corrupt[topic] = corrupt.get(topic, 0) + 1
            continue
        out.append((ns, seq, topic, payload))
    out.sort(key=lambda m: (m[0], m[1]))
    return [(ns, topic, payload) for ns, _seq, topic, payload in out], corrupt


def _common_frame(bag, msgs, body_topics):
    """Return the frame id all bodies share (first of each topic), else raise BagError."""
    first = {}
    for _ns, topic, payload in msgs:
        if topic in body_topics and topic not in first:
            first[topic] = payload[1]
            if len(first) == len(body_topics):
                break
    frames = sorted(set(first.values()))
    if len(frames) > 1:
        listing = ', '.join(f"{t}: '{f}'" for t, f in sorted(first.items()))
        raise BagError(f'bag {bag.path}: the bodies are in different frames ({listing}); '
                       'all must share one')
    return frames[0] if frames else ''


def _up_axis_hint(positions):
    """
    Return a hint when the bodies move in x-z at constant y (a Y-up stream), or None.

    positions: {topic: [(x, y, z), ...]} as recorded. Each body's y must stay within 0.1 of
    its z span and some body's z must span more than 0.5 m.
    """
    spans = []
    for pts in positions.values():
        pts = np.array(pts, dtype=float).reshape(-1, 3)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if len(pts) >= 2:
            spans.append(pts.max(axis=0) - pts.min(axis=0))
    if not spans:
        return None
    z_span = max(s[2] for s in spans)
    if z_span > 0.5 and all(s[1] <= max(0.1 * s[2], 0.02) for s in spans):
        y_span = max(s[1] for s in spans)
        return (f'the bodies move in x-z (z spans {z_span:.2f} m) at almost constant y '
                f'(within {y_span:.3f} m): this looks like a Y-up stream (Motive default); '
                'try --up-axis y')
    return None


def _finite_goal(goal):
    return goal is not None and all(math.isfinite(v) for v in goal)


def replay(bag_path, options=ReplayOptions()):
    """Replay the bag at bag_path; returns a ReplayResult. Raises BagError / ValueError."""
    with Bag(bag_path) as bag:
        topics = _resolve_topics(bag, options)
        wanted = topics.bodies() + [t for t in (topics.goal, topics.cmd, topics.z) if t]
        msgs, corrupt = _load(bag, wanted)
        frame = _common_frame(bag, msgs, set(topics.bodies())) if not options.rules.frame_id \
            else options.rules.frame_id
        path = bag.path
    _require_poses(path, options, topics.robot, topics.bodies(), msgs, corrupt)
    if options.goal is None and topics.goal is None:
        raise BagError(f'bag {path} has no {messages.GOAL_TOPIC}: pass --goal X,Y')
    rules = replace(options.rules, frame_id=frame)
    result = _run(path, options, rules, topics, msgs, corrupt)
    _warn_corrupt(result, corrupt)
    return result


def _require_poses(path, options, robot_topic, bodies, msgs, corrupt):
    """
    Raise BagError unless the bodies have poses to replay.

    Open loop, and closed loop without --start, need at least one decodable robot pose; any
    mode needs one pose of some body. msgs: the decoded messages; corrupt: {topic: count of
    undecodable messages}.
    """
    have = {topic for _ns, topic, _p in msgs}
    if robot_topic is not None and robot_topic not in have and (
            options.mode == 'open-loop' or options.start is None):
        why = (f'all {corrupt[robot_topic]} cannot be decoded' if corrupt.get(robot_topic)
               else 'it is in the bag but holds no message')
        need = '' if options.mode == 'open-loop' else ' (or pass --start X,Y,YAW)'
        raise BagError(f"bag {path}: robot topic '{robot_topic}' has no pose to replay "
                       f'({why}){need}')
    if not have & set(bodies):
        listing = ', '.join(bodies) if bodies else 'no PoseStamped body topic'
        raise BagError(f'bag {path} has no message on {listing}')


def _warn_corrupt(result, corrupt):
    """Add a warning per topic with undecodable messages (counted in metrics 'skipped')."""
    for topic, count in sorted(corrupt.items()):
        text = (f"{count} message(s) on '{topic}' cannot be decoded (malformed CDR) and were "
                'skipped')
        result.warnings.append(text)
        result.metrics['warnings'].append(text)


def _restamp(s, stamp):
    return BodyState(s.x, s.y, s.yaw, s.vx, s.vy, stamp)


def _tick_start(msgs, options, topics):
    """Bag time [ns] of the first control tick."""
    if options.mode == 'open-loop':
        if topics.cmd is not None:
            for ns, topic, _p in msgs:
                if topic == topics.cmd:
                    return ns     # the planner's own tick times, when it was recorded
        first = next(ns for ns, topic, _p in msgs if topic == topics.robot)
        return first
    return next(ns for ns, topic, _p in msgs if topic in topics.humans or topic == topics.robot)


@dataclass
class _Counts:
    """What the tick loop counts and keeps beside the trajectory (for metrics.json)."""

    holds: dict = field(default_factory=lambda: {
        'stale': 0, 'future': 0, 'no_pose': 0, 'no_goal': 0, 'at_goal': 0,
        'human_too_close': 0, 'no_human_source': 0, 'nonfinite_command': 0})
    gaps: int = 0                   # robot stream gaps: runs of stale or future ticks
    goal_skipped: int = 0           # goal messages not finite or in another frame
    recorded: list = field(default_factory=list)      # (log ns, (v, omega)) recorded commands
    recorded_z: list = field(default_factory=list)    # (log ns, z) recorded opinions
    reached: bool = False           # closed loop: the controller reported the goal
    t_goal: float = math.nan        # when [s since the first tick]
    was_stale: bool = False

    def count(self, reason, n=1):
        """Count n ticks' hold reason ('ok': none) and the robot stream gaps."""
        stale = reason in ('robot_stale', 'robot_future')
        if stale and not self.was_stale:
            self.gaps += 1
        self.was_stale = stale
        if reason != 'ok':
            self.holds[HOLD_KEYS.get(reason, reason)] += n


IDLE_REASONS = ('no_robot_pose', 'robot_stale')
"""Holds that last, with no human present, until the next message arrives."""
TRACE_CHUNK = 1024
"""Initial rows of the per-tick arrays; they double when full [rows]."""


class _Trace:
    """
    The per-tick arrays of a ReplayResult, one row per stored tick (N humans).

    Rows are added with `row(k)` for control tick k; the arrays start at TRACE_CHUNK rows (or
    `ticks` if fewer) and double when full, so their size follows the stored ticks.
    """

    def __init__(self, ticks, n):
        self.n, self.rows = n, 0
        self.reasons = []
        self._alloc(max(1, min(ticks, TRACE_CHUNK)))

    def _alloc(self, size):
        n = self.n
        new = {'tick': np.zeros(size, dtype=np.int64), 'robot': np.full((size, 4), np.nan),
               'humans': np.full((size, n, 3), np.nan), 'command': np.zeros((size, 3)),
               'z': np.zeros(size), 'u': np.zeros(size), 'gamma': np.zeros(size, dtype=int),
               'k_rep': np.zeros(size), 'attended': np.full(size, -1, dtype=int),
               'rho': np.full((size, n), np.nan), 'inside': np.zeros(size, dtype=bool),
               'stepped': np.zeros(size, dtype=bool), 'ovals': np.full((size, n, 3), np.nan)}
        for name, arr in new.items():
            old = getattr(self, name, None)
            if old is not None:
                arr[:self.rows] = old[:self.rows]
            setattr(self, name, arr)

    @property
    def capacity(self):
        """Rows allocated."""
        return len(self.tick)

    def row(self, k):
        """Add a row for control tick k; returns its index."""
        if self.rows == self.capacity:
            self._alloc(2 * self.capacity)
        r = self.rows
        self.rows += 1
        self.tick[r] = k
        return r

    def record(self, k, robot, tick, index, controller=None):
        """
        Keep row k: the robot (or None), the loop's Tick; index: {human topic: column}.

        With the `controller`, also the ovals it holds (core.simulation.held_oval_rows), as
        the simulation records them, so a replay draws the oval the controller held.
        """
        if robot is not None:
            self.robot[k] = robot.x, robot.y, robot.yaw, robot.speed
        command, internals = tick.command, tick.internals
        self.command[k] = command.v, command.omega, command.steering
        self.reasons.append(tick.decided_by)
        if internals is None:
            return
        self.stepped[k] = True
        self.z[k], self.u[k], self.gamma[k] = internals.z, internals.u, internals.gamma
        self.k_rep[k] = internals.k_rep
        # a human seen in two places has two hypotheses ('<topic>#k'): one column, max level
        used = [index[track_of(t)] for t in tick.names]
        self.attended[k] = used[internals.attended] if internals.attended >= 0 else -1
        for j, i in enumerate(used[:len(internals.rho)]):   # the opinion baseline has none
            level = self.rho[k, i]
            self.rho[k, i] = internals.rho[j] if not level >= internals.rho[j] else level
        self.inside[k] = any(level > 0.0 for level in internals.rho)
        if controller is not None:
            self.ovals[k] = held_oval_rows(controller, tick.names, index, self.n)

    def result(self, last, period_ns, t0, names, goal, frame_id):
        """Return the ReplayResult of the rows of the ticks before `last` (metrics empty)."""
        rows = int(np.searchsorted(self.tick[:self.rows], last))
        sl = slice(0, rows)
        tick = self.tick[sl].copy()
        t = (tick * period_ns) * 1e-9
        return ReplayResult(t, t0, self.robot[sl], self.humans[sl], names, self.command[sl],
                            self.z[sl], self.u[sl], self.gamma[sl], self.k_rep[sl],
                            self.attended[sl], self.rho[sl], self.inside[sl],
                            self.stepped[sl], goal, {}, frame_id, tick=tick, ticks_total=last,
                            ovals=self.ovals[sl], reasons=self.reasons[:rows])


class _Intake:
    """
    Hands the bag's messages up to each tick's bag time to the planner loop.

    Human poses go to the loop's human tracks, the robot's to its robot track (in closed loop
    to recorded_robot instead: the recorded robot only gives the start), the goal to the loop
    unless --goal is given; recorded commands and opinions are kept for the comparison. Times
    are seconds since the first tick: epoch seconds as floats lose ~0.2 us.
    """

    def __init__(self, msgs, loop, topics, options, rules, t0, counts, recorded_robot):
        self.msgs, self.loop, self.topics = msgs, loop, topics
        self.options, self.rules, self.t0 = options, rules, t0
        self.counts, self.recorded_robot = counts, recorded_robot
        self.index = {t: i for i, t in enumerate(topics.humans)}
        self.goal = tuple(options.goal) if options.goal is not None else None
        if self.goal is not None:
            loop.set_goal(self.goal)
        self.raw_xyz = {}           # the first 2000 raw positions per body: the up-axis hint
        self.next = 0
        self.at_tick = options.human_intake == 'tick'
        self.waiting = {}           # human topic -> [(log [s], stamp [s], frame, pos, quat)]

    def until(self, now_ns):
        """Hand over every message logged at or before now_ns [ns] (the humans' as the node)."""
        self._messages(now_ns)
        for topic, poses in self.waiting.items():
            for k in taken_at_tick(self.rules, [(p[0], p[2], p[3]) for p in poses]):
                self.loop.human_pose(topic, *poses[k])
        self.waiting = {}

    def _messages(self, now_ns):
        while self.next < len(self.msgs) and self.msgs[self.next][0] <= now_ns:
            log_ns, topic, payload = self.msgs[self.next]
            self.next += 1
            if topic == self.topics.cmd:
                self.counts.recorded.append((log_ns, payload))
            elif topic == self.topics.z:
                self.counts.recorded_z.append((log_ns, payload))
            elif topic == self.topics.goal:
                self._goal(payload)
            else:
                self._pose(log_ns, topic, payload)

    def _goal(self, payload):
        if self.options.goal is not None:
            return
        _stamp, frm, pos, _q = payload
        if all(math.isfinite(v) for v in pos) and (not self.rules.frame_id
                                                   or frm == self.rules.frame_id):
            self.goal = (float(pos[0]), float(pos[1]))
            self.loop.set_goal(self.goal)
        else:
            self.counts.goal_skipped += 1

    def _pose(self, log_ns, topic, payload):
        stamp, frm, pos, quat = payload
        raw = self.raw_xyz.setdefault(topic, [])
        if len(raw) < 2000:
            raw.append(pos)
        # the log time is the listener's clock when the pose arrived
        t_stamp, t_log = (stamp - self.t0) * 1e-9, (log_ns - self.t0) * 1e-9
        if topic in self.index:
            if self.at_tick:
                self.waiting.setdefault(topic, []).append((t_log, t_stamp, frm, pos, quat))
            else:
                self.loop.human_pose(topic, t_log, t_stamp, frm, pos, quat)
        elif self.recorded_robot is not None:
            self.recorded_robot.offer(t_stamp, pos, quat, frm, t_log)
        else:
            self.loop.robot_pose(t_log, t_stamp, frm, pos, quat)


def _tick_grid(path, msgs, options, topics):
    """Return (period [ns], first tick's bag time t0 [ns], number of ticks) of the replay."""
    period_ns = int(round(1e9 / options.rate_hz))
    t0 = _tick_start(msgs, options, topics)
    t_end = msgs[-1][0]
    if (t_end - t0) * 1e-9 > MAX_SPAN:
        raise BagError(f'bag {path} spans {(t_end - t0) * 1e-9:.0f} s of log time from the '
                       f'first control tick (more than {MAX_SPAN / 3600:g} h): mixed clocks?')
    return period_ns, t0, max(1, (t_end - t0) // period_ns + 1)


def _run(path, options, rules, topics, msgs, corrupt):
    """Drive the planner loop at every control tick of bag time; returns a ReplayResult."""
    period_ns, t0, ticks = _tick_grid(path, msgs, options, topics)
    dt_nominal = period_ns * 1e-9
    closed = options.mode == 'closed-loop'
    # the same loop as the planner node: every PoseStamped human topic is a human source
    loop = PlannerLoop(options.params, _loop_params(options, rules), rules, humans=topics.humans,
                       has_human_source=bool(topics.humans))
    recorded_robot = PoseTrack(topics.robot, rules) if closed and topics.robot else None
    counts = _Counts()
    intake = _Intake(msgs, loop, topics, options, rules, t0, counts, recorded_robot)
    trace = _Trace(ticks, len(topics.humans))
    sim_robot, v_robot = None, 0.0
    if closed and options.start is not None:
        sim_robot = BodyState(*(float(v) for v in options.start))
    last = ticks
    k = 0
    while k < ticks:
        now_ns = t0 + k * period_ns
        intake.until(now_ns)
        now = (now_ns - t0) * 1e-9
        present, states = loop.present(now)
        idle = _idle_until(loop, intake, present, closed and sim_robot is not None, now,
                           t0, period_ns, k, ticks)
        if idle is not None:
            # nothing to act on until tick `idle`: count those holds, tick the loop at the
            # one before it only (the dt of the next step is then the one of every tick)
            reason, until = idle
            counts.count(reason, until - 1 - k)
            k = until - 1
            continue
        r = trace.row(k)
        for topic, st in zip(present, states):
            trace.humans[r, intake.index[topic]] = st.x, st.y, st.yaw
        if closed:
            if sim_robot is None and recorded_robot is not None \
                    and recorded_robot.state is not None:
                s = recorded_robot.state
                sim_robot = BodyState(s.x, s.y, s.yaw, 0.0, 0.0, now)
            if sim_robot is not None:
                loop.set_robot_state(sim_robot)
        tick = loop.tick(now)
        counts.count(tick.reason)
        trace.record(r, sim_robot if closed else loop.robot.state, tick, intake.index,
                     loop.controller)
        if tick.internals is not None and tick.internals.at_goal and not counts.reached:
            counts.reached, counts.t_goal = True, now
        if closed and sim_robot is not None:
            if tick.reason == 'at_goal':
                last = k + 1
                break
            moved, _ = step_world(sim_robot, tick.command, (), (), now, dt_nominal,
                                  options.limits, v_robot)
            sim_robot = _restamp(moved, now + dt_nominal)
            v_robot = sim_robot.speed
        k += 1

    result = trace.result(last, period_ns, t0, [body_name(t) for t in topics.humans],
                          intake.goal, rules.frame_id)
    hint = _up_axis_hint(intake.raw_xyz) if rules.up_axis == 'z' else None
    if hint:
        result.warnings.append(hint)
    tracks = dict(loop.humans)
    if topics.robot:
        tracks[topics.robot] = recorded_robot if recorded_robot is not None else loop.robot
    skipped = {topic: dict(tr.skipped) for topic, tr in sorted(tracks.items())}
    for topic, count in corrupt.items():
        skipped.setdefault(topic, {r: 0 for r in REASONS})['corrupt'] = count
    result.metrics = _metrics(result, options, path, topics, skipped, counts, period_ns)
    result.metrics['opinion_difference'] = \
        _compare_opinion(counts.recorded_z, result, t0, period_ns) \
        if options.mode == 'open-loop' else None
    return result


def _idle_until(loop, intake, present, simulated, now, t0, period_ns, k, ticks):
    """
    (hold reason, tick of the next message) when tick k and all before that one are idle.

    Idle: no human present and a robot hold that only a message ends (IDLE_REASONS), with no
    simulated robot. Returns None when tick k must run (or the next tick already has news).
    """
    if present or simulated or loop.last_now is None:
        return None
    robot = loop.robot.state
    if robot is None:
        reason = 'no_robot_pose'
    elif now - robot.stamp > loop.rules.stale_timeout:
        reason = 'robot_stale'
    else:
        return None
    if not loop.has_human_source or (loop.last_tick is not None
                                     and loop.last_tick.reason not in IDLE_REASONS):
        return None
    if intake.next < len(intake.msgs):
        until = min(ticks, -(-(intake.msgs[intake.next][0] - t0) // period_ns))
    else:
        until = ticks
    return (reason, until) if until - 1 > k else None


def _row_of(result, k):
    """Row of control tick k in the result, or None when it was an unstored idle tick."""
    r = int(np.searchsorted(result.tick, k, side='right')) - 1
    return r if r >= 0 and result.tick[r] == k else None


def _compare(recorded, result, t0, period_ns):
    """Compare each recorded command with the recomputed one of the last tick <= it."""
    if not recorded:
        return None
    dv, dw = [], []
    for ns, (v, w) in recorded:
        k = (ns - t0) // period_ns
        if k < 0 or k >= result.ticks_total or not (math.isfinite(v) and math.isfinite(w)):
            continue
        r = _row_of(result, k)
        recomputed = (0.0, 0.0) if r is None else result.command[r, :2]   # idle: a hold
        dv.append(v - recomputed[0])
        dw.append(w - recomputed[1])
    dv, dw = np.abs(np.array(dv)), np.abs(np.array(dw))
    if not len(dv):
        return {'compared': 0}

    def stats(d):
        return {'max_abs': float(d.max()), 'mean_abs': float(d.mean()),
                'rms': float(np.sqrt(np.mean(d * d)))}
    return {'compared': int(len(dv)), 'v': stats(dv), 'omega': stats(dw)}


def _compare_opinion(recorded, result, t0, period_ns):
    """Compare each recorded opinion z with the recomputed one of the last stepped tick."""
    if not recorded:
        return None
    d = []
    for ns, z in recorded:
        k = (ns - t0) // period_ns
        r = _row_of(result, k) if 0 <= k < result.ticks_total else None
        if r is not None and result.stepped[r] and math.isfinite(z):
            d.append(abs(z - result.z[r]))
    if not d:
        return {'compared': 0}
    d = np.array(d)
    return {'compared': int(len(d)), 'max_abs': float(d.max()), 'mean_abs': float(d.mean()),
            'rms': float(np.sqrt(np.mean(d * d)))}


def _metrics(result, options, path, topics, skipped, counts, period_ns):
    """
    Return the metrics.json content of a replay (before the opinion comparison).

    skipped: {topic: {reason: count}} of the pose tracks; counts: the tick loop's _Counts;
    period_ns: the control period [ns]. Open loop: the goal counts as reached when the
    recorded robot came within goal_tolerance of it.
    """
    have = np.isfinite(result.robot[:, 0])
    goal = result.goal if _finite_goal(result.goal) else (math.nan, math.nan)
    reached, t_goal = counts.reached, counts.t_goal
    if np.any(have):
        rob = result.robot[have]
        start = (float(rob[0, 0]), float(rob[0, 1]))
        if options.mode == 'open-loop':
            dist = np.hypot(rob[:, 0] - goal[0], rob[:, 1] - goal[1])
            hit = np.flatnonzero(dist < options.params.controller.goal_tolerance)
            reached = bool(len(hit))
            t_goal = float(result.t[have][hit[0]]) if reached else math.nan
        with warnings.catch_warnings():   # ticks with no human present: NaN rows, by design
            warnings.simplefilter('ignore', RuntimeWarning)
            core = evaluate_run(result.t[have], rob[:, :2], rob[:, 2],
                                result.humans[have][:, :, :2], start, goal, reached, t_goal,
                                options.collision_radius)
    else:
        core = {}
    total = {r: sum(s.get(r, 0) for s in skipped.values()) for r in REASONS + ('corrupt',)}
    t0 = result.t0_ns
    return {
        'bag': path.name,
        'mode': options.mode,
        'method': options.params.controller.method,
        'goal': list(goal),
        'robot_topic': topics.robot,
        'human_topics': list(topics.humans),
        'frame_id': result.frame_id,
        'up_axis': options.rules.up_axis,
        'rate_hz': options.rate_hz,
        'ticks': int(len(result.t)),
        'idle_ticks_not_stored': int(result.ticks_total - len(result.t)),
        'controller_steps': int(result.stepped.sum()),
        'duration': float(result.t[-1]) if len(result.t) else 0.0,
        'start_bag_time_ns': int(t0),
        'metrics': core,
        'skipped': skipped,
        'skipped_total': total,
        'goal_messages_skipped': counts.goal_skipped,
        'held_ticks': dict(counts.holds),
        'reason_shares': reason_shares(result.reasons or []),
        'robot_stream_gaps': int(counts.gaps),
        'command_difference': _compare(counts.recorded, result, t0, period_ns)
        if options.mode == 'open-loop' else None,
        'warnings': list(result.warnings),
    }


# --- outputs ----------------------------------------------------------------------------------

OUTPUT_BAG = outputs.OUTPUT_BAG
METRICS = outputs.METRICS
PLOT = outputs.PLOT


def metrics_text(result):
    """metrics.json content: sorted keys, strict JSON (NaN as null), trailing newline."""
    return jsonio.dumps(result.metrics, indent=2, sort_keys=True) + '\n'


def write_bag(result, path, robot_topic=None, params=None):
    """
    Write the recomputed commands and internals as an MCAP bag at `path` (must be new).

    Topics as the planner publishes them, the held ovals as its markers (/planner/ovals,
    5 Hz); in closed loop also the simulated robot pose on `robot_topic`. Stamps: the tick
    times on bag time.
    """
    m = messages
    names = ','.join(result.human_names)
    topics = m.INTERNAL_TOPICS
    shape = OvalShape.from_params((params if params is not None else Params()).oval)
    every = m.marker_every(result.t)
    with BagRecorder(path, custom_data={'content': 'friwalk_socnav replay'}) as rec:
        for k in range(len(result.t)):
            ns = result.t0_ns + int(round(result.t[k] * 1e9))
            if robot_topic is not None and np.isfinite(result.robot[k, 0]):
                x, y, yaw, _v = result.robot[k]
                rec.write(robot_topic, m.POSE_STAMPED,
                          m.pose_stamped(ns, result.frame_id or m.MOCAP_FRAME, (x, y, 0.0),
                                         quaternion_of_yaw(yaw)), ns, m.SENSOR_QOS)
            v, w, steer = result.command[k]
            rec.write(m.CMD_TOPIC, m.TWIST_STAMPED, m.twist_stamped(ns, 'base_link', v, w), ns)
            rec.write(m.STEERING_TOPIC, m.FLOAT64, m.scalar(steer), ns)
            if result.reasons is not None:
                rec.write(topics['reason'][0], m.STRING, m.scalar(result.reasons[k], m.STRING),
                          ns)
            if not result.stepped[k]:
                continue
            present = np.isfinite(result.rho[k])
            a = int(result.attended[k])
            rec.write(topics['z'][0], m.FLOAT64, m.scalar(result.z[k]), ns)
            rec.write(topics['u'][0], m.FLOAT64, m.scalar(result.u[k]), ns)
            rec.write(topics['gamma'][0], m.INT8, m.scalar(int(result.gamma[k]), m.INT8), ns)
            rec.write(topics['attended'][0], m.STRING,
                      m.scalar(result.human_names[a] if a >= 0 else '', m.STRING), ns)
            label = ','.join(n for n, p in zip(result.human_names, present) if p) \
                if not present.all() else names
            rec.write(topics['rho'][0], m.FLOAT64_ARRAY,
                      m.float_array(result.rho[k][present], label), ns)
            rec.write(topics['k_rep'][0], m.FLOAT64, m.scalar(result.k_rep[k]), ns)
            if result.ovals is not None and k % every == 0:
                rec.write(m.OVALS_TOPIC, m.MARKER_ARRAY, m.oval_scene(
                    ns, result.frame_id or m.MOCAP_FRAME, result.humans[k], result.ovals[k],
                    a, result.human_names, shape), ns)


def plot(result, path, params=None):
    """replay.png: trajectories (the oval at the closest approach), z and u over time."""
    from .. import plots    # matplotlib: imported only when a plot is drawn
    params = params if params is not None else Params()
    have = np.isfinite(result.robot[:, 0])
    rob = result.robot[have, :2]
    hum = result.humans[have][:, :, :2]
    inside = result.inside[have]
    oval, moment = None, None
    if len(rob) and hum.size:
        moment, i = plots.representative_moment(rob, hum, inside)
        if moment is not None:
            held = result.ovals[have][moment, i] if result.ovals is not None else None
            oval = plots.oval_drawn(rob[moment], hum[moment, i], held, params,
                                    u=result.u[have][moment])
    goal = result.goal if _finite_goal(result.goal) else None
    title = f"replay ({result.metrics.get('mode')}, {result.metrics.get('method')}): " \
            f"{result.metrics.get('bag')}"
    plots.plot_trajectories(result.t[have], rob, hum, inside, result.z[have], result.u[have],
                            goal, path, title=title, oval=oval, moment=moment,
                            human_names=list(result.human_names),
                            reasons=[r for r, h in zip(result.reasons, have) if h]
                            if result.reasons is not None else None)


def output_names(bag=True, png=True):
    """Return the outputs write_outputs writes with these options (metrics.json last)."""
    return [n for n, want in ((OUTPUT_BAG, bag), (PLOT, png), (METRICS, True)) if want]


def write_outputs(result, out_dir, params=None, robot_topic=None, bag=True, png=True):
    """
    Write metrics.json, replay.png and replay_bag/ into out_dir, all or nothing.

    The rules of bagio.outputs apply: everything is first written into a hidden temporary
    directory inside out_dir, then moved into place, metrics.json last, replacing only
    outputs an earlier replay wrote there (outputs.OutputError otherwise). Returns the list
    of written paths.
    """
    closed_loop_robot = robot_topic if result.metrics.get('mode') == 'closed-loop' else None
    writers = {
        OUTPUT_BAG: lambda path: write_bag(result, path, closed_loop_robot, params),
        PLOT: lambda path: plot(result, path, params),
        METRICS: lambda path: path.write_text(metrics_text(result), encoding='utf-8'),
    }
    return outputs.publish(out_dir, [(name, writers[name])
                                     for name in output_names(bag, png)])
