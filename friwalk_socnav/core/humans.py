"""
Human motion models: unaware, cooperative, crossing, indecisive, reactive, erratic, replayed.

Each model is a small object with `start()` -> BodyState and
`step(state, robot, t, dt)` -> BodyState (the state after dt [s] at time t [s]); models that
ignore the robot simply do not read it. A model with `sees_others = True` (the reactive one)
also takes `others`, the other humans' states. Positions in m, speeds in m/s, angles in rad.
`make_human(spec)` builds one from a plain dict (the scenario YAML's `humans:` entries); a
model that draws random numbers takes its seed from that dict, so a scenario is reproducible.
"""
import bisect
from dataclasses import dataclass
import math
import random

from .opinion import OpinionState, wrap
from .params import OpinionParams
from .types import BodyState


def _walk(state, heading, speed, dt):
    """Constant-velocity step along `heading` [rad] at `speed` [m/s]."""
    vx, vy = speed * math.cos(heading), speed * math.sin(heading)
    return BodyState(state.x + vx * dt, state.y + vy * dt, heading, vx, vy, state.stamp + dt)


def _toward(state, goal, speed, dt, tolerance=0.05):
    """Walk straight toward `goal` (x, y); stand still (keeping the heading) once there."""
    dx, dy = goal[0] - state.x, goal[1] - state.y
    d = math.hypot(dx, dy)
    if d < tolerance:
        return BodyState(state.x, state.y, state.yaw, 0.0, 0.0, state.stamp + dt)
    return _walk(state, math.atan2(dy, dx), min(speed, d / dt), dt)


@dataclass
class Unaware:
    """Walks straight from `start` to `goal` at `speed`, ignoring the robot."""

    start_xy: tuple
    goal: tuple
    speed: float = 1.0

    def start(self):
        h = math.atan2(self.goal[1] - self.start_xy[1], self.goal[0] - self.start_xy[0])
        return BodyState(self.start_xy[0], self.start_xy[1], h,
                         self.speed * math.cos(h), self.speed * math.sin(h), 0.0)

    def step(self, state, robot, t, dt):
        return _toward(state, self.goal, self.speed, dt)


@dataclass
class Cooperative(Unaware):
    """
    Walks to its goal and gives way: its own opinion dynamics about the robot.

    Heading = direction to the goal + beta tanh(z_h) (the opinion-only law of core/baselines.py
    used as a human model), with the robot as the attended agent while it is ahead within `view`
    [m].
    """

    beta: float = math.pi / 5
    view: float = 6.0

    def __post_init__(self):
        self.opinion = OpinionState(OpinionParams())

    def step(self, state, robot, t, dt):
        to_goal = math.atan2(self.goal[1] - state.y, self.goal[0] - state.x)
        if math.hypot(self.goal[0] - state.x, self.goal[1] - state.y) < 0.05:
            return BodyState(state.x, state.y, state.yaw, 0.0, 0.0, state.stamp + dt)
        if robot is not None and self._sees(state, robot):
            self.opinion.update(state, robot, dt)
        else:
            self.opinion.reset()
        return _walk(state, to_goal + self.beta * math.tanh(self.opinion.z), self.speed, dt)

    def _sees(self, state, robot):
        """Tell whether the robot is ahead (within +-90 deg of the heading) and within `view`."""
        dx, dy = robot.x - state.x, robot.y - state.y
        ahead = abs(wrap(math.atan2(dy, dx) - state.yaw)) < math.pi / 2
        return ahead and math.hypot(dx, dy) < self.view


def crossing(path_point, heading, speed, lead_time, far=10.0):
    """
    Build an unaware human crossing a path: at `path_point` after `lead_time` [s], along `heading`.

    Starts speed * lead_time before the point and walks on `far` metres past it.
    """
    c, s = math.cos(heading), math.sin(heading)
    back = speed * lead_time
    return Unaware((path_point[0] - back * c, path_point[1] - back * s),
                   (path_point[0] + far * c, path_point[1] + far * s), speed)


@dataclass
class Indecisive(Unaware):
    """
    Hesitate before committing to the goal.

    Sways +-`sway` [rad] about its goal direction, switching every `period` [s], until
    `commit_time` [s]; then walks straight to its goal.
    """

    sway: float = 0.6
    period: float = 1.5
    commit_time: float = 5.0

    def step(self, state, robot, t, dt):
        if t >= self.commit_time:
            return _toward(state, self.goal, self.speed, dt)
        to_goal = math.atan2(self.goal[1] - state.y, self.goal[0] - state.x)
        side = 1.0 if int(t / self.period) % 2 == 0 else -1.0
        return _walk(state, to_goal + side * self.sway, self.speed, dt)


