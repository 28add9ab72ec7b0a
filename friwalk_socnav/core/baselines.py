"""
The two methods the paper combines, as baselines (the paper's Table I).

- Opinion dynamics only (Cathcart et al. 2023): the same opinion and attention about the
  closest human in view, heading law d(theta)/dt = k_r sin(beta_r tanh(z) + phi_g), constant speed.
- Oval limit cycles only (Boldrer et al. 2020): the vortex fields of core/oval.py with a constant
  k_rep and Boldrer's own side rule, frozen at the first activation of each encounter.
"""
import math

from .controller_base import bearing, closest_in_view, ControllerBase, goal_attraction
from .opinion import OpinionState, wrap
from .oval import OvalShape, robot_level, vortex_field
from .types import Internals

COS_45 = math.cos(math.pi / 4)


class OpinionOnlyController(ControllerBase):
    """Opinion dynamics steering the heading directly, no vortex field."""

    method = 'opinion'

    def reset(self):
        super().reset()
        self.opinion = OpinionState(self.params.opinion)

    def step(self, robot, humans, goal, dt, ids=None, opinions=None):
        c = self.params.controller
        r2 = c.attention_range ** 2
        near = [i for i, h in enumerate(humans)
                if (h.x - robot.x) ** 2 + (h.y - robot.y) ** 2 < r2]
        attended = closest_in_view(robot, humans, c.fov_half_angle, near)
        if attended < 0:
            self.opinion.reset()
        else:
            social = 0.0
            if opinions is not None and opinions[attended] is not None:
                social = self.params.opinion.gamma_c * opinions[attended]
            self.opinion.update(robot, humans[attended], dt, social)
        z, u = self.opinion.z, self.opinion.u
        phi_g = wrap(math.atan2(goal[1] - robot.y, goal[0] - robot.x) - robot.yaw)
        offset = c.beta_r * math.tanh(z)
        internals = Internals(z=z, u=u, gamma=(-1 if z >= 0 else 1) if attended >= 0 else 0,
                              attended=attended, heading_desired=wrap(robot.yaw + phi_g + offset))
        if self._at_goal(robot, goal):
            return self._stop(internals._replace(at_goal=True))
        omega = c.k_r * math.sin(offset + phi_g)
        return self._drive(robot, goal, omega, phi_g + offset, humans, speed_law=False), internals


def boldrer_side(robot, human, goal):
    """
    Boldrer's choice of rotation sense gamma (+1 or -1) for one encounter.

    dir = sign(h_perp . h_u + h_perp . h - 2.5 sign(h_perp . v_i) g2 g), h_perp the unit
    human->robot vector turned +90 deg, h_u the unit attraction, h the robot heading,
    g = min(|v_i| / 0.5, 1), g2 = 1 for h . v_i/|v_i| <= cos 45 deg, falling linearly to 0 at 1.
    gamma = dir (gamma = +1 pushes the robot along +h_perp); a tie gives -1 (as z >= 0).
    """
    ex, ey = robot.x - human.x, robot.y - human.y
    d = math.hypot(ex, ey) or 1.0
    px, py = -ey / d, ex / d
    gx, gy = goal[0] - robot.x, goal[1] - robot.y
    dg = math.hypot(gx, gy) or 1.0
    hx, hy = math.cos(robot.yaw), math.sin(robot.yaw)
    speed = human.speed
    g = min(speed / 0.5, 1.0)
    g2 = 0.0
    sv = 0.0
    if speed > 1e-9:
        vx, vy = human.vx / speed, human.vy / speed
        align = hx * vx + hy * vy
        g2 = 1.0 if align <= COS_45 else (1.0 - align) / (1.0 - COS_45)
        sv = math.copysign(1.0, px * vx + py * vy) if abs(px * vx + py * vy) > 1e-12 else 0.0
    value = (px * gx + py * gy) / dg + (px * hx + py * hy) - 2.5 * sv * g2 * g
    return 1 if value > 0.0 else -1


class OvalsOnlyController(ControllerBase):
    """Vortex fields with constant repulsion and Boldrer's frozen side, no opinion."""

    method = 'ovals'

    def reset(self):
        super().reset()
        self.sides = {}
        self._shape = OvalShape.from_params(self.params.oval)

    def step(self, robot, humans, goal, dt, ids=None, opinions=None):
        c = self.params.controller
        shape = self._shape
        ids = range(len(humans)) if ids is None else ids
        fx, fy = goal_attraction(robot, goal, c.k_att)
        levels, inside = [], []
        reach2 = shape.reach ** 2
        for i, (key, h) in enumerate(zip(ids, humans)):
            if (h.x - robot.x) ** 2 + (h.y - robot.y) ** 2 >= reach2:
                levels.append(-1.0)
                self.sides.pop(key, None)
                continue
            level = robot_level(robot.x, robot.y, h.x, h.y, shape)
            levels.append(level)
            if level <= 0.0:
                self.sides.pop(key, None)
                continue
            inside.append(i)
            side = self.sides.get(key)
            if side is None:
                side = self.sides[key] = boldrer_side(robot, h, goal)
            rx, ry, _ = vortex_field(robot.x, robot.y, robot.x, robot.y, h.x, h.y, side,
                                     c.k_rep_ovals, shape)
            fx += rx
            fy += ry
        nearest = min(inside, key=lambda i: (humans[i].x - robot.x) ** 2
                      + (humans[i].y - robot.y) ** 2, default=-1)
        ids = list(ids)
        heading = math.atan2(fy, fx)
        internals = Internals(gamma=self.sides[ids[nearest]] if nearest >= 0 else 0,
                              attended=nearest, rho=tuple(levels), k_rep=c.k_rep_ovals,
                              heading_desired=heading)
        if self._at_goal(robot, goal):
            return self._stop(internals._replace(at_goal=True))
        err = wrap(heading - robot.yaw)
        return self._drive(robot, goal, c.k_theta * err, err, humans), internals


__all__ = ['OpinionOnlyController', 'OvalsOnlyController', 'boldrer_side', 'bearing']
