"""
Clearance guard: a last-resort safety filter on the motion command (no ROS).

Numpy for the candidates, compiled kernels for their distances to the humans (core/jit.py).

The vortex fields shape a smooth pass, but they are bounded below the attraction and hold
their sense for the encounter, so a human who turns into the walker, a crowd closing from both
sides or a faster pedestrian from behind is not always escaped by them. The guard predicts,
over a horizon T [s], the walker driving the arc of a command (v [m/s], omega [rad/s]) from
its pose and each human walking at its current velocity, and the smallest distance between
them over the prediction samples t_k in (0, T]:

    d(v, omega) = min_h min_k | p_r(t_k; v, omega) - (p_h + v_h t_k) |          [m]

with the arc p_r(t) = p_0 + v t sinc(omega t / 2) (cos, sin)(yaw_0 + omega t / 2), exact for
omega = 0 too (the unicycle's arc of kinematics.unicycle_step). A nominal command whose d is at
least the guard radius r passes unchanged. Otherwise the guard takes, among plans the walker
can drive (speeds from 0 to v_max, turn rates within omega_max and v tan(delta_max) / L), the
one that maximises min(d, r), and among those within 1 cm of the best the one closest to the
nominal command. Stopping (v = 0) is one of the arcs: a stopped walker lets a crossing human
pass. Beside the arcs of constant (v, omega), which curl back within the horizon when sharp,
the candidates include turns to a new heading: the walker turns toward a heading offset
psi_target at omega = sat(k (psi_target - psi)) within the same turn-rate limit, then drives
straight, so stepping aside by 30-90 deg and walking on is an option, not only a circle.

A human whose constant-velocity prediction has been wrong gets a wider berth: with a growth
rate g_h [m/s] per human (core/prediction.py: the gain times its observed error rate), the
distance at sample t_k counts as |p_r(t_k) - p_h(t_k)| - min(g_h t_k, cap), a cone of
uncertainty around the prediction that is zero for a human who keeps its course. Only while
few humans are within reach (growth_max_humans): in a crowd, widening every pedestrian closes
the gaps between them, the guard finds no plan but stopping, and a crowd that does not give
way leaves the walker waiting (the freezing robot problem).
"""
import functools
import math

import numpy as np

from .jit import FLOAT, kernel, READ_1D, READ_2D
from .kinematics import sinc, sinc_array
from .scene import slacks

# candidate speeds as shares of v_max, and turn rates as shares of the limit at that speed
SPEED_SHARES = np.array([0.0, 0.25, 0.5, 0.75, 1.0])
TURN_SHARES = np.linspace(-1.0, 1.0, 9)
TIE = 0.01          # clearances within this of the best count as equal [m]
# heading offsets of the turn-then-straight candidates [rad], and their turn gain k [1/s]
HEADING_OFFSETS = np.radians([-90.0, -60.0, -30.0, 30.0, 60.0, 90.0])
HEADING_GAIN = 5.0


def arc_offsets(v, omega, times):
    """
    Return the arcs' shape, independent of the pose: (half, reach), arrays (K, S).

    half = omega t / 2 [rad] and reach = v t sinc(omega t / 2) [m], so that the arc from
    (x, y, yaw) is p(t) = (x, y) + reach (cos, sin)(yaw + half), exact for omega = 0 too.
    """
    t = np.asarray(times, dtype=float)[None, :]
    half = 0.5 * np.asarray(omega, dtype=float)[:, None] * t
    reach = np.asarray(v, dtype=float)[:, None] * t * sinc_array(half)
    return half, reach


def arc_points(x, y, yaw, v, omega, times):
    """
    Positions [m] of the walker on the arcs (v, omega) at the given times [s].

    v, omega: arrays (K,); times: (S,). Returns px, py of shape (K, S) (see arc_offsets).
    """
    half, reach = arc_offsets(v, omega, times)
    return _placed(x, y, yaw, half, reach)


def _placed(x, y, yaw, half, reach):
    """Positions [m] of the arcs of shape (half, reach) (arc_offsets) from the pose (x, y, yaw)."""
    heading = yaw + half
    return x + reach * np.cos(heading), y + reach * np.sin(heading)


