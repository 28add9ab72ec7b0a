"""
Deterministic fixed-step closed loop: the robot's planner loop + FriWalk kinematics + humans.

`simulate(scenario, params)` runs one scenario and returns a `Run` (numpy arrays of the whole
run plus its core.metrics); `simulate_batch` runs many. The controller runs inside the
planner loop the robot runs (friwalk_socnav.loop.PlannerLoop: the pose tracks with their
velocity estimate, hypotheses and memory, the stop zone, the caps), fed the simulated poses
at each step as the node feeds it the mocap's, so every result is the robot's code path.
Same inputs, same output: nothing here draws random numbers (scenarios are drawn beforehand
in scenarios.py; an erratic human draws from the seed in its own spec, the tracking noise
from its own seed).
"""
from dataclasses import dataclass, field, replace
import math
from typing import Optional

import numpy as np

from .controller import make_controller
from .controller_base import held_oval
from .humans import make_human
from .kinematics import FRIWALK_LIMITS, unicycle_step
from .metrics import evaluate_run, reason_shares
from .params import Params
from .tracking_noise import NoisyTracker, TrackingNoise
from .types import BodyState
from .velocity import Perception
from .world import step_world
from ..loop.params import NodeParams
from ..loop.planner_loop import PlannerLoop
from ..pose_filter import quaternion_of_yaw, track_of


@dataclass
class Scenario:
    """
    A robot, its goal and the humans around it.

    robot_start: (x, y, yaw) [m, m, rad]; goal: (x, y) [m]; humans: list of human-model dicts
    (see humans.make_human); duration: time limit [s]; second_agent: for the two-agent mode
    (the paper's Fig. 5), {'start': (x, y, yaw), 'goal': (x, y)} of another walker running the same
    controller with an oval around the robot (and the robot one around it); tracking_noise:
    None (the planner sees exact poses) or a tracking_noise.TrackingNoise on the humans'
    positions as the planner sees them (the metrics always use the true positions).
    """

    name: str
    robot_start: tuple
    goal: tuple
    humans: list = field(default_factory=list)
    duration: float = 30.0
    second_agent: Optional[dict] = None
    description: str = ''
    tracking_noise: Optional[TrackingNoise] = None


@dataclass
class Run:
    """One simulated run. Arrays are per step k (T rows); humans (T, N, .) with NaN if absent."""

    scenario: Scenario
    method: str
    t: np.ndarray
    robot: np.ndarray          # (T, 4): x, y, yaw, v
    humans: np.ndarray         # (T, N, 3): x, y, yaw
    command: np.ndarray        # (T, 3): v, omega, steering
    z: np.ndarray
    u: np.ndarray
    gamma: np.ndarray
    attended: np.ndarray
    inside: np.ndarray         # robot inside some human's limit cycle
    metrics: dict
    # (T, N, 3): held oval per human, axis yaw [rad], b1, x_t [m]; NaN
    ovals: Optional[np.ndarray] = None
    # (T,) the stage that decided each command (loop.planner_loop.Tick.decided_by)
    reasons: Optional[list] = None


def _opinion_of(controller):
    """Return the opinion z a controller shares in the two-agent mode (None: ovals baseline)."""
    state = getattr(controller, 'opinion', None)
    return None if state is None else state.z


def held_oval_rows(ctrl, names, column, n):
    """
    Rows (axis yaw [rad], b1 [m], x_t [m]) of the held ovals by human row (NaN: none).

    names: the tick's hypothesis ids; column: {track name: row}. A person seen in two places
    has two hypotheses: the first that holds an oval gives the row. Used by the simulation
    and by replay, so both record the ovals the same way.
    """
    rows = [(math.nan, math.nan, math.nan)] * n
    if getattr(ctrl, 'encounters', None):
        for key in names:
            held = held_oval(ctrl, key)
            i = column[track_of(key)]
            if held is not None and math.isnan(rows[i][0]):
                rows[i] = (held[0], held[1].b1, held[1].x_t)
    return rows


FRAME = 'world'
"""Frame of the simulated poses (the planner loop's default frame_id)."""
AGENT = 'agent'
"""Track name of the second walker (two-agent scenarios); humans are 'human1', ..."""


def _two_agent_params(params):
    return replace(params, oval=replace(params.oval, size_from_attention=True))


