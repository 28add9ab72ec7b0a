"""
Speed plan by rollout: yielding to several humans along the path the field will drive.

The conflict test (core/yielding.py) asks for one speed that keeps every human clear of the
straight line to the goal. With several humans that often fails because of one human no speed
clears (a head-on walker is passed, not waited for), and the walker then drives at full speed
into the vortex, across the others' paths. The plan instead predicts the closed loop itself:
from the walker's pose, the desired heading of the cone attraction plus the vortex of the
conflicting human (held axis and sense, its frame moving with the human), turn rate
sat(k_theta err) within omega_max and v tan(delta_max) / L, speed min(cap, v_max
max(cos err, 0)^p) but at least v_min, reached at the walker's accel_max [m/s^2]
(core/kinematics.controller_limits, as the safety filter steps it), integrated at STEP [s] for the
horizon T [s], each human walking at constant velocity. For each speed cap from v_max down to
v_min (CAPS of them), the walker's path without the vortex and with it:

    d(cap, vortex) = min_k min_h |p_r(t_k) - (p_h + v_h t_k)|                       [m]

The plan is the fastest cap whose path (without the vortex first) keeps d >= the plan
clearance; when none does, the one with the largest d (the fastest of equals, to the cm).
Waiting comes first: when the straight path at v_max does not keep the clearance, each slower
cap without the vortex is tried over the longer wait horizon T_w [s] (from 0.5 m/s down, a
walker at 0.2 m/s covers 0.8 m in 4 s: the horizon would end before it reaches the humans'
lines, and a wait that only ends in front of the next human would look clear), then
standing still (cap 0: creeping at v_min often meets the very stream it waits for); the first
wait that keeps the clearance is driven before any vortex is tried. A wait bets on each human
walking past as predicted: the plan waits only while every human in reach has kept to its
constant-velocity prediction (error rate, core/prediction.py, at most plan_wait_error_rate).
A rollout is one compiled kernel (core/jit.py, the oval field's kernels inside): about a
microsecond for 20 steps against a few humans, where the same loop in Python took ~30 us.
"""
import math

import numpy as np

from .guard import row_slacks
from .jit import kernel
from .kinematics import controller_limits
from .opinion import wrap
from .oval import bounded, world_field
from .scene import slacks

CAPS = 5            # speed caps tried, from v_max down to v_min
STEP = 0.2          # rollout time step [s]
VORTEX_COLUMNS = 13  # a vortex row: index, ex, ey, gamma, k_rep, then OvalShape.args (8)


@kernel('f8(f8, f8, f8, f8, f8, f8, f8[:, ::1], f8[:, ::1], f8, f8, f8, f8, f8, f8, f8, f8, '
        'f8, f8, f8, i8, f8)')
def least_distance(x, y, yaw, v, goal_x, goal_y, humans, vortices, cap, k_att, limit, v_max,
                   v_min, slowdown, omega_max, turn_per_speed, k_theta, goal_tolerance, accel,
                   steps, stop_at):
    """
    Least distance [m] to any human along the path predicted from (x, y, yaw, v) at cap [m/s].

    humans: (N, 4) rows (x, y, vx, vy) [m, m/s]; vortices: (V, VORTEX_COLUMNS) rows; the rest
    the controller's numbers of `rollout` (limit: the vortex bound [m/s], turn_per_speed
    [rad/m], inf: none; accel [m/s^2]); steps of STEP [s]; stops early as `rollout` does.
    """
    least = math.inf
    for k in range(1, steps + 1):
        t = (k - 1) * STEP
        gx, gy = goal_x - x, goal_y - y
        d = math.hypot(gx, gy)
        if d < goal_tolerance:
            break
        fx, fy = 0.0, 0.0
        for j in range(vortices.shape[0]):
            i = int(vortices[j, 0])
            f1, f2, _ = world_field(
                x, y, humans[i, 0] + humans[i, 2] * t, humans[i, 1] + humans[i, 3] * t,
                vortices[j, 1], vortices[j, 2], vortices[j, 3], vortices[j, 4], vortices[j, 5],
                vortices[j, 6], vortices[j, 7], vortices[j, 8], vortices[j, 9],
                vortices[j, 10], vortices[j, 11], vortices[j, 12])
            fx += f1
            fy += f2
        fx, fy = bounded(fx, fy, limit)
        err = wrap(math.atan2(k_att * gy / d + fy, k_att * gx / d + fx) - yaw)
        # a cap of 0 stands (the controller's yield stop); any other is at least v_min
        target = max(min(v_max * max(math.cos(err), 0.0) ** slowdown, cap),
                     v_min) if cap > 0.0 else 0.0
        v = min(target, v + accel * STEP) if target > v else max(target, v - accel * STEP)
        omega = max(-omega_max, min(omega_max, k_theta * err))
        if turn_per_speed < math.inf:
            omega = max(-v * turn_per_speed, min(v * turn_per_speed, omega))
        yaw += omega * STEP
        x += v * STEP * math.cos(yaw)
        y += v * STEP * math.sin(yaw)
        t += STEP
        for i in range(humans.shape[0]):
            dd = math.hypot(x - humans[i, 0] - humans[i, 2] * t,
                            y - humans[i, 1] - humans[i, 3] * t)
            if dd < least:
                least = dd
        if least < stop_at:
            break
    return least


def human_rows(humans):
    """Rows (x, y, vx, vy) [m, m/s] as the kernel's C-contiguous (N, 4) float array."""
    return np.ascontiguousarray(np.asarray(humans, dtype=float).reshape(-1, 4))


