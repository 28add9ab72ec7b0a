"""
Typed, validated parameters of the method, one dataclass per concern.

Every field carries its description, unit and allowed range in the dataclass metadata, so the
ROS node declares the same parameters (with descriptors) and the CLI reads the same YAML without
a second list. Defaults are the paper's published values where the paper gives them
(its Sec. II-III); the others are this package's choices, documented in the README.
"""
from dataclasses import asdict, dataclass, field, fields, replace
import math


class ParameterError(ValueError):
    """A parameter has an impossible value; the message names the parameter."""

    def __init__(self, name, value, reason):
        super().__init__(f"parameter '{name}' = {value!r}: {reason}")
        self.name = name
        self.value = value
        self.reason = reason


def _p(default, description, unit='', low=None, high=None, low_open=False, high_open=False,
       choices=None):
    """Declare one parameter field with its metadata (range is inclusive unless *_open)."""
    return field(default=default, metadata={
        'description': description, 'unit': unit, 'low': low, 'high': high,
        'low_open': low_open, 'high_open': high_open, 'choices': choices})


class _Validated:
    """Mixin: range checks from field metadata, then the dataclass's own `_check`."""

    def __post_init__(self):
        for f in fields(self):
            _check_field(f, getattr(self, f.name))
        self._check()

    def _check(self):
        """Cross-field constraints; overridden where needed."""

    def replace(self, **changes):
        """Return a validated copy with some fields changed."""
        return replace(self, **changes)


def _check_field(f, value):
    m = f.metadata
    name = f.name
    if m.get('choices') is not None:
        if value not in m['choices']:
            raise ParameterError(name, value, f"must be one of {list(m['choices'])}")
        return
    if isinstance(f.default, bool):
        if not isinstance(value, bool):
            raise ParameterError(name, value, 'must be true or false')
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, value, 'must be a number')
    if not math.isfinite(value):
        raise ParameterError(name, value, 'must be finite')
    low, high = m.get('low'), m.get('high')
    if low is not None and (value < low or (m['low_open'] and value == low)):
        raise ParameterError(name, value, f"must be {'>' if m['low_open'] else '>='} {low}")
    if high is not None and (value > high or (m['high_open'] and value == high)):
        raise ParameterError(name, value, f"must be {'<' if m['high_open'] else '<='} {high}")


TWO_AGENT_B1_MIN_SHARE = 0.6
"""Two-agent mode: b1 at zero attention over b1 at full attention (the paper: 1.5 / 2.5)."""

OVALS_REPULSION_PER_ATTRACTION = 1.25
"""Ovals-only baseline: repulsion gain per unit of k_att (Boldrer's code: F_max = 5, k_a = 4)."""

_ONE_CLEARANCE = "renamed: use 'safety_clearance' (one clearance for the guard and the filter)"
_ONE_HORIZON = "renamed: use 'safety_horizon' (one horizon for the guard and the filter)"
_TWO_AGENT_SIZE = ("retired: in two-agent mode b1 grows from 0.6 b1 to b1 (the paper's 1.5 to "
                   '2.5 m)')
RETIRED = {
    'guard_radius': _ONE_CLEARANCE, 'filter_clearance': _ONE_CLEARANCE,
    'guard_horizon': _ONE_HORIZON, 'filter_horizon': _ONE_HORIZON,
    'conflict_horizon': "merged: use 'plan_horizon' (one horizon for the walker's plan on its "
                        'goal line)',
    'k_rep_ovals': "retired: the ovals-only baseline's repulsion is 1.25 k_att (Boldrer's code)",
    'b1_min': _TWO_AGENT_SIZE, 'b1_max': _TWO_AGENT_SIZE,
}
"""Parameter names that existed before and what became of them (said in the error)."""


def unknown_reason(name):
    """Why `name` is not a parameter: 'unknown parameter', or what became of a retired one."""
    return RETIRED.get(name, 'unknown parameter')


