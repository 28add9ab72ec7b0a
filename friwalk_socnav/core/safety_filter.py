"""
Safety filter: one sampling-based predictive filter on the field's command (no ROS).

Every candidate is a plan (v [m/s], psi [rad]): command the speed v and follow the heading psi
with the controller's heading law omega = sat(k_theta wrap(psi - theta)), for the horizon T
[s], through the simulation's own kinematics step (core/kinematics.heading_rollout: the
acceleration, turn-rate and front-steering limits). The candidates are the field's plan
(v_f, theta_d) with its speed capped at CAP_SHARES of v_f, down to standstill, and swerves:
SWERVE_SPEEDS shares of v_max toward the headings theta + SWERVE_HEADINGS (turn, then walk
straight). Every human is predicted at constant velocity, its distance less min(g r t, cap)
at prediction time t, r [m/s] being how wrong its constant-velocity prediction has been
(core/prediction.py). A candidate's clearance is

    d_k = min_h min_t ( |p_k(t) - p_h - v_h t| - min(g r_h t, cap) )                     [m]

and the one cost, lexicographic: (1) min(d_k, R) the most (within TIE), R the clearance;
(2) the closest to the field's command, ((v - v_f)/v_max)^2 + ((omega - omega_f)/omega_max)^2
with omega the turn rate the plan commands now;
(3) the most progress: the least distance to the goal at the horizon. When the field's own
plan keeps every human R away its command is driven as it is ('field'); else the winner's
reason is 'filter:slow' (the field's heading, slower), 'filter:stop' (standstill) or
'filter:swerve' (another heading).

With safety 'filter_line' (line_filter) the filter also takes over the conflict test and the
speed plan: the goal line's plans (the field without the vortices, yielding by speed down to
standing) come before every other plan in the cost, judged over one longer horizon
(doc/tuning.md, "The filter alone").

The rollouts (field_rollout, kinematics.heading_rollout) and the clearances are compiled
kernels (core/jit.py); choosing among the plans is numpy.
"""
import math
from typing import NamedTuple

import numpy as np

from .jit import kernel
from .kinematics import heading_rollout, KinematicLimits, unicycle_advance
from .opinion import wrap
from .yielding import turned

CAP_SHARES = np.array([1.0, 0.75, 0.5, 0.25, 0.0])          # of the field's speed
SWERVE_SPEEDS = np.array([0.25, 0.5, 0.75, 1.0])            # of v_max
SWERVE_HEADINGS = np.radians([0.0, -20.0, 20.0, -45.0, 45.0, -70.0, 70.0, -90.0, 90.0])
ARC_TURNS = np.linspace(-1.0, 1.0, 9)     # arcs: of the turn-rate limit at their speed
TIE = 0.01          # clearances within this of the best count as equal [m]
STEP = 0.2          # rollout step [s]


class Filtered(NamedTuple):
    """The filter's output: the command to drive and why."""

    v: float                # [m/s]
    omega: float            # [rad/s]
    reason: str             # 'field', 'filter:slow', 'filter:stop', 'filter:swerve'
    clearance: float        # predicted d of the plan chosen [m] (inf: nobody in reach)
    heading: float          # heading psi of the plan chosen [rad]


def wrap_array(a):
    """Angles [rad] wrapped to [-pi, pi)."""
    return np.mod(np.asarray(a, dtype=float) + math.pi, 2.0 * math.pi) - math.pi


def candidates(v_f, heading_f, yaw, limits, around=None):
    """
    Return the plans (v [m/s], psi [rad], omega [rad/s]), arrays (K,).

    The field's at CAP_SHARES, the heading swerves (SWERVE_HEADINGS about the yaw, or about
    the heading `around` [rad] when given), then the arcs (psi NaN: constant omega,
    ARC_TURNS of the turn-rate limit at that speed).
    """
    around = yaw if around is None else around
    n, m = len(SWERVE_HEADINGS), len(ARC_TURNS)
    speeds = SWERVE_SPEEDS * limits.v_max
    arc_v = np.repeat(speeds, m)
    limit = np.full_like(arc_v, limits.omega_max)
    if limits.steering_limited:
        limit = np.minimum(limit, arc_v * math.tan(limits.steering_max) / limits.wheelbase)
    v = np.concatenate((CAP_SHARES * v_f, np.repeat(speeds, n), arc_v))
    psi = np.concatenate((np.full(len(CAP_SHARES), heading_f),
                          around + np.tile(SWERVE_HEADINGS, len(speeds)),
                          np.full(len(arc_v), np.nan)))
    omega = np.concatenate((np.zeros(len(CAP_SHARES) + n * len(speeds)),
                            np.tile(ARC_TURNS, len(speeds)) * limit))
    return v, psi, omega