def vortex_rows(vortices):
    """(index, ex, ey, gamma, k_rep, OvalShape) tuples as the kernel's (V, 13) float array."""
    rows = [(i, ex, ey, gamma, k_rep) + shape.args
            for i, ex, ey, gamma, k_rep, shape in vortices]
    return np.array(rows, dtype=float).reshape(-1, VORTEX_COLUMNS)


def rollouts(robot, goal, c, limits=None):
    """
    Return least(humans, vortices, cap, horizon, stop_at=-inf): rollouts from this state.

    The walker's pose and speed, the goal and the controller's numbers bound once for the
    several rollouts of one plan; humans, vortices: human_rows and vortex_rows arrays;
    limits: the walker's (KinematicLimits; None: controller_limits(c)), for its acceleration.
    """
    limits = controller_limits(c) if limits is None else limits
    pose = (robot.x, robot.y, robot.yaw, math.hypot(robot.vx, robot.vy), goal[0], goal[1])
    numbers = (c.k_att, c.vortex_bound * c.k_att, c.v_max, c.v_min, c.heading_slowdown,
               c.omega_max, c.turn_per_speed, c.k_theta, c.goal_tolerance, limits.accel_max)

    def least(humans, vortices, cap, horizon, stop_at=-math.inf):
        return least_distance(*pose, humans, vortices, cap, *numbers,
                              int(round(horizon / STEP)), stop_at)
    return least


def rollout(robot, goal, humans, vortices, cap, c, horizon, stop_at=-math.inf):
    """
    Least distance [m] to any human along the predicted path at speed cap [m/s] (0: stand).

    robot: BodyState; goal (x, y) [m]; humans: rows (x, y, vx, vy) [m, m/s] at constant
    velocity; vortices: (row index, ex, ey, gamma, k_rep, shape) of each acting vortex, its
    frame moving with that human; c: ControllerParams; horizon [s]. Stops early at the goal,
    and as soon as the least distance is below stop_at [m] (then it only tells that it is).
    """
    return rollouts(robot, goal, c)(human_rows(humans), vortex_rows(vortices), cap, horizon,
                                    stop_at)


def in_reach(robot, humans, horizon, v_max, clearance, measures=None):
    """
    Return the rows (x, y, vx, vy) [indices] that may come within clearance [m] in horizon [s].

    core/guard.py's row_slacks <= clearance: the others cannot matter to the plan. measures:
    None, or (distance [m], speed [m/s]) of each row as already computed (core/scene.slacks).
    """
    slack = (row_slacks(robot, humans, horizon, v_max) if measures is None
             else slacks(*measures, horizon, v_max))
    return [k for k, s in enumerate(slack) if s <= clearance]


def speed_caps(c):
    """Return the speed caps [m/s] the plan tries, CAPS of them from c.v_max down to c.v_min."""
    return [c.v_max - (c.v_max - c.v_min) * n / (CAPS - 1) for n in range(CAPS)]


def planned_speed(robot, goal, humans, vortices, c, rates=None, limits=None, measures=None):
    """
    Return (vortex acts, speed cap [m/s], 0: stand) of the plan.

    Caps from c.v_max down to c.v_min: v_max without the vortices; with
    c.plan_wait_horizon > 0 each slower cap without them over that horizon, then standing
    (waiting), while every human within reach has a prediction error rate (rates [m/s] per
    human; None: unknown, no waits) of at most c.plan_wait_error_rate; then at
    each cap the path without the vortices, then with them (when there are any); the first
    whose rollout keeps c.plan_clearance from every human within reach (over c.plan_horizon
    but for the waits) is the plan, else the one that keeps the most over c.plan_horizon (see
    the module docstring). limits: the walker's as the controller holds them (None:
    controller_limits(c)); measures: None, or the rows' (distances [m], speeds [m/s]) as the
    step already has them.
    """
    near = in_reach(robot, humans, c.plan_horizon, c.v_max, c.plan_clearance, measures)
    rows = human_rows([humans[k] for k in near])
    none = vortex_rows([])
    caps = speed_caps(c)
    least = rollouts(robot, goal, c, limits)
    straight = least(rows, none, caps[0], c.plan_horizon)
    if straight >= c.plan_clearance:
        return False, caps[0]
    if c.plan_wait_horizon > 0.0 and rates is not None:
        reach = in_reach(robot, humans, c.plan_wait_horizon, c.v_max, c.plan_clearance,
                         measures)
        if all(rates[k] <= c.plan_wait_error_rate for k in reach):
            waited = human_rows([humans[k] for k in reach])
            for cap in caps[1:] + [0.0]:
                if least(waited, none, cap, c.plan_wait_horizon,
                         c.plan_clearance) >= c.plan_clearance:
                    return False, cap
    index = {k: j for j, k in enumerate(near)}
    acting = vortex_rows([(index[v[0]],) + tuple(v[1:]) for v in vortices if v[0] in index])
    safest = (round(straight, 2), False, caps[0])
    for cap in caps:
        # a vortex whose human is out of reach leaves the path as without it: not tried again
        for use in ((False, True) if len(acting) else (False,)):
            if cap == caps[0] and not use:
                continue            # the straight path at v_max, rolled out above
            # a path already closer than the clearest so far (and than the clearance: the
            # clearest so far may round up to it) cannot be chosen: stop it there
            d = least(rows, acting if use else none, cap, c.plan_horizon,
                      min(safest[0] + 0.005, c.plan_clearance))
            if d >= c.plan_clearance:
                return use, cap
            if round(d, 2) > safest[0]:
                safest = (round(d, 2), use, cap)
    return safest[1:]
