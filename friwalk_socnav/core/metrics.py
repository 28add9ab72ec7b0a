"""
Evaluation metrics of a run (the paper's Table I and social-navigation benchmarks).

Inputs are numpy arrays of one run at a fixed step: robot positions (T, 2) [m], human positions
(T, N, 2) [m] with NaN where a human is absent, times (T,) [s].
"""
import math

import numpy as np

INTIMATE_ZONE = 0.45   # m, Hall's intimate distance
PERSONAL_ZONE = 1.2    # m, Hall's personal distance
BACKING_SPEED = 0.02   # m/s, growth of the distance to the goal counted as backing away


def path_length(xy):
    """Travelled length L = sum |p_k+1 - p_k| [m]."""
    if len(xy) < 2:
        return 0.0
    return float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))


def path_increase_pct(xy, start, goal):
    """
    100 (L - D) / D [%], D = |goal - start| the straight distance.

    L is the travelled length plus the straight remainder from the last position to the goal,
    so stopping within the goal tolerance does not count as a shorter path, and a run that
    stopped short pays for the rest.
    """
    straight = math.hypot(goal[0] - start[0], goal[1] - start[1])
    rest = math.hypot(goal[0] - xy[-1][0], goal[1] - xy[-1][1]) if len(xy) else straight
    return 100.0 * (path_length(xy) + rest - straight) / straight


def distances(robot_xy, humans_xy):
    """Centre distances |p_r - p_i| (T, N) [m]; NaN where the human is absent."""
    if humans_xy.size == 0:
        return np.full((len(robot_xy), 0), np.nan)
    return np.hypot(humans_xy[..., 0] - robot_xy[:, None, 0],
                    humans_xy[..., 1] - robot_xy[:, None, 1])


def mean_abs_curvature(xy, yaw):
    """
    Path-averaged |curvature| = sum |d theta| / sum ds over the moving steps [1/m].

    Weighted by distance, so turning while almost stopped (which a per-sample mean of
    d theta / ds blows up) counts by the path it bends, not by how slowly it was driven.
    Steps shorter than 0.1 mm are standing still and left out.
    """
    ds = np.hypot(*np.diff(xy, axis=0).T)
    dth = np.abs(np.angle(np.exp(1j * np.diff(yaw))))
    moving = ds > 1e-4
    if not np.any(moving):
        return 0.0
    return float(np.sum(dth[moving]) / np.sum(ds[moving]))


def backing_steps(t, robot_xy, goal, threshold=BACKING_SPEED):
    """
    Tell for each step k -> k+1 whether the robot backs away from its goal: (T - 1,) bool.

    Backing away: d/dt |p_goal - p_r| > threshold [m/s] (progress toward the goal negative
    beyond a small noise threshold), the rate taken as the finite difference over the step.
    """
    if len(t) < 2:
        return np.zeros(0, dtype=bool)
    to_goal = np.hypot(goal[0] - robot_xy[:, 0], goal[1] - robot_xy[:, 1])
    return np.diff(to_goal) / np.diff(t) > threshold


def backing_time(t, robot_xy, goal, threshold=BACKING_SPEED):
    """Total time [s] during which the robot backs away from its goal (see backing_steps)."""
    back = backing_steps(t, robot_xy, goal, threshold)
    return float(np.sum(np.diff(t)[back])) if back.size else 0.0


def longest_backing(t, robot_xy, goal, threshold=BACKING_SPEED):
    """Longest uninterrupted stretch [s] of backing away from the goal (see backing_steps)."""
    back = backing_steps(t, robot_xy, goal, threshold)
    longest = current = 0.0
    for step, is_back in zip(np.diff(t), back):
        current = current + step if is_back else 0.0
        longest = max(longest, current)
    return float(longest)


def evaluate_run(t: np.ndarray, robot_xy: np.ndarray, robot_yaw: np.ndarray,
                 humans_xy: np.ndarray, start: tuple[float, float], goal: tuple[float, float],
                 reached: bool, t_goal: float, collision_radius: float = 0.4) -> dict:
    """
    All metrics of one run as a dict of plain floats/bools.

    reached: goal tolerance hit before the time limit; t_goal: time it was hit [s] (or NaN).
    min_distance is NaN (reported as null) when no human was ever present. backing_time [s]:
    total time the distance to the goal grew faster than BACKING_SPEED; backing_longest [s]:
    the longest such stretch.
    """
    d = distances(robot_xy, humans_xy)
    # closest human per step; NaN at steps where nobody is present (no all-NaN warning)
    closest = np.min(np.where(np.isnan(d), np.inf, d), axis=1) if d.shape[1] else \
        np.full(len(t), np.inf)
    closest[np.isinf(closest)] = np.nan
    finite = np.isfinite(closest)
    min_distance = float(np.min(closest[finite])) if np.any(finite) else float('nan')
    collision = bool(np.any(closest[finite] < collision_radius))
    dt = np.diff(t, append=t[-1] + (t[1] - t[0] if len(t) > 1 else 0.0))
    total = float(np.sum(dt)) or 1.0
    return {
        'path_length': path_length(robot_xy),
        'path_increase_pct': path_increase_pct(robot_xy, start, goal),
        'min_distance': min_distance,
        'collision': collision,
        'reached_goal': bool(reached),
        'success': bool(reached and not collision),
        'time_to_goal': float(t_goal) if reached else float('nan'),
        'mean_abs_curvature': mean_abs_curvature(robot_xy, robot_yaw),
        'intimate_time_share': float(np.sum(dt[finite & (closest < INTIMATE_ZONE)]) / total),
        'personal_time_share': float(np.sum(dt[finite & (closest < PERSONAL_ZONE)]) / total),
        'backing_time': backing_time(t, robot_xy, goal),
        'backing_longest': longest_backing(t, robot_xy, goal),
    }


def summarize(runs: list[dict]) -> dict:
    """Aggregate per-run metric dicts: counts and means (NaN-aware) as in results.json."""
    def mean(key):
        vals = [r[key] for r in runs if r.get(key) is not None and math.isfinite(r[key])]
        return float(np.mean(vals)) if vals else None
    return {
        'runs': len(runs),
        'successes': sum(1 for r in runs if r['success']),
        'collisions': sum(1 for r in runs if r['collision']),
        'path_increase_pct_mean': mean('path_increase_pct'),
        'min_distance_mean': mean('min_distance'),
        'min_distance_min': min((r['min_distance'] for r in runs
                                 if math.isfinite(r['min_distance'])), default=None),
        'time_to_goal_mean': mean('time_to_goal'),
        'mean_abs_curvature_mean': mean('mean_abs_curvature'),
        'intimate_time_share_mean': mean('intimate_time_share'),
        'personal_time_share_mean': mean('personal_time_share'),
        'backing_time_mean': mean('backing_time'),
        'backing_longest_max': max((r['backing_longest'] for r in runs
                                    if 'backing_longest' in r), default=None),
    }


def reason_shares(reasons) -> dict:
    """Share [-] of the steps each reason decided the command (Internals.reason), by name."""
    total = len(reasons)
    if total == 0:
        return {}
    names, counts = np.unique(np.asarray(reasons, dtype=str), return_counts=True)
    return {str(name): float(count) / total for name, count in zip(names, counts)}