def _clearance(robot, half, reach, humans, times, margins=None):
    """Least distance [m] to any human (N, 4) of each arc given by arc_offsets: array (K,)."""
    return _clearance_local(robot, np.ascontiguousarray(reach * np.cos(half)),
                            np.ascontiguousarray(reach * np.sin(half)), humans, times, margins)


NO_MARGINS = np.zeros((0, 0))
"""The kernels' margins when none are taken off (an empty (0, 0) array)."""
NO_GROWTH = np.zeros(0)
"""nominal_clearance's growth rates when none widen the distances (an empty array)."""


@kernel(FLOAT[::1](FLOAT, FLOAT, FLOAT, READ_2D, READ_2D, READ_2D, READ_1D, READ_2D))
def local_clearance(x, y, yaw, ox, oy, humans, times, margins):
    """
    Least distance [m] to any human of each arc given in the walker's frame: array (K,).

    ox, oy (K, S): the arcs' positions [m] at the times (S,) [s], relative to the walker's pose
    (x, y, yaw) and along its heading (x forward, y left); the humans (N, 4) rows x, y, vx, vy
    at constant velocity are taken to that frame instead. margins (N, S) [m] (_margins), if
    not empty, are taken off each human's distances.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    n_humans, n_times = humans.shape[0], times.shape[0]
    hx = np.empty((n_humans, n_times))
    hy = np.empty((n_humans, n_times))
    for n in range(n_humans):
        for j in range(n_times):
            wx = humans[n, 0] - x + humans[n, 2] * times[j]     # world offsets
            wy = humans[n, 1] - y + humans[n, 3] * times[j]
            hx[n, j] = c * wx + s * wy
            hy[n, j] = -s * wx + c * wy
    widened = margins.shape[0] > 0
    out = np.empty(ox.shape[0])
    for k in range(ox.shape[0]):
        least = math.inf        # squared distance without margins, else the distance
        for n in range(n_humans):
            for j in range(n_times):
                dx = ox[k, j] - hx[n, j]
                dy = oy[k, j] - hy[n, j]
                d = dx * dx + dy * dy
                if widened:
                    d = math.sqrt(d) - margins[n, j]
                if d < least:
                    least = d
        out[k] = least if widened else math.sqrt(least)
    return out


def _clearance_local(robot, ox, oy, humans, times, margins=None):
    """local_clearance from the walker's BodyState; margins None: none taken off."""
    return local_clearance(robot.x, robot.y, robot.yaw, ox, oy,
                           np.ascontiguousarray(humans, dtype=float),
                           np.ascontiguousarray(times, dtype=float),
                           NO_MARGINS if margins is None else np.ascontiguousarray(margins))


def row_slacks(robot, humans, horizon, v_max):
    """
    For each human (x, y, vx, vy), how far [m] beyond any radius it stays within horizon [s].

    core/scene.slacks of each row's distance |p_h - p_r| and speed |v_h|. humans: rows in the
    world frame (m, m/s), a list of plain floats (faster than numpy for the few humans near a
    walker).
    """
    x, y = robot.x, robot.y
    return slacks([math.hypot(h[0] - x, h[1] - y) for h in humans],
                  [math.hypot(h[2], h[3]) for h in humans], horizon, v_max)


@kernel(FLOAT(FLOAT, FLOAT, FLOAT, FLOAT, FLOAT, READ_2D, READ_1D, READ_1D, FLOAT))
def nominal_clearance(x, y, yaw, v, omega, humans, times, growth, cap):
    """
    d(v, omega) [m] of one arc from (x, y, yaw) against humans (N, 4) (see the module).

    growth: empty, or one growth rate [m/s] per human, each distance less min(g t, cap) [m].
    """
    widened = growth.shape[0] > 0
    least = math.inf            # squared distance without growth, else the distance
    for t in times:
        half = 0.5 * omega * t
        reach = v * t * sinc(half)
        px = x + reach * math.cos(yaw + half)
        py = y + reach * math.sin(yaw + half)
        for k in range(humans.shape[0]):
            dx, dy = px - (humans[k, 0] + humans[k, 2] * t), py - (humans[k, 1] + humans[k, 3] * t)
            if widened:
                least = min(least, math.sqrt(dx * dx + dy * dy) - min(growth[k] * t, cap))
            else:
                least = min(least, dx * dx + dy * dy)
    return least if widened else math.sqrt(least)


