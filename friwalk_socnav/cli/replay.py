"""
`replay`: rerun a recorded rosbag2 bag through the controller, offline.

    replay BAG --out DIR [--mode open-loop|closed-loop] [--params config/planner.yaml]
           [--method proposed|opinion|ovals] [--goal X,Y] [--start X,Y,YAW]
           [--robot-topic T] [--human-topics T [T ...]] [--up-axis z|y] [--rate HZ]

BAG is a rosbag2 directory (MCAP or SQLite3 storage, metadata v4-v9) or a bare .mcap file.
Writes DIR/metrics.json (core.metrics, skipped poses, held ticks, recorded vs recomputed
commands), DIR/replay.png and DIR/replay_bag/ (the recomputed commands and internals, MCAP).
Same input, same files. Errors print one line naming the problem and exit with status 2,
leaving no output in DIR (see friwalk_socnav/bagio/outputs.py for what replay replaces and
what it never touches).
"""
import argparse
import math
import sys

from friwalk_socnav.bagio import outputs
from friwalk_socnav.bagio.replay import output_names, replay, ReplayOptions, write_outputs
from friwalk_socnav.cli.arguments import float_in
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.simulation import with_method
from friwalk_socnav.loop.params import node_and_core_params, NodeParams
from friwalk_socnav.param_files import node_section
from friwalk_socnav.pose_filter import PoseRules

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """One-line errors with exit status 2 (no usage dump)."""

    def error(self, message):
        self.exit(EXIT_USAGE, f'{self.prog}: error: {message}\n')


def _floats(count, what):
    def parse(text):
        try:
            values = tuple(float(v) for v in text.split(','))
        except ValueError:
            raise argparse.ArgumentTypeError(f'{what} {text!r} is not {count} numbers '
                                             'separated by commas') from None
        if len(values) != count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f'{what} {text!r} must be {count} finite numbers '
                                             'separated by commas')
        return values
    return parse


def build_parser():
    p = _Parser(prog='replay', description='Replay a rosbag2 bag through the controller '
                '(open loop: recorded poses; closed loop: recorded humans, simulated robot).')
    p.add_argument('bag', help='rosbag2 directory (mcap or sqlite3) or a .mcap file')
    p.add_argument('--out', required=True, help='output directory')
    p.add_argument('--mode', choices=('open-loop', 'closed-loop'), default='open-loop')
    p.add_argument('--params', help="planner YAML ('planner: ros__parameters:'), checked "
                   'like the node checks it: core parameters, rate_hz, stale_timeout, '
                   'human_timeout, max_dt, future_tolerance, stop_distance, topics')
    p.add_argument('--method', choices=('proposed', 'opinion', 'ovals'),
                   help="controller method (default: the YAML's, else proposed)")
    p.add_argument('--goal', type=_floats(2, 'goal'), help='goal X,Y [m] (default: the '
                   "bag's goal_pose)")
    p.add_argument('--start', type=_floats(3, 'start'), help='closed loop: robot start '
                   'X,Y,YAW [m, m, rad] (default: its first recorded pose); write a '
                   'negative one as --start=-2.5,0,0')
    p.add_argument('--robot-topic', help="robot PoseStamped topic (default: the planner's, "
                   '/vrpn_mocap/friwalk/pose)')
    p.add_argument('--human-topics', nargs='+', metavar='TOPIC', help='human PoseStamped '
                   'topics (default: every other PoseStamped topic but goal_pose)')
    p.add_argument('--up-axis', choices=('z', 'y'), default='z', help="'y': the mocap "
                   'streamed Y-up (Motive default): (x, y, z) -> (x, -z, y)')
    p.add_argument('--rate', type=float_in(0.0, 1000.0, 'Hz', 'rate'),
                   help='control rate [Hz] (default: rate_hz, 50)')
    p.add_argument('--no-plot', action='store_true', help='skip replay.png')
    return p


def options_from_args(args):
    """
    Build the ReplayOptions of the parsed arguments; ValueError names the bad input.

    A --params file goes through the planner node's own validation (loop.params): every key
    must be a planner parameter, of the right type and in its range.
    """
    params, node = Params(), NodeParams()
    if args.params:
        node, params = node_and_core_params(node_section(args.params),
                                            where=f'parameter file {args.params}')
    if args.method:
        params = with_method(params, args.method)
    prefix = node.mocap_prefix.rstrip('/')
    robot_topic = args.robot_topic
    if robot_topic is None:
        robot_topic = node.robot_topic or f'{prefix}/{node.robot_body}/pose'
    humans = args.human_topics
    if humans is None and (node.human_bodies or node.human_topics):
        humans = [f'{prefix}/{b}/pose' for b in node.human_bodies] + list(node.human_topics)
    # frame_id is not taken from the YAML: a bag's bodies are in whatever frame its recorder
    # used, and replay only requires that they all share it
    rules = PoseRules(frame_id='', stale_timeout=node.stale_timeout,
                      human_timeout=node.human_timeout,
                      future_tolerance=node.future_tolerance, up_axis=args.up_axis,
                      human_max_speed=node.human_max_speed,
                      human_memory_speed=node.human_memory_speed)
    return ReplayOptions(mode=args.mode, robot_topic=robot_topic, human_topics=humans,
                         goal=args.goal, start=args.start, params=params,
                         rate_hz=args.rate or node.rate_hz, max_dt=node.max_dt, rules=rules,
                         stop_distance=node.stop_distance, human_intake=node.human_intake)


def main(argv=None):
    """Entry point; returns the exit status (0 ok, 2 bad input or bag)."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:        # bad arguments: argparse printed the one-line error
        return exc.code
    try:
        outputs.check(args.out, output_names(png=not args.no_plot))
        options = options_from_args(args)
        result = replay(args.bag, options)
        written = write_outputs(result, args.out, options.params, options.robot_topic,
                                png=not args.no_plot)
    except (ValueError, OSError) as exc:   # BagError, OutputError, ParameterError: ValueError
        outputs.discard(args.out)          # no output of an earlier replay is left to pass
        print(f'replay: error: {_one_line(exc)}', file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        outputs.discard(args.out)
        print(f'replay: error: not enough memory to replay {args.bag}', file=sys.stderr)
        return EXIT_USAGE
    m = result.metrics
    for w in m['warnings']:
        print(f'replay: warning: {w}', file=sys.stderr)
    core = m['metrics']
    skipped = sum(m['skipped_total'].values())
    print(f"replay {m['mode']} {m['method']}: {m['ticks']} ticks ({m['duration']:.2f} s), "
          f"{len(m['human_topics'])} human(s), {skipped} pose(s) skipped, "
          f"min distance {_fmt(core.get('min_distance'))} m, "
          f"path increase {_fmt(core.get('path_increase_pct'))} %, "
          f"goal {'reached' if core.get('reached_goal') else 'not reached'}")
    diff = m.get('command_difference')
    if diff and diff.get('compared'):
        print(f"recorded vs recomputed ({diff['compared']} commands): max |dv| "
              f"{diff['v']['max_abs']:.3g} m/s, max |domega| {diff['omega']['max_abs']:.3g} "
              'rad/s')
    for path in written:
        print(f'wrote {path}')
    return 0


def _one_line(exc):
    """Return the exception's text on one line (YAML and OS errors can span several)."""
    return ' '.join(str(exc).split()) or type(exc).__name__


def _fmt(value):
    return 'n/a' if value is None or not math.isfinite(value) else f'{value:.3f}'


if __name__ == '__main__':
    sys.exit(main())
