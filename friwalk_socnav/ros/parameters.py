"""
Declare every core parameter on a node, from the core's dataclass metadata.

Each parameter gets a descriptor with its description and unit, a range where the core gives
one (open ends are enforced by the core's own validation) and its choices. Values are
validated together through ``Params().with_values``: a bad value (at start or at run time) is
refused with the core's message naming the parameter, and the node keeps the old value.
"""
import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from ..core.params import parameter_index, ParameterError, Params


def describe(f):
    """Build the ParameterDescriptor of one core dataclass field."""
    m = f.metadata
    text = m['description']
    if m.get('unit') and m['unit'] != '-':
        text += f" [{m['unit']}]"
    constraints = []
    d = ParameterDescriptor(name=f.name, description=text)
    if m.get('choices') is not None:
        constraints.append('one of: ' + ', '.join(m['choices']))
    elif not isinstance(f.default, bool) and (m.get('low') is not None
                                              or m.get('high') is not None):
        low = -math.inf if m.get('low') is None else m['low']
        high = math.inf if m.get('high') is None else m['high']
        if isinstance(f.default, int):
            d.integer_range = [IntegerRange(from_value=int(max(low, -2 ** 62)),
                                            to_value=int(min(high, 2 ** 62)), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                         to_value=float(high), step=0.0)]
        lo = '(' if m.get('low_open') else '['
        hi = ')' if m.get('high_open') else ']'
        constraints.append(f'{lo}{low}, {high}{hi}')
    d.additional_constraints = '; '.join(constraints)
    return d


def _coerce(default, value):
    """Take an integer where the core wants a float (YAML `n: 7`) as that float."""
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def declare_checked(node, name, default, descriptor):
    """
    Declare a parameter; an override of the wrong type or range is logged and refused.

    An integer override of a float parameter is taken as that float. Returns the value in
    force (the override, or `default` when the override was refused).
    """
    overrides = getattr(node, '_parameter_overrides', {})
    value = default
    if name in overrides:
        value = _coerce(default, overrides[name].value)
    try:
        return node.declare_parameter(name, value, descriptor, ignore_override=True).value
    except (InvalidParameterValueException, InvalidParameterTypeException, TypeError) as exc:
        node.get_logger().error(
            f"parameter '{name}' = {value!r} refused ({_short(exc)}); keeping {default!r}")
        return node.declare_parameter(name, default, descriptor, ignore_override=True).value


class CoreParameters:
    """
    The core's parameters declared on `node`, kept valid; `.params` is the current Params.

    on_change(params) is called after every accepted change (e.g. to rebuild the controller).
    """

    def __init__(self, node, on_change=None):
        """Declare all core parameters on `node` (overrides from the command line / YAML)."""
        self.node = node
        self.on_change = on_change
        self.index = parameter_index()
        defaults = Params().flat()
        values = {}
        for name, (_group, f) in self.index.items():
            values[name] = declare_checked(node, name, defaults[name], describe(f))
        # cross-field constraints (x_t < b1, v_min <= v_max, ...): drop offenders one by one
        for _ in range(len(values) + 1):
            try:
                self.params = Params().with_values(values)
                break
            except ParameterError as exc:
                node.get_logger().error(f'{exc}; keeping {defaults[exc.name]!r}')
                values[exc.name] = defaults[exc.name]
                node.set_parameters([Parameter(exc.name, value=defaults[exc.name])])
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._accepted)

    def _validate(self, parameters):
        """Accept a set of changes only if the core accepts the whole resulting set."""
        changes = {p.name: p.value for p in parameters if p.name in self.index}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            Params().with_values({**self.params.flat(), **changes})
        except ParameterError as exc:
            self.node.get_logger().warning(f'refused: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _accepted(self, parameters):
        changes = {p.name: p.value for p in parameters if p.name in self.index}
        if not changes:
            return
        self.params = Params().with_values({**self.params.flat(), **changes})
        self.node.get_logger().info(
            'parameters changed: ' + ', '.join(f'{k}={v!r}' for k, v in changes.items()))
        if self.on_change is not None:
            self.on_change(self.params)


def _short(exc):
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