@kernel('UniTuple(f8[:, ::1], 2)(f8, f8, f8, f8, f8, f8, f8, f8, i8, f8, f8, f8, f8, f8, f8, '
        'b1)')
def _field_path(x, y, yaw, v, v_f, heading_f, k_theta, dt, steps, v_min, v_max, accel_max,
                omega_max, steering_max, wheelbase, steering_limited):
    """field_rollout on plain numbers (the limits as KinematicLimits' fields)."""
    px, py = np.empty((1, steps)), np.empty((1, steps))
    for n in range(steps):
        x, y, yaw, v_new = unicycle_advance(x, y, yaw, v, v_f, k_theta * wrap(heading_f - yaw),
                                            dt, v_min, v_max, accel_max, omega_max,
                                            steering_max, wheelbase, steering_limited)
        # the speed as the next unicycle_step reads it from the state: |(v cos, v sin)|
        v = math.hypot(v_new * math.cos(yaw), v_new * math.sin(yaw))
        px[0, n], py[0, n] = x, y
    return px, py


def field_rollout(robot, v0, v_f, heading_f, k_theta, dt, steps, limits):
    """
    Positions [m] of the field's plan, (1, steps) each: unicycle_step repeated (compiled).

    The plan commands v_f [m/s] and omega = k_theta wrap(heading_f - yaw) every dt [s],
    stepped by unicycle_advance as the simulation steps the walker (heading_rollout, for the
    other plans, has the speed ramp in closed form).
    """
    return _field_path(robot.x, robot.y, robot.yaw, v0, v_f, heading_f, k_theta, dt,
                       int(steps), limits.v_min, limits.v_max, limits.accel_max,
                       limits.omega_max, limits.steering_max, limits.wheelbase,
                       limits.steering_limited)


def first_turn(v, psi, arc_omega, omega_f, yaw, k_theta, limits):
    """
    Turn rate [rad/s] each plan commands now: (K,), within omega_max and the front steering.

    The field's own turn rate at the caps, k_theta wrap(psi - yaw) for a held heading, the
    arc's omega for an arc; then within min(omega_max, v tan(steering_max) / L) at its v.
    """
    first = np.where(np.isnan(psi), arc_omega, k_theta * wrap_array(psi - yaw))
    first[:len(CAP_SHARES)] = omega_f
    limit = np.full_like(v, limits.omega_max)
    if limits.steering_limited:
        limit = np.minimum(limit, v * (math.tan(limits.steering_max) / limits.wheelbase))
    return np.minimum(np.maximum(first, -limit), limit)


@kernel('f8[::1](f8[:, ::1], f8[:, ::1], f8[:, ::1], f8[::1], f8[::1], f8)')
def _path_clearances(px, py, humans, times, margin_rate, margin_cap):
    """Clearances on C-contiguous float arrays; margin_rate empty: no widening."""
    plans, n_times, n_humans = px.shape[0], times.shape[0], humans.shape[0]
    widened = margin_rate.shape[0] > 0
    out = np.empty(plans)
    for k in range(plans):
        least = math.inf
        for n in range(n_humans):
            for j in range(n_times):
                dx = px[k, j] - (humans[n, 0] + humans[n, 2] * times[j])
                dy = py[k, j] - (humans[n, 1] + humans[n, 3] * times[j])
                d = math.sqrt(dx * dx + dy * dy)
                if widened:
                    d = d - min(margin_rate[n] * times[j], margin_cap)
                if d < least:
                    least = d
        out[k] = least
    return out


NO_RATES = np.zeros(0)


def clearances(px, py, humans, times, margin_rate=None, margin_cap=0.0):
    """
    d_k [m] of each rollout (K, S) against humans (N, 4) at constant velocity: array (K,).

    margin_rate: None or (N,) widening rates g r [m/s], each distance less min(g r t, cap).
    A compiled kernel (core/jit.py); +inf with no human.
    """
    rates = margin_rate
    if rates is None or not np.any(np.asarray(rates) > 0.0):
        rates = NO_RATES
    return _path_clearances(np.ascontiguousarray(px, dtype=float),
                            np.ascontiguousarray(py, dtype=float),
                            np.ascontiguousarray(humans, dtype=float).reshape(-1, 4),
                            np.ascontiguousarray(times, dtype=float).reshape(-1),
                            np.ascontiguousarray(rates, dtype=float).reshape(-1),
                            float(margin_cap))


def _steps(horizon, v0, limits):
    """Return (steps, dt [s], times (steps,) [s], v0 clipped to the limits [m/s]) of a horizon."""
    steps = max(1, int(round(horizon / STEP)))
    dt = horizon / steps
    return steps, dt, dt * np.arange(1, steps + 1), min(max(v0, limits.v_min), limits.v_max)


