"""
One planner loop for the live node, replay and tests: events in, a command and its reason out.

No rclpy, no files. A shell converts its inputs into calls:

- `robot_pose(now, stamp, frame, position, quaternion)` / `human_pose(name, now, ...)`: a
  decoded pose that arrived at `now` on the listener's clock [s]; returns None (accepted) or
  the reason it was dropped (pose_filter.REASONS: 'nan', 'quaternion', 'frame', 'duplicate',
  'backwards', 'future');
- `undecodable(name)`: a message that was not a PoseStamped (counted, dropped);
- `set_goal((x, y))`, `set_params(params)`, `add_human(name)`;
- `tick(now)` -> `Tick(command, reason, detail, internals, humans, names, dt)`.

Rules of a tick, in order (doc/safety.md, 'Safety rules'): the clock going back forgets every
pose; no human source -> 'no_human_source'; no accepted robot pose -> 'no_robot_pose'; robot
pose older than stale_timeout -> 'robot_stale' (or stamped that much ahead, 'robot_future');
no goal -> 'no_goal'; the controller steps (dt = time since the last tick, at most max_dt)
with every human hypothesis kept (memory, below); a human whose uncertainty disc reaches into
the stop zone (closer than stop_distance + its memory radius ahead, or at the robot's
position) -> 'human_too_close'; at the goal -> 'at_goal'; a non-finite command ->
'nonfinite_command'. Each of these gives a zero command (v = omega = 0, the steering angle
held); otherwise 'ok' with the command clipped to the physical caps.

Memory (issue 28: a person the walker stops seeing is a person it still stops for): each human
track keeps hypotheses (pose_filter.HumanTrack). A hypothesis seen `age` seconds ago may be
anywhere within `memory_radius` = human_memory_speed * age of where it was seen. Older than
stale_timeout it is *remembered*: the controller gets it as a standing body (velocity 0) at its
last position; the stop rule adds the radius to stop_distance for it (the half-disc ahead of
the robot, grown by the radius, `stop_zone_gap`). A hypothesis older than human_timeout is
dropped only when its disc is clear of the stop zone; a near one stays (and holds the walker)
until the body is seen again. The controller's clearance guard has no per-human radius: the
remembered body is a standing point obstacle there, the disc acts through the stop rule.
"""
import math
from typing import Any, NamedTuple, Optional, Sequence

from .params import NodeParams, PHYSICAL_CAPS
from ..core.controller import make_controller
from ..core.params import Params
from ..core.reasons import because
from ..core.types import BodyState, Command, Internals
from ..pose_filter import (age_problem, explain, HumanTrack, memory_radius,
                           PoseRules, PoseTrack, REASONS)

HOLD_REASONS = ('no_human_source', 'no_robot_pose', 'robot_stale', 'robot_future', 'no_goal',
                'human_too_close', 'at_goal', 'nonfinite_command')
"""Reasons of a zero command; 'ok' is the only other reason of a Tick."""

CLOCK_MISMATCH = 60.0
"""Stamps this far [s] from the listener's clock hint at mixed clocks (use_sim_time)."""


class Tick(NamedTuple):
    """
    What one tick decided.

    command: the Command to send; reason: 'ok' or one of HOLD_REASONS; detail: one line for
    logs and diagnostics; internals: the controller's Internals when it stepped, else None;
    humans, names: the human states it used and their names (a human seen in two places
    has two: '<name>' and '<name>#k'); dt: the step [s]; radii: per human, its memory radius
    [m] (how far it may be from where it was seen).
    """

    command: Command
    reason: str
    detail: str = ''
    internals: Optional[Internals] = None
    humans: tuple = ()
    names: tuple = ()
    dt: float = 0.0
    radii: tuple = ()

    @property
    def stepped(self) -> bool:
        """Say whether the controller ran this tick."""
        return self.internals is not None

    @property
    def decided_by(self) -> str:
        """
        Return the stage that decided the command, as published and recorded.

        'loop:<reason>' when the loop held it (a stale pose, a person in the stop zone, the
        goal reached, ...), else the controller's stage (Internals.reason: 'field',
        'side:...', 'filter:...').
        """
        if self.reason != 'ok' or self.internals is None:
            return f'loop:{self.reason}'
        return self.internals.reason

    def why(self, params=None) -> str:
        """
        One line: why the stage `decided_by` decided the command (core/reasons.py).

        A hold gives its detail ("human 'a' is 0.40 m ahead ...: stopped"); a command sent
        what its stage acted on ("passes 'a' keeping them on its right: set by the
        opinion"). params: the core Params whose safety_clearance and safety_horizon the text
        quotes (default Params()).
        """
        if self.reason != 'ok' or self.internals is None:
            return self.detail
        c = (params if params is not None else Params()).controller
        i = self.internals
        return because(i.reason, i.cause, self.names, c.safety_clearance, c.safety_horizon)


