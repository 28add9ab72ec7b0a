"""
Is the robot pose stream one body? Publisher conflicts and physically impossible jumps.

A second publisher on the robot pose topic (a forgotten bag replay, a second mocap bridge, a
ghost) interleaves two robots in one stream; the planner then steers one that is not there.
`publisher_conflict` names the publishers when there is more than one; `impossible_jump` says
when a pose moved farther than the walker can between two stamps, the symptom that triggers an
immediate publisher check. Pure functions: the node asks rclpy for the publishers.
"""
import math
from typing import Optional, Sequence

from .params import PHYSICAL_CAPS

JUMP_SPEED_FACTOR = 2.0
"""A pose may move up to this many times the v_max cap between stamps (pushed by its user)."""
JUMP_SLACK_M = 0.1
"""... plus this much [m] (mocap noise, a re-fitted rigid body)."""


def publisher_conflict(topic: str, publishers: Sequence[str]) -> Optional[str]:
    """One line naming the publishers of `topic` when there is more than one, else None."""
    if len(publishers) <= 1:
        return None
    counts: dict = {}
    for name in publishers:
        counts[name] = counts.get(name, 0) + 1
    named = ', '.join(n if k == 1 else f'{n} (x{k})' for n, k in sorted(counts.items()))
    return (f'{len(publishers)} publishers on the robot pose topic {topic}: {named}; '
            'stopped until one remains')


def impossible_jump(prev: Optional[tuple], new: tuple,
                    v_cap: float = PHYSICAL_CAPS['v_max']) -> Optional[str]:
    """
    Say why pose `new` cannot follow `prev` (both (stamp [s], x [m], y [m])), or None.

    Farther than JUMP_SPEED_FACTOR * v_cap * (stamp difference) + JUMP_SLACK_M is impossible
    for the walker.
    """
    if prev is None:
        return None
    dt = abs(new[0] - prev[0])
    d = math.hypot(new[1] - prev[1], new[2] - prev[2])
    if d <= JUMP_SPEED_FACTOR * v_cap * dt + JUMP_SLACK_M:
        return None
    return (f'the robot pose jumped {d:.2f} m in {dt:.3f} s (more than '
            f'{JUMP_SPEED_FACTOR:g} x {v_cap:g} m/s + {JUMP_SLACK_M:g} m)')
