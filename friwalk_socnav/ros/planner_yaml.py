"""
Write config/planner.yaml: the node section by hand, the core section from the core.

    python -m friwalk_socnav.ros.planner_yaml [PATH]

Run it after a change of the core's parameters (a new one, a new default): the core section
lists every field of core.params with its default, description and unit. No rclpy here.
"""
from dataclasses import fields
import math
import os
import sys

from ..core.params import ControllerParams, OpinionParams, OvalParams
from ..loop.params import NodeParams

HEADER = """\
# Parameters of the `planner` node (ros2 run friwalk_socnav planner --ros-args
#   --params-file config/planner.yaml); `planner --help` lists them, `replay --params` reads
# this file through the same checks. Core values: the paper's where it gives them, the
# package defaults otherwise; units in brackets. Written by
# `python -m friwalk_socnav.ros.planner_yaml` from friwalk_socnav/loop/params.py (node) and
# friwalk_socnav/core/params.py (core): edit those, then rerun it.
planner:
  ros__parameters:
    # --- node: inputs, rate, timeouts, safety (friwalk_socnav/loop/params.py)
"""

SHIPPED = {'ignore_bodies': ('friwalk',)}
"""Where the shipped file differs from the node's defaults: discovery tracks every mocap body
but these (the robot's own is always excluded; list props and other robots here)."""

GROUPS = (('opinion and attention (the paper, Sec. II-A)', OpinionParams),
          ('oval limit cycle and vortex field (the paper, Sec. II-B)', OvalParams),
          ('controller (the paper, Sec. III, and the baselines of its Table I)', ControllerParams))


def _value(v):
    if isinstance(v, tuple):
        return '[' + ', '.join(v) + ']'
    if isinstance(v, str) and (v == '' or v[0] in '{[*&!|>%@`#' or ': ' in v):
        return repr(v)
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _line(name, value, f, width):
    unit = f.metadata.get('unit')
    u = f' [{unit}]' if unit and unit != '-' else ''
    line = f'    {name}: {_value(value)}'
    if isinstance(value, float) and math.isnan(value):
        line = f'    # {name}: 0.0'         # unset (NaN): the goal comes from goal_pose
    return line + '  # ' + _comment(f.metadata['description'], u, width - len(line) - 4)


def _comment(description, unit, room):
    """
    Return the description and its unit in at most `room` characters (at least the unit).

    A description too long is cut at a word boundary and marked '...'; the unit stays, since
    it is the part of the comment a value cannot be read without.
    """
    if len(description) + len(unit) <= room:
        return description + unit
    keep = room - len(unit) - 3
    cut = description[:max(keep, 0)]
    if ' ' in cut and description[len(cut)] != ' ':
        cut = cut.rsplit(' ', 1)[0]         # do not end inside a word
    cut = cut.rstrip(' ,;:(')
    if not cut:
        return unit.lstrip() or '...'
    return cut + '...' + unit


def text(width=99):
    """Return the whole file's text."""
    lines = [HEADER.rstrip('\n')]
    for f in fields(NodeParams):
        lines.append(_line(f.name, SHIPPED.get(f.name, f.default), f, width))
    for title, cls in GROUPS:
        lines.append(f'    # --- {title}')
        for f in fields(cls):
            lines.append(_line(f.name, f.default, f, width))
    return '\n'.join(lines) + '\n'


def default_path(name='planner.yaml'):
    """Return config/<name> of the source tree."""
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.join(here, '..', '..', 'config', name)


def write_main(argv, module, node, file_text):
    """
    Write a generated parameter file: the one entry point of planner_yaml and simulator_yaml.

    argv: [OUT.yaml] or nothing (config/<node>.yaml of the source tree); module: the module's
    short name for the messages; node: 'planner' or 'simulator'; file_text: () -> the text.
    Returns 0, or 2 on bad arguments.
    """
    usage = f'usage: python -m friwalk_socnav.ros.{module} [OUT.yaml]'
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in ('-h', '--help'):
        print(f'{usage}\nwrites the {node} parameter file (default: config/{node}.yaml)')
        return 0
    if len(argv) > 1 or (argv and argv[0].startswith('-')):
        print(f'{usage}\n{module}: unexpected arguments {argv}', file=sys.stderr)
        return 2
    path = argv[0] if argv else default_path(f'{node}.yaml')
    with open(path, 'w', encoding='utf-8') as fh:
        fh.write(file_text())
    print(os.path.normpath(path))
    return 0


def main(argv=None):
    """Write the file (default: the source tree's config/planner.yaml); 2 on bad arguments."""
    return write_main(argv, 'planner_yaml', 'planner', text)


if __name__ == '__main__':
    sys.exit(main())