@dataclass(frozen=True)
class OpinionParams(_Validated):
    """Opinion and attention dynamics (the paper, Sec. II-A, after Cathcart et al. 2023)."""

    d_r: float = _p(1.5, 'opinion damping d_r', '1/s', 0.0, low_open=True)
    alpha_r: float = _p(100.0, 'opinion self-reinforcement alpha_r', '-', 0.0, low_open=True)
    gamma_r: float = _p(100.0, "weight gamma_r of the human's perceived opinion z_hat", '-')
    b_r: float = _p(0.0, 'opinion bias b_r (> 0 favours passing by moving left)', '-')
    u_min: float = _p(0.0, 'minimum (resting) attention u_min', '-', 0.0)
    u_max: float = _p(1.5, 'maximum attention u_max', '-', 0.0)
    R_r: float = _p(3.0, 'critical distance R_r: attention half-way at chi = R_r kappa', 'm',
                    0.0, low_open=True)
    n: float = _p(7.0, 'Hill exponent n of the attention function', '-', 1.0)
    tau_u: float = _p(1.0, 'attention time constant tau_u', 's', 0.0, low_open=True)
    z_hat_max: float = _p(3.0, 'clip of the perceived human opinion |z_hat|', '-', 0.0,
                          low_open=True)
    cue: str = _p('tan', 'perceived opinion z_hat = tan(eta) (paper) or sin(eta)', '',
                  choices=('tan', 'sin'))
    attention_mode: str = _p('distance', 'attention driven by distance (paper) or by time to '
                             'collision along the line of sight', '', choices=('distance', 'ttc'))
    z_initial: float = _p(0.0, 'opinion after a reset (a tiny value breaks exact symmetry '
                          'in simulation)', '-', -1.0, 1.0)
    gamma_c: float = _p(50.0, "two-agent mode: weight gamma_c > 0 of the other agent's opinion",
                        '-', 0.0)

    def _check(self):
        if self.u_max < self.u_min:
            raise ParameterError('u_max', self.u_max, f'must be >= u_min ({self.u_min})')

    @property
    def u_critical(self):
        """Attention above which the neutral opinion is unstable: u* = d_r / alpha_r."""
        return self.d_r / self.alpha_r


@dataclass(frozen=True)
class OvalParams(_Validated):
    """Oval limit cycle and vortex field around each human (the paper, Sec. II-B)."""

    b1: float = _p(3.5, 'major semi-axis b1 of the oval, along its axis (the paper: 2.5)', 'm',
                   0.0, low_open=True)
    epsilon: float = _p(0.5, 'axis ratio epsilon = b2 / b1', '-', 0.0, low_open=True)
    nu: float = _p(0.5, 'oval deformation nu (0: ellipse; > 0: wide end at the human)', '1/m',
                   0.0)
    alpha1: float = _p(0.3, 'feedback gain alpha1 along the major axis (the paper: 0.5)', '-',
                       0.0)
    alpha2: float = _p(5.0, 'feedback gain alpha2 along the minor axis', '-', 0.0)
    x_t: float = _p(1.75, "shift x_t of the oval's centre from the human along the axis, toward "
                          "the robot's side", 'm',
                    0.0)
    scaling: str = _p('boldrer', "field magnitude: 'boldrer' k_rep (1 - D) f/|f|, fading on the "
                                 "limit cycle, or 'unscaled' k_rep f", '',
                      choices=('boldrer', 'unscaled'))
    size_from_attention: bool = _p(False, 'two-agent mode: the oval grows with attention u, '
                                   'b1 (0.6 + 0.4 u / u_max) (the paper: 1.5 to 2.5 m; x_t and b2 '
                                   'scale with it)')
    frame: str = _p('held', "'held': axis and sense fixed when the robot enters the oval "
                            "(Boldrer); 'per_step': re-oriented each step", '',
                    choices=('held', 'per_step'))
    lookahead_time: float = _p(4.5, 'a held oval is lengthened until its tip lies this much '
                                    'relative motion ahead of the human', 's', 0.0)
    axis: str = _p('relative_velocity', "held axis chosen at entry: 'relative_velocity', 'path' "
                                        "(back along the robot's path) or 'line_of_sight'", '',
                   choices=('relative_velocity', 'path', 'line_of_sight'))

    def _check(self):
        if self.x_t >= self.b1:
            raise ParameterError('x_t', self.x_t, f'must be < b1 ({self.b1})')

    @property
    def b2(self):
        """Minor semi-axis b2 = epsilon b1 [m]."""
        return self.epsilon * self.b1

    @property
    def b1_min(self):
        """Two-agent mode: b1 at zero attention, 0.6 b1 [m] (the paper: 1.5 of 2.5 m)."""
        return TWO_AGENT_B1_MIN_SHARE * self.b1

    @property
    def b1_max(self):
        """Two-agent mode: b1 at full attention, b1 itself [m] (the paper: 2.5 m)."""
        return self.b1


