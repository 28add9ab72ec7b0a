"""
The combined controller of the paper's Algorithm 1 (Sec. III), and make_controller.

One control step: the humans within reach (core/scene.py, once) -> attended human ->
attention u, opinion z -> rotation sense gamma and
repulsion k_rep -> conflict test (core/yielding.py: of the humans whose oval holds the robot,
only one in conflict with the plan straight at the goal keeps its vortex, and the walker yields
by speed to the others, standing for one it cannot creep behind; with several humans the speed
and whether that vortex acts come from rollouts of the field instead, core/speed_plan.py; off
in the paper preset) -> cone attraction + the vortices -> desired heading -> turn rate, speed
and the FriWalk's front steering angle -> clearance guard (core/guard.py: the plan that keeps
the most clearance when the command would come within safety_clearance of a human within
safety_horizon, a wider berth to a human whose constant-velocity prediction has been wrong,
core/prediction.py; off in the paper preset). With safety 'filter_line' the last stage is
instead the predictive filter with the goal line's plans first (core/safety_filter.py), meant
with the conflict test and the speed plan off (preset 'filter_line').

State (z, u, the steering angle held at standstill, the baselines' frozen sides) lives in the
controller object: `reset()` and `copy()` serve the planner node, replay and batch simulation.
"""
from dataclasses import replace
import math
from typing import Optional

import numpy as np

from .baselines import OpinionOnlyController, OvalsOnlyController
from .controller_base import bearing, closest_in_view, ControllerBase, Encounter, goal_attraction
from .guard import guarded
from .kinematics import controller_limits, steering_angle
from .opinion import closing_speed, OpinionState, wrap
from .oval import (bounded, encounter_axis, level as oval_level, line_of_sight, OvalShape,
                   robot_level, to_frame, vortex_field_along)
from .params import Params
from .prediction import PredictionError
from .safety_filter import safety_filter
from .scene import reach_of, scene_of, slacks
from .speed_plan import planned_speed
from .types import BodyState, Command, Internals
from .yielding import conflicts, MOVING_SPEED


def rotation_sense(z):
    """Return gamma = -1 for z >= 0 (robot moves to its left), +1 otherwise (the paper's rule)."""
    return -1 if z >= 0.0 else 1


def side_sense(x2):
    """Return the sense gamma passing on the robot's side of the held axis: +1 for x2 > 0 [m]."""
    return 1 if x2 > 0.0 else -1


def behind_sense(robot, human, goal, x2):
    """
    Rotation sense of a vortex the opinion is not about: pass behind a crossing human.

    With n the left normal of the robot->goal direction, a human crossing the goal line
    (|v_i . n| > MOVING_SPEED [m/s]) is passed on the side it comes from: gamma = -1 (robot
    to its left) when v_i . n < 0, +1 when > 0, so the human walks out of the robot's way
    instead of racing it sideways. Otherwise (a human along the line) side_sense(x2), with
    x2 [m] the robot's offset from the held axis.
    """
    gx, gy = goal[0] - robot.x, goal[1] - robot.y
    norm = math.hypot(gx, gy)
    if norm > 1e-9:
        lateral = (gx * human.vy - gy * human.vx) / norm
        if abs(lateral) > MOVING_SPEED:
            return -1 if lateral < 0.0 else 1
    return side_sense(x2)


def urgency(robot, human, closing=None):
    """
    Sort key of how urgent a human is: (not closing, time to contact [s]) or (True, distance).

    A human closing in along the line of sight (closing speed > 0) comes before any other, the
    sooner the contact chi / closing speed the more urgent; the others by distance [m].
    closing: the closing speed [m/s] if already known.
    """
    chi = math.hypot(human.x - robot.x, human.y - robot.y)
    if closing is None:
        closing = closing_speed(robot, human)
    if closing > 1e-6:
        return (False, chi / closing)
    return (True, chi)


