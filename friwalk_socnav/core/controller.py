"""
The combined controller of the paper's Algorithm 1 (SPEC 3), and what all methods share.

One control step: attended human -> attention u, opinion z -> rotation sense gamma and
repulsion k_rep -> cone attraction + one vortex per human whose oval holds the robot ->
desired heading -> turn rate, speed and the FriWalk's front steering angle.

State (z, u, the steering angle held at standstill, the baselines' frozen sides) lives in the
controller object: `reset()` and `copy()` serve the planner node, replay and batch simulation.
"""
import copy
import math

from .kinematics import steering_angle
from .opinion import OpinionState, wrap
from .oval import OvalShape, robot_level, vortex_field
from .params import Params
from .types import Command, Internals


def goal_attraction(robot, goal, k_att):
    """Cone potential: F_att = k_att (p_g - p_r)/|p_g - p_r| (constant pull) [-]."""
    dx, dy = goal[0] - robot.x, goal[1] - robot.y
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return 0.0, 0.0
    return k_att * dx / d, k_att * dy / d


def bearing(robot, human):
    """Bearing of the human from the robot's heading, wrap(atan2(p_i - p_r) - theta_r) [rad]."""
    return wrap(math.atan2(human.y - robot.y, human.x - robot.x) - robot.yaw)


def closest_in_view(robot, humans, fov_half_angle, candidates):
    """Index of the closest human among `candidates` with |bearing| < fov_half_angle, or -1."""
    best, best_d2 = -1, math.inf
    for i in candidates:
        h = humans[i]
        d2 = (h.x - robot.x) ** 2 + (h.y - robot.y) ** 2
        if d2 < best_d2 and abs(bearing(robot, h)) < fov_half_angle:
            best, best_d2 = i, d2
    return best


def rotation_sense(z):
    """Return gamma = -1 for z >= 0 (robot moves to its left), +1 otherwise (the paper's rule)."""
    return -1 if z >= 0.0 else 1