def _rolled_out(robot, v0, plans, k_theta, grid, limits, first_clear, people, clearance):
    """
    Roll out the plans after the first (already rolled out, clearance first_clear [m]).

    plans: (v, psi, arc_omega, turn cap or None) arrays (K,); grid: (dt [s], steps, times
    [s]); people: (humans (N, 4), margin_rate, margin_cap). Returns (clearance (K,) [m],
    end x (K,), end y (K,) [m], NaN for the first, whether each is among the clearest (K,)).
    """
    v, psi, arc_omega, cap = plans
    dt, steps, times = grid
    humans, margin_rate, margin_cap = people
    px, py = heading_rollout(robot.x, robot.y, robot.yaw, v0, v[1:], psi[1:], k_theta, dt,
                             steps, limits, arc_omega[1:], None if cap is None else cap[1:])
    clear = np.concatenate(([first_clear], clearances(px, py, humans, times, margin_rate,
                                                      margin_cap)))
    capped = np.minimum(clear, clearance)
    return (clear, np.concatenate(([np.nan], px[:, -1])), np.concatenate(([np.nan], py[:, -1])),
            capped >= capped.max() - TIE)


def safety_filter(robot, v0, goal, v_f, omega_f, heading_f, humans, margin_rate,
                  limits: KinematicLimits, k_theta, clearance, horizon, margin_cap, line=None,
                  spread=0.0):
    """
    Filter the field's command (v_f [m/s], omega_f [rad/s], heading theta_d [rad]): a Filtered.

    robot: BodyState (pose); v0: its current speed [m/s]; goal (x, y) [m]; humans: array
    (N, 4) x, y, vx, vy of the humans within reach (world frame, m and m/s); margin_rate: None
    or (N,) widening rate g r [m/s] of each; limits: the walker's (core/kinematics.py);
    k_theta [1/s] the heading gain; clearance R [m]; horizon T [s]; margin_cap [m] the
    largest widening. line: None, or (v_g [m/s], omega_g [rad/s], psi_g [rad]) the field's
    command without the vortices (the goal line): its plans at CAP_SHARES of v_g come before
    every other plan in the cost, each human also predicted with its heading turned by
    +-spread [rad] (see line_filter).
    """
    if line is not None:
        return line_filter(robot, v0, goal, (v_f, omega_f, heading_f), line, humans,
                           margin_rate, limits, k_theta, clearance, horizon, margin_cap, spread)
    if len(humans) == 0:
        return Filtered(v_f, omega_f, 'field', math.inf, heading_f)
    steps, dt, times, v0 = _steps(horizon, v0, limits)
    # the field's own plan first, through the simulation's own step (a kernel): most steps
    # it keeps R, and nothing else is rolled out
    px, py = field_rollout(robot, v0, v_f, heading_f, k_theta, dt, steps, limits)
    field = float(clearances(px, py, humans, times, margin_rate, margin_cap)[0])
    if field >= clearance:
        return Filtered(v_f, omega_f, 'field', field, heading_f)
    v, psi, arc_omega = candidates(v_f, heading_f, robot.yaw, limits)
    clear, px_end, py_end, best = _rolled_out(
        robot, v0, (v, psi, arc_omega, None), k_theta, (dt, steps, times), limits, field,
        (humans, margin_rate, margin_cap), clearance)
    # an arc's heading: where it points halfway through the horizon
    planned = np.where(np.isnan(psi), robot.yaw + 0.5 * arc_omega * horizon, psi)
    first = first_turn(v, psi, arc_omega, omega_f, robot.yaw, k_theta, limits)
    closeness = ((v - v_f) / limits.v_max) ** 2 + ((first - omega_f) / limits.omega_max) ** 2
    closeness = np.round(closeness, 6)
    left = np.hypot(goal[0] - px_end, goal[1] - py_end)
    left[0] = -math.inf         # the field's plan itself wins any tie it is in
    k = int(np.lexsort((left, closeness, ~best))[0])
    if k == 0:
        return Filtered(v_f, omega_f, 'field', float(clear[0]), heading_f)
    if k < len(CAP_SHARES):
        reason = 'filter:stop' if CAP_SHARES[k] == 0.0 or v_f <= 0.0 else 'filter:slow'
    else:
        reason = 'filter:swerve'
    return Filtered(float(v[k]), float(first[k]), reason, float(clear[k]), float(planned[k]))


