"""
Write config/planner.yaml: the node section by hand, the core section from the core.

    python -m friwalk_socnav.ros.planner_yaml [PATH]

Run it after a change of the core's parameters (a new one, a new default): the core section
lists every field of core.params with its default, description and unit. No rclpy here.
"""
from dataclasses import fields
import os
import sys

from ..core.params import ControllerParams, OpinionParams, OvalParams

HEADER = """\
# Parameters of the `planner` node (ros2 run friwalk_socnav planner --ros-args
#   --params-file config/planner.yaml). Core values: the paper's where it gives them
# (SPEC 1-3), the package defaults otherwise; units in brackets. The core section is
# written by `python -m friwalk_socnav.ros.planner_yaml` from friwalk_socnav/core/params.py.
planner:
  ros__parameters:
    # --- mocap input (vrpn_mocap: /vrpn_mocap/<body>/pose, frame world, best effort)
    robot_body: friwalk
    robot_topic: ''              # '' = <mocap_prefix>/<robot_body>/pose
    mocap_prefix: /vrpn_mocap
    # human_bodies: [human1, human2]   # mocap body names (empty lists are not allowed
    # human_topics: [/people/a/pose]   # in a ROS parameter file: list them when needed)
    discover_humans: false       # also track any other <mocap_prefix>/<body>/pose
    # agent_bodies: [agent]      # two-agent mode (SPEC 5): bodies sharing their opinion z
    agent_opinion_topic: /{body}/opinion
    frame_id: world
    mocap_qos: sensor_data       # or reliable
    # --- control
    rate_hz: 50.0                # [Hz]
    trigger: timer               # timer | pose
    # goal_x: 2.0                # [m]; unset: the goal comes from goal_pose
    # goal_y: 0.0                # [m]
    stamped: true                # cmd_vel as TwistStamped (false: Twist)
    base_frame: base_link
    stale_timeout: 0.2           # [s]
    human_timeout: 1.0           # [s]
    max_dt: 0.2                  # [s]
    warn_period: 2.0             # [s]
    marker_rate_hz: 5.0          # [Hz]
    executor: events             # single | events (rclpy EventsExecutor, cheaper)
"""

GROUPS = (('opinion and attention (SPEC 1)', OpinionParams),
          ('oval limit cycle and vortex field (SPEC 2)', OvalParams),
          ('controller (SPEC 3, 4)', ControllerParams))


def _value(v):
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, float):
        return repr(v)
    return str(v)


def text(width=99):
    """Return the whole file's text."""
    lines = [HEADER.rstrip('\n')]
    for title, cls in GROUPS:
        lines.append(f'    # --- {title}')
        for f in fields(cls):
            unit = f.metadata.get('unit')
            u = f' [{unit}]' if unit and unit != '-' else ''
            line = f'    {f.name}: {_value(f.default)}'
            comment = f"  # {f.metadata['description']}{u}"
            if len(line) + len(comment) > width:
                comment = comment[:width - len(line) - 3] + '...'
            lines.append(line + comment)
    return '\n'.join(lines) + '\n'


def default_path():
    """Return config/planner.yaml of the source tree."""
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.join(here, '..', '..', 'config', 'planner.yaml')


def main(argv=None):
    """Write the file (default: the source tree's config/planner.yaml)."""
    argv = sys.argv[1:] if argv is None else argv
    path = argv[0] if argv else default_path()
    with open(path, 'w', encoding='utf-8') as fh:
        fh.write(text())
    print(os.path.normpath(path))
    return 0


if __name__ == '__main__':
    sys.exit(main())