@dataclass(frozen=True)
class ControllerParams(_Validated):
    """Gains and limits of the combined controller (the paper's Algorithm 1) and of the FriWalk."""

    preset: str = _p('default', "starting point of the other values: 'default' (this package), "
                                "'paper' (the paper's reading), 'filter_line' (doc/tuning.md)",
                     '',
                     choices=('default', 'paper', 'filter_line'))
    method: str = _p('proposed', "'proposed' (opinion + ovals), 'opinion' (opinion dynamics "
                     "only) or 'ovals' (oval limit cycles only)", '',
                     choices=('proposed', 'opinion', 'ovals'))
    k_att: float = _p(0.75, 'attraction gain k_att (constant pull of the cone potential)', '-',
                      0.0, low_open=True)
    k_u: float = _p(4.0, 'repulsion per unit attention: k_rep = k_0 + k_u u', '-', 0.0)
    k_0: float = _p(8.0, 'repulsion floor k_0 inside an oval (0 is the paper)', '-', 0.0)
    k_theta: float = _p(5.0, 'heading gain: omega = sat(k_theta wrap(theta_d - theta))', '1/s',
                        0.0, low_open=True)
    hold_in_oval: bool = _p(True, 'keep attending a human who leaves the field of view while '
                                  'the robot is inside their oval')
    fov_half_angle: float = _p(math.pi / 3, 'half-angle of the field of view in which a human '
                               'can be attended', 'rad', 0.0, math.pi, low_open=True)
    k_r: float = _p(1.5, 'opinion-only baseline: heading gain k_r', '1/s', 0.0, low_open=True)
    beta_r: float = _p(math.pi / 4, 'opinion-only baseline: deviation angle beta_r', 'rad',
                       0.0, math.pi / 2)
    attention_range: float = _p(8.0, 'farthest human attended by the opinion-only baseline, and '
                                "by the proposed method with attend: 'in_view'", 'm',
                                0.0, low_open=True)
    attend: str = _p('in_view', "whom the opinion is about: 'in_view' (most urgent in view) or "
                                "'in_oval' (the paper's Algorithm 1)", '',
                     choices=('in_view', 'in_oval'))
    vortex_bound: float = _p(0.99, 'bound on the summed vortex fields, |sum F_rep| <= '
                                   'vortex_bound k_att (0: none, the paper)',
                             '-', 0.0, 1.0, high_open=True)
    hold_sense: bool = _p(True, "fix each held oval's rotation sense when its vortex first "
                                'acts')
    vortex_while_closing: bool = _p(True, 'a vortex acts only while its human is closing in '
                                          '(the distance shrinks)')
    velocity_compensation: float = _p(0.5, "share lambda of a moving human's velocity added "
                                           'where its vortex acts (0: the paper)',
                                      '-', 0.0, 1.0)
    lane_push_share: float = _p(0.0, "share kept of a vortex's push along a moving human's "
                                     'walking direction while ahead of it', '-', 0.0, 1.0)
    velocity_filter_tau: float = _p(1.0, "time constant of the low-pass filter on each human's "
                                         'velocity (held axis, closing test)', 's', 0.0)
    safety: str = _p('legacy', "last safety stage: 'legacy' (core/guard.py), 'filter' or "
                               "'filter_line' (goal line first, core/safety_filter.py)", '',
                     choices=('legacy', 'filter', 'filter_line'))
    safety_clearance: float = _p(0.7, 'clearance the last safety stage keeps from every human '
                                      "(the guard with 'legacy', else the filter; 0: off)", 'm',
                                 0.0)
    safety_horizon: float = _p(2.5, 'prediction horizon of the last safety stage', 's', 0.0,
                               low_open=True)
    guard_growth_gain: float = _p(0.5, 'the guard widens its clearance by min(gain r t, '
                                       'guard_growth_cap), r the prediction error rate', '-',
                                  0.0)
    guard_growth_cap: float = _p(0.5, 'largest widening of the clearance guard for a human '
                                 'whose prediction has been wrong', 'm', 0.0)
    guard_growth_max_humans: int = _p(2, 'the guard widens its clearance only while at most '
                                         'this many humans are within reach', '-', 0)
    prediction_error_lag: float = _p(2.0, 'age of the constant-velocity prediction checked '
                                          "against each human's measured position", 's', 0.0,
                                     low_open=True)
    prediction_error_window: float = _p(3.0, "how long a human's largest prediction error "
                                        'is remembered', 's', 0.0)
    conflict_clearance: float = _p(1.2, 'a human whose oval holds the robot gets a vortex only '
                                        'while its closest approach is below this', 'm', 0.0)
    yield_heading_spread: float = _p(
        0.3, "the yield speed (with 'filter_line': the filter's prediction) keeps each "
        "human's heading turned by +- this", 'rad', 0.0, math.pi / 2)
    yield_stop: bool = _p(True, 'when no speed keeps the yield clearance, stand still where '
                                'standing keeps every human that far')
    plan_clearance: float = _p(0.9, "with several humans, the speed plan's clearance over "
                                    'plan_horizon (0: the straight-line test)',
                               'm', 0.0)
    plan_horizon: float = _p(4.0, 'prediction horizon of the goal-line plan: conflict test, '
                                  'yield speed (not for humans under 0.2 m/s), speed plan', 's',
                             0.0, low_open=True)
    plan_wait_horizon: float = _p(10.0, 'horizon over which the speed plan judges waiting (each '
                                        'cap without the vortex, then standing)', 's', 0.0)
    plan_wait_error_rate: float = _p(0.1, 'the speed plan waits only while every human in reach '
                                          'kept to its prediction this well', 'm/s', 0.0)
    plan_min_humans: int = _p(2, 'the speed plan runs only while at least this many humans are '
                                 'tracked', '-', 1)
    vortex_for: str = _p('attended', 'with conflict_clearance > 0, whose vortex acts: '
                                     "'attended' (one) or 'every' human in conflict", '',
                         choices=('attended', 'every'))
    entry_side_offset: float = _p(0.2, 'entering the attended oval this far to one side, its '
                                       'held sense follows the crossing rule', 'm', 0.0)
    behind_feedback_share: float = _p(
        0.5, 'share of the alpha2 feedback kept while passing a crossing human behind '
        '(entry_side_offset)', '-', 0.0, 1.0)
    unattended_sense: str = _p('behind', 'rotation sense of a vortex the opinion is not about: '
                                         "'behind' (crossing rule) or 'opinion'", '',
                               choices=('behind', 'opinion'))
    v_max: float = _p(0.5, 'cruise speed (FriWalk walking speed)', 'm/s', 0.0, low_open=True)
    v_min: float = _p(0.1, 'least forward speed while not at the goal (the front-steered '
                      'walker turns only while it moves)', 'm/s', 0.0)
    omega_max: float = _p(1.0, 'turn-rate limit', 'rad/s', 0.0, low_open=True)
    heading_slowdown: float = _p(0.5, 'speed factor max(cos(heading error), 0)^p: exponent p '
                                 '(0 disables)', '-', 0.0)
    goal_tolerance: float = _p(0.15, 'distance to the goal at which the robot stops', 'm',
                               0.0, low_open=True)
    slowdown_radius: float = _p(0.8, 'distance to the goal below which speed ramps down', 'm',
                                0.0)
    steering_turn_limit: bool = _p(True, 'limit the turn rate to v tan(steering_max) / L, what '
                                         'the front-steered FriWalk can follow')
    wheelbase: float = _p(0.6, 'FriWalk wheelbase L (front steered wheels to rear axle)', 'm',
                          0.0, low_open=True)
    steering_max: float = _p(1.0, 'front steering angle limit delta_max', 'rad', 0.0,
                             math.pi / 2, low_open=True, high_open=True)

    @property
    def k_rep_ovals(self):
        """Ovals-only baseline: constant repulsion gain 1.25 k_att (Boldrer: F_max 5, k_a 4)."""
        return OVALS_REPULSION_PER_ATTRACTION * self.k_att

    @property
    def turn_per_speed(self):
        """tan(steering_max) / L [rad/m]: the turn-rate limit per unit speed (inf: unicycle)."""
        if not self.steering_turn_limit:
            return math.inf
        return math.tan(self.steering_max) / self.wheelbase

    def _check(self):
        if self.v_min > self.v_max:
            raise ParameterError('v_min', self.v_min, f'must be <= v_max ({self.v_max})')


