"""
The paper's scenarios (SPEC 7) and the random Table I protocol.

Frame: the robot starts on the x axis heading +x toward its goal; y is the robot's left.
Lab-sized scenarios use the paper's goal (2, 0). All randomness is drawn here from a
numpy Generator seeded by the caller, so a seed fixes the scenario set.
"""
import math

import numpy as np

from .simulation import Scenario

LAB_START = (-2.5, 0.0, 0.0)
LAB_GOAL = (2.0, 0.0)


def _lab(name, humans, description, duration=30.0, **kw):
    return Scenario(name, LAB_START, LAB_GOAL, humans, duration, description=description, **kw)


def paper_scenarios():
    """{name: Scenario} of the paper's scenarios (section 7 of SPEC)."""
    s = {}
    s['head_on_straight'] = _lab('head_on_straight', [
        {'model': 'unaware', 'start': (3.0, 0.0), 'goal': (-4.0, 0.0), 'speed': 0.6}],
        'Unaware human walking straight at the robot: no cue, the opinion must still commit.')
    s['head_on_drift_right'] = _lab('head_on_drift_right', [
        {'model': 'unaware', 'start': (3.0, 0.0), 'goal': (-4.0, -1.2), 'speed': 0.6}],
        "Head-on, the human drifting toward the robot's right: z > 0, the robot moves left.")
    s['head_on_drift_left'] = _lab('head_on_drift_left', [
        {'model': 'unaware', 'start': (3.0, 0.0), 'goal': (-4.0, 1.2), 'speed': 0.6}],
        "Head-on, the human drifting toward the robot's left: z < 0, the robot moves right.")
    s['head_on_cooperative'] = _lab('head_on_cooperative', [
        {'model': 'cooperative', 'start': (3.0, 0.1), 'goal': (-4.0, 0.1), 'speed': 0.6}],
        'Head-on with a cooperative human who gives way by its own opinion dynamics.')
    s['crossing'] = _lab('crossing', [
        {'model': 'crossing', 'point': (0.0, 0.0), 'heading': math.pi / 2, 'speed': 0.5,
         'lead_time': 5.25}],
        "A human crossing the robot's path from its right: the robot passes behind.")
    s['indecisive'] = _lab('indecisive', [
        {'model': 'indecisive', 'start': (3.0, 0.0), 'goal': (-4.0, 0.0), 'speed': 0.5,
         'sway': 0.5, 'period': 1.2, 'commit_time': 4.0}],
        'An indecisive human swaying left and right before committing: the robot hesitates, '
        'then commits as attention rises.')
    s['several_humans'] = Scenario('several_humans', (-3.0, 0.0, 0.0), (3.0, 0.0), [
        {'model': 'unaware', 'start': (3.0, 0.3), 'goal': (-4.0, 0.3), 'speed': 0.5},
        {'model': 'crossing', 'point': (1.5, 0.0), 'heading': -math.pi / 2, 'speed': 0.4,
         'lead_time': 9.0},
        {'model': 'unaware', 'start': (5.0, -2.0), 'goal': (-4.0, 1.5), 'speed': 0.6}],
        40.0, description='Three humans: one vortex each, the opinion about the closest.')
    s['two_agents'] = Scenario('two_agents', LAB_START, (2.5, 0.0), [], 30.0,
                               second_agent={'start': (2.5, 0.05, math.pi),
                                             'goal': (-2.5, 0.05)},
                               description='Two walkers, each with an oval around the other '
                                           'and coupled opinions (Fig. 5).')
    return s


# The random protocol of Table I -------------------------------------------------------------

PROTOCOL = {
    'robot_start': (-3.0, 0.0, 0.0), 'goal': (3.0, 0.0), 'robot_speed': 0.5, 'robot_accel': 1.0,
    'conflict_x': (-1.0, 1.5), 'human_speed': (0.3, 1.0), 'approach_angle_deg': (-75.0, 75.0),
    'min_start_distance': 3.0, 'duration': 40.0}


def random_scenario(rng, index=0, protocol=PROTOCOL):
    """
    One scenario of the Table I protocol (see the README, "Protocol").

    An unaware human walks through a conflict point on the robot's straight path, timed to be
    there when a robot driving straight at cruise speed would be: a collision if the robot does
    not react. Drawn uniformly: conflict point x in conflict_x [m], human speed [m/s], approach
    angle [deg] from head-on (0: walking straight at the robot). Rejected and redrawn (same
    generator, so still deterministic): a human starting closer than min_start_distance [m] to
    the robot, or behind it, which no walker at 0.5 m/s could be expected to evade.
    """
    p = protocol
    sx, sy, _ = p['robot_start']
    while True:
        xc = rng.uniform(*p['conflict_x'])
        vh = rng.uniform(*p['human_speed'])
        psi = math.radians(rng.uniform(*p['approach_angle_deg']))
        heading = math.pi + psi
        t_c = (xc - sx) / p['robot_speed'] + p['robot_speed'] / (2.0 * p['robot_accel'])
        hx = xc - vh * t_c * math.cos(heading)
        hy = -vh * t_c * math.sin(heading)
        far = math.hypot(hx - sx, hy - sy) >= p['min_start_distance']
        if far and hx > sx:
            break
    goal = (xc + 8.0 * math.cos(heading), 8.0 * math.sin(heading))
    return Scenario(f'random_{index:04d}', p['robot_start'], p['goal'],
                    [{'model': 'unaware', 'start': (hx, hy), 'goal': goal, 'speed': vh}],
                    p['duration'],
                    description=f'conflict at x={xc:.2f} m, human {vh:.2f} m/s, '
                                f'approach {math.degrees(psi):+.1f} deg')


def random_scenarios(n, seed, protocol=PROTOCOL):
    """Return the first n scenarios of the protocol for this seed (a prefix of a longer set)."""
    rng = np.random.default_rng(seed)
    return [random_scenario(rng, i, protocol) for i in range(n)]