def _nominal_clearance(robot, v, omega, humans, times, growth=None, cap=0.0):
    """
    d(v, omega) [m] of one arc against rows (x, y, vx, vy) at the times [s] (nominal_clearance).

    growth: None, or one growth rate [m/s] per row, each distance less min(g t, cap) [m].
    """
    return nominal_clearance(robot.x, robot.y, robot.yaw, v, omega,
                             np.ascontiguousarray(humans, dtype=float).reshape(-1, 4),
                             np.ascontiguousarray(times, dtype=float),
                             NO_GROWTH if growth is None else
                             np.ascontiguousarray(growth, dtype=float),
                             cap)


def _margins(growth, cap, times):
    """Widening min(g_h t_k, cap) [m] of each human's distance at each time: (N, S) or None."""
    if growth is None:
        return None
    return np.minimum(np.asarray(growth, dtype=float)[:, None] * times[None, :], cap)


def predicted_clearance(robot, v, omega, humans, times, growth=None, cap=0.0):
    """
    d(v, omega) [m] of each candidate arc: the least distance to any human over the times.

    humans: array (N, 4) of x, y, vx, vy (world frame, m and m/s); growth: None or (N,)
    growth rates [m/s], each distance less min(g t, cap) [m]. Returns an array (K,); +inf
    with no human.
    """
    if len(humans) == 0:
        return np.full(len(v), math.inf)
    times = np.asarray(times, dtype=float)
    half, reach = arc_offsets(v, omega, times)
    return _clearance(robot, half, reach, humans, times, _margins(growth, cap, times))


def candidate_arcs(v_max, omega_max, turn_per_speed):
    """
    Return the guard's candidate arcs: speeds [m/s] and turn rates [rad/s], arrays (K,).

    Every pair of SPEED_SHARES of v_max and TURN_SHARES of the turn-rate limit at that speed,
    min(omega_max, v tan(delta_max) / L) (omega_max with turn_per_speed = inf).
    """
    speeds = np.repeat(SPEED_SHARES * v_max, len(TURN_SHARES))
    limits = (np.full_like(speeds, omega_max) if math.isinf(turn_per_speed)
              else np.minimum(omega_max, speeds * turn_per_speed))
    turns = np.tile(TURN_SHARES, len(SPEED_SHARES)) * limits
    return speeds, turns


def _toward(target, psi, limit):
    """Turn rate [rad/s] toward a heading offset: sat(k (psi_target - psi)) within limit."""
    return max(-limit, min(limit, HEADING_GAIN * (target - psi)))


def heading_turns(v_max, omega_max, turn_per_speed, times, dt=0.01):
    """
    Turn-then-straight candidates: speeds, first turn rates (K,) and their shape (half, reach).

    For each moving speed of SPEED_SHARES and each of HEADING_OFFSETS psi_t, the heading
    follows d psi/dt = sat(k (psi_t - psi)) within the turn-rate limit at that speed (k =
    HEADING_GAIN), integrated in steps of at most dt [s] from psi = 0 at the walker's pose;
    the position's offset at each sample time [s] is returned in the polar form of
    arc_offsets (angle from the yaw, distance), so that _placed puts it at any pose.
    """
    speeds, turns, half, reach = [], [], [], []
    for v in SPEED_SHARES[SPEED_SHARES > 0.0] * v_max:
        limit = omega_max if math.isinf(turn_per_speed) else min(omega_max, v * turn_per_speed)
        for target in HEADING_OFFSETS:
            x = y = psi = t = 0.0
            offsets = []
            for sample in times:
                steps = max(1, math.ceil((sample - t) / dt))
                h = (sample - t) / steps        # land on the sample time exactly
                for _ in range(steps):
                    omega = _toward(target, psi, limit)
                    x += v * h * math.cos(psi + 0.5 * omega * h)
                    y += v * h * math.sin(psi + 0.5 * omega * h)
                    psi += omega * h
                t = sample
                offsets.append((math.atan2(y, x), math.hypot(x, y)))
            speeds.append(v)
            turns.append(_toward(target, 0.0, limit))
            half.append([a for a, _ in offsets])
            reach.append([r for _, r in offsets])
    return np.array(speeds), np.array(turns), np.array(half), np.array(reach)