@dataclass
class Reactive(Unaware):
    """
    Social-force pedestrian: walks to its goal, pushed away from the robot and other humans.

    After Helbing and Molnar, Phys. Rev. E 51, 4282 (1995):
    dv/dt = (speed e_goal - v) / tau + sum_j A exp((r_j - d_j) / B) w_j n_j   [m/s^2]

    e_goal: unit vector to the goal; tau [s]: relaxation time; for each neighbour j (the robot,
    the other humans) at centre distance d_j along the unit vector n_j pointing from j to this
    human, r_j = radius + (robot_radius or radius) [m] the sum of the radii, A =
    `repulsion` [m/s^2] and B = `repulsion_range` [m]; w_j = lam + (1 - lam)(1 + cos phi_j) / 2
    weighs a neighbour ahead (phi_j: angle between the walking direction and the direction to
    j) more than one behind (lam = `anisotropy`, 1: isotropic). The speed is capped at
    `max_speed_factor` * speed. Semi-implicit Euler; stands still within 0.05 m of its goal.
    """

    tau: float = 0.5
    repulsion: float = 2.1
    repulsion_range: float = 0.3
    radius: float = 0.3
    robot_radius: float = 0.3
    anisotropy: float = 0.35
    max_speed_factor: float = 1.3

    sees_others = True

    def step(self, state, robot, t, dt, others=()):
        dx, dy = self.goal[0] - state.x, self.goal[1] - state.y
        d_goal = math.hypot(dx, dy)
        if d_goal < 0.05:
            return BodyState(state.x, state.y, state.yaw, 0.0, 0.0, state.stamp + dt)
        ax = (self.speed * dx / d_goal - state.vx) / self.tau
        ay = (self.speed * dy / d_goal - state.vy) / self.tau
        walking = (math.cos(state.yaw), math.sin(state.yaw))
        neighbours = [] if robot is None else [(robot, self.robot_radius)]
        neighbours += [(o, self.radius) for o in others]
        for body, body_radius in neighbours:
            fx, fy = self._push(state, body, self.radius + body_radius, walking)
            ax, ay = ax + fx, ay + fy
        vx, vy = state.vx + ax * dt, state.vy + ay * dt
        v = math.hypot(vx, vy)
        cap = self.max_speed_factor * self.speed
        if v > cap:
            vx, vy, v = vx * cap / v, vy * cap / v, cap
        yaw = math.atan2(vy, vx) if v > 1e-6 else state.yaw
        return BodyState(state.x + vx * dt, state.y + vy * dt, yaw, vx, vy, state.stamp + dt)

    def _push(self, state, body, reach, walking):
        """Repulsion A exp((r - d) / B) w n from one neighbour [m/s^2] (see the class)."""
        nx, ny = state.x - body.x, state.y - body.y
        d = math.hypot(nx, ny)
        if d < 1e-9:
            return 0.0, 0.0
        nx, ny = nx / d, ny / d
        cos_phi = -(walking[0] * nx + walking[1] * ny)     # neighbour ahead: +1
        weight = self.anisotropy + (1.0 - self.anisotropy) * (1.0 + cos_phi) / 2.0
        magnitude = self.repulsion * math.exp((reach - d) / self.repulsion_range) * weight
        return magnitude * nx, magnitude * ny


@dataclass
class Erratic(Unaware):
    """
    A walker whose heading wanders about the direction to its goal; ignores the robot.

    heading = atan2(p_goal - p) + phi, with phi an Ornstein-Uhlenbeck process of stationary
    standard deviation `sigma` [rad] and correlation time `tau` [s], integrated exactly:
    phi_k+1 = phi_k e^(-dt/tau) + sigma sqrt(1 - e^(-2 dt/tau)) N(0, 1), phi_0 = 0, at a
    constant `speed`. The normal draws come from random.Random(seed), restarted by `start()`,
    so a given seed (and dt) always gives the same walk. A constant-velocity prediction of it
    is wrong within a few tau.
    """

    sigma: float = 0.3
    tau: float = 1.5
    seed: int = 0

    def __post_init__(self):
        self._restart()

    def _restart(self):
        self._rng = random.Random(int(self.seed))
        self._phi = 0.0

    def start(self):
        self._restart()
        return super().start()

    def step(self, state, robot, t, dt):
        dx, dy = self.goal[0] - state.x, self.goal[1] - state.y
        if math.hypot(dx, dy) < 0.05:
            return BodyState(state.x, state.y, state.yaw, 0.0, 0.0, state.stamp + dt)
        decay = math.exp(-dt / self.tau)
        self._phi = self._phi * decay + \
            self.sigma * math.sqrt(1.0 - decay * decay) * self._rng.gauss(0.0, 1.0)
        return _walk(state, math.atan2(dy, dx) + self._phi, self.speed, dt)


