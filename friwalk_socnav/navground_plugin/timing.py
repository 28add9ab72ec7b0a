"""
Per-step compute time of our controller beside navground's ORCA and HL, on the same states.

`peer_step_times()` draws, for each neighbour count, `states` random situations (seeded: a
robot heading for its goal 6 m ahead, the neighbours uniformly in a 4 m disc in front of it
with walking velocities) and lets each walk for `repeats` control steps (every body at its
constant velocity, stamped with the time: the trackers and the prediction-error layer see
real motion), timing every step, interleaved in the same run so that the machine's load
hits every method alike:
- ours: `Controller.step(robot, humans, goal, dt)` of the core (the proposed method by
  default), core BodyStates in, Command out;
- navground: `Behavior.compute_cmd(dt)` of ORCA and HL with the same robot, target and
  neighbours already set as navground objects (that conversion is not timed; navground's own
  C++ does the rest), Ahead kinematics at the FriWalk's limits, as in `evaluate peers`.
The result is the median over states of the mean time of the `repeats` steps [microseconds],
and the ratios ours / peer (> 1: ours is slower). Setting a navground agent's pose and
neighbours for a step is not timed.
"""
import math
import time

import navground.core as nav
import numpy as np

from .driver import HUMAN_RADIUS, ROBOT_RADIUS
from .. import installed_version
from ..core.controller import make_controller
from ..core.params import Params
from ..core.simulation import with_method
from ..core.types import BodyState, walked

PEERS_TIMED = {'orca': 'ORCA', 'hl': 'HL'}


def random_states(n, count, seed):
    """`count` (robot, humans, goal) situations with `n` humans each (world frame, SI)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        robot = BodyState(0.0, 0.0, float(rng.uniform(-0.2, 0.2)), 0.5, 0.0)
        humans = []
        for _ in range(n):
            r, a = 4.0 * math.sqrt(rng.uniform()), rng.uniform(-math.pi, math.pi)
            x, y = 2.5 + r * math.cos(a), r * math.sin(a)
            heading, speed = rng.uniform(-math.pi, math.pi), rng.uniform(0.0, 1.2)
            humans.append(BodyState(x, y, heading, speed * math.cos(heading),
                                    speed * math.sin(heading)))
        out.append((robot, humans, (6.0, 0.0)))
    return out


def _navground_behavior(kind, params, robot, humans, goal):
    c = params.controller
    b = nav.Behavior.make_type(kind)
    b.kinematics = nav.kinematics.AheadKinematics(c.v_max, c.omega_max)
    b.radius = ROBOT_RADIUS
    b.optimal_speed = c.v_max
    b.horizon = 5.0
    b.target = nav.Target.Point(goal, c.goal_tolerance)
    _place(b, robot, humans)
    return b


def _place(b, robot, humans):
    """Set a navground behaviour's pose, twist and neighbours to one scene (not timed)."""
    b.pose = nav.Pose2((robot.x, robot.y), robot.yaw)
    b.twist = nav.Twist2((robot.vx, robot.vy), 0.0, frame=nav.Frame.absolute)
    b.environment_state.neighbors = [
        nav.Neighbor((h.x, h.y), HUMAN_RADIUS, (h.vx, h.vy), k + 1)
        for k, h in enumerate(humans)]


def walk(robot, humans, steps, dt):
    """Return `steps` scenes (robot, humans) dt [s] apart, every body at constant velocity."""
    return [(walked(robot, k * dt), [walked(h, k * dt) for h in humans]) for k in range(steps)]


def _navground_us(b, scenes, dt):
    """Mean time [us] of b.compute_cmd(dt) over the scenes, each placed first (untimed)."""
    clock, total = time.perf_counter_ns, 0
    for robot, humans in scenes:
        _place(b, robot, humans)
        t0 = clock()
        b.compute_cmd(dt)
        total += clock() - t0
    return total / len(scenes) / 1000.0


def _mean_us(scenes, step):
    """Mean time [us] of step(robot, humans) over the scenes, each call timed alone."""
    clock, total = time.perf_counter_ns, 0
    for robot, humans in scenes:
        t0 = clock()
        step(robot, humans)
        total += clock() - t0
    return total / len(scenes) / 1000.0


def peer_step_times(counts=(1, 10, 100), states=20, repeats=20, seed=0, params=None,
                    method='proposed', dt=0.02):
    """
    {'neighbours': {n: {method: us, peer: us, ..., 'ratio_<method>_over_<peer>': x}}, ...}.

    Times in microseconds per control step (median over the states of the mean over the
    `repeats` steps the scene walks); methods interleaved state by state in the same run.
    """
    params = with_method(params if params is not None else Params(), method)
    result = {}
    for n in counts:
        samples = {m: [] for m in (method, *PEERS_TIMED)}
        for robot, humans, goal in random_states(n, states, seed + n):
            scenes = walk(robot, humans, repeats + 1, dt)
            ctrl = make_controller(params)
            ids = list(range(n))
            ctrl.step(*scenes[0], goal, dt, ids=ids)    # warm up (caches, first-call costs)
            samples[method].append(_mean_us(
                scenes[1:], lambda r, h: ctrl.step(r, h, goal, dt, ids=ids)))
            for key, kind in PEERS_TIMED.items():
                b = _navground_behavior(kind, params, *scenes[0], goal)
                b.compute_cmd(dt)
                samples[key].append(_navground_us(b, scenes[1:], dt))
        row = {m: float(np.median(v)) for m, v in samples.items()}
        for key in PEERS_TIMED:
            row[f'ratio_{method}_over_{key}'] = row[method] / row[key] if row[key] > 0 else None
        result[str(n)] = row
    return {'neighbours': result, 'method': method, 'states': states, 'repeats': repeats,
            'seed': seed, 'unit': 'us per step',
            'navground_version': installed_version('navground')}


def format_peer_times(doc):
    """Markdown table of peer_step_times() output, with the ratios."""
    m = doc['method']
    lines = [f'| neighbours | {m} us | ORCA us | HL us | {m} / ORCA | {m} / HL |',
             '|---|---|---|---|---|---|']
    for n, row in doc['neighbours'].items():
        lines.append(f"| {n} | {row[m]:.1f} | {row['orca']:.1f} | {row['hl']:.1f} | "
                     f"{row[f'ratio_{m}_over_orca']:.1f}x | {row[f'ratio_{m}_over_hl']:.1f}x |")
    return '\n'.join(lines) + '\n'
