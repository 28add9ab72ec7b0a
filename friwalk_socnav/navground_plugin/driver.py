"""
A navground behaviour behind the core controller interface, to drive the FriWalk in our loop.

`NavgroundController(name, params)` has the interface of `core.controller.make_controller`'s
controllers (`step(robot, humans, goal, dt, ids, opinions) -> (Command, Internals)`, `reset()`,
`copy()`, `method`), so `core.simulation.simulate(..., controller=...)` runs ORCA, HL, HRVO or
SocialForce among exactly the same human models, with the same goal test and metrics, as our
three methods.

What the behaviour sees each step (world frame, ENU, SI units):
- the robot: a disc of radius `robot_radius` [m] at the robot's pose, with its world-frame
  velocity and the last commanded turn rate, `Ahead` kinematics (forward only, like the
  unicycle) limited to params.controller.v_max [m/s] and omega_max [rad/s]; optimal speed v_max
  (the FriWalk's cruise speed, as our methods); navground's `safety_margin` [m] (extra
  clearance the behaviour keeps beyond the sum of the radii; 0 is navground's default);
- the humans: discs of radius `human_radius` [m] with their positions and velocities (a
  human model's velocity, not a finite difference);
- the target: a point at the goal with the core's goal_tolerance [m].
Its command (forward speed [m/s], turn rate [rad/s] in the robot's frame) goes to the motors
through the same FriWalk kinematics as ours (speed, acceleration, turn-rate limits in simulate),
with the front steering angle of the bicycle model.
"""
import math

import navground.core as nav

from ..core.kinematics import steering_angle
from ..core.params import Params
from ..core.types import Command, Internals

# result key -> navground behaviour type
PEER_BEHAVIORS = {
    'orca': 'ORCA',
    'hl': 'HL',
    'hrvo': 'HRVO',
    'social_force': 'SocialForce',
}

ROBOT_RADIUS = 0.3   # m, half the FriWalk's width, about
HUMAN_RADIUS = 0.3   # m, a walking person's body and elbows


class NavgroundController:
    """A navground behaviour (`PEER_BEHAVIORS` key or navground type name) as a core controller."""

    def __init__(self, name, params=None, robot_radius=ROBOT_RADIUS, human_radius=HUMAN_RADIUS,
                 horizon=5.0, safety_margin=0.0):
        """
        Behaviour `name` ('orca', 'hl', 'hrvo', 'social_force' or a navground type).

        params: core Params for the FriWalk's limits (v_max [m/s], omega_max [rad/s],
        goal_tolerance [m], wheelbase, steering_max); horizon: the behaviour's look-ahead [s];
        safety_margin: navground's Behavior.safety_margin [m], >= 0.
        """
        if not (math.isfinite(safety_margin) and safety_margin >= 0.0):
            raise ValueError(f'safety_margin = {safety_margin!r}: must be a finite number >= 0')
        self.behavior_type = PEER_BEHAVIORS.get(name, name)
        if self.behavior_type not in nav.Behavior.types or not self.behavior_type:
            known = ', '.join(sorted(PEER_BEHAVIORS))
            raise ValueError(f"unknown navground behaviour '{name}' (known: {known}, or a "
                             f"navground type: {', '.join(t for t in nav.Behavior.types if t)})")
        self.method = name
        self.params = params if params is not None else Params()
        self.robot_radius = robot_radius
        self.human_radius = human_radius
        self.horizon = horizon
        self.safety_margin = float(safety_margin)
        self.reset()

    def reset(self):
        """Start a fresh behaviour (navground behaviours keep some state, e.g. HL's speeds)."""
        c = self.params.controller
        b = nav.Behavior.make_type(self.behavior_type)
        b.kinematics = nav.kinematics.AheadKinematics(c.v_max, c.omega_max)
        b.radius = self.robot_radius
        b.optimal_speed = c.v_max
        b.optimal_angular_speed = c.omega_max
        b.horizon = self.horizon
        b.safety_margin = self.safety_margin
        self.behavior = b
        self._goal = None
        self._omega = 0.0
        self.steering = 0.0

    def copy(self):
        """Return an independent controller with the same settings (navground state afresh)."""
        return NavgroundController(self.method, self.params, self.robot_radius,
                                   self.human_radius, self.horizon, self.safety_margin)

    def step(self, robot, humans, goal, dt, ids=None, opinions=None):
        """One control step; ids and opinions are accepted for the interface and not used."""
        c = self.params.controller
        b = self.behavior
        at_goal = math.hypot(goal[0] - robot.x, goal[1] - robot.y) < c.goal_tolerance
        if at_goal:
            return Command(0.0, 0.0, self.steering), Internals(at_goal=True)
        goal = (float(goal[0]), float(goal[1]))
        if goal != self._goal:
            b.target = nav.Target.Point(goal, c.goal_tolerance)
            self._goal = goal
        b.pose = nav.Pose2((robot.x, robot.y), robot.yaw)
        twist = nav.Twist2((robot.vx, robot.vy), self._omega, frame=nav.Frame.absolute)
        b.twist = twist
        b.actuated_twist = twist
        b.environment_state.neighbors = [
            nav.Neighbor((h.x, h.y), self.human_radius, (h.vx, h.vy), k + 1)
            for k, h in enumerate(humans)]
        cmd = b.compute_cmd(dt, nav.Frame.relative)
        v = max(0.0, min(c.v_max, float(cmd.velocity[0])))
        omega = max(-c.omega_max, min(c.omega_max, float(cmd.angular_speed)))
        if not (math.isfinite(v) and math.isfinite(omega)):
            v, omega = 0.0, 0.0      # never a non-finite command to the motors
        self._omega = omega
        self.steering = steering_angle(v, omega, c.wheelbase, c.steering_max, self.steering)
        return Command(v, omega, self.steering), Internals(rho=tuple(-1.0 for _ in humans))
