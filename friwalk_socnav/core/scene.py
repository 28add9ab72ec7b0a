"""
The humans one control step looks at: those within the walker's reach (no ROS, plain Python).

A human at distance d [m] from the walker, walking at |v| [m/s], can come within r [m] of it
in T [s] only if both walk straight at each other:

    d - T (v_max + |v|) <= r                                        (reach slack <= r)

Every stage of the proposed controller looks no farther: the oval (its tip plus its width,
stretched over lookahead_time), the conflict test, the speed plan (also over its waiting
horizon), the clearance guard and the safety filter (clearance plus the largest widening), and
the opinion's attention (attention_range, a disc: a standing human there is attended). With T
the longest of their horizons and r the largest of their radii, a human out of that reach
cannot change the command, so the step drops such humans once, before any stage runs, instead
of every stage looping over a crowd the walker cannot reach. A human enters the scene at
least T seconds before it could come within r, so the stages' own memories of it (velocity
filter, prediction error) start well before it can matter.
"""
import math
from typing import NamedTuple, Sequence

from .oval import OvalShape
from .params import Params
from .types import BodyState


class Reach(NamedTuple):
    """
    How far a step looks: a human is in reach if d - T (v_max + |v|) <= r for one (T, r).

    bounds: ((T [s], r [m]), ...), one per kind of stage; v_max: the walker's top speed [m/s].
    """

    bounds: tuple
    v_max: float


def reach_slack(dist, speed, horizon, v_max):
    """
    How far [m] beyond any radius a human stays for horizon [s]: dist - horizon (v_max + speed).

    dist [m] from the walker, speed [m/s] its own; floats or arrays. It may come within a
    radius r in that time (both walking straight, the walker at v_max) only if slack <= r.
    """
    return dist - horizon * (v_max + speed)


def reach_of(params: Params) -> Reach:
    """
    Return the union of every stage's reach under `params` (see the module).

    Three bounds: the oval (its tip plus its width, the tip moved out by lookahead_time at the
    closing speed), the predictive stages (the largest clearance plus widening over the longest
    horizon: conflict test, speed plan and its wait, guard, safety filter) and the attention
    disc (attention_range, no horizon; only with attend 'in_view').
    """
    c, o = params.controller, params.oval
    shape = OvalShape.from_params(o, o.b1)      # the two-agent oval grows up to b1 itself
    widening = c.guard_growth_cap if c.guard_growth_gain > 0.0 else 0.0
    clearance = max(c.conflict_clearance, c.plan_clearance, c.safety_clearance + widening)
    horizon = max(c.plan_horizon, c.plan_wait_horizon, c.safety_horizon)
    bounds = [(o.lookahead_time, shape.reach + shape.b2), (horizon, clearance)]
    if c.attend == 'in_view':
        bounds.append((0.0, c.attention_range))
    return Reach(tuple(bounds), c.v_max)


class Scene(NamedTuple):
    """
    The humans of one step within reach, with what every stage's reach test needs.

    indices: their positions in the step's input; distance: |p_i - p_r| [m] of each from the
    walker; speed: |v_i| [m/s] of each, as measured. Computed once per step (math.hypot),
    so each later stage's test over its own (T, r) is arithmetic on these (`slacks`).
    """

    indices: list
    distance: list
    speed: list


def scene_of(robot: BodyState, humans: Sequence[BodyState], reach: Reach) -> Scene:
    """
    Return the Scene of the humans within `reach` of the walker at `robot` (see the module).

    A human whose distance or speed is not a number is kept: unknown is never out of reach.
    """
    x, y, v_max, bounds = robot.x, robot.y, reach.v_max, reach.bounds
    index, distance, speed = [], [], []
    for k, h in enumerate(humans):
        d, s = math.hypot(h.x - x, h.y - y), math.hypot(h.vx, h.vy)
        # written as 'not out of every reach': a NaN position or velocity keeps the human
        if not all(reach_slack(d, s, horizon, v_max) > radius for horizon, radius in bounds):
            index.append(k)
            distance.append(d)
            speed.append(s)
    return Scene(index, distance, speed)


def in_reach(robot: BodyState, humans: Sequence[BodyState], reach: Reach) -> list:
    """Return the indices of the humans within `reach` of the walker at `robot` (scene_of)."""
    return scene_of(robot, humans, reach).indices


def slacks(distance: Sequence[float], speed: Sequence[float], horizon: float,
           v_max: float) -> list:
    """reach_slack of each human from its distance [m] and speed [m/s] (a list, in order)."""
    return [reach_slack(d, s, horizon, v_max) for d, s in zip(distance, speed)]
