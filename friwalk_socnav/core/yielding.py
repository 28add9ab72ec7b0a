"""
Conflict test and yielding by speed (no ROS; numpy and a compiled kernel, core/jit.py).

A human whose oval holds the robot is not always in the robot's way: a pedestrian crossing
ahead is past by the time the walker gets there, and the walker can let them through by
slowing down instead of swerving. The undisturbed plan is to drive straight at the goal,
along psi_g [rad], at a speed s [m/s]; with each human keeping its velocity v_h, the relative
position is q(t) = (p_r - p_h) + w t with w = s e_psi - v_h, and the closest approach over the
horizon T [s] is

    c(s) = |q(t*)|,   t* = clamp(-q(0) . w / |w|^2, 0, T)                          [m]

The yield speed is the fastest s in [v_min, v_max] for which every human, with its heading
also turned by +-spread [rad] (a wandering walker may not keep its course), has c(s) at least
the conflict clearance d_c [m]. When none reaches it, the walker may stand (with `stop`):
s = 0 if standing keeps every hypothesis at least d_c away over the human's whole walk
(c(0) with no horizon: a standing walker is passed only if the human's line misses it) and
every human in the way at v_min is moving; else v_max (a human coming head-on is passed, not
waited for). Creeping at v_min instead takes the walker 0.4 m into a 4 s wait, toward the
line a crossing human is about to walk. A human is in conflict when c at the yield speed,
for its measured heading, is below d_c: only a human in conflict needs a vortex. A human
slower than 0.2 m/s is predicted without a horizon: waiting does not move a standing human
out of the way, so the walker is not slowed to a crawl toward one, nor stands before it; it
passes it.
"""
import functools
import math

from numba import types
import numpy as np
from numpy.typing import ArrayLike

from .jit import FLOAT, kernel, READ_1D, READ_2D

YIELD_SPEEDS = 9        # speeds tried, from v_max down to v_min
MOVING_SPEED = 0.2      # a human slower than this [m/s] has no walking direction to speak of


def standing(humans: np.ndarray) -> np.ndarray:
    """Which rows (N, 4) are standing humans, not faster than MOVING_SPEED: bool array (N,)."""
    return np.hypot(humans[:, 2], humans[:, 3]) <= MOVING_SPEED


@kernel(types.UniTuple(FLOAT[:, ::1], 2)(FLOAT, FLOAT, FLOAT, READ_1D, READ_2D, FLOAT))
def _approaches(x, y, heading, speeds, humans, horizon):
    """closest_approach on C-contiguous float arrays: (c, t*), each (S, N)."""
    n_speeds, n_humans = speeds.shape[0], humans.shape[0]
    c = np.empty((n_speeds, n_humans))
    when = np.empty((n_speeds, n_humans))
    cos_h, sin_h = math.cos(heading), math.sin(heading)
    for n in range(n_humans):
        qx, qy = x - humans[n, 0], y - humans[n, 1]
        # a standing human stays in the way however slowly the walker comes: no horizon
        until = math.inf if np.hypot(humans[n, 2], humans[n, 3]) <= MOVING_SPEED else horizon
        for k in range(n_speeds):
            wx = speeds[k] * cos_h - humans[n, 2]
            wy = speeds[k] * sin_h - humans[n, 3]
            w2 = wx * wx + wy * wy
            t = min(max(-(qx * wx + qy * wy) / (w2 if w2 > 1e-12 else 1.0), 0.0), until)
            dx, dy = qx + wx * t, qy + wy * t
            c[k, n] = math.sqrt(dx * dx + dy * dy)
            when[k, n] = t
    return c, when


def closest_approach(x: float, y: float, heading: float, speeds: ArrayLike, humans: np.ndarray,
                     horizon: float) -> tuple[np.ndarray, np.ndarray]:
    """
    c(s) [m] and t* [s] for each speed (S,) and each human (N, 4): two arrays (S, N).

    (x, y) [m], heading [rad]: where the walker is and the direction it drives; humans: rows
    x, y, vx, vy in the world frame (m, m/s); horizon T [s], none for a human not faster
    than MOVING_SPEED (a standing human). A compiled kernel (core/jit.py).
    """
    return _approaches(x, y, heading, np.ascontiguousarray(speeds, dtype=float),
                       np.ascontiguousarray(humans, dtype=float).reshape(-1, 4), horizon)


