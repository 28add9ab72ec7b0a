"""
Human motion models for simulation: unaware, cooperative, crossing, indecisive, replayed.

Each model is a small object with `start()` -> BodyState and
`step(state, robot, t, dt)` -> BodyState (the state after dt [s] at time t [s]); models that
ignore the robot simply do not read it. Positions in m, speeds in m/s, angles in rad.
`make_human(spec)` builds one from a plain dict (the scenario YAML's `humans:` entries).
"""
import bisect
from dataclasses import dataclass
import math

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

    Heading = direction to the goal + beta tanh(z_h) (the opinion-only law of SPEC 4 used as a
    human model), with the robot as the attended agent while it is ahead within `view` [m].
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


MODELS = {'unaware': Unaware, 'cooperative': Cooperative, 'indecisive': Indecisive}


def make_human(spec):
    """
    Build a human model from a dict: {model, start: [x, y], goal: [x, y], speed, ...}.

    model: 'unaware' | 'cooperative' | 'indecisive' | 'crossing' | 'replay'. Extra keys are
    the model's own (sway, period, commit_time, beta; crossing: point, heading, lead_time;
    replay: t, x, y lists). Raises ValueError naming the missing or unknown key.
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