def line_filter(robot, v0, goal, field, line, humans, margin_rate, limits, k_theta,
                clearance, horizon, margin_cap, spread=0.0):
    """
    Filter with the goal line's plans ahead of the field's in the cost: return a Filtered.

    field, line: (v [m/s], omega [rad/s], psi [rad]) of the field's command and of the field
    without the vortices (the walker's plan straight at the goal); spread [rad]: each human is
    predicted at its velocity and, with spread > 0, also at it turned by +-spread. The plans
    are the goal line's at CAP_SHARES of v_g (yielding by speed, down to standing), then the
    field's set (candidates): its swerves about psi_g, its arcs turning only until they head
    across the goal line (psi_g +- 90 deg, held from there). The cost, lexicographic: (1)
    min(d_k, R) the most (within TIE); (2) a goal line plan before any other, the fastest
    first, the others the closest to the field's command; (3) the most progress. When the goal
    line's plan at v_g keeps R it is driven as it is ('line') and nothing else is rolled out;
    else the winner's reason is 'line' (the goal line at v_g), 'filter:slow' / 'filter:stop'
    (the goal line's or the field's heading, slower / standing), 'field' (the field's own plan)
    or 'filter:swerve'.
    """
    v_g, omega_g, psi_g = line
    if len(humans) == 0:
        return Filtered(v_g, omega_g, 'line', math.inf, psi_g)
    if spread > 0.0:
        # each human also walking with its heading turned by +-spread: a wait bets on the
        # human keeping its course, and so does every other plan
        humans = np.vstack((humans, turned(humans, spread), turned(humans, -spread)))
        if margin_rate is not None:
            margin_rate = np.tile(margin_rate, 3)
    steps, dt, times, v0 = _steps(horizon, v0, limits)
    px, py = field_rollout(robot, v0, v_g, psi_g, k_theta, dt, steps, limits)
    first_line = float(clearances(px, py, humans, times, margin_rate, margin_cap)[0])
    if first_line >= clearance:
        return Filtered(v_g, omega_g, 'line', first_line, psi_g)
    v_f, omega_f, heading_f = field
    n_line = len(CAP_SHARES)
    v, psi, arc_omega = candidates(v_f, heading_f, robot.yaw, limits, psi_g)
    v = np.concatenate((CAP_SHARES * v_g, v))
    psi = np.concatenate((np.full(n_line, psi_g), psi))
    arc_omega = np.concatenate((np.zeros(n_line), arc_omega))
    # an arc turns at its rate only until it heads across the goal line (psi_g +- 90 deg),
    # then holds that heading: over a long horizon a constant turn curls back toward where
    # the walker came from, and re-planned every step it spins the walker round
    cap = np.full(len(v), np.inf)
    arc = np.isnan(psi)
    cap[arc] = np.abs(arc_omega[arc])
    psi[arc] = np.where(arc_omega[arc] > 0.0, psi_g + 0.5 * math.pi,
                        np.where(arc_omega[arc] < 0.0, psi_g - 0.5 * math.pi, robot.yaw))
    clear, px_end, py_end, best = _rolled_out(
        robot, v0, (v, psi, arc_omega, cap), k_theta, (dt, steps, times), limits, first_line,
        (humans, margin_rate, margin_cap), clearance)
    planned = np.where(np.isnan(psi), robot.yaw + 0.5 * arc_omega * horizon, psi)
    first = first_turn(v[n_line:], psi[n_line:], arc_omega[n_line:], omega_f, robot.yaw,
                       k_theta, limits)
    first_l = first_turn(v[:n_line], psi[:n_line], arc_omega[:n_line], omega_g, robot.yaw,
                         k_theta, limits)
    first_l[0] = omega_g
    first = np.concatenate((first_l, first))
    first = np.minimum(np.maximum(first, -cap), cap)
    closeness = ((v - v_f) / limits.v_max) ** 2 + ((first - omega_f) / limits.omega_max) ** 2
    closeness = np.round(closeness, 6)
    closeness[:n_line] = np.arange(n_line)          # the goal line: the fastest first
    tier = np.concatenate((np.zeros(n_line), np.ones(len(v) - n_line)))
    left = np.hypot(goal[0] - px_end, goal[1] - py_end)
    left[0] = -math.inf
    left[n_line] = -math.inf    # the field's own plan wins any tie it is in among its set
    k = int(np.lexsort((left, closeness, tier, ~best))[0])
    if k == 0:
        return Filtered(v_g, omega_g, 'line', float(clear[0]), psi_g)
    if k == n_line:
        return Filtered(v_f, omega_f, 'field', float(clear[k]), heading_f)
    if k < 2 * n_line:     # the goal line's or the field's heading, slower
        reason = 'filter:stop' if v[k] <= 0.0 else 'filter:slow'
    else:
        reason = 'filter:swerve'
    return Filtered(float(v[k]), float(first[k]), reason, float(clear[k]), float(planned[k]))
