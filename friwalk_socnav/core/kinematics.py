"""
FriWalk kinematics: unicycle with speed, acceleration and turn-rate limits (Algorithm 1 step 8).

The walker's rear axle moves as a unicycle (x, y, yaw); the front wheels are steered, and the
steering angle of the bicycle model with wheelbase L is delta = atan(L omega / v).
"""
from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

from .jit import kernel
from .opinion import wrap
from .types import BodyState


@dataclass(frozen=True)
class KinematicLimits:
    """Physical limits of the simulated walker (SI units)."""

    v_max: float = 0.7          # forward speed limit [m/s]
    v_min: float = 0.0          # least forward speed [m/s] (the walker does not reverse)
    accel_max: float = 1.0      # |dv/dt| limit [m/s^2]
    omega_max: float = 1.2      # |turn rate| limit [rad/s]
    steering_max: float = 1.2   # |front steering angle| limit [rad]
    wheelbase: float = 0.6      # L [m]
    steering_limited: bool = False   # |omega| <= v tan(steering_max) / L (front-steered)


# The FriWalk as every evaluation simulates it, whatever drives it: front-steered, so it turns
# at most v tan(steering_max) / L and never on the spot. The one place to change the walker.
FRIWALK_LIMITS = KinematicLimits(steering_limited=True)


def controller_limits(c) -> KinematicLimits:
    """
    Return the walker as the controller's predictions model it, from ControllerParams `c`.

    Its speed, turn-rate and steering limits are the controller's parameters (v_max, omega_max,
    steering_max, wheelbase, steering_turn_limit), it does not reverse (v_min 0), and it changes
    speed at the FriWalk's accel_max [m/s^2]: the safety filter steps it, the speed plan rolls
    it out (core/speed_plan.py).
    """
    return KinematicLimits(v_max=c.v_max, v_min=0.0, accel_max=FRIWALK_LIMITS.accel_max,
                           omega_max=c.omega_max, steering_max=c.steering_max,
                           wheelbase=c.wheelbase, steering_limited=c.steering_turn_limit)


SINC_SERIES_BELOW = 1e-4
"""|x| [rad] below which sinc(x) is its series 1 - x^2/6 (truncation error < x^4/120 < 1e-18)."""


@kernel('f8(f8)')
def sinc(x: float) -> float:
    """
    Return sin(x) / x, 1 at x = 0, accurate to a few ulp for every x (compiled, core/jit.py).

    sin(x) / x itself is accurate for any x != 0 in floating point; the series below
    SINC_SERIES_BELOW only spares the division where x is 0 or denormal. What loses digits is
    the other form of the arc, v / omega (sin(yaw + omega dt) - sin(yaw)): a difference of two
    nearly equal sines scaled by 1 / omega, whose relative error grows as 1 / (omega dt).
    """
    if abs(x) < SINC_SERIES_BELOW:
        return 1.0 - x * x / 6.0
    return math.sin(x) / x