class Replay:
    """
    A recorded trajectory: timed positions (t [s], x [m], y [m]), linearly interpolated.

    Heading and velocity come from the segment being traversed; before the first sample the
    human stands at it, after the last it stands at the last. `present(t)` says whether the
    recording covers t (a pedestrian is only annotated while in view).
    """

    def __init__(self, times, xs, ys):
        if not (len(times) == len(xs) == len(ys)) or len(times) < 2:
            raise ValueError('a replayed trajectory needs >= 2 samples of (t, x, y)')
        order = sorted(range(len(times)), key=lambda k: times[k])
        self.t = [float(times[k]) for k in order]
        self.x = [float(xs[k]) for k in order]
        self.y = [float(ys[k]) for k in order]
        if any(b <= a for a, b in zip(self.t, self.t[1:])):
            raise ValueError('a replayed trajectory needs strictly increasing times')

    def present(self, t):
        return self.t[0] <= t <= self.t[-1]

    def at(self, t):
        """Return the state at time t [s]."""
        k = min(max(bisect.bisect_right(self.t, t) - 1, 0), len(self.t) - 2)
        t0, t1 = self.t[k], self.t[k + 1]
        a = min(max((t - t0) / (t1 - t0), 0.0), 1.0)
        x = self.x[k] + a * (self.x[k + 1] - self.x[k])
        y = self.y[k] + a * (self.y[k + 1] - self.y[k])
        vx = (self.x[k + 1] - self.x[k]) / (t1 - t0)
        vy = (self.y[k + 1] - self.y[k]) / (t1 - t0)
        if not self.present(t):
            vx = vy = 0.0
        yaw = math.atan2(self.y[k + 1] - self.y[k], self.x[k + 1] - self.x[k])
        return BodyState(x, y, yaw, vx, vy, t)

    def start(self):
        return self.at(self.t[0])

    def step(self, state, robot, t, dt):
        return self.at(t + dt)


MODELS = {'unaware': Unaware, 'cooperative': Cooperative, 'indecisive': Indecisive,
          'reactive': Reactive, 'erratic': Erratic}


def make_human(spec):
    """
    Build a human model from a dict: {model, start: [x, y], goal: [x, y], speed, ...}.

    model: 'unaware' | 'cooperative' | 'indecisive' | 'reactive' | 'erratic' | 'crossing' |
    'replay'. Extra keys are the model's own (sway, period, commit_time, beta; reactive: tau,
    repulsion, repulsion_range, radius, robot_radius, anisotropy, max_speed_factor; erratic:
    sigma, tau, seed; crossing: point, heading, lead_time; replay: t, x, y lists). Raises
    ValueError naming the missing or unknown key.
    """
    spec = dict(spec)
    model = spec.pop('model', 'unaware')
    spec.pop('name', None)
    try:
        if model == 'crossing':
            return crossing(tuple(spec.pop('point')), float(spec.pop('heading')),
                            float(spec.pop('speed', 1.0)), float(spec.pop('lead_time')),
                            **{k: float(v) for k, v in spec.items()})
        if model == 'replay':
            return Replay(spec.pop('t'), spec.pop('x'), spec.pop('y'))
        cls = MODELS[model]
    except KeyError as exc:
        raise ValueError(f"human model '{model}': missing key {exc}") from None
    except TypeError as exc:
        raise ValueError(f"human model '{model}': {exc}") from None
    if 'start' not in spec or 'goal' not in spec:
        raise ValueError(f"human model '{model}' needs 'start' and 'goal'")
    start = tuple(float(v) for v in spec.pop('start'))
    goal = tuple(float(v) for v in spec.pop('goal'))
    try:
        return cls(start, goal, **{k: float(v) for k, v in spec.items()})
    except TypeError as exc:
        raise ValueError(f"human model '{model}': {exc}") from None
