"""
Validation of incoming mocap poses: the one set of rules for the live planner and replay.

ROS-free on purpose: the planner node (friwalk_socnav.ros) turns a PoseStamped message into
plain numbers and asks these functions; `replay` does the same with poses read from a bag, so
a pose the robot would have ignored live is ignored offline too, for the same reason.

Conventions: positions in metres, stamps in seconds, quaternions (x, y, z, w), the world frame
is the mocap frame with z up (ENU, REP-103). ``stamp`` is the measurement time written by the
tracker (header.stamp); ``now`` is the listener's clock (the node clock live, the bag's log
time offline). As in the planner node, ages are ``now - stamp``.

Rules (in this order), each with the reason code counted when a pose is skipped:

- ``nan``: a position or quaternion component (or the stamp) is not finite, or a position
  component is beyond MAX_COORDINATE (no tracked volume is 1000 km wide: a corrupt value);
- ``quaternion``: ``| |q| - 1 | > quaternion_tolerance`` (1e-3 by default; a zero
  quaternion included);
- ``frame``: the frame id is not the expected one (an empty expected frame accepts any);
- ``duplicate``: the stamp equals the last accepted stamp (trackers repeat stamps);
- ``backwards``: the stamp is older than the last accepted stamp (out of order);
- ``future``: the stamp is more than ``future_tolerance`` after the listener's clock ``now``
  (checked when ``now`` is given): such a pose is never accepted, so it cannot make the real
  poses that follow look ``backwards``. With ``now`` given, a pose older than the last
  accepted one is not ``backwards`` while that last stamp is itself ahead of the clock (an
  outlier within the tolerance); and a second pose in a row that is older than the last
  accepted one but newer than the first refused one replaces it too (two consistent poses
  outvote one): one outlier costs at most one real pose, never the stream.

Staleness (`age_problem`, applied by friwalk_socnav.loop's PlannerLoop at each tick): the
robot pose is ``stale`` once ``now - stamp > stale_timeout``
(0.2 s by default), or ``future`` when stamped more than that ahead; the planner then commands
a stop.

Humans (`HumanTrack`) fail safe instead: a person the walker stops seeing is a person it still
stops for. A human pose needs only a finite position (within MAX_COORDINATE) in the expected
frame; everything else is repaired and counted in `HumanTrack.repaired` (HUMAN_REPAIRS):

- ``orientation``: the quaternion is not finite or not unit: the heading of the last good
  pose is kept (the planner uses the human's position and velocity, not its orientation);
- ``stale_stamp``: the stamp is not finite or older than human_timeout at arrival (a tracker
  whose clock runs behind, a bag stamped days before its log time);
- ``future_stamp``: the stamp is more than future_tolerance after the listener's clock;
- ``frozen_stamp``: the stamp is not after the newest stamp of the track (repeated, frozen,
  out of order) while that stamp is not itself ahead of the clock;

each of these takes the receipt time ``now`` as the time of the observation. Without a clock
(``now`` None) the stamp rules of the robot apply.

Plausibility and memory: a track holds one or more hypotheses (`Hypothesis`), each a place
where the body was seen. A pose at time t supersedes every hypothesis it could have walked
from, ``|p - h| <= human_max_speed * (t - h.t) + JUMP_SLACK``; the nearest of them is
updated, the others are merged into it. A pose no hypothesis explains (a marker swap, a ghost
from a second publisher, a jump faster than human_max_speed) starts a new hypothesis, and the
old ones stay: every place the body may be is kept as an obstacle. A hypothesis not seen for a
while is *remembered*: the planner loop gives it to the controller as a standing body at its
last position, inside a disc of radius ``human_memory_speed * age`` (`memory_radius`), and
drops it only when it is older than human_timeout and that disc is clear of the walker's stop
zone (friwalk_socnav.loop.planner_loop).
"""
from dataclasses import dataclass
import math

from .core.types import BodyState
from .core.velocity import (  # noqa: F401  (VelocityEstimator: part of this module's API)
    VELOCITY_MAX_GAP, VELOCITY_TAU, VelocityEstimator)

