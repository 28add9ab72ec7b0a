"""
Write config/simulator.yaml: every simulator parameter with its default, unit and range.

    python -m friwalk_socnav.ros.simulator_yaml [PATH]

From `simulator_node.simulator_parameters()`, the data the node declares: run it after a
change there (a test checks that the shipped file is current and loads in the node).
"""
import sys

from .planner_yaml import _comment, _value, write_main
from .simulator_node import simulator_parameters

HEADER = """\
# Parameters of the `simulator` node (ros2 run friwalk_socnav simulator --ros-args
#   --params-file config/simulator.yaml; sim.launch.py loads it and sets scenario,
# real_time_factor and bag_path from its arguments). `simulator --help` lists them. Written by
# `python -m friwalk_socnav.ros.simulator_yaml` from friwalk_socnav/ros/simulator_node.py
# (simulator_parameters): edit that, then rerun it.
simulator:
  ros__parameters:
"""


def _line(name, default, description, options, width):
    value = list(default) if isinstance(default, tuple) else default
    text = _value(tuple(value)) if isinstance(value, list) else _value(value)
    line = f'    {name}: {text}'
    allowed = ''
    for r in options.get('floating_point_range', ()):
        allowed = f' [{r.from_value:g}, {r.to_value:g}]'
    if options.get('choices'):
        allowed = ' {' + '|'.join(options['choices']) + '}'
    return line + '  # ' + _comment(description, allowed, width - len(line) - 4)


def text(width=99):
    """Return the whole file's text."""
    lines = [HEADER.rstrip('\n')]
    lines += [_line(*entry, width) for entry in simulator_parameters()]
    return '\n'.join(lines) + '\n'


def main(argv=None):
    """Write the file (default: the source tree's config/simulator.yaml); 2 on bad arguments."""
    return write_main(argv, 'simulator_yaml', 'simulator', text)


if __name__ == '__main__':
    sys.exit(main())