def rules_of(node: NodeParams, **changes) -> PoseRules:
    """Return the PoseRules of NodeParams `node` (frame, timeouts, future tolerance), changed."""
    values: dict[str, Any] = {
        'frame_id': node.frame_id, 'stale_timeout': node.stale_timeout,
        'human_timeout': node.human_timeout, 'future_tolerance': node.future_tolerance,
        'human_max_speed': node.human_max_speed, 'human_memory_speed': node.human_memory_speed}
    values.update(changes)
    return PoseRules(**values)


def clock_hint(offset: float) -> str:
    """Text for a stamp `offset` [s] from the clock: names use_sim_time when it is far."""
    if abs(offset) < CLOCK_MISMATCH:
        return ''
    return (f' (pose stamps are {offset:.0f} s from the node clock: is use_sim_time right? '
            "true when the poses come with a simulator's /clock, false for a live mocap)")


def clip_to_caps(command: Command) -> Command:
    """Return the command with v, omega and steering within PHYSICAL_CAPS."""
    v_cap, w_cap, s_cap = (PHYSICAL_CAPS[k] for k in ('v_max', 'omega_max', 'steering_max'))
    return Command(max(-v_cap, min(v_cap, command.v)),
                   max(-w_cap, min(w_cap, command.omega)),
                   max(-s_cap, min(s_cap, command.steering)))


def stop_zone_gap(robot: BodyState, x: float, y: float, distance: float) -> float:
    """
    Distance [m] from the point (x, y) to the stop zone: the half-disc of radius `distance`.

    The half-disc ahead of the robot (robot-frame forward >= 0) within `distance` [m]; 0 inside.
    """
    c, s = math.cos(robot.yaw), math.sin(robot.yaw)
    dx, dy = x - robot.x, y - robot.y
    forward = dx * c + dy * s
    if forward >= 0.0:
        return max(0.0, math.hypot(dx, dy) - distance)
    return math.hypot(forward, max(0.0, abs(dy * c - dx * s) - distance))


def human_in_stop_zone(robot: BodyState, humans: Sequence[BodyState], distance: float,
                       radii: Optional[Sequence[float]] = None) -> int:
    """
    Index of the closest human whose disc reaches into the stop zone, or -1.

    A human without radius (radii None or 0) reaches it closer than `distance` [m] ahead of
    the robot (or at its position); one with radius r [m] when its disc of radius r does:
    closer than distance + r ahead, or within r of the zone when behind.
    """
    c, s = math.cos(robot.yaw), math.sin(robot.yaw)
    best, best_d = -1, math.inf
    for i, h in enumerate(humans):
        r = radii[i] if radii else 0.0
        dx, dy = h.x - robot.x, h.y - robot.y
        d = math.hypot(dx, dy)
        if dx * c + dy * s >= 0.0:
            inside = d < distance + r
        else:
            inside = r > 0.0 and stop_zone_gap(robot, h.x, h.y, distance) < r
        if inside and d < best_d:
            best, best_d = i, d
    return best