@functools.lru_cache(maxsize=8)
def _grid(v_max, omega_max, turn_per_speed, horizon, samples):
    """
    Sample times (S,), every candidate's speed and turn rate (K,), and its positions (K, S).

    The positions are in the walker's frame (ox forward, oy left, m), so that one rotation of
    the humans places every candidate; cached and read-only.
    """
    times = np.linspace(horizon / samples, horizon, samples)
    speeds, turns = candidate_arcs(v_max, omega_max, turn_per_speed)
    half, reach = arc_offsets(speeds, turns, times)
    more = heading_turns(v_max, omega_max, turn_per_speed, times)
    speeds, turns = np.concatenate((speeds, more[0])), np.concatenate((turns, more[1]))
    half, reach = np.vstack((half, more[2])), np.vstack((reach, more[3]))
    ox, oy = reach * np.cos(half), reach * np.sin(half)
    ox, oy = np.ascontiguousarray(ox), np.ascontiguousarray(oy)
    for a in (times, speeds, turns, ox, oy):
        a.flags.writeable = False
    return times, speeds, turns, ox, oy


def guarded(robot, v, omega, humans, radius, horizon, v_max, omega_max, turn_per_speed,
            samples=12, growth=None, growth_cap=0.0, growth_max_humans=math.inf, slack=None):
    """
    Filter a command (v [m/s], omega [rad/s]): return (v, omega, active, clearance).

    The nominal command if its d >= radius, else the first step of the candidate that keeps
    the most clearance (see the module docstring); active tells which, and clearance [m] is
    the predicted d of the plan chosen (the nominal arc or the candidate; inf with no human in
    reach).

    humans: (N, 4) array of x, y, vx, vy; turn_per_speed: tan(delta_max) / L [rad/m] for the
    front-steered walker (math.inf for a unicycle that may turn on the spot); growth: None or
    one growth rate [m/s] per human, widening its clearance by min(g t, growth_cap) [m] at
    prediction time t, as long as at most growth_max_humans humans are within its reach (in a
    denser crowd every human is predicted at constant velocity, see the module); slack: None,
    or the humans' row_slacks over horizon as the step's scene already has them
    (core/scene.slacks).
    """
    rows = humans.tolist() if hasattr(humans, 'tolist') else humans
    if growth is not None and not any(g > 0.0 for g in growth):
        growth = None
    if slack is None:
        slack = row_slacks(robot, rows, horizon, v_max)
    reach = radius + (growth_cap if growth is not None else 0.0)
    near = [k for k, s in enumerate(slack) if s <= reach]
    if growth is not None and len(near) > growth_max_humans:
        growth = None
        near = [k for k in near if slack[k] <= radius]
    if not near:
        return v, omega, False, math.inf
    rows = [rows[k] for k in near]
    if growth is not None:
        growth = [float(growth[k]) for k in near]
    times, speeds, turns, ox, oy = _grid(v_max, omega_max, turn_per_speed, horizon, samples)
    rows = np.array(rows, dtype=float)
    nominal = _nominal_clearance(robot, v, omega, rows, times, growth, growth_cap)
    if nominal >= radius:
        return v, omega, False, nominal
    clear = _clearance_local(robot, ox, oy, rows, times, _margins(growth, growth_cap, times))
    capped = np.minimum(clear, radius)
    top = max(float(capped.max()), min(nominal, radius)) - TIE
    best = capped >= top
    cost = ((turns - omega) / max(omega_max, 1e-9)) ** 2 + ((speeds - v) / v_max) ** 2
    k = int(np.argmin(np.where(best, cost, math.inf)))
    if min(nominal, radius) >= top and not (best[k] and cost[k] <= 0.0):
        # the field's own arc keeps as much clearance as any: it costs nothing to keep it
        return v, omega, True, nominal
    return float(speeds[k]), float(turns[k]), True, float(clear[k])