def lane_limited(fx, fy, robot, human, share):
    """
    Return the vortex (fx, fy) with only `share` of its push along a moving human's lane.

    With u = v_i / |v_i| and the robot ahead of the human ((p_r - p_i) . u > 0), a forward
    part F . u > 0 is scaled: F <- F - (1 - share) (F . u) u. Pushed along the lane, the walker
    (0.5 m/s) runs ahead of a faster pedestrian for as long as the encounter lasts; the part
    across the lane steps it out. Humans slower than MOVING_SPEED [m/s], a robot behind or
    beside-behind the human and a push against the walking direction are left as they are.
    """
    speed = math.hypot(human.vx, human.vy)
    if share >= 1.0 or speed <= MOVING_SPEED:
        return fx, fy
    ux, uy = human.vx / speed, human.vy / speed
    forward = fx * ux + fy * uy
    if forward <= 0.0 or (robot.x - human.x) * ux + (robot.y - human.y) * uy <= 0.0:
        return fx, fy
    cut = (1.0 - share) * forward
    return fx - cut * ux, fy - cut * uy


def toward_robot_part(human, robot):
    """
    Return the human's velocity (vx, vy) [m/s] less any part pointing from the robot to it.

    Following a human's velocity keeps the robot's path relative to that human; a part that
    would carry the robot toward the human (against the human->robot line) is never followed.
    """
    nx, ny = line_of_sight(robot.x, robot.y, human.x, human.y)
    along = human.vx * nx + human.vy * ny
    if along >= 0.0:
        return human.vx, human.vy
    return human.vx - along * nx, human.vy - along * ny


def compensated(heading, v_max, hvx, hvy, gx, gy):
    """
    Desired (heading [rad], speed [m/s]) of v_d = v_max (cos, sin)(heading) + (hvx, hvy).

    (hvx, hvy) [m/s] is the share of the humans' velocity the robot adds so that the vortex,
    defined in each human's moving frame, shapes the path relative to that human. The oncoming
    part of it (against the goal direction (gx, gy)) is left out: for a human coming head-on the
    robot keeps walking forward and moves sideways, which is the short way past; a backward
    component of v_d along the goal direction is removed: the robot never backs away.
    """
    g = math.hypot(gx, gy)
    if g > 1e-9:
        ux, uy = gx / g, gy / g
        oncoming = hvx * ux + hvy * uy
        if oncoming < 0.0:
            hvx, hvy = hvx - oncoming * ux, hvy - oncoming * uy
    vx = v_max * math.cos(heading) + hvx
    vy = v_max * math.sin(heading) + hvy
    if g > 1e-9:
        along = vx * ux + vy * uy
        if along < 0.0:
            vx, vy = vx - along * ux, vy - along * uy
    speed = math.hypot(vx, vy)
    if speed < 1e-6:
        return heading, 0.0
    return math.atan2(vy, vx), min(speed, v_max)