@dataclass(frozen=True)
class Params:
    """All parameters of the planner: one validated object, grouped by concern."""

    opinion: OpinionParams = field(default_factory=OpinionParams)
    oval: OvalParams = field(default_factory=OvalParams)
    controller: ControllerParams = field(default_factory=ControllerParams)

    GROUPS = ('opinion', 'oval', 'controller')

    def flat(self):
        """{name: value} of every parameter (names are unique across groups)."""
        out = {}
        for g in self.GROUPS:
            out.update(asdict(getattr(self, g)))
        return out

    def with_values(self, values):
        """
        Return a validated copy with the given flat {name: value}; unknown names raise.

        A `preset` among the values is applied first (PRESETS), the other values over it.
        """
        preset = values.get('preset')
        if preset is not None and preset in PRESETS:
            rest = {k: v for k, v in values.items() if k != 'preset'}
            return self._with({**PRESETS[preset], 'preset': preset})._with(rest)
        return self._with(values)

    def _with(self, values):
        groups = {g: {} for g in self.GROUPS}
        index = parameter_index()
        for name, value in values.items():
            if name not in index:
                raise ParameterError(name, value, unknown_reason(name))
            group, f = index[name]
            groups[group][name] = _coerce(f, name, value)
        return Params(**{g: replace(getattr(self, g), **groups[g]) for g in self.GROUPS})


