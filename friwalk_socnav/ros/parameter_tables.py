"""
The README's parameter tables, generated from the parameters the nodes declare.

`python -m friwalk_socnav.ros.parameter_tables README.md` rewrites each block between
`<!-- parameters:<table> -->` and `<!-- /parameters -->` (tables: `planner`, `method`,
`simulator`); `--check` only reports (exit 1) a block that differs, which the test suite runs.
The rows come from the same metadata the nodes build their ParameterDescriptors from
(core/params.py, loop/params.py, ros/simulator_node.simulator_parameters), so a table cannot
drift from `ros2 param describe`: name, type, default, unit, allowed values, read-only, and
the description.
"""
from dataclasses import fields
import math
import re
import sys

from .parameters import describe
from ..core.params import parameter_index, Params
from ..loop.params import NodeParams

HEADER = ('| name | type | default | unit | allowed | description |\n'
          '|---|---|---|---|---|---|\n')
BEGIN = re.compile(r'<!-- parameters:(\w+) -->\n')
END = '<!-- /parameters -->'


def _type(value):
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'int'
    if isinstance(value, float):
        return 'double'
    if isinstance(value, (list, tuple)):
        return 'string[]'
    return 'string'


def _value(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return 'NaN' if math.isnan(value) else f'{value:g}'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(str(v) for v in value) + ']'
    return f'`{value}`' if value != '' else "`''`"


def _cell(text):
    """Text safe in a markdown table cell."""
    return text.replace('|', '\\|')


def _field_row(f, default, read_only):
    d = describe(f, read_only)
    unit = f.metadata.get('unit') or ''
    allowed = d.additional_constraints.replace('|', '\\|')
    name = f'`{f.name}`' + (' (read-only)' if read_only else '')
    return (f'| {name} | {_type(default)} | {_value(default)} | {unit if unit != "-" else ""} '
            f'| {allowed} | {_cell(f.metadata["description"])} |')


def planner_rows():
    """Rows of the planner node's own parameters (NodeParams)."""
    return [_field_row(f, f.default, f.name in NodeParams.READ_ONLY)
            for f in fields(NodeParams)]


def method_rows():
    """Rows of the method's parameters (core Params), declared by the planner too."""
    defaults = Params().flat()
    return [_field_row(f, defaults[name], False)
            for name, (_group, f) in parameter_index().items()]


_UNIT = re.compile(r'\s*\[([^\]]+)\]')


def simulator_rows():
    """Rows of the simulator node's parameters (all read-only)."""
    from .simulator_node import simulator_parameters    # rclpy messages: only when asked
    rows = []
    for name, default, text, options in simulator_parameters():
        m = _UNIT.search(text)
        unit = m.group(1) if m else ''
        text = _UNIT.sub('', text, count=1) if m else text
        if options.get('choices'):
            allowed = 'one of: ' + ', '.join(options['choices'])
        elif options.get('floating_point_range'):
            r = options['floating_point_range'][0]
            allowed = f'[{r.from_value:g}, {r.to_value:g}]'
        else:
            allowed = ''
        rows.append(f'| `{name}` | {_type(default)} | {_value(default)} | {unit} | {allowed} '
                    f'| {_cell(text)} |')
    return rows


TABLES = {'planner': planner_rows, 'method': method_rows, 'simulator': simulator_rows}


def render(table):
    """Return the markdown table `table` ('planner', 'method' or 'simulator'), header included."""
    return HEADER + '\n'.join(TABLES[table]()) + '\n'


def update(text):
    """Return `text` with every generated block replaced by its current table."""
    out, pos = [], 0
    for m in BEGIN.finditer(text):
        if m.start() < pos:
            continue
        end = text.find(END, m.end())
        if end < 0:
            raise ValueError(f'<!-- parameters:{m.group(1)} --> has no {END}')
        if m.group(1) not in TABLES:
            raise ValueError(f'unknown parameter table {m.group(1)!r} (known: '
                             f'{", ".join(TABLES)})')
        out += [text[pos:m.end()], render(m.group(1))]
        pos = end
    out.append(text[pos:])
    return ''.join(out)


def main(argv=None):
    """Rewrite (or with --check, compare) the generated tables of the given markdown files."""
    args = sys.argv[1:] if argv is None else argv
    check = '--check' in args
    paths = [a for a in args if a != '--check']
    if not paths or any(p.startswith('-') for p in paths):
        sys.stderr.write('usage: python -m friwalk_socnav.ros.parameter_tables [--check] '
                         'FILE.md...\n')
        return 2
    stale = []
    for path in paths:
        with open(path, encoding='utf-8') as fh:
            text = fh.read()
        new = update(text)
        if new != text:
            stale.append(path)
            if not check:
                with open(path, 'w', encoding='utf-8') as fh:
                    fh.write(new)
    if check and stale:
        sys.stderr.write(f"parameter tables out of date in {', '.join(stale)}: run "
                         'make readme\n')
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