class ControllerBase:
    """What every method shares: goal test, speed law, turn-rate limit and steering."""

    method = None

    def __init__(self, params=None):
        self.params = params if params is not None else Params()
        self.reset()

    def reset(self):
        """Forget the encounter: neutral opinion, resting attention, steering straight."""
        self.steering = 0.0

    def copy(self):
        """Return an independent copy, state included."""
        return copy.deepcopy(self)

    def step(self, robot, humans, goal, dt, ids=None, opinions=None):
        """
        One control step; returns (Command, Internals).

        robot, humans: BodyState in the world frame; goal: (x, y) [m]; dt: time since the last
        step [s] (> 0); ids: stable identity per human (default: the index); opinions: the
        other agent's opinion z_k per human, or None, for the two-agent mode (SPEC 5).
        """
        raise NotImplementedError

    def _at_goal(self, robot, goal):
        tolerance = self.params.controller.goal_tolerance
        return math.hypot(goal[0] - robot.x, goal[1] - robot.y) < tolerance

    def _stop(self, internals):
        return Command(0.0, 0.0, self.steering), internals

    def _drive(self, robot, goal, omega, heading_error, humans, speed_law=True):
        """
        Command from a turn rate [rad/s] and the heading error [rad] it corrects.

        omega is saturated at omega_max; the speed is v_max, reduced by
        max(cos(heading error), 0)^p, by a human close ahead and within slowdown_radius of the
        goal, never below v_min (with speed_law False: v_max, the goal ramp only); with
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
            if c.human_slowdown_distance > 0.0 and humans:
                v *= self._human_slowdown(robot, humans)
        if c.slowdown_radius > 0.0:
            v *= min(1.0, dist / c.slowdown_radius)
        v = max(v, c.v_min)
        if c.steering_turn_limit:
            limit = v * math.tan(c.steering_max) / c.wheelbase
            omega = max(-limit, min(limit, omega))
        self.steering = steering_angle(v, omega, c.wheelbase, c.steering_max, self.steering)
        return Command(v, omega, self.steering)

    def _human_slowdown(self, robot, humans):
        """Speed factor in [0, 1] for the closest human in the field of view."""
        c = self.params.controller
        i = closest_in_view(robot, humans, c.fov_half_angle, range(len(humans)))
        if i < 0:
            return 1.0
        d = math.hypot(humans[i].x - robot.x, humans[i].y - robot.y)
        span = c.human_slowdown_distance - c.human_stop_distance
        if span <= 0.0:
            return 1.0 if d > c.human_stop_distance else 0.0
        return min(1.0, max(0.0, (d - c.human_stop_distance) / span))


class ProposedController(ControllerBase):
    """Opinion dynamics choose the side, oval vortex fields make the path (Algorithm 1)."""

    method = 'proposed'

    def reset(self):
        super().reset()
        self.opinion = OpinionState(self.params.opinion)
        self._base_shape = OvalShape.from_params(self.params.oval)
        self._attended_id = None

    def shape(self):
        """Return the oval used this step: fixed, or sized by attention in the two-agent mode."""
        p = self.params.oval
        if not p.size_from_attention:
            return self._base_shape
        o = self.params.opinion
        frac = 0.0 if o.u_max <= 0.0 else (self.opinion.u - o.u_min) / (o.u_max - o.u_min or 1.0)
        frac = min(max(frac, 0.0), 1.0)
        return OvalShape.from_params(p, p.b1_min + (p.b1_max - p.b1_min) * frac)

    def step(self, robot, humans, goal, dt, ids=None, opinions=None):
        c = self.params.controller
        shape = self.shape()
        reach2 = shape.reach ** 2
        levels = []
        inside = []
        for i, h in enumerate(humans):
            dx, dy = h.x - robot.x, h.y - robot.y
            if dx * dx + dy * dy >= reach2:
                levels.append(-1.0)
                continue
            level = robot_level(robot.x, robot.y, h.x, h.y, shape)
            levels.append(level)
            if level > 0.0:
                inside.append(i)
        attended = closest_in_view(robot, humans, c.fov_half_angle, inside)
        if attended < 0 and c.hold_in_oval and self._attended_id is not None:
            keys = list(range(len(humans))) if ids is None else list(ids)
            if self._attended_id in keys and keys.index(self._attended_id) in inside:
                attended = keys.index(self._attended_id)
        self._attended_id = None if attended < 0 else (attended if ids is None else ids[attended])
        if attended < 0:
            self.opinion.reset()
        else:
            social = 0.0
            if opinions is not None and opinions[attended] is not None:
                social = self.params.opinion.gamma_c * opinions[attended]
            self.opinion.update(robot, humans[attended], dt, social)
        z, u = self.opinion.z, self.opinion.u
        gamma = rotation_sense(z) if attended >= 0 else 0
        k_rep = c.k_0 + c.k_u * u
        fx, fy = goal_attraction(robot, goal, c.k_att)
        sense = rotation_sense(z)
        for i in inside:
            h = humans[i]
            rx, ry, _ = vortex_field(robot.x, robot.y, robot.x, robot.y, h.x, h.y, sense, k_rep,
                                     shape)
            fx += rx
            fy += ry
        heading = math.atan2(fy, fx)
        internals = Internals(z=z, u=u, gamma=gamma, attended=attended, rho=tuple(levels),
                              k_rep=k_rep, heading_desired=heading)
        if self._at_goal(robot, goal):
            return self._stop(internals._replace(at_goal=True))
        err = wrap(heading - robot.yaw)
        return self._drive(robot, goal, c.k_theta * err, err, humans), internals


def make_controller(params=None):
    """Build the controller for params.controller.method: 'proposed', 'opinion' or 'ovals'."""
    from .baselines import OpinionOnlyController, OvalsOnlyController
    params = params if params is not None else Params()
    cls = {'proposed': ProposedController, 'opinion': OpinionOnlyController,
           'ovals': OvalsOnlyController}[params.controller.method]
    return cls(params)
