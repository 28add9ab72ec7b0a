"""
Declare a node's parameters from dataclass metadata, strictly.

Start-up values (`-p name:=value`, `--params-file`) are checked before anything is declared,
by the same code that checks `replay --params` files (friwalk_socnav.loop.params): a wrong
type (`human_timeout:=abc`, `discover_humans:='false'`), a value out of range, an unknown
choice or a name no parameter has raises ParameterError (a ValueError), which `common.run`
prints as one line before exiting with status 2. Nothing has been published by then.

Every parameter gets a descriptor with its description and unit, its range and its choices;
string lists are declared with an explicit (possibly empty) value of type STRING_ARRAY, so
`ros2 param dump` and get_parameters answer for all of them. Changes at run time are checked
the same way and refused with the reason.
"""
import difflib
import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

from ..core.params import parameter_index, ParameterError
from ..loop.params import check_caps, field_bounds, node_and_core_params, NodeParams
from ..loop.params import node_field_index, PRE_DECLARED, with_node_values


def describe(f, read_only=False):
    """Build the ParameterDescriptor of one dataclass field (core or node parameters)."""
    m = f.metadata
    text = m['description']
    if m.get('unit') and m['unit'] != '-':
        text += f" [{m['unit']}]"
    constraints = []
    d = ParameterDescriptor(name=f.name, description=text, read_only=read_only)
    if isinstance(f.default, tuple):
        d.type = Parameter.Type.STRING_ARRAY.value
    bounds = field_bounds(f)
    if m.get('choices') is not None:
        constraints.append('one of: ' + ', '.join(m['choices']))
    elif bounds is not None:
        low, high, lo, hi = bounds
        if isinstance(f.default, int):
            d.integer_range = [IntegerRange(from_value=int(max(low, -2 ** 62)),
                                            to_value=int(min(high, 2 ** 62)), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                         to_value=float(high), step=0.0)]
        constraints.append(f'{lo}{low}, {high}{hi}')
    d.additional_constraints = '; '.join(constraints)
    return d


def override_value(p):
    """
    Return the value of a start-up override `p` (an rclpy Parameter).

    rcl reads an empty YAML list (`human_bodies: []`, as `ros2 param dump` writes it) as a
    parameter without a value (NOT_SET): an empty list has no element type. It is taken as the
    empty list here; for a parameter that is not a list, the check then names it.
    """
    return [] if p.type_ == Parameter.Type.NOT_SET else p.value


def overrides_of(node):
    """{name: value} of the node's start-up overrides (-p, --params-file), rclpy's excepted."""
    return {name: override_value(p)
            for name, p in getattr(node, '_parameter_overrides', {}).items()
            if name not in PRE_DECLARED}


def declare_value(node, name, value, descriptor):
    """
    Declare `name` with an already validated `value` (overrides are not read again).

    A string list is declared by type, then set to its value, so that it has a value even
    when empty (rclpy takes an empty list for a byte array); rclpy cannot set a read-only
    parameter, so a read-only list gets its read-only descriptor only after that
    (set_descriptor), and `ros2 param describe` and `set` then agree.
    """
    if descriptor.type != Parameter.Type.STRING_ARRAY.value:
        node.declare_parameter(name, value, descriptor, ignore_override=True)
        return
    fixed = descriptor.read_only
    descriptor.type, descriptor.read_only = 0, False    # type: from the declared one
    node.declare_parameter(name, Parameter.Type.STRING_ARRAY, descriptor, ignore_override=True)
    node.set_parameters([Parameter(name, Parameter.Type.STRING_ARRAY, list(value))])
    if fixed:     # a new descriptor: rclpy keeps the one it was declared with
        node.set_descriptor(name, ParameterDescriptor(
            name=name, type=Parameter.Type.STRING_ARRAY.value, read_only=True,
            description=descriptor.description,
            additional_constraints=descriptor.additional_constraints))