class ProposedController(ControllerBase):
    """
    Opinion dynamics choose the side, oval vortex fields make the path (Algorithm 1).

    With oval.frame 'held' (default) each human's oval is oriented once, when the robot enters
    it (oval.axis), and keeps that orientation and its rotation sense for the encounter; the
    summed vortex is bounded below the attraction (vortex_bound), so the desired heading stays
    within 90 deg of the goal; with conflict_clearance > 0 a vortex acts only for a human in
    conflict with the walker's plan (_in_conflict). 'per_step' is the paper's reading: the
    oval re-oriented along the human-robot line every step, the sense following z every step.
    """

    method = 'proposed'

    def reset(self):
        super().reset()
        self.opinion = OpinionState(self.params.opinion)
        self._base_shape = OvalShape.from_params(self.params.oval)
        self._reach = reach_of(self.params)
        self._attended_id = None
        self.encounters = {}
        self._velocity = {}
        c = self.params.controller
        self.limits = controller_limits(c)
        self.prediction_error = PredictionError(c.prediction_error_lag,
                                                c.prediction_error_window)

    def _filtered(self, humans, keys, dt):
        """
        Humans with low-pass filtered velocities: v <- v + dt / (tau + dt) (v_meas - v) [m/s].

        A human seen for the first time starts at the measured velocity, and so does one whose
        velocity was exactly zero so far (a tracker reports 0 until it has two positions: the
        filter must not crawl up from that); tau = 0 passes the velocity on.
        """
        tau = self.params.controller.velocity_filter_tau
        if tau <= 0.0:
            return humans
        a = dt / (tau + dt)
        out, seen = [], {}
        for key, h in zip(keys, humans):
            old = self._velocity.get(key)
            if old is None or old == (0.0, 0.0):
                v = (h.vx, h.vy)
            else:
                v = (old[0] + a * (h.vx - old[0]), old[1] + a * (h.vy - old[1]))
            seen[key] = v
            out.append(BodyState(h.x, h.y, h.yaw, v[0], v[1], h.stamp))
        self._velocity = seen
        return out

    def shape(self):
        """Return the oval used this step: fixed, or sized by attention in the two-agent mode."""
        p = self.params.oval
        if not p.size_from_attention:
            return self._base_shape
        o = self.params.opinion
        frac = 0.0 if o.u_max <= 0.0 else (self.opinion.u - o.u_min) / (o.u_max - o.u_min or 1.0)
        frac = min(max(frac, 0.0), 1.0)
        return OvalShape.from_params(p, p.b1_min + (p.b1_max - p.b1_min) * frac)

    def _levels(self, robot, humans, goal, keys, shape, closing):
        """
        Level rho_i of the robot in each human's oval and the unit axis used [-, (ex, ey)].

        Held frames: an encounter starts when the robot enters the oval of the axis chosen now
        (oval.axis) while the human is closing in, and ends once the robot is outside its held
        oval while the human is no longer closing in (or is out of reach); a human who is not
        in an encounter has level -1 or the candidate frame's level and no axis. The
        candidate oval is lengthened to look lookahead_time T [s] of relative motion ahead:
        its tip lies at least that far ahead of the human, x_t + b1 >= T |v_i - v_r|, with b1
        and x_t scaled alike and b2 kept [m]; an encounter holds that size.
        """
        held = self.params.oval.frame == 'held'
        lookahead = self.params.oval.lookahead_time
        levels, axes, shapes = [], [], []
        seen = set()
        for key, h, closing_i in zip(keys, humans, closing):
            seen.add(key)
            d2 = (h.x - robot.x) ** 2 + (h.y - robot.y) ** 2
            if not held:
                ex, ey = line_of_sight(robot.x, robot.y, h.x, h.y)
                reach2 = (shape.reach + shape.b2) ** 2
                levels.append(robot_level(robot.x, robot.y, h.x, h.y, shape)
                              if d2 < reach2 else -1.0)
                axes.append((ex, ey))
                shapes.append(shape)
                continue
            enc = self.encounters.get(key)
            if enc is None:
                # cheap test first: farther than the (stretched) tip plus the width is outside
                reach = shape.reach
                if lookahead > 0.0:
                    relative_speed = math.hypot(h.vx - robot.vx, h.vy - robot.vy)
                    reach = max(reach, lookahead * relative_speed)
                reach2 = (reach + shape.b2) ** 2
                if d2 >= reach2:
                    levels.append(-1.0)
                    axes.append(None)
                    shapes.append(shape)
                    continue
                # the candidate oval's numbers (b1 and x_t scaled by s, b2 and nu kept); an
                # OvalShape is made only for an encounter
                base, s = shape, reach / shape.reach
                ex, ey = encounter_axis(self.params.oval.axis, robot, h, goal)
            else:
                base, s, ex, ey = enc.shape, 1.0, enc.ex, enc.ey
                reach2 = (base.reach + base.b2) ** 2
            b1, x_t = base.b1 * s, base.x_t * s
            x1, x2 = to_frame(robot.x, robot.y, h.x, h.y, ex, ey, x_t)
            level = oval_level(x1, x2, b1, base.b2, base.nu)
            if enc is None and level > 0.0 and closing_i > 0.0:
                own = shape if s == 1.0 else replace(shape, b1=b1, x_t=x_t)
                enc = self.encounters[key] = Encounter(ex, ey, own)
            elif enc is not None and level <= 0.0:
                if d2 >= reach2 or closing_i <= 0.0:
                    del self.encounters[key]
                    enc = None
            # no held oval, no field: a receding human's candidate level is capped at 0
            levels.append(level if enc is not None else min(level, 0.0))
            axes.append((ex, ey) if enc is not None else None)
            shapes.append(enc.shape if enc is not None else shape)
        for key in [k for k in self.encounters if k not in seen]:
            del self.encounters[key]
        return levels, axes, shapes

    def _attend(self, robot, humans, keys, inside, closing):
        """Index of the attended human (Algorithm 1 step 1, or the most urgent in view), or -1."""
        c = self.params.controller
        if c.attend == 'in_oval':
            attended = closest_in_view(robot, humans, c.fov_half_angle, inside)
        else:
            r2 = c.attention_range ** 2
            near = [i for i, h in enumerate(humans)
                    if (h.x - robot.x) ** 2 + (h.y - robot.y) ** 2 < r2
                    and abs(bearing(robot, h)) < c.fov_half_angle]
            attended = min(near, key=lambda i: urgency(robot, humans[i], closing[i]),
                           default=-1)
            if self._attended_id in keys:
                held = keys.index(self._attended_id)
                if held in inside or held in near:
                    # keep the opinion about the human it is passing: no mid-pass switch
                    attended = held
        if attended < 0 and c.hold_in_oval and self._attended_id in keys:
            held = keys.index(self._attended_id)
            if held in inside:
                attended = held
        return attended

    def step(self, robot, humans, goal, dt, ids=None, opinions=None):
        """
        One control step: (Command, Internals), Internals per human of `humans`.

        Only the humans within reach (core/scene.py) enter the stages; the others get level
        -1 and no axis, as any human out of every oval's reach.
        """
        keys = list(range(len(humans))) if ids is None else list(ids)
        scene = scene_of(robot, humans, self._reach)
        measures = (scene.distance, scene.speed)
        if len(scene.indices) == len(humans):
            return self._step(robot, humans, goal, dt, keys, opinions, measures)
        index = scene.indices
        command, internals = self._step(
            robot, [humans[k] for k in index], goal, dt, [keys[k] for k in index],
            None if opinions is None else [opinions[k] for k in index], measures)
        rho, axes = [-1.0] * len(humans), [math.nan] * len(humans)
        for j, k in enumerate(index):
            rho[k], axes[k] = internals.rho[j], internals.axes[j]
        attended = index[internals.attended] if internals.attended >= 0 else -1
        return command, internals._replace(rho=tuple(rho), axes=tuple(axes), attended=attended,
                                           cause=_cause_in(internals.cause, index))

    def _step(self, robot, humans, goal, dt, keys, opinions, measures):
        """
        Step over the humans in reach.

        measures: their (distances [m] from the walker, measured speeds [m/s]), as the scene
        computed them (core/scene.Scene).
        """
        c = self.params.controller
        self._goal = goal
        shape = self.shape()
        measured = humans
        growth, rates = None, None
        filtering = c.safety in ('filter', 'filter_line')
        guard_grows = (c.safety_clearance > 0.0 or filtering) and c.guard_growth_gain > 0.0
        if guard_grows or (c.plan_clearance > 0.0 and c.plan_wait_horizon > 0.0):
            rates = self.prediction_error.update(keys, measured)
        if guard_grows:
            growth = [c.guard_growth_gain * r for r in rates]
        distance = measures[0]
        humans = self._filtered(humans, keys, dt)
        closing = [closing_speed(robot, h) for h in humans]
        levels, axes, shapes = self._levels(robot, humans, goal, keys, shape, closing)
        inside = [i for i, level in enumerate(levels) if level > 0.0]
        attended = self._attend(robot, humans, keys, inside, closing)
        if c.vortex_while_closing:
            inside = [i for i in inside if closing[i] > 0.0]
        self._attended_id = None if attended < 0 else keys[attended]
        if attended < 0:
            self.opinion.reset()
        else:
            social = 0.0
            if opinions is not None and opinions[attended] is not None:
                social = self.params.opinion.gamma_c * opinions[attended]
            self.opinion.update(robot, measured[attended], dt, social)
        z, u = self.opinion.z, self.opinion.u
        k_rep = c.k_0 + c.k_u * u
        sense = rotation_sense(z)
        speed_cap = math.inf
        let_through = ()
        if c.conflict_clearance > 0.0 and inside:
            held = inside
            inside, speed_cap = self._in_conflict(robot, humans, goal, inside, attended,
                                                  (keys, axes, shapes, k_rep, sense, rates,
                                                   distance))
            let_through = tuple(i for i in held if i not in inside)
        yield_cap = speed_cap
        rx, ry = 0.0, 0.0
        cx, cy = 0.0, 0.0
        side, strongest = 'field', 0.0      # the reason: who set the strongest vortex's side
        cause = ()
        for i in inside:
            gamma = sense
            by = 'opinion'
            enc = self.encounters.get(keys[i])     # none in the per-step frame
            if enc is not None and c.hold_sense:
                if enc.gamma is None:
                    self._hold_sense(robot, humans[i], goal, enc, i == attended, sense)
                gamma, by = enc.gamma, enc.by
            ex, ey = axes[i]
            h = humans[i]
            fx, fy, _ = vortex_field_along(robot.x, robot.y, h.x, h.y, ex, ey, gamma, k_rep,
                                           shapes[i])
            fx, fy = lane_limited(fx, fy, robot, h, c.lane_push_share)
            rx += fx
            ry += fy
            if fx * fx + fy * fy > strongest:
                side, strongest = 'side:' + by, fx * fx + fy * fy
                cause = (i, gamma)
            cx_i, cy_i = toward_robot_part(h, robot)
            share = min(1.0, math.hypot(fx, fy) / c.k_att)
            cx += share * cx_i
            cy += share * cy_i
        rx, ry = bounded(rx, ry, c.vortex_bound * c.k_att)
        ax, ay = goal_attraction(robot, goal, c.k_att)
        heading = math.atan2(ay + ry, ax + rx)
        if c.velocity_compensation > 0.0 and (cx or cy):
            heading, speed = compensated(heading, c.v_max, c.velocity_compensation * cx,
                                         c.velocity_compensation * cy, ax, ay)
            speed_cap = min(speed_cap, speed)
        gamma_out = 0
        if attended >= 0:
            enc = self.encounters.get(keys[attended])
            gamma_out = enc.gamma if enc is not None and enc.gamma is not None else sense
        internals = Internals(z=z, u=u, gamma=gamma_out, attended=attended, rho=tuple(levels),
                              k_rep=k_rep, heading_desired=heading,
                              axes=tuple(math.nan if a is None else math.atan2(a[1], a[0])
                                         for a in axes), reason=side, cause=cause)
        if self._at_goal(robot, goal):
            return self._stop(internals._replace(at_goal=True))
        previous_steering = self.steering
        line = None
        if c.safety == 'filter_line':
            # the field without the vortices: the plan straight at the goal (its yield speed
            # is the filter's to choose, core/safety_filter.line_filter)
            psi_g = math.atan2(ay, ax)
            err_g = wrap(psi_g - robot.yaw)
            straight = self._drive(robot, goal, c.k_theta * err_g, err_g, measured)
            line = (straight.v, straight.omega, psi_g)
            self.steering = previous_steering
        err = wrap(heading - robot.yaw)
        command = self._drive(robot, goal, c.k_theta * err, err, measured, speed_cap=speed_cap)
        if yield_cap < c.v_max and command.v <= yield_cap:
            # the conflict test's or the speed plan's cap drove the speed (core/yielding.py)
            internals = internals._replace(reason='filter:stop' if command.v <= 0.0
                                           else 'filter:slow',
                                           cause=('yield', yield_cap, let_through))
        if filtering and measured:
            # one velocity estimator: the filter predicts each human from the low-passed
            # velocity the field uses (a swaying gait is no course change)
            command, reason, kept = self._filter(robot, command, heading, humans, growth,
                                                 previous_steering, line, distance)
            if reason == 'line':
                internals = internals._replace(reason='field', cause=())
            elif reason != 'field':
                internals = internals._replace(guarded=True, reason=reason,
                                               cause=('filter', kept))
        elif c.safety_clearance > 0.0 and measured:
            field = command
            command, active, kept = self._guard(robot, command, measured, growth,
                                                previous_steering, measures)
            if active and command != field:
                reason = ('filter:stop' if command.v <= 0.0 else
                          'filter:slow' if command.omega == field.omega else 'filter:swerve')
                internals = internals._replace(reason=reason, cause=('guard', kept))
            internals = internals._replace(guarded=active)
        return command, internals

    def _hold_sense(self, robot, human, goal, enc, is_attended, sense):
        """
        Fix enc.gamma when the human's vortex first acts: the opinion's sense, or the rule's.

        The opinion is about the attended human: its sense, unless the robot enters well to
        one side of the held axis (entry_side_offset), where the opinion's sign is no longer
        what the pass turns on: the robot then passes a human crossing the goal line behind
        it, and keeps the side it is on for one walking along the line (behind_sense). For
        any other human the opinion says nothing: with unattended_sense 'behind',
        behind_sense.

        When the attended human crosses the goal line and the robot entered on the side of
        the axis the human walks toward, the oval's feedback, pushing away from the axis
        toward the limit cycle on the robot's side, where this sense circulates back, carried
        the walker ahead of the human. Only behind_feedback_share of the alpha2 feedback then
        acts on that side (enc.shape): the circulation brings the walker across the axis,
        behind the human.
        """
        c = self.params.controller
        _, x2 = to_frame(robot.x, robot.y, human.x, human.y, enc.ex, enc.ey, enc.shape.x_t)
        if not is_attended and c.unattended_sense == 'behind':
            enc.gamma, enc.by = behind_sense(robot, human, goal, x2), 'rule'
        elif is_attended and 0.0 < c.entry_side_offset < abs(x2):
            enc.gamma, enc.by = behind_sense(robot, human, goal, x2), 'rule'
            if enc.gamma != side_sense(x2) and c.behind_feedback_share < 1.0:
                # only a crossing human's sense can be against the side: behind it
                enc.shape = replace(enc.shape,
                                    alpha2_against=enc.shape.alpha2 * c.behind_feedback_share)
        else:
            enc.gamma = sense

    def _in_conflict(self, robot, humans, goal, inside, attended, fields):
        """
        Humans whose vortex acts, and the speed cap [m/s] (core/yielding.py, core/speed_plan.py).

        Of the humans whose oval holds the robot, only those in conflict with the plan straight
        at the goal at the yield speed keep a vortex; with vortex_for 'attended' only one of
        them: the attended human, else the one whose closest approach comes first. When the
        test takes a vortex away, the walker drives at most at the yield speed (0 with
        yield_stop: it stands): it lets the human through instead of swerving. With
        plan_clearance > 0 and at least
        plan_min_humans humans tracked, the speed and whether the vortex acts come from the
        rollout plan instead (core/speed_plan.py).
        fields: (keys, axes, shapes, k_rep, sense, prediction error rates [m/s] or None,
        distances [m]) of this step, for the plan's vortex, whether it may wait and who is
        within its reach.
        """
        c = self.params.controller
        rows = np.array([(h.x, h.y, h.vx, h.vy) for h in humans], dtype=float)
        if c.plan_clearance > 0.0 and len(humans) >= c.plan_min_humans:
            return self._planned(robot, humans, goal, inside, attended, rows, fields)
        speed, conflict, when = conflicts(robot.x, robot.y, goal, c.v_max, c.v_min, rows,
                                          c.conflict_clearance, c.plan_horizon,
                                          c.yield_heading_spread, c.yield_stop)
        acting = self._one_vortex([i for i in inside if conflict[i]], attended, when)
        return acting, (speed if len(acting) < len(inside) else math.inf)

    def _one_vortex(self, acting, attended, when):
        """With vortex_for 'attended': the attended human if acting, else the earliest [-]."""
        if self.params.controller.vortex_for == 'attended' and len(acting) > 1:
            return [attended if attended in acting else min(acting, key=lambda i: when[i])]
        return acting

    def _planned(self, robot, humans, goal, inside, attended, rows, fields):
        """
        Return (acting, speed cap [m/s]) from the rollout plan of core/speed_plan.py.

        The vortex planned with is that of the humans in conflict with the straight line at
        v_max (one of them with vortex_for 'attended'), with its held sense, else the
        opinion's. With yield_stop, when the walker could stand and let every human pass at
        conflict_clearance (their whole lines miss it; only moving humans in the way), none
        is in conflict: the plan then chooses a speed, without a vortex; a cap of v_max is
        no cap. It waits (slower caps, then standing, before any vortex) only while every
        human in reach has kept to its constant-velocity prediction (plan_wait_error_rate).
        """
        c = self.params.controller
        keys, axes, shapes, k_rep, sense, rates, distance = fields
        _, conflict, when = conflicts(robot.x, robot.y, goal, c.v_max, c.v_max, rows,
                                      c.conflict_clearance, c.plan_horizon,
                                      stop=c.yield_stop)
        acting = self._one_vortex([i for i in inside if conflict[i]], attended, when)
        vortices = []
        for i in acting:
            enc = self.encounters.get(keys[i])
            gamma = enc.gamma if enc is not None and enc.gamma is not None else sense
            vortices.append((i, axes[i][0], axes[i][1], gamma, k_rep, shapes[i]))
        use, cap = planned_speed(robot, goal, rows.tolist(), vortices, c, rates, self.limits,
                                 (distance, _speeds(humans)))
        return (acting if use else []), (math.inf if cap >= c.v_max else cap)

    def _filter(self, robot, command, heading, humans, growth, previous_steering, line,
                distance):
        """
        Apply the safety filter (core/safety_filter.py): (command, reason, clearance [m]).

        heading: the field's desired heading [rad]; growth: None or per human the widening
        rate [m/s] of its clearance, applied while at most guard_growth_max_humans humans are
        within reach (in a denser crowd widening every pedestrian leaves no plan but standing);
        distance: the humans' distances [m] from the walker (the scene's).
        """
        c = self.params.controller
        if growth is not None and not any(g > 0.0 for g in growth):
            growth = None
        cap = c.guard_growth_cap if growth is not None else 0.0
        # reach in plain floats: most steps nobody is within it, and no array is built
        slack = slacks(distance, _speeds(humans), c.safety_horizon, c.v_max)
        near = [k for k, s in enumerate(slack) if s <= c.safety_clearance + cap]
        if growth is not None and len(near) > c.guard_growth_max_humans:
            growth, cap = None, 0.0
            near = [k for k in near if slack[k] <= c.safety_clearance]
        if not near and line is None:
            return command, 'field', math.inf
        rows = np.array([(humans[k].x, humans[k].y, humans[k].vx, humans[k].vy) for k in near],
                        dtype=float).reshape(-1, 4)
        rate = None if growth is None else np.array([growth[k] for k in near], dtype=float)
        # with the goal line's plans, the conflict test's heading spread is the filter's, for
        # as few humans as the widening (a crowd spread so leaves no plan but standing)
        spread = (c.yield_heading_spread if line is not None
                  and len(near) <= c.guard_growth_max_humans else 0.0)
        out = safety_filter(robot, robot.speed, self._goal, command.v, command.omega, heading,
                            rows, rate, self.limits, c.k_theta, c.safety_clearance,
                            c.safety_horizon, cap, line, spread)
        if out.reason == 'field':
            return command, 'field', out.clearance
        if out.reason == 'line':
            # the goal line at its own speed: the field without the vortices, as it is
            self.steering = steering_angle(line[0], line[1], c.wheelbase, c.steering_max,
                                           previous_steering)
            return Command(line[0], line[1], self.steering), 'line', out.clearance
        self.steering = steering_angle(out.v, out.omega, c.wheelbase, c.steering_max,
                                       previous_steering)
        return Command(out.v, out.omega, self.steering), out.reason, out.clearance

    def _guard(self, robot, command, humans, growth, previous_steering, measures):
        """
        Apply the clearance guard (core/guard.py): (command, active, clearance kept [m]).

        The steering is recomputed for the guard's command.

        growth: None, or per human the widening rate [m/s] of its clearance (gain times its
        constant-velocity prediction error rate, core/prediction.py); measures: the humans'
        (distances [m], measured speeds [m/s]).
        """
        c = self.params.controller
        rows = [(h.x, h.y, h.vx, h.vy) for h in humans]
        v, omega, active, kept = guarded(robot, command.v, command.omega, rows, c.safety_clearance,
                                         c.safety_horizon, c.v_max, c.omega_max, c.turn_per_speed,
                                         growth=growth, growth_cap=c.guard_growth_cap,
                                         growth_max_humans=c.guard_growth_max_humans,
                                         slack=slacks(*measures, c.safety_horizon, c.v_max))
        if not active:
            return command, False, kept
        self.steering = steering_angle(v, omega, c.wheelbase, c.steering_max, previous_steering)
        return Command(v, omega, self.steering), True, kept


def _speeds(humans):
    """Speeds |v| [m/s] of the humans (the low-passed ones where the stage reads those)."""
    return [math.hypot(h.vx, h.vy) for h in humans]


def _cause_in(cause, scene):
    """Internals.cause with its human indices taken from the scene's to the step's input's."""
    if cause and isinstance(cause[0], int):        # a side: (human, gamma, ...)
        return (scene[cause[0]],) + cause[1:]
    if cause and cause[0] == 'yield':
        return ('yield', cause[1], tuple(scene[i] for i in cause[2]))
    return cause


def make_controller(params: Optional[Params] = None) -> ControllerBase:
    """Build the controller for params.controller.method: 'proposed', 'opinion' or 'ovals'."""
    params = params if params is not None else Params()
    cls = {'proposed': ProposedController, 'opinion': OpinionOnlyController,
           'ovals': OvalsOnlyController}[params.controller.method]
    return cls(params)
