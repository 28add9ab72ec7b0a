"""
What decided a command, and why, in one line (no ROS, plain Python).

The controller's stages (doc/method.md, "How one command is made") leave two things in the
step's Internals: `reason`, the label of the stage that decided the command, and `cause`,
what that stage acted on:

- reason 'field', cause (): no vortex acts, the goal's attraction alone;
- 'side:opinion' or 'side:rule', cause (human index, gamma) or (human index, gamma,
  'boldrer') for the ovals-only baseline: whose vortex (or, opinion-only, whose opinion)
  shapes the pass, on which side, set by whom;
- 'filter:slow' or 'filter:stop' from the goal-line plan, cause ('yield', cap [m/s], human
  indices let through): who is let through, at what speed;
- 'filter:slow', 'filter:stop' or 'filter:swerve' from the last stage, cause ('guard' or
  'filter', clearance [m]): what the field's command would have done, what this one keeps.

`because()` turns them into text only when someone reads it (diagnostics, markers, tests):
the step itself stores a small tuple. gamma = -1 is the robot passing by moving to its left,
the human on its right (doc/method.md, conventions).
"""
import math
from typing import Sequence

LABELS = ('field', 'side:opinion', 'side:rule', 'filter:slow', 'filter:stop', 'filter:swerve')
"""The controller's reasons; the planner loop adds 'loop:<hold reason>'."""

SET_BY = {'side:opinion': 'the opinion',
          'side:rule': 'the side rule (behind a person crossing the goal line, else the side '
                       'entered)',
          'boldrer': "Boldrer's side rule, fixed when the vortex first acts"}


def _name(names: Sequence[str], i: int) -> str:
    return repr(names[i]) if 0 <= i < len(names) else f'human #{i}'


def because(reason: str, cause: tuple, names: Sequence[str], clearance: float,
            horizon: float) -> str:
    """
    One line saying why the stage `reason` decided the command (see the module table).

    names: the humans' names, in the order of the step's humans; clearance [m], horizon [s]:
    the last safety stage's (safety_clearance, safety_horizon).
    """
    if reason.startswith('side:') and len(cause) in (2, 3):
        i, gamma = cause[:2]
        side = 'right' if gamma < 0 else 'left'
        by = SET_BY['boldrer'] if cause[2:] == ('boldrer',) else SET_BY[reason]
        return f'passes {_name(names, i)} keeping them on its {side}: set by {by}'
    if cause and cause[0] == 'yield':
        _, cap, let = cause
        who = ', '.join(_name(names, i) for i in let) or 'the people in the way'
        if reason == 'filter:stop' or cap <= 0.0:
            return f'stands on its goal line to let {who} through'
        return f'lets {who} through on its goal line: at most {cap:.2f} m/s'
    if cause and cause[0] in ('guard', 'filter'):
        kept = cause[1]
        stage = 'the clearance guard' if cause[0] == 'guard' else 'the safety filter'
        keeps = (f'this command keeps {kept:.2f} m' if math.isfinite(kept)
                 else 'this command keeps clear')
        return (f"{stage}: the field's command would come closer than {clearance:g} m (more "
                f'to a person who left their predicted course) within {horizon:g} s; {keeps}')
    if reason == 'field':
        return "no vortex acts: the goal's attraction"
    return reason