class PlannerParameters:
    """
    The planner's node and core parameters, declared on `node` and kept valid.

    `.node_params` (NodeParams) and `.params` (core Params) are the values in force;
    on_change(node_params, params, names) is called after every accepted change.
    """

    def __init__(self, node, on_change=None):
        """Validate the overrides (ParameterError on any problem), then declare all."""
        self.node = node
        self.on_change = on_change
        self.node_params, self.params = node_and_core_params(overrides_of(node))
        self.node_index = node_field_index()
        self.core_index = parameter_index()
        values = {f: getattr(self.node_params, f) for f in self.node_index}
        values.update(self.params.flat())
        for name, value in values.items():
            f = self.node_index.get(name) or self.core_index[name][1]
            declare_value(node, name, value, describe(
                f, read_only=name in NodeParams.READ_ONLY))
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._accepted)

    def _split(self, parameters):
        node_changes, core_changes = {}, {}
        for p in parameters:
            if p.name in self.node_index:
                node_changes[p.name] = p.value
            elif p.name in self.core_index:
                core_changes[p.name] = p.value
        return node_changes, core_changes

    def _apply(self, parameters):
        node_changes, core_changes = self._split(parameters)
        node_params = with_node_values(self.node_params, node_changes) if node_changes \
            else self.node_params
        params = check_caps(self.params.with_values({**self.params.flat(), **core_changes})) \
            if core_changes else self.params
        return node_params, params, set(node_changes) | set(core_changes)

    def _validate(self, parameters):
        """Accept a set of changes only if the whole resulting set is valid."""
        try:
            self._apply(parameters)
        except ParameterError as exc:
            self.node.get_logger().warning(f'refused: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _accepted(self, parameters):
        node_params, params, names = self._apply(parameters)
        if not names:
            return
        core_changed = params is not self.params
        self.node_params, self.params = node_params, params
        self.node.get_logger().info('parameters changed: ' + ', '.join(
            f'{p.name}={p.value!r}' for p in parameters if p.name in names))
        if self.on_change is not None:
            self.on_change(node_params, params if core_changed else None, names)


def check_type(name, value, default):
    """Raise ParameterError unless `value` has the type of `default` (an int for a float)."""
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, (list, tuple)):
        ok = isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)
    else:
        ok = isinstance(value, type(default))
    if not ok:
        raise ParameterError(name, value, f'must be a {type(default).__name__}, like '
                             f'{default!r}')


def declare_strict(node, name, default, descriptor, choices=None):
    """
    Declare a parameter of a node without a dataclass (the simulator), strictly.

    The override must have the default's type, lie within the descriptor's range and be one
    of `choices` (if given); otherwise ParameterError. Lists are STRING_ARRAY. Returns the
    value in force.
    """
    overrides = getattr(node, '_parameter_overrides', {})
    value = override_value(overrides[name]) if name in overrides else default
    check_type(name, value, default)
    if isinstance(default, float):
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(name, value, 'must be finite')
    for r in descriptor.floating_point_range:
        if not r.from_value <= value <= r.to_value:
            raise ParameterError(name, value, f'must be in [{r.from_value:g}, '
                                 f'{r.to_value:g}]')
    if choices is not None:
        if value not in choices:
            raise ParameterError(name, value, f'must be one of {list(choices)}')
        descriptor.additional_constraints = 'one of: ' + ', '.join(choices)
    if isinstance(default, (list, tuple)):
        descriptor.type = Parameter.Type.STRING_ARRAY.value
    declare_value(node, name, value, descriptor)
    return value


def refuse_undeclared_overrides(node):
    """Raise ParameterError for a start-up override that names no declared parameter."""
    declared = set(node._parameters)
    for name in getattr(node, '_parameter_overrides', {}):
        if name not in declared:
            close = difflib.get_close_matches(name, sorted(declared), n=1)
            hint = f' (did you mean {close[0]!r}?)' if close else ''
            raise ParameterError(name, node._parameter_overrides[name].value,
                                 f'{node.get_name()} has no such parameter{hint}')
