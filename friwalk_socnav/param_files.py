"""
Files at the edge of the core: YAML reading and the planner's ROS 2 parameter file.

The core takes values (`Params().with_values`); reading them from disk happens here, so the
same file serves `ros2 run ... --params-file`, `evaluate --params` and `replay --params`.
"""
import yaml

from .core.params import parameter_index, Params


def read_yaml(path, what):
    """Parse the YAML file `path`; ValueError naming `what` (e.g. 'parameter file') and path."""
    try:
        with open(path, encoding='utf-8') as fh:
            return yaml.safe_load(fh)
    except OSError as exc:
        raise ValueError(f'cannot read {what} {path}: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ValueError(f'{what} {path} is not valid YAML: {exc}') from None


def node_section(path, node_name='planner'):
    """Return the `<node>: ros__parameters:` mapping of a ROS 2 parameter file."""
    doc = read_yaml(path, 'parameter file')
    try:
        values = doc[node_name]['ros__parameters']
    except (KeyError, TypeError):
        raise ValueError(f"parameter file {path} has no '{node_name}: ros__parameters:' "
                         'section') from None
    return values or {}


def load_params_yaml(path, node_name='planner'):
    """
    Read the core's parameters from a ROS 2 parameter file (`<node>: ros__parameters: {...}`).

    Only the core's parameters are taken; node-only parameters (topics, rates) are ignored.
    Raises ParameterError / ValueError naming the file and the problem.
    """
    index = parameter_index()
    core = {k: v for k, v in node_section(path, node_name).items() if k in index}
    return Params().with_values(core)
