"""
The FriWalk controllers as navground behaviours (registered on import).

Each behaviour wraps `core.controller.make_controller` with its own `Params`. Every core
parameter except `method` is a registered navground property of the same name, unit and range
(`dataclasses.fields` metadata), so an experiment YAML can set, e.g., ``k_u: 3.0``. A value out
of its range raises ValueError (core.params.ParameterError) naming the parameter; constraints
between parameters (x_t < b1, v_min <= v_max, u_min <= u_max) are checked when the controller
is next built, at the following control step, so a YAML may set them in any order.

Per control step (navground calls `compute_cmd_internal(time_step)`):
- robot: the agent's pose and world-frame velocity -> BodyState (ENU, m, rad, m/s);
- humans: the environment state's neighbours (positions, velocities); a neighbour's heading is
  the direction of its velocity; below HEADING_SPEED [m/s] the last heading seen for that id is
  kept, and a neighbour never seen moving is taken as facing the robot (full attention, the
  cautious choice);
- goal: the target's position (no position: the behaviour stops);
- output: twist (v [m/s], 0) and omega [rad/s] in the agent's frame (Frame.relative); navground
  then clips it to the agent's kinematics.
"""
import math
import types

import navground.core as nav

from ..core.controller import make_controller
from ..core.params import check_value, parameter_index, ParameterError, Params
from ..core.types import BodyState

HEADING_SPEED = 0.05   # m/s: slower neighbours keep their last heading

# navground behaviour name -> core method
BEHAVIOR_NAMES = {
    'friwalk_proposed': 'proposed',
    'friwalk_opinion': 'opinion',
    'friwalk_ovals': 'ovals',
}


def _description(f):
    m = f.metadata
    unit = f" [{m['unit']}]" if m.get('unit') and m['unit'] != '-' else ''
    return f"{m.get('description', f.name)}{unit}"


def _make_property(name, f):
    """Make the registered navground property of core parameter `name` (dataclass field f)."""
    def getter(self):
        return self._values[name]

    getter.__name__ = name
    getter = nav.register(f.default, _description(f))(getter)

    def setter(self, value):
        # raises ParameterError naming the parameter
        self._values[name] = check_value(name, value)
        self._controller = None         # rebuilt, fully validated, at the next step

    return property(getter, setter, doc=_description(f))


def _neighbour_heading(memory, key, n, robot):
    vx, vy = float(n.velocity[0]), float(n.velocity[1])
    if math.hypot(vx, vy) >= HEADING_SPEED:
        memory[key] = math.atan2(vy, vx)
    elif key not in memory:
        return math.atan2(robot.y - float(n.position[1]), robot.x - float(n.position[0]))
    return memory[key]


class _FriWalkMixin:
    """Shared implementation; the concrete classes are built by `_make_behavior`."""

    method = None

    def _setup(self):
        base = Params()
        self._values = {name: getattr(getattr(base, group), name)
                        for name, (group, _) in parameter_index().items() if name != 'method'}
        self._controller = None
        self._state = nav.GeometricState()
        self._headings = {}
        self._clock = 0.0       # [s], the stamp of each step's states (prediction error)
        self.last_internals = None

    def get_environment_state(self):
        """Return the geometric state (neighbours, obstacles) navground fills in each step."""
        return self._state

    def params(self):
        """Return the validated core Params of this behaviour (ParameterError if inconsistent)."""
        values = dict(self._values, method=self.method)
        return Params().with_values(values)

    def _ensure_controller(self):
        if self._controller is None:
            self._controller = make_controller(self.params())
            self._headings = {}
        return self._controller

    def reset_controller(self):
        """Forget the encounter (opinion, attention, frozen sides)."""
        if self._controller is not None:
            self._controller.reset()
        self._headings = {}
        self._clock = 0.0

    def compute_cmd_internal(self, time_step):
        """One step of the core controller: twist in the agent's frame (v [m/s], omega [rad/s])."""
        ctrl = self._ensure_controller()
        goal = self.get_target_position(nav.Frame.absolute)
        if goal is None or time_step <= 0.0:
            return nav.Twist2((0.0, 0.0), 0.0, frame=nav.Frame.relative)
        self._clock += float(time_step)
        p = self.position
        vel = self.velocity
        robot = BodyState(float(p[0]), float(p[1]), float(self.orientation),
                          float(vel[0]), float(vel[1]), self._clock)
        humans, ids = [], []
        for i, n in enumerate(self._state.neighbors):
            key = int(n.id) if n.id else -(i + 1)
            yaw = _neighbour_heading(self._headings, key, n, robot)
            humans.append(BodyState(float(n.position[0]), float(n.position[1]), yaw,
                                    float(n.velocity[0]), float(n.velocity[1]), self._clock))
            ids.append(key)
        if len(set(ids)) != len(ids):
            ids = None
        cmd, internals = ctrl.step(robot, humans, (float(goal[0]), float(goal[1])),
                                   float(time_step), ids=ids)
        self.last_internals = internals
        return nav.Twist2((cmd.v, 0.0), cmd.omega, frame=nav.Frame.relative)


def _make_behavior(class_name, nav_name, method, doc):
    index = parameter_index()

    def body(ns):
        for name, (_, f) in index.items():
            if name != 'method':
                ns[name] = _make_property(name, f)

        def __init__(self, kinematics=None, radius=0.0):
            nav.Behavior.__init__(self, kinematics, radius)
            self._setup()

        ns['__init__'] = __init__
        ns['__doc__'] = doc
        ns['method'] = method
        ns['__module__'] = __name__

    return types.new_class(class_name, (_FriWalkMixin, nav.Behavior), {'name': nav_name}, body)


FriWalkProposed = _make_behavior(
    'FriWalkProposed', 'friwalk_proposed', 'proposed',
    "FriWalk: opinion dynamics choose the side, oval vortex fields make the path (the paper's "
    'Algorithm 1).')
FriWalkOpinion = _make_behavior(
    'FriWalkOpinion', 'friwalk_opinion', 'opinion',
    'FriWalk baseline: opinion dynamics only, heading law of Cathcart et al.')
FriWalkOvals = _make_behavior(
    'FriWalkOvals', 'friwalk_ovals', 'ovals',
    "FriWalk baseline: oval limit cycles only, Boldrer's side rule.")

__all__ = ['BEHAVIOR_NAMES', 'FriWalkOpinion', 'FriWalkOvals', 'FriWalkProposed',
           'ParameterError']
