"""
The paper's scenarios (its Sec. IV) and the random Table I protocol.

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
    """{name: Scenario} of the paper's scenarios (its Sec. IV)."""
    s = {}
    s['head_on'] = _lab('head_on', [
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

# Several humans converging on the robot's path, each timed like the single human of PROTOCOL.
SEVERAL_PROTOCOL = dict(PROTOCOL, humans_count=(2, 5), conflict_x=(-1.5, 2.0),
                        min_human_separation=1.0)

PROTOCOLS = {'single': PROTOCOL, 'several': SEVERAL_PROTOCOL}

# The protocol's human models (--humans): 'mix' draws one of HUMAN_MODELS per human.
HUMAN_MODELS = ('unaware', 'reactive', 'erratic')
HUMAN_CHOICES = HUMAN_MODELS + ('mix',)
# The human models and their seeds come from a second generator, numpy default_rng((seed,
# HUMAN_STREAM)), so the geometry and timing of a seed are the same whatever --humans is.
HUMAN_STREAM = 1


def _draw_crossing(rng, p):
    """
    Draw one human crossing the robot's straight path, timed to meet the robot there.

    Returns (conflict x [m], speed [m/s], approach angle from head-on [rad], start (x, y) [m],
    heading [rad]). Redraws (same generator) a start closer than min_start_distance [m] to the
    robot or behind it.
    """
    sx, sy, _ = p['robot_start']
    while True:
        xc = rng.uniform(*p['conflict_x'])
        vh = rng.uniform(*p['human_speed'])
        psi = math.radians(rng.uniform(*p['approach_angle_deg']))
        heading = math.pi + psi
        t_c = conflict_time(xc, p)
        hx = xc - vh * t_c * math.cos(heading)
        hy = -vh * t_c * math.sin(heading)
        far = math.hypot(hx - sx, hy - sy) >= p['min_start_distance']
        if far and hx > sx:
            return xc, vh, psi, (hx, hy), heading


def conflict_time(xc, protocol=PROTOCOL):
    """
    Time [s] a robot driving straight from rest reaches x = xc [m] on its path.

    t_c = (xc - x_start) / v + v / (2 a): cruise speed v [m/s] reached at acceleration a
    [m/s^2] (robot_speed, robot_accel).
    """
    v, a = protocol['robot_speed'], protocol['robot_accel']
    return (xc - protocol['robot_start'][0]) / v + v / (2.0 * a)


def _human(model, start, heading, xc, speed, human_rng):
    """
    Human-model dict walking from `start` along `heading` through (xc, 0), 8 m past it.

    model: one of HUMAN_MODELS or 'mix'. Two numbers are always drawn from human_rng (the
    model of a mix, the seed of an erratic walker), so every choice keeps the stream aligned.
    """
    pick = int(human_rng.integers(len(HUMAN_MODELS)))
    seed = int(human_rng.integers(2 ** 31))
    if model == 'mix':
        model = HUMAN_MODELS[pick]
    goal = (xc + 8.0 * math.cos(heading), 8.0 * math.sin(heading))
    spec = {'model': model, 'start': start, 'goal': goal, 'speed': speed}
    if model == 'erratic':
        spec['seed'] = seed
    return spec


def _check_humans(humans):
    if humans not in HUMAN_CHOICES:
        raise ValueError(f"human model '{humans}' is not one of {', '.join(HUMAN_CHOICES)}")


def random_scenario(rng, index=0, protocol=PROTOCOL, humans='unaware', human_rng=None):
    """
    One scenario of the Table I protocol (see the README, "Protocol").

    A human walks through a conflict point on the robot's straight path, timed to be there
    when a robot driving straight at cruise speed would be: a collision if the robot does not
    react (and an unaware human does not). Drawn uniformly: conflict point x in conflict_x
    [m], human speed [m/s], approach angle [deg] from head-on (0: walking straight at the
    robot). Rejected and redrawn (same generator, so still deterministic): a human starting
    closer than min_start_distance [m] to the robot, or behind it, which no walker at 0.5 m/s
    could be expected to evade. humans: 'unaware' (walks straight, ignores the robot),
    'reactive', 'erratic' or 'mix' (core.humans), drawn from human_rng (random_scenarios
    passes one per seed; None: a fresh default_rng(HUMAN_STREAM)); the geometry from rng
    alone.
    """
    _check_humans(humans)
    p = protocol
    xc, vh, psi, start, heading = _draw_crossing(rng, p)
    if human_rng is None:
        human_rng = np.random.default_rng(HUMAN_STREAM)
    spec = _human(humans, start, heading, xc, vh, human_rng)
    description = (f'conflict at x={xc:.2f} m, human {vh:.2f} m/s, '
                   f'approach {math.degrees(psi):+.1f} deg')
    if spec['model'] != 'unaware':
        description += f", {spec['model']} human"
    return Scenario(f'random_{index:04d}', p['robot_start'], p['goal'], [spec], p['duration'],
                    description=description)


def random_scenarios(n, seed, protocol=PROTOCOL, humans='unaware'):
    """Return the first n scenarios of the protocol for this seed (a prefix of a longer set)."""
    rng = np.random.default_rng(seed)
    human_rng = np.random.default_rng((seed, HUMAN_STREAM))
    return [random_scenario(rng, i, protocol, humans, human_rng) for i in range(n)]


def several_scenario(rng, index=0, protocol=SEVERAL_PROTOCOL, humans='unaware',
                     human_rng=None):
    """
    One scenario of the several-humans protocol: 2-5 humans converging on the robot's path.

    The number of humans is drawn uniformly in humans_count; each is drawn like the single
    human of random_scenario (its own conflict point in conflict_x, speed, approach angle,
    timed to meet the straight-driving robot there). A human starting within
    min_human_separation [m] of an earlier one is redrawn (same generator).
    """
    _check_humans(humans)
    p = protocol
    low, high = p['humans_count']
    count = int(rng.integers(low, high + 1))
    if human_rng is None:
        human_rng = np.random.default_rng(HUMAN_STREAM)
    drawn = []
    while len(drawn) < count:
        xc, vh, psi, start, heading = _draw_crossing(rng, p)
        if all(math.dist(start, other[3]) >= p['min_human_separation'] for other in drawn):
            drawn.append((xc, vh, psi, start, heading))
    specs = [_human(humans, start, heading, xc, vh, human_rng)
             for xc, vh, psi, start, heading in drawn]
    parts = [f"x={xc:.2f} m {vh:.2f} m/s {math.degrees(psi):+.0f} deg {spec['model']}"
             for (xc, vh, psi, _, _), spec in zip(drawn, specs)]
    return Scenario(f'several_{index:04d}', p['robot_start'], p['goal'], specs, p['duration'],
                    description=f"{count} humans: {'; '.join(parts)}")


def several_scenarios(n, seed, protocol=SEVERAL_PROTOCOL, humans='unaware'):
    """Return the first n several-humans scenarios for this seed (a prefix of a longer set)."""
    rng = np.random.default_rng(seed)
    human_rng = np.random.default_rng((seed, HUMAN_STREAM))
    return [several_scenario(rng, i, protocol, humans, human_rng) for i in range(n)]


def protocol_scenarios(protocol, n, seed, humans='unaware'):
    """Return the first n scenarios of protocol 'single' (Table I) or 'several' for a seed."""
    if protocol == 'single':
        return random_scenarios(n, seed, humans=humans)
    if protocol == 'several':
        return several_scenarios(n, seed, humans=humans)
    raise ValueError(f"protocol '{protocol}' is not one of {', '.join(PROTOCOLS)}")
