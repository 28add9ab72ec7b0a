"""
The two methods the paper combines, as baselines (the paper's Table I).

- Opinion dynamics only (Cathcart et al. 2023): the same opinion and attention about the
  closest human in view, heading law d(theta)/dt = k_r sin(beta_r tanh(z) + phi_g), constant speed.
- Oval limit cycles only (Boldrer et al. 2020): the vortex fields of core/oval.py in a frame
  held from the first activation of each encounter (Boldrer's code), a constant k_rep,
  Boldrer's own side rule frozen at that activation, and the summed field clipped below the
  attraction (Boldrer's code).
"""
import math

from .controller_base import (bearing, closest_in_view, ControllerBase, Encounter,
                              goal_attraction)
from .opinion import OpinionState, wrap
from .oval import encounter_axis, OvalShape, rho, to_frame, vortex_field_along
from .types import Internals

COS_45 = math.cos(math.pi / 4)
# Boldrer's code clips the summed limit-cycle force per component to this share of k_a
BOLDRER_CLIP = 0.99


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
        gamma = (-1 if z >= 0 else 1) if attended >= 0 else 0
        # the opinion about the attended human turns the heading off the goal: it sets the side
        internals = Internals(z=z, u=u, gamma=gamma, attended=attended,
                              heading_desired=wrap(robot.yaw + phi_g + offset),
                              reason='side:opinion' if attended >= 0 else 'field',
                              cause=(attended, gamma) if attended >= 0 else ())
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
    """
    Boldrer et al. 2020 as their code runs it: held oval frames, frozen sides, clipped sum.

    - Frame (Boldrer's `dynamic_obstacle_limit_cycles3.m` computes it, `rot_matrix_store` of
      `main_simplified.m` keeps it and `dynamic_obstacle_limit_cycles4.m` reuses it): chosen
      once, when the robot first enters the oval, then held for the encounter while the oval
      translates with the human. Its axis is oval.axis, the one the proposed method holds (the
      paper ran all three methods with the same parameters, its Sec. IV); Boldrer's code
      orients it along the robot's planned path ('path'). Re-oriented along the human->robot
      line every step (the paper's Sec. II-B read literally), the robot sits on the axis,
      x2 = 0: alpha2, b2 and nu never act there, the field is a radial push that backs the
      robot away, and the paths get long (doc/tuning.md, "The baselines"). oval.frame is not
      read here: the baseline always holds.
    - Rotation sense: boldrer_side at that first step, frozen for the encounter.
    - Magnitude: the nested-oval scaling k_rep (1 - D) f/|f| (core/oval.py, 'boldrer'), with
      the constant k_rep_ovals in place of F_max.
    - Bound: the summed limit-cycle force is clipped per world component to +-0.99 k_att
      (`main_simplified.m`: F_lc = min(.99 k_a, max(-.99 k_a, F_lc))), below the attraction.
    An encounter ends when the human is out of reach of the held oval (Boldrer's code, one
    obstacle, never ends it).
    """

    method = 'ovals'

    def reset(self):
        super().reset()
        self.encounters = {}
        self._shape = OvalShape.from_params(self.params.oval)

    def step(self, robot, humans, goal, dt, ids=None, opinions=None):
        c = self.params.controller
        shape = self._shape
        ids = list(range(len(humans)) if ids is None else ids)
        fx, fy = goal_attraction(robot, goal, c.k_att)
        levels, inside, axes = [], [], []
        reach2 = (shape.reach + shape.b2) ** 2
        present = set(ids)
        for key in [k for k in self.encounters if k not in present]:
            del self.encounters[key]      # a human no longer tracked: encounter over
        rx, ry = 0.0, 0.0
        for i, (key, h) in enumerate(zip(ids, humans)):
            enc = self.encounters.get(key)
            if (h.x - robot.x) ** 2 + (h.y - robot.y) ** 2 >= reach2:
                levels.append(-1.0)
                axes.append(math.nan)
                if enc is not None:
                    del self.encounters[key]
                continue
            ex, ey = (enc.ex, enc.ey) if enc is not None else encounter_axis(
                self.params.oval.axis, robot, h, goal)
            x1, x2 = to_frame(robot.x, robot.y, h.x, h.y, ex, ey, shape.x_t)
            level = rho(x1, x2, shape)
            if enc is None and level > 0.0:
                enc = self.encounters[key] = Encounter(ex, ey, shape,
                                                       boldrer_side(robot, h, goal), 'rule')
            levels.append(level)
            axes.append(math.atan2(ey, ex) if enc is not None else math.nan)
            if enc is None or level <= 0.0:
                continue
            inside.append(i)
            vx, vy, _ = vortex_field_along(robot.x, robot.y, h.x, h.y, ex, ey, enc.gamma,
                                           c.k_rep_ovals, shape)
            rx += vx
            ry += vy
        limit = BOLDRER_CLIP * c.k_att
        fx += min(limit, max(-limit, rx))
        fy += min(limit, max(-limit, ry))
        nearest = min(inside, key=lambda i: (humans[i].x - robot.x) ** 2
                      + (humans[i].y - robot.y) ** 2, default=-1)
        heading = math.atan2(fy, fx)
        gamma = self.encounters[ids[nearest]].gamma if nearest >= 0 else 0
        # every acting vortex holds the sense Boldrer's rule fixed at its activation
        internals = Internals(gamma=gamma, attended=nearest, rho=tuple(levels),
                              k_rep=c.k_rep_ovals, heading_desired=heading, axes=tuple(axes),
                              reason='side:rule' if inside else 'field',
                              cause=(nearest, gamma, 'boldrer') if inside else ())
        if self._at_goal(robot, goal):
            return self._stop(internals._replace(at_goal=True))
        err = wrap(heading - robot.yaw)
        return self._drive(robot, goal, c.k_theta * err, err, humans), internals


__all__ = ['OpinionOnlyController', 'OvalsOnlyController', 'boldrer_side', 'bearing']