def turned(humans: np.ndarray, angle: float) -> np.ndarray:
    """Return the rows (N, 4) with each velocity rotated by angle [rad] (positions kept)."""
    c, s = math.cos(angle), math.sin(angle)
    out = np.array(humans, dtype=float)
    out[:, 2] = c * humans[:, 2] - s * humans[:, 3]
    out[:, 3] = s * humans[:, 2] + c * humans[:, 3]
    return out


def _hypotheses(humans, spread):
    """Return the rows (N, 4) and, with spread > 0 [rad], the rows turned by +-spread."""
    if spread <= 0.0:
        return humans
    return np.vstack((humans, turned(humans, spread), turned(humans, -spread)))


@functools.lru_cache(maxsize=8)
def _speeds(v_max, v_min):
    """Return the speeds [m/s] tried, fastest first: YIELD_SPEEDS from v_max to v_min."""
    if v_max <= v_min:
        speeds = np.array([v_max], dtype=float)
    else:
        speeds = np.linspace(v_max, v_min, YIELD_SPEEDS)
    speeds.flags.writeable = False      # cached: shared by every call
    return speeds


def _yield(x, y, heading, v_max, v_min, humans, clearance, horizon, spread, stop):
    """Return (yield speed [m/s], c (M,) [m], t* (M,) [s]) at it, the hypotheses' columns."""
    speeds = _speeds(v_max, v_min)
    rows = _hypotheses(humans, spread)
    c, t = closest_approach(x, y, heading, speeds, rows, horizon)
    ok = np.nonzero(c.min(axis=1) >= clearance)[0]
    if len(ok):
        return float(speeds[ok[0]]), c[ok[0]], t[ok[0]]
    if stop:
        still, when = closest_approach(x, y, heading, [0.0], rows, math.inf)
        in_way = c[-1] < clearance
        if still[0].min() >= clearance and not standing(rows)[in_way].any():
            return 0.0, still[0], when[0]
    return float(speeds[0]), c[0], t[0]


def yield_speed(x: float, y: float, heading: float, v_max: float, v_min: float,
                humans: np.ndarray, clearance: float, horizon: float, spread: float = 0.0,
                stop: bool = False) -> float:
    """
    Return the fastest speed [m/s] along heading that keeps every human >= clearance away.

    clearance [m]; speeds from v_max down to v_min (YIELD_SPEEDS of them) are tried against
    each human and, with spread > 0 [rad], against its velocity turned by +-spread; when none
    keeps the clearance, 0 if stop and standing does (no horizon, moving humans only in the
    way), else v_max (see the module docstring).
    """
    if len(humans) == 0:
        return v_max
    return _yield(x, y, heading, v_max, v_min, humans, clearance, horizon, spread, stop)[0]


def conflicts(x: float, y: float, goal: tuple[float, float], v_max: float, v_min: float,
              humans: np.ndarray, clearance: float, horizon: float, spread: float = 0.0,
              stop: bool = False) -> tuple[float, np.ndarray, np.ndarray]:
    """
    Return (speed [m/s], in_conflict (N,) bool, t* (N,) [s]) for the plan straight at goal.

    speed is the yield speed toward goal (x, y) [m] (0: stand, with stop); a human is in
    conflict when its closest approach at that speed, at its measured velocity, is below
    clearance [m]; t* is when. One prediction serves both: the first N columns are the
    humans at their measured velocities.
    """
    heading = math.atan2(goal[1] - y, goal[0] - x)
    speed, c, t = _yield(x, y, heading, v_max, v_min, humans, clearance, horizon, spread,
                         stop)
    n = len(humans)
    return speed, c[:n] < clearance, t[:n]