def sinc_array(x):
    """Elementwise `sinc` of an array (same series below SINC_SERIES_BELOW); returns an array."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < SINC_SERIES_BELOW
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 - x * x / 6.0, np.sin(safe) / safe)


@kernel('UniTuple(f8, 4)(f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, b1)')
def unicycle_advance(x, y, yaw0, v0, v_cmd, omega_cmd, dt, v_min, v_max, accel_max,
                     omega_max, steering_max, wheelbase, steering_limited):
    """
    unicycle_step on plain numbers: the new (x [m], y [m], yaw [rad], v [m/s]).

    v0 [m/s] the current speed; the limits as KinematicLimits' fields (compiled, core/jit.py).
    """
    dv = max(-accel_max * dt, min(accel_max * dt, v_cmd - v0))
    v = max(v_min, min(v_max, v0 + dv))
    w_max = omega_max
    if steering_limited:
        w_max = min(w_max, v * math.tan(steering_max) / wheelbase)
    w = max(-w_max, min(w_max, omega_cmd))
    half = 0.5 * w * dt
    chord = v * dt * sinc(half)
    return (x + chord * math.cos(yaw0 + half), y + chord * math.sin(yaw0 + half),
            wrap(yaw0 + w * dt), v)


def unicycle_step(state: BodyState, v_cmd: float, omega_cmd: float, dt: float,
                  limits: KinematicLimits = KinematicLimits(),
                  v_prev: Optional[float] = None) -> BodyState:
    """
    Advance a unicycle by dt [s] under the commanded (v [m/s], omega [rad/s]).

    The speed is rate-limited by accel_max from v_prev (the current speed; default the state's
    speed) and clipped to [v_min, v_max]; omega is clipped to omega_max and, with
    steering_limited, to what the front steering allows at the new speed,
    v tan(steering_max) / L (a front-steered walker cannot turn on the spot). Exact
    integration on an arc for constant (v, omega). Returns the new BodyState (velocity filled
    in, stamp + dt).
    """
    v0 = state.speed if v_prev is None else v_prev
    x, y, yaw, v = unicycle_advance(state.x, state.y, state.yaw, v0, v_cmd, omega_cmd, dt,
                                    limits.v_min, limits.v_max, limits.accel_max,
                                    limits.omega_max, limits.steering_max, limits.wheelbase,
                                    limits.steering_limited)
    return BodyState(x, y, yaw, v * math.cos(yaw), v * math.sin(yaw), state.stamp + dt)


def steering_angle(v: float, omega: float, wheelbase: float, steering_max: float,
                   previous: float = 0.0) -> float:
    """
    Front steering angle of the bicycle model, delta = atan(L omega / v) [rad], saturated.

    At v = 0 the angle is undefined: hold the previous one.
    """
    if abs(v) < 1e-6:
        return previous
    return max(-steering_max, min(steering_max, math.atan(wheelbase * omega / v)))


def heading_rollout(x: float, y: float, yaw: float, v0: float, v_cmd, heading, k_theta: float,
                    dt: float, steps: int, limits: KinematicLimits = KinematicLimits(),
                    omega=None, turn_cap=None):
    """
    Positions [m] of the walker holding K (speed, heading) plans: px, py arrays (K, steps).

    Each plan commands the speed v_cmd [m/s] and the turn rate of the controller's heading
    law, omega = k_theta wrap(heading - yaw) [rad/s], every dt [s] for `steps` unicycle_step's
    (the simulation's step, its limits included) from the pose (x, y, yaw) [m, rad] at speed
    v0 [m/s] in [v_min, v_max]. v_cmd, heading: arrays (K,); omega: None or (K,) constant turn
    rates [rad/s] commanded instead where heading is NaN (an arc). The speed ramp is in closed
    form, v_n = clip(v0 + sign(v_cmd - v0) min(accel_max dt n, |v_cmd - v0|)), the heading
    law is stepped, each step an exact arc. turn_cap: None or (K,) a held heading's own
    turn-rate limit [rad/s] (inf: none), within the walker's. A compiled kernel
    (_heading_paths, core/jit.py), in the order of operations of numpy's cumulative sums.
    """
    v_cmd = np.ascontiguousarray(v_cmd, dtype=float).reshape(-1)
    heading = np.ascontiguousarray(heading, dtype=float).reshape(-1)
    omega = np.zeros(len(v_cmd)) if omega is None else \
        np.ascontiguousarray(omega, dtype=float).reshape(-1)
    turn_cap = np.full(len(v_cmd), math.inf) if turn_cap is None else \
        np.ascontiguousarray(turn_cap, dtype=float).reshape(-1)
    return _heading_paths(x, y, yaw, v0, v_cmd, heading, omega, turn_cap, k_theta, dt,
                          int(steps), limits.v_min, limits.v_max, limits.accel_max,
                          limits.omega_max, limits.steering_max, limits.wheelbase,
                          limits.steering_limited)


@kernel('UniTuple(f8[:, ::1], 2)(f8, f8, f8, f8, f8[::1], f8[::1], f8[::1], f8[::1], f8, f8, '
        'i8, f8, f8, f8, f8, f8, f8, b1)')
def _heading_paths(x, y, yaw, v0, v_cmd, heading, omega, turn_cap, k_theta, dt, steps, v_min,
                   v_max, accel_max, omega_max, steering_max, wheelbase, steering_limited):
    """heading_rollout on plain numbers and arrays (K,); returns px, py (K, steps)."""
    plans = v_cmd.shape[0]
    px, py = np.empty((plans, steps)), np.empty((plans, steps))
    ramp = accel_max * dt
    turn_per_speed = math.tan(steering_max) / wheelbase
    for k in range(plans):
        gap = v_cmd[k] - v0
        sign = 1.0 if gap > 0.0 else (-1.0 if gap < 0.0 else 0.0)
        cur = yaw               # the heading the law steers from
        turned = 0.0            # the sum of the turns, and of the chords' offsets, so far
        sx, sy = 0.0, 0.0
        for j in range(steps):
            # the speed ramp in closed form, v_n = clip(v0 + sign min(a dt n, |gap|))
            v = min(max(v0 + sign * min(ramp * (j + 1.0), abs(gap)), v_min), v_max)
            w_max = omega_max
            if steering_limited:
                w_max = min(w_max, v * turn_per_speed)
            if math.isnan(heading[k]):
                w = min(max(omega[k], -w_max), w_max)
            else:
                limit = min(w_max, turn_cap[k])
                err = np.mod(heading[k] - cur + math.pi, 2.0 * math.pi) - math.pi
                w = min(max(k_theta * err, -limit), limit)
                cur = cur + w * dt
            step_turn = w * dt
            turned += step_turn
            before = yaw + turned - step_turn       # yaw before the step (as numpy's cumsum)
            half = 0.5 * step_turn
            chord = v * dt * sinc(half)
            sx += chord * math.cos(before + half)
            sy += chord * math.sin(before + half)
            px[k, j], py[k, j] = x + sx, y + sy
    return px, py


def command_path(state: BodyState, v_cmd: float, omega_cmd: float, horizon: float, dt: float,
                 limits: KinematicLimits = KinematicLimits()):
    """
    Positions [m] of the walker holding the command (v [m/s], omega [rad/s]) for horizon [s].

    The safety stage's picture of a command: the simulation's step (heading_rollout with a
    constant turn rate, its limits included) every dt [s] from `state`; returns xs, ys lists
    starting at the walker's position.
    """
    steps = max(1, int(round(horizon / dt)))
    v0 = min(max(state.speed, limits.v_min), limits.v_max)
    px, py = heading_rollout(state.x, state.y, state.yaw, v0, [v_cmd], [math.nan], 0.0, dt,
                             steps, limits, omega=[omega_cmd])
    return [state.x] + px[0].tolist(), [state.y] + py[0].tolist()