class PlannerLoop:
    """The planner's state and rules: tracks, goal, controller; see the module docstring."""

    def __init__(self, params, node=NodeParams(), rules=None, humans=(),
                 has_human_source=None, controller=None):
        """
        Build the loop.

        params: core Params (the controller); node: NodeParams (timeouts, stop distance,
        max_dt, rate); rules: PoseRules (default from `node`); humans: names tracked from the
        start; has_human_source: whether humans can be tracked at all (default:
        node.has_human_source, or True when `humans` are given); controller: an object with
        the controller interface to run instead of make_controller(params) (a peer planner in
        the simulation).
        """
        self.node = node
        self.rules = rules if rules is not None else rules_of(node)
        self.controller = make_controller(params) if controller is None else controller
        self.params = params
        self.robot = PoseTrack('robot', self.rules)
        self.humans = {}
        self.undecodable_counts = {}
        for name in humans:
            self.add_human(name)
        self.has_human_source = (node.has_human_source or bool(humans)) \
            if has_human_source is None else has_human_source
        self.goal = None
        self.last_now = None
        self.last_tick = None
        self.clock_resets = 0

    # --- events -----------------------------------------------------------------------------
    def add_human(self, name: str) -> HumanTrack:
        """Track a human `name` (idempotent); returns its HumanTrack."""
        track = self.humans.get(name)
        if track is None:
            track = self.humans[name] = HumanTrack(name, self.rules)
        return track

    def robot_pose(self, now: float, stamp: float, frame: str, position: Sequence[float],
                   quaternion: Sequence[float]) -> Optional[str]:
        """Offer a robot pose that arrived at `now` [s]; returns None or the skip reason."""
        self._clock(now)
        return self.robot.offer(stamp, position, quaternion, frame, now)

    def human_pose(self, name: str, now: float, stamp: float, frame: str,
                   position: Sequence[float], quaternion: Sequence[float]) -> Optional[str]:
        """
        Offer a pose of human `name`; returns None (taken) or the skip reason.

        A taken pose may have been repaired (its track's `last_repairs`, counted in
        `repaired()`): a human is still a person when its stamp or orientation is wrong.
        """
        self._clock(now)
        track = self.humans.get(name) or self.add_human(name)
        return track.offer(stamp, position, quaternion, frame, now)

    def set_robot_state(self, state: BodyState) -> None:
        """Take a simulated robot state as the latest robot pose (closed-loop replay)."""
        self.robot.set_state(state)

    def undecodable(self, name):
        """Count a message of body `name` that could not be decoded (it is dropped)."""
        self.undecodable_counts[name] = self.undecodable_counts.get(name, 0) + 1

    def set_goal(self, goal: tuple[float, float]) -> bool:
        """Set the goal (x, y) [m]; a new goal resets the controller. Returns True if new."""
        goal = (float(goal[0]), float(goal[1]))
        if not all(math.isfinite(v) for v in goal):
            raise ValueError(f'goal {goal} is not finite')
        if goal == self.goal:
            return False
        self.goal = goal
        self.controller.reset()
        return True

    def clear_goal(self) -> bool:
        """Forget the goal (ticks then hold 'no_goal'); returns True if there was one."""
        had = self.goal is not None
        self.goal = None
        self.controller.reset()
        return had

    def set_params(self, params):
        """Take new core Params: the controller restarts (z, u afresh)."""
        self.params = params
        self.controller = make_controller(params)

    def set_node_params(self, node):
        """Take new NodeParams (timeouts, stop distance, max_dt); the tracks keep their poses."""
        self.node = node
        self.rules = rules_of(node, up_axis=self.rules.up_axis, frame_id=self.rules.frame_id)
        for track in [self.robot] + list(self.humans.values()):
            track.rules = self.rules

    def skipped(self):
        """{body: {reason: count}} of every dropped pose (undecodable ones as 'undecodable')."""
        out = {'robot': dict(self.robot.skipped)}
        out.update({n: dict(t.skipped) for n, t in self.humans.items()})
        for name, n in self.undecodable_counts.items():
            out.setdefault(name, {r: 0 for r in REASONS})['undecodable'] = n
        return out

    def repaired(self):
        """Return {human: {kind: count}} of the human poses taken with a repair (HUMAN_REPAIRS)."""
        return {n: dict(t.repaired) for n, t in self.humans.items()}

    def _clock(self, now):
        """Forget every pose and the controller's state when the clock went back."""
        if self.last_now is not None and now < self.last_now:
            for track in [self.robot] + list(self.humans.values()):
                track.reset()
            self.controller.reset()
            self.last_now = None
            self.last_tick = None
            self.clock_resets += 1

    # --- the tick ---------------------------------------------------------------------------
    def obstacles(self, now: float) -> tuple[list[str], list[BodyState], list[float]]:
        """
        (ids, states, radii) of every human hypothesis kept at `now` [s].

        First drops the hypotheses older than human_timeout whose memory disc is clear of the
        stop zone of the latest robot pose (none while there is no robot pose). States of
        hypotheses older than stale_timeout stand (velocity 0); radii [m]: memory_radius.
        """
        rules, robot = self.rules, self.robot.state
        distance = self.node.stop_distance
        ids, states, radii = [], [], []
        for track in self.humans.values():
            for h in list(track.hypotheses):
                age = now - h.t
                r = memory_radius(rules, age)
                if age > rules.human_timeout and robot is not None \
                        and stop_zone_gap(robot, h.x, h.y, distance) >= r:
                    track.forget(h)
                    continue
                ids.append(h.id)
                states.append(h.state(now, rules.stale_timeout))
                radii.append(r)
        return ids, states, radii

    def present(self, now: float) -> tuple[list[str], list[BodyState]]:
        """(names, states) of the humans kept at `now`: per track its freshest hypothesis."""
        self.obstacles(now)
        names, states = [], []
        fresh = self.rules.stale_timeout
        for name, track in self.humans.items():
            if track.hypotheses:
                names.append(name)
                states.append(max(track.hypotheses, key=lambda h: h.t).state(now, fresh))
        return names, states

    def tick(self, now: float, opinions: Optional[dict[str, float]] = None) -> Tick:
        """
        One control step at `now` [s] on the listener's clock; returns a Tick.

        opinions: {human name: z} of agents sharing their opinion (two-agent mode), or None.
        A tick at the same `now` as the last one returns that Tick again (time did not pass).
        """
        self._clock(now)
        if self.last_now is not None and now == self.last_now and self.last_tick is not None:
            return self.last_tick
        if self.last_now is None:
            dt = 1.0 / self.node.rate_hz
        else:
            dt = now - self.last_now
        dt = min(max(dt, 1e-4), self.node.max_dt)
        self.last_now = now
        self.last_tick = tick = self._decide(now, dt, opinions)
        return tick

    def _hold(self, reason, detail, dt, internals=None, names=(), humans=(), radii=()):
        steering = max(-PHYSICAL_CAPS['steering_max'],
                       min(PHYSICAL_CAPS['steering_max'], self.controller.steering))
        return Tick(Command(0.0, 0.0, steering), reason, detail, internals, tuple(humans),
                    tuple(names), dt, tuple(radii))

    def _decide(self, now, dt, opinions):
        if not self.has_human_source:
            return self._hold('no_human_source', 'no human source: no human_bodies, no '
                              'human_topics and discover_humans false; refusing to drive',
                              dt)
        robot = self.robot.state
        if robot is None:
            return self._hold('no_robot_pose', 'no valid robot pose yet', dt)
        age = now - robot.stamp
        timeout = self.rules.stale_timeout
        problem = age_problem(now, robot.stamp, timeout)
        if problem == 'stale':
            return self._hold('robot_stale', f'robot pose is stale ({age:.3f} s > '
                              f'stale_timeout {timeout:g} s){clock_hint(-age)}', dt)
        if problem == 'future':
            return self._hold('robot_future', f'robot pose is stamped {-age:.3f} s in the '
                              f'future{clock_hint(-age)}', dt)
        if self.goal is None:
            return self._hold('no_goal', 'no goal: set goal_x/goal_y or publish goal_pose', dt)
        names, humans, radii = self.obstacles(now)
        z_of = None
        if opinions:
            z_of = [opinions.get(n) for n in names]
            if all(z is None for z in z_of):
                z_of = None
        command, internals = self.controller.step(robot, humans, self.goal, dt, ids=names,
                                                  opinions=z_of)
        close = human_in_stop_zone(robot, humans, self.node.stop_distance, radii)
        if close >= 0:
            h, r = humans[close], radii[close]
            seen = (f'; last seen {now - h.stamp:.2f} s ago, may be {r:.2f} m from there'
                    if now - h.stamp > self.rules.stale_timeout else '')
            return self._hold('human_too_close', f"human '{names[close]}' is "
                              f'{math.hypot(h.x - robot.x, h.y - robot.y):.2f} m ahead '
                              f'(stop_distance {self.node.stop_distance:g} m{seen}): stopped',
                              dt, internals, names, humans, radii)
        if internals.at_goal:
            return self._hold('at_goal', 'at goal: stopped', dt, internals, names, humans,
                              radii)
        if not all(math.isfinite(v) for v in command):
            return self._hold('nonfinite_command', f'the controller gave a non-finite command '
                              f'{tuple(command)}', dt, internals, names, humans, radii)
        return Tick(clip_to_caps(command), 'ok', 'driving', internals, tuple(humans),
                    tuple(names), dt, tuple(radii))


def explain_skip(reason, stamp, now, quaternion, frame_id, expected_frame, last_stamp):
    """One line saying why a pose was dropped (pose_filter.explain, clock hints added)."""
    if reason == 'future':
        return (f'stamp {stamp:.3f} s is {stamp - now:.3f} s after the clock (more than '
                f'future_tolerance){clock_hint(stamp - now)}')
    text = explain(reason, stamp, quaternion, frame_id, expected_frame, last_stamp)
    if reason in ('backwards', 'duplicate'):
        text += clock_hint(stamp - now)
    return text