# The paper's reading of the method (its text and Algorithm 1), for reproduction:
# the oval re-oriented along the human-robot line every step, the sense following z every step,
# the repulsion proportional to attention with no floor and no bound, the opinion only about a
# human whose oval holds the robot, the human's velocity unused; x_t = 0.75 b1 as in the
# authors' code. The walker physics (front steering) and hold_in_oval stay as configured.
PRESETS = {
    'default': {},
    'paper': {
        'frame': 'per_step', 'attend': 'in_oval', 'vortex_bound': 0.0, 'hold_sense': False,
        'velocity_compensation': 0.0, 'vortex_while_closing': False, 'velocity_filter_tau': 0.0,
        'k_0': 0.0, 'k_u': 4.0, 'x_t': 1.875, 'b1': 2.5, 'epsilon': 0.5, 'nu': 0.5,
        'alpha1': 0.5, 'alpha2': 5.0, 'safety_clearance': 0.0,
        'lane_push_share': 1.0, 'conflict_clearance': 0.0, 'plan_clearance': 0.0,
        'unattended_sense': 'opinion', 'behind_feedback_share': 1.0,
    },
    # one predictive safety filter in place of the conflict test, the speed plan and the guard
    # (doc/tuning.md, "The filter alone"): the goal line's plans ahead of the field's, judged
    # over 6 s at 0.8 m, each of up to two humans also turned by +-0.15 rad
    'filter_line': {
        'safety': 'filter_line', 'conflict_clearance': 0.0, 'plan_clearance': 0.0,
        'safety_clearance': 0.8, 'safety_horizon': 6.0, 'yield_heading_spread': 0.15,
    },
}


def _coerce(f, name, value):
    """Accept ints for float fields (YAML writes 100 for 100.0), nothing else implicit."""
    if isinstance(f.default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def check_value(name, value):
    """
    Return `value` as parameter `name` takes it (an int for a float), or raise.

    Checks the type and range of one value alone (ParameterError naming the parameter);
    constraints between parameters (x_t < b1, ...) are checked when a Params is built.
    """
    index = parameter_index()
    if name not in index:
        raise ParameterError(name, value, unknown_reason(name))
    f = index[name][1]
    value = _coerce(f, name, value)
    _check_field(f, value)
    return value


def parameter_index():
    """{name: (group, dataclass field)} for every parameter."""
    index = {}
    for g, cls in (('opinion', OpinionParams), ('oval', OvalParams),
                   ('controller', ControllerParams)):
        for f in fields(cls):
            index[f.name] = (g, f)
    return index
