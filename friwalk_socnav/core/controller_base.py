"""
What every controller shares (no ROS, plain floats).

The goal's cone attraction, the bearing of a human, the closest human in view, and
ControllerBase: goal test, speed law, turn-rate limit and steering. The proposed controller
(core/controller.py) and the two baselines (core/baselines.py) build on it.
"""
import copy
import math
from typing import Iterable, Optional, Sequence

from .kinematics import steering_angle
from .opinion import wrap
from .params import Params
from .types import BodyState, Command, Internals


def goal_attraction(robot: BodyState, goal: tuple[float, float],
                    k_att: float) -> tuple[float, float]:
    """Cone potential: F_att = k_att (p_g - p_r)/|p_g - p_r| (constant pull) [-]."""
    dx, dy = goal[0] - robot.x, goal[1] - robot.y
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return 0.0, 0.0
    return k_att * dx / d, k_att * dy / d


def bearing(robot: BodyState, human: BodyState) -> float:
    """Bearing of the human from the robot's heading, wrap(atan2(p_i - p_r) - theta_r) [rad]."""
    return wrap(math.atan2(human.y - robot.y, human.x - robot.x) - robot.yaw)


def closest_in_view(robot: BodyState, humans: Sequence[BodyState], fov_half_angle: float,
                    candidates: Iterable[int]) -> int:
    """Index of the closest human among `candidates` with |bearing| < fov_half_angle, or -1."""
    best, best_d2 = -1, math.inf
    for i in candidates:
        h = humans[i]
        d2 = (h.x - robot.x) ** 2 + (h.y - robot.y) ** 2
        if d2 < best_d2 and abs(bearing(robot, h)) < fov_half_angle:
            best, best_d2 = i, d2
    return best


class ControllerBase:
    """What every method shares: goal test, speed law, turn-rate limit and steering."""

    method: str | None = None     # the params' controller.method it implements

    def __init__(self, params=None):
        self.params = params if params is not None else Params()
        self.reset()

    def reset(self):
        """Forget the encounter: neutral opinion, resting attention, steering straight."""
        self.steering = 0.0

    def copy(self):
        """Return an independent copy, state included."""
        return copy.deepcopy(self)

    def step(self, robot: BodyState, humans: Sequence[BodyState], goal: tuple[float, float],
             dt: float, ids: Optional[Sequence] = None,
             opinions: Optional[Sequence[Optional[float]]] = None) -> tuple[Command, Internals]:
        """
        One control step; returns (Command, Internals).

        robot, humans: BodyState in the world frame; goal: (x, y) [m]; dt: time since the last
        step [s] (> 0); ids: stable identity per human (default: the index); opinions: the
        other agent's opinion z_k per human, or None, for the two-agent mode (the paper's Fig. 5).
        """
        raise NotImplementedError

    def _at_goal(self, robot, goal):
        tolerance = self.params.controller.goal_tolerance
        return math.hypot(goal[0] - robot.x, goal[1] - robot.y) < tolerance

    def _stop(self, internals):
        return Command(0.0, 0.0, self.steering), internals

    def _drive(self, robot, goal, omega, heading_error, humans, speed_law=True,
               speed_cap=math.inf):
        """
        Command from a turn rate [rad/s] and the heading error [rad] it corrects.

        omega is saturated at omega_max; the speed is v_max, reduced by
        max(cos(heading error), 0)^p, by a human close ahead and within slowdown_radius of the
        goal, never below v_min but for a speed_cap of 0, which stands (with speed_law False:
        v_max, the goal ramp only); with
        steering_turn_limit, omega is then kept within v tan(steering_max) / L so that the
        front-steered walker can follow it; the steering angle follows from the bicycle model,
        delta = atan(L omega / v).
        """
        c = self.params.controller
        omega = max(-c.omega_max, min(c.omega_max, omega))
        dist = math.hypot(goal[0] - robot.x, goal[1] - robot.y)
        v = c.v_max
        if speed_law:
            if c.heading_slowdown > 0.0:
                v *= max(math.cos(heading_error), 0.0) ** c.heading_slowdown
        if c.slowdown_radius > 0.0:
            v *= min(1.0, dist / c.slowdown_radius)
        # a cap of 0 is the yield standing (core/yielding.py): the only stop short of the goal
        v = max(min(v, speed_cap), c.v_min) if speed_cap > 0.0 else 0.0
        if c.steering_turn_limit:
            limit = v * math.tan(c.steering_max) / c.wheelbase
            omega = max(-limit, min(limit, omega))
        self.steering = steering_angle(v, omega, c.wheelbase, c.steering_max, self.steering)
        return Command(v, omega, self.steering)


class Encounter:
    """
    The held oval of one human: unit axis (ex, ey) in the world, shape and rotation sense.

    The proposed controller (core/controller.py) and the ovals baseline (core/baselines.py)
    hold one per encounter. gamma is None until the human's vortex first acts (then fixed);
    `by` says what set it: the opinion or a side rule (behind_sense,
    boldrer_side);
    the frame translates with the human and keeps its orientation and shape until the
    encounter ends (the shape's feedback may be weakened when the sense is fixed,
    ProposedController._hold_sense).
    """

    __slots__ = ('ex', 'ey', 'shape', 'gamma', 'by')

    def __init__(self, ex, ey, shape, gamma=None, by='opinion'):
        self.ex, self.ey, self.shape, self.gamma = ex, ey, shape, gamma
        self.by = by        # what set gamma: 'opinion' or 'rule' (behind_sense, boldrer_side)

    def __deepcopy__(self, memo):
        return Encounter(self.ex, self.ey, self.shape, self.gamma, self.by)


def held_oval(controller, key):
    """
    Return (axis yaw [rad], OvalShape) of the oval `controller` holds for human `key`, or None.

    The proposed controller holds each encounter's frame and stretched size (core/controller.py),
    the ovals baseline its frame (core/baselines.py), both as an Encounter; the opinion-only
    baseline holds none. Figures, markers and recorded rows all draw this one.
    """
    held = getattr(controller, 'encounters', None)
    held = held.get(key) if held else None
    if held is None:
        return None
    return math.atan2(held.ey, held.ex), held.shape