REASONS = ('nan', 'quaternion', 'frame', 'duplicate', 'backwards', 'future')
HUMAN_REPAIRS = ('orientation', 'stale_stamp', 'future_stamp', 'frozen_stamp')
"""What a human pose may have repaired (it is still taken, at the receipt time if a stamp)."""
JUMP_SLACK = 0.05        # [m] tracking noise allowed on top of human_max_speed * dt
MAX_HYPOTHESES = 8
"""Most hypotheses of one human track; beyond, the one seen longest ago is forgotten."""
MAX_COORDINATE = 1e6     # [m]; a position beyond this is corrupt, not a place
UP_AXES = ('z', 'y')
QUATERNION_TOLERANCE = 1e-3
"""Largest accepted | |q| - 1 | of an orientation quaternion."""


@dataclass(frozen=True)
class PoseRules:
    """Thresholds of the pose checks (SI units); defaults are the planner node's."""

    frame_id: str = 'world'             # expected frame id ('' = any)
    quaternion_tolerance: float = QUATERNION_TOLERANCE   # allowed | |q| - 1 | [-]
    stale_timeout: float = 0.2          # robot pose older than this -> stop [s]
    human_timeout: float = 1.0          # human pose older than this -> dropped [s]
    velocity_tau: float = VELOCITY_TAU          # low-pass time constant of the velocity [s]
    velocity_max_gap: float = VELOCITY_MAX_GAP  # longest gap the velocity estimate bridges [s]
    up_axis: str = 'z'                  # 'y': the stream is Y-up (Motive's default), remapped
    future_tolerance: float = 0.5       # stamp - now above this -> 'future' [s]
    human_max_speed: float = 3.0        # a human faster than this between poses: 2 bodies [m/s]
    human_memory_speed: float = 1.5     # growth of a remembered human's uncertainty disc [m/s]

    def __post_init__(self):
        for name in ('quaternion_tolerance', 'stale_timeout', 'human_timeout',
                     'velocity_tau', 'velocity_max_gap', 'human_max_speed',
                     'human_memory_speed'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value < 0 \
                    or (value == 0 and name != 'velocity_tau'):
                raise ValueError(f"pose rule '{name}' = {value!r}: must be a number > 0")
        ft = self.future_tolerance
        if isinstance(ft, bool) or not isinstance(ft, (int, float)) or math.isnan(ft) \
                or ft < 0:
            raise ValueError(f"pose rule 'future_tolerance' = {ft!r}: must be a number >= 0")
        if self.up_axis not in UP_AXES:
            raise ValueError(f"pose rule 'up_axis' = {self.up_axis!r}: must be one of "
                             f'{list(UP_AXES)}')


_S = math.sqrt(0.5)


def y_up_to_z_up(position, quaternion):
    """
    Map a Y-up pose to the Z-up world by a rotation of +90 deg about x.

    This is what the ROS OptiTrack drivers apply: position (x, y, z) -> (x, -z, y);
    orientation q -> q_x(+90 deg) * q.

    position (x, y, z) [m], quaternion (x, y, z, w); returns both, mapped.
    """
    x, y, z = position
    qx, qy, qz, qw = quaternion
    # Hamilton product p * q with p = (x, y, z, w) = (s, 0, 0, s), s = sqrt(1/2)
    return (x, -z, y), (_S * (qw + qx), _S * (qy - qz), _S * (qz + qy), _S * (qw - qx))


def z_up_to_y_up(position, quaternion):
    """Inverse of `y_up_to_z_up` (makes Y-up test streams): (x, y, z) -> (x, z, -y)."""
    x, y, z = position
    qx, qy, qz, qw = quaternion
    return (x, z, -y), (_S * (qx - qw), _S * (qy + qz), _S * (qz - qy), _S * (qw + qx))


def yaw_of(quaternion):
    """Heading [rad] of the body's x axis projected on the ground plane (z-up world)."""
    qx, qy, qz, qw = quaternion
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def quaternion_of_yaw(yaw):
    """Return the unit quaternion (x, y, z, w) of a rotation by yaw [rad] about z."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


def check_pose(stamp, position, quaternion, frame_id, expected_frame, last_stamp,
               quaternion_tolerance=QUATERNION_TOLERANCE):
    """
    Reason code (one of REASONS) to skip this pose, or None to accept it.

    stamp [s] (header.stamp), position (x, y, z) [m], quaternion (x, y, z, w), frame_id of the
    message, expected_frame ('' or None: any), last_stamp: stamp of the last accepted pose of
    the same body [s] or None.
    """
    x, y, z = position
    qx, qy, qz, qw = quaternion
    # written out (no generator): replay checks ~20k poses a minute of a 3-body bag
    finite = math.isfinite
    if not (finite(x) and finite(y) and finite(z) and finite(qx) and finite(qy)
            and finite(qz) and finite(qw) and finite(stamp)):
        return 'nan'
    if abs(x) > MAX_COORDINATE or abs(y) > MAX_COORDINATE or abs(z) > MAX_COORDINATE:
        return 'nan'
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > quaternion_tolerance:
        return 'quaternion'
    if expected_frame and frame_id != expected_frame:
        return 'frame'
    if last_stamp is not None:
        if stamp == last_stamp:
            return 'duplicate'
        if stamp < last_stamp:
            return 'backwards'
    return None


def explain(reason, stamp, quaternion, frame_id, expected_frame, last_stamp):
    """One-line text of a check_pose reason code, for logs and error messages."""
    if reason == 'nan':
        return 'position or orientation is NaN or infinite (or a position beyond 1000 km)'
    if reason == 'quaternion':
        norm = math.sqrt(sum(q * q for q in quaternion))
        return f'orientation quaternion is not unit (norm {norm:.4g})'
    if reason == 'frame':
        return f"frame '{frame_id}' is not '{expected_frame}'"
    if reason == 'future':
        return f'stamp {stamp:.3f} s is in the future of the clock'
    return f'stamp {stamp:.3f} s is not after the previous one ({last_stamp:.3f} s)'


def age_problem(now, stamp, timeout):
    """'stale' (older than timeout [s]), 'future' (stamped more than timeout ahead) or None."""
    age = now - stamp
    if age > timeout:
        return 'stale'
    if age < -timeout:
        return 'future'
    return None


class PoseTrack:
    """
    The accepted pose stream of one body: latest state, velocity, skip counts.

    `offer(...)` applies the rules and, on acceptance, updates `state`: a BodyState in the
    z-up world with the velocity from VelocityEstimator on the header stamps and stamp = the
    header stamp [s]. Skips are counted per reason code in `skipped`.
    """

    def __init__(self, name, rules=PoseRules()):
        """Track body `name` under `rules`."""
        self.name = name
        self.rules = rules
        self.skipped = {r: 0 for r in REASONS}
        self.accepted = 0
        self.last_stamp = None
        self.velocity = VelocityEstimator(rules.velocity_tau, rules.velocity_max_gap)
        self._last = None       # (x, y, quaternion, vx, vy, stamp) of the last accepted pose
        self._state = None
        self._behind = None     # stamp of the last pose refused as 'backwards' (if the last)

    @property
    def rejected(self):
        """Return how many poses the rules dropped, all reasons together."""
        return sum(self.skipped.values())

    def set_state(self, state):
        """
        Take a BodyState as the latest pose, unchecked (a simulated body's own state).

        Its velocity is estimated from the positions like a tracked body's (the planner never
        sees a true velocity), so closed-loop replay hands the controller what simulate does.
        """
        vx, vy = self.velocity.update(state.x, state.y, state.stamp)
        state = state._replace(vx=vx, vy=vy)
        self._last = (state.x, state.y, quaternion_of_yaw(state.yaw), vx, vy, state.stamp)
        self._state = state
        self.last_stamp = state.stamp
        self.accepted += 1

    def reset(self):
        """Forget the accepted poses (the clock went back); the skip counts stay."""
        self.last_stamp = self._behind = None
        self.velocity.reset()
        self._last = self._state = None

    @property
    def state(self):
        """
        Return the state of the last accepted pose (a BodyState), or None.

        Built when asked: poses outnumber control ticks, most are superseded unread.
        """
        if self._state is None and self._last is not None:
            x, y, q, vx, vy, stamp = self._last
            self._state = BodyState(x, y, yaw_of(q), vx, vy, stamp)
        return self._state

    def offer(self, stamp, position, quaternion, frame_id, now=None):
        """
        Apply the rules to one pose; returns the skip reason code or None (accepted).

        now: the listener's clock when the pose arrived [s], or None to skip the 'future'
        rule.
        """
        if self.rules.up_axis == 'y':
            position, quaternion = y_up_to_z_up(position, quaternion)
        reason = check_pose(stamp, position, quaternion, frame_id, self.rules.frame_id,
                            self.last_stamp, self.rules.quaternion_tolerance)
        if reason is None and now is not None and stamp - now > self.rules.future_tolerance:
            reason = 'future'
        elif reason == 'backwards':
            behind, self._behind = self._behind, stamp
            if (now is not None and self.last_stamp > now) or \
                    (behind is not None and behind < stamp):
                # the last accepted pose is ahead of the clock, or two poses in a row agree
                # with each other and not with it: it was the outlier, they replace it
                self.velocity.reset()
                reason = None
        if reason is not None:
            self.skipped[reason] += 1
            return reason
        self._behind = None
        x, y = float(position[0]), float(position[1])
        vx, vy = self.velocity.update(x, y, stamp)
        self._last = (x, y, quaternion, vx, vy, stamp)
        self._state = None
        self.last_stamp = stamp
        self.accepted += 1
        return None


def track_of(hypothesis_id):
    """Name of the track of a hypothesis id: '<name>#k' -> '<name>' (a name is its own)."""
    head, sep, tail = hypothesis_id.rpartition('#')
    return head if sep and tail.isdigit() else hypothesis_id


def supersedes(rules, newer, t_newer, older, t_older):
    """
    Whether pose `newer` (x, y [m] at t_newer [s]) explains the older one, which adds nothing.

    The hypotheses' rule: the body could have walked from `older` to `newer`,
    ``|p_new - p_old| <= human_max_speed (t_new - t_old) + JUMP_SLACK``, both positions finite.
    Used by the planner's tick intake to offer only the poses of a tick that could be another
    place (a ghost, a marker swap): the same body's earlier poses of that tick are superseded.
    """
    dx, dy = newer[0] - older[0], newer[1] - older[1]
    d = math.hypot(dx, dy)
    return math.isfinite(d) and d <= rules.human_max_speed * max(0.0, t_newer - t_older) \
        + JUMP_SLACK


def taken_at_tick(rules, poses):
    """
    Return the indices of one body's poses taken together at a tick that are offered.

    poses: [(t [s], frame_id, position)] oldest first (human_intake 'tick': the poses that
    waited since the last tick). The newest is always offered; an earlier one only when the
    newest does not explain it (`supersedes`, or another frame): another place the body may
    be. The planner node and replay both take human poses this way in 'tick' mode.
    """
    if not poses:
        return []
    t_new, frame_new, p_new = poses[-1]
    keep = [k for k, (t, frame, p) in enumerate(poses[:-1])
            if frame != frame_new or not supersedes(rules, p_new, t_new, p, t)]
    return keep + [len(poses) - 1]


def memory_radius(rules, age):
    """Radius [m] of the disc a human seen `age` [s] ago may be in: human_memory_speed * age."""
    return rules.human_memory_speed * max(0.0, age)


class Hypothesis:
    """
    One place a human body was seen: position [m], heading [rad], time of the observation [s].

    `id` names it for the controller (the track's name for the first, '<name>#k' for others);
    `velocity` is its own VelocityEstimator.
    """

    __slots__ = ('id', 'x', 'y', 'yaw', 't', 'velocity')

    def __init__(self, id_, x, y, yaw, t, velocity):
        """Take the fields (see the class docstring)."""
        self.id, self.x, self.y, self.yaw, self.t = id_, x, y, yaw, t
        self.velocity = velocity

    def state(self, now=None, fresh=math.inf):
        """
        Return the BodyState of the hypothesis, stamped with its observation time.

        With `now` [s] given and the observation older than `fresh` [s], the body is
        remembered: it stands (velocity 0), its uncertainty is the planner's memory radius.
        """
        v = self.velocity
        if now is not None and now - self.t > fresh:
            return BodyState(self.x, self.y, self.yaw, 0.0, 0.0, self.t)
        return BodyState(self.x, self.y, self.yaw, v.vx, v.vy, self.t)


class HumanTrack(PoseTrack):
    """
    The pose stream of one human: hypotheses that are remembered, repairs that are counted.

    A PoseTrack whose `offer` takes every pose with a finite position in the expected frame
    (module docstring: HUMAN_REPAIRS, hypotheses). `repaired` counts the repairs per kind;
    `last_repairs` holds the kinds of the last offered pose (for the caller's log line).
    `state` is the freshest hypothesis; `hypotheses` all of them (the planner's obstacles).
    """

    def __init__(self, name, rules=PoseRules()):
        """Track human `name` under `rules`."""
        super().__init__(name, rules)
        self.repaired = {r: 0 for r in HUMAN_REPAIRS}
        self.last_repairs = ()
        self.hypotheses = []
        self.newest_stamp = None    # newest finite header stamp taken [s]
        self._serial = 1
        self._yaw = 0.0

    def reset(self):
        """Forget the hypotheses (the clock went back); the counts stay."""
        super().reset()
        self.hypotheses = []
        self.newest_stamp = None

    @property
    def state(self):
        """Return the freshest hypothesis as a BodyState (tracked velocity), or None."""
        if not self.hypotheses:
            return None
        return max(self.hypotheses, key=lambda h: h.t).state()

    def set_state(self, state):
        """Take a BodyState as an observation of this body at its stamp, unchecked."""
        self._observe(state.x, state.y, state.yaw, state.stamp)
        self.accepted += 1

    def forget(self, hypothesis):
        """Drop one hypothesis (the planner found it out of reach)."""
        self.hypotheses.remove(hypothesis)
        if not self.hypotheses:
            self.last_stamp = None

    def offer(self, stamp, position, quaternion, frame_id, now=None):
        """
        Take one human pose; returns the skip reason code or None (taken, maybe repaired).

        Skipped only for a non-finite or absurd position ('nan') or another frame ('frame');
        without `now`, also as the robot's stamps are ('nan', 'duplicate', 'backwards').
        """
        self.last_repairs = ()
        if self.rules.up_axis == 'y':
            position, quaternion = y_up_to_z_up(position, quaternion)
        x, y, z = float(position[0]), float(position[1]), float(position[2])
        finite = math.isfinite
        # |c| <= MAX_COORDINATE is False for NaN and infinities too
        if not (abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE
                and abs(z) <= MAX_COORDINATE):
            return self._skip('nan')
        if self.rules.frame_id and frame_id != self.rules.frame_id:
            return self._skip('frame')
        repairs = []
        qx, qy, qz, qw = quaternion
        norm2 = qx * qx + qy * qy + qz * qz + qw * qw     # NaN or inf if any part is
        if finite(norm2) and abs(math.sqrt(norm2) - 1.0) <= self.rules.quaternion_tolerance:
            self._yaw = yaw_of(quaternion)
        else:
            repairs.append('orientation')
        newest = self.newest_stamp
        if now is None:
            if not finite(stamp):
                return self._skip('nan')
            if newest is not None and stamp <= newest:
                return self._skip('duplicate' if stamp == newest else 'backwards')
            t = stamp
        else:
            t = now
            if not finite(stamp) or now - stamp > self.rules.human_timeout:
                repairs.append('stale_stamp')
            elif stamp - now > self.rules.future_tolerance:
                repairs.append('future_stamp')
            elif newest is not None and stamp <= newest and newest <= now:
                repairs.append('frozen_stamp')
            else:
                t = stamp
        if finite(stamp) and (newest is None or stamp > newest or t == stamp):
            self.newest_stamp = stamp
        for r in repairs:
            self.repaired[r] += 1
        self.last_repairs = tuple(repairs)
        self._observe(x, y, self._yaw, t)
        self.accepted += 1
        return None

    def _skip(self, reason):
        self.skipped[reason] += 1
        return reason

    def _observe(self, x, y, yaw, t):
        """Add an observation at (x, y) [m], time t [s]: update, merge or add hypotheses."""
        reach, slack = self.rules.human_max_speed, JUMP_SLACK
        explained, best, best_d = [], None, math.inf
        for h in self.hypotheses:
            d = math.hypot(x - h.x, y - h.y)
            if d <= reach * max(0.0, t - h.t) + slack:
                explained.append(h)
                if d < best_d:
                    best, best_d = h, d
        if best is None:
            ids = {h.id for h in self.hypotheses}
            id_ = self.name
            while id_ in ids:
                self._serial += 1
                id_ = f'{self.name}#{self._serial}'
            best = Hypothesis(id_, x, y, yaw, t, VelocityEstimator(
                self.rules.velocity_tau, self.rules.velocity_max_gap))
            self.hypotheses.append(best)
            if len(self.hypotheses) > MAX_HYPOTHESES:
                self.hypotheses.remove(min((h for h in self.hypotheses if h is not best),
                                           key=lambda h: h.t))
        else:
            for h in explained:
                if h is not best:
                    self.hypotheses.remove(h)
            best.x, best.y, best.yaw, best.t = x, y, yaw, t
        best.velocity.update(x, y, t)
        hyps = self.hypotheses
        self.last_stamp = t if len(hyps) == 1 else max(h.t for h in hyps)
