"""
Safety filter: one sampling-based predictive filter on the field's command (numpy only).

Candidates, each a constant command (v [m/s], omega [rad/s]) driven for the horizon T [s]:
the field's command (v_f, omega_f) with its speed capped at CAP_SHARES of it, down to
standstill, and turning arcs: SWERVE_SPEEDS shares of v_max times TURN_SHARES of the turn
rate the front steering allows at that speed. Each is rolled out with the simulation's own
kinematics step (core/kinematics.unicycle_rollout: the acceleration, turn-rate and steering
limits), and every human is predicted at constant velocity, its distance widened by
min(g r t, cap) at prediction time t, r [m/s] being how wrong its constant-velocity
prediction has been (core/prediction.py). A candidate's clearance is

    d_k = min_h min_t ( |p_k(t) - p_h - v_h t| - min(g r_h t, cap) )                     [m]

and the one cost, lexicographic: (1) min(d_k, R) the most (within TIE), R the clearance;
(2) the closest to the field's command, ((v - v_f)/v_max)^2 + ((omega - omega_f)/omega_max)^2;
(3) the most progress toward the goal at the horizon. The field's own command keeps every
human R away: it is driven as it is ('field'); else the winner's reason is 'filter:slow' (a
slower field command), 'filter:stop' (standstill) or 'filter:swerve' (an arc).
"""
import functools
import math
from typing import NamedTuple

import numpy as np

from .kinematics import KinematicLimits, unicycle_rollout

CAP_SHARES = np.array([1.0, 0.75, 0.5, 0.25, 0.0])      # of the field's speed
SWERVE_SPEEDS = np.array([0.25, 0.5, 0.75, 1.0])        # of v_max
TURN_SHARES = np.linspace(-1.0, 1.0, 9)                 # of the turn-rate limit at that speed
TIE = 0.01          # clearances within this of the best count as equal [m]
STEP = 0.2          # rollout step [s]


class Filtered(NamedTuple):
    """The filter's output: the command to drive and why."""

    v: float                # [m/s]
    omega: float            # [rad/s]
    reason: str             # 'field', 'filter:slow', 'filter:stop', 'filter:swerve'
    clearance: float        # predicted d of the command chosen [m] (inf: nobody in reach)


@functools.lru_cache(maxsize=8)
def _swerves(v_max, omega_max, turn_per_speed):
    """Speeds and turn rates (M,) of the turning arcs (cached, read-only)."""
    speeds = np.repeat(SWERVE_SPEEDS * v_max, len(TURN_SHARES))
    limits = np.minimum(omega_max, speeds * turn_per_speed)
    turns = np.tile(TURN_SHARES, len(SWERVE_SPEEDS)) * limits
    speeds.flags.writeable = False
    turns.flags.writeable = False
    return speeds, turns


def in_reach(dist, speed, horizon, v_max, radius):
    """Which humans may come within radius [m] in horizon [s]: bool (N,) (both walking straight)."""
    return dist - horizon * (v_max + speed) <= radius


def safety_filter(robot, v0, goal, v_f, omega_f, humans, margin_rate, limits: KinematicLimits,
                  clearance, horizon, margin_cap):
    """
    Filter the field's command (v_f [m/s], omega_f [rad/s]): return a Filtered.

    robot: BodyState (pose); v0: its current speed [m/s]; goal (x, y) [m]; humans: array
    (N, 4) x, y, vx, vy of the humans within reach (world frame, m and m/s); margin_rate: (N,)
    widening rate g r [m/s] of each; limits: the walker's (core/kinematics.py); clearance R
    [m]; horizon T [s]; margin_cap [m] the largest widening.
    """
    if len(humans) == 0:
        return Filtered(v_f, omega_f, 'field', math.inf)
    steps = max(1, int(round(horizon / STEP)))
    dt = horizon / steps
    turn_per_speed = (math.tan(limits.steering_max) / limits.wheelbase
                      if limits.steering_limited else math.inf)
    sv, sw = _swerves(limits.v_max, limits.omega_max, turn_per_speed)
    n_caps = len(CAP_SHARES)
    v = np.concatenate((CAP_SHARES * v_f, sv))
    w = np.concatenate((np.full(n_caps, omega_f), sw))
    px, py = unicycle_rollout(robot.x, robot.y, robot.yaw, min(max(v0, limits.v_min),
                                                               limits.v_max),
                              v, w, dt, steps, limits)
    t = dt * np.arange(1, steps + 1)
    hx = humans[:, 0, None] + humans[:, 2, None] * t            # (N, S)
    hy = humans[:, 1, None] + humans[:, 3, None] * t
    dx = px[:, None, :] - hx[None]
    dy = py[:, None, :] - hy[None]
    d = np.sqrt(dx * dx + dy * dy)                              # (K, N, S)
    if margin_rate is not None and np.any(margin_rate > 0.0):
        d = d - np.minimum(margin_rate[:, None] * t[None, :], margin_cap)[None]
    clear = d.min(axis=(1, 2))
    if clear[0] >= clearance:
        return Filtered(v_f, omega_f, 'field', float(clear[0]))
    capped = np.minimum(clear, clearance)
    best = capped >= capped.max() - TIE
    closeness = ((v - v_f) / limits.v_max) ** 2 + ((w - omega_f) / limits.omega_max) ** 2
    closeness = np.round(closeness, 6)
    left = np.hypot(goal[0] - px[:, -1], goal[1] - py[:, -1])
    order = np.lexsort((left, closeness, ~best))
    k = int(order[0])
    if k == 0:
        reason = 'field'
    elif k < n_caps:
        reason = 'filter:stop' if CAP_SHARES[k] == 0.0 or v_f <= 0.0 else 'filter:slow'
    else:
        reason = 'filter:swerve'
    return Filtered(float(v[k]), float(w[k]), reason, float(clear[k]))