def simulate(scenario, params=None, dt=0.02, limits=FRIWALK_LIMITS, collision_radius=0.4,
             controller=None):
    """
    Run `scenario` with `params` (method in params.controller.method) at step dt [s].

    limits: the simulated walker (kinematics.KinematicLimits); default the front-steered
    FriWalk, kinematics.FRIWALK_LIMITS, for every method and every peer alike.

    controller: optional object with the controller interface (`.step(robot, humans, goal, dt,
    ids, opinions) -> (Command, Internals)`, `.reset()`, attribute `method`) that drives the
    robot instead of make_controller(params), e.g. a peer planner; it is reset first. The humans
    and the metrics are exactly those of the built-in methods.

    Every controller sees the bodies as the planner node does, through the same PlannerLoop:
    the humans' poses (exact, or with the scenario's tracking noise) offered to their tracks
    at each step, the robot's state with its velocity estimated from the positions, and the
    loop's rules on the command (a human in the stop zone: zero; the caps).
    """
    params = params if params is not None else Params()
    two = scenario.second_agent is not None
    if two:
        params = _two_agent_params(params)
    if controller is None:
        ctrl = make_controller(params)
    else:
        ctrl = controller
        ctrl.reset()
    models = [make_human(h) for h in scenario.humans]
    hstates = [m.start() for m in models]
    robot = BodyState(*scenario.robot_start)
    v_robot = 0.0
    if two:
        other_ctrl = make_controller(params)
        other = BodyState(*scenario.second_agent['start'])
        other_goal = tuple(scenario.second_agent['goal'])
        v_other = 0.0
    steps = int(round(scenario.duration / dt)) + 1
    offset = 1 if two else 0
    replayed = [i for i, m in enumerate(models) if hasattr(m, 'present')]
    absent = (math.nan, math.nan, math.nan)
    rob, hum, cmd, opi, att, inside, ovals, reasons = [], [], [], [], [], [], [], []
    reached, t_goal = False, math.nan
    perception_other = Perception()
    noise = scenario.tracking_noise
    # no noise: the poses go to the tracks as they are, with no per-body call per step
    tracker = NoisyTracker(noise, scenario.name) if noise is not None and noise.active else None
    ids_all = list(range(len(models)))
    names = [f'human{i + 1}' for i in ids_all]
    column = {n: i + offset for i, n in enumerate(names)}
    if two:
        column[AGENT] = 0
    loop = PlannerLoop(params, NodeParams(max_dt=max(NodeParams().max_dt, dt)),
                       humans=([AGENT] if two else []) + names, has_human_source=True,
                       controller=ctrl)
    loop.set_goal(scenario.goal)
    internals = None
    for k in range(steps):
        t = k * dt
        rob.append((robot.x, robot.y, robot.yaw, v_robot))
        row = [(h.x, h.y, h.yaw) for h in hstates]
        visible, ids = hstates, ids_all
        if replayed:
            gone = {i for i in replayed if not models[i].present(t)}
            if gone:
                for i in gone:
                    row[i] = absent
                ids = [i for i in ids_all if i not in gone]
                visible = [hstates[i] for i in ids]
        opinions = None
        keys = [names[i] for i in ids]
        if two:
            row.insert(0, (other.x, other.y, other.yaw))
            visible = [other] + visible
            keys = [AGENT] + keys
            opinions = {AGENT: _opinion_of(other_ctrl)}
        hum.append(row)
        # the loop sees poses, as on the robot: the tracks estimate the velocities
        for key, h in zip(keys, visible):
            if tracker is not None:
                h = tracker.seen(key, h, t)
            loop.human_pose(key, t, t, FRAME, (h.x, h.y, 0.0), quaternion_of_yaw(h.yaw))
        loop.set_robot_state(robot._replace(stamp=t))
        tick = loop.tick(t, opinions)
        command = tick.command
        reasons.append(tick.decided_by)
        internals = tick.internals if tick.internals is not None else internals
        cmd.append((command.v, command.omega, command.steering))
        if internals is None:
            opi.append((0.0, 0.0, 0))
            att.append(-1)
            inside.append(False)
            ovals.append([absent] * len(row))
        else:
            opi.append((internals.z, internals.u, internals.gamma))
            a = internals.attended
            att.append(column[track_of(tick.names[a])] if 0 <= a < len(tick.names) else -1)
            inside.append(any(level > 0.0 for level in internals.rho))
            ovals.append(held_oval_rows(loop.controller, tick.names, column, len(row)))
        if tick.reason == 'at_goal':
            reached, t_goal = True, t
            break
        if two:
            seen_other = loop.humans[AGENT].state
            c2, _ = other_ctrl.step(seen_other, [perception_other.see('robot', robot, t)],
                                    other_goal, dt, ids=['robot'],
                                    opinions=[_opinion_of(loop.controller)])
            other = unicycle_step(other, c2.v, c2.omega, dt, limits, v_other)
            v_other = other.speed
        robot, hstates = step_world(robot, command, models, hstates, t, dt, limits, v_robot)
        v_robot = robot.speed
    n = len(models) + offset
    t_arr = np.arange(len(rob)) * dt
    rob = np.array(rob, dtype=float)
    hum = np.array(hum, dtype=float).reshape(len(t_arr), n, 3)
    cmd = np.array(cmd, dtype=float)
    opi = np.array(opi, dtype=float)
    metrics = evaluate_run(t_arr, rob[:, :2], rob[:, 2], hum[:, :, :2],
                           scenario.robot_start[:2], scenario.goal, reached, t_goal,
                           collision_radius)
    metrics['reason_shares'] = reason_shares(reasons)
    method = params.controller.method if controller is None else controller.method
    return Run(scenario, method, t_arr, rob, hum, cmd, opi[:, 0], opi[:, 1],
               opi[:, 2].astype(int), np.array(att, dtype=int), np.array(inside, dtype=bool),
               metrics, np.array(ovals, dtype=float).reshape(len(t_arr), n, 3), reasons)


def with_method(params: Params, method: str) -> Params:
    """Params with controller.method set."""
    return replace(params, controller=replace(params.controller, method=method))


def simulate_batch(scenarios, params=None, methods=('opinion', 'ovals', 'proposed'), dt=0.02,
                   progress=None):
    """
    Every method on every scenario: {method: [metrics dict per scenario]}.

    progress: optional callable(done, total) for long runs.
    """
    params = params if params is not None else Params()
    out = {m: [] for m in methods}
    total, done = len(scenarios) * len(methods), 0
    for m in methods:
        pm = with_method(params, m)
        for sc in scenarios:
            out[m].append(simulate(sc, pm, dt).metrics)
            done += 1
            if progress is not None:
                progress(done, total)
    return out
