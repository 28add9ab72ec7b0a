"""Small shell helpers shared by the nodes: throttled warnings, parameter reads, main loop."""
from dataclasses import fields
import signal
import sys
import threading
import time
import traceback

from rclpy.exceptions import ParameterUninitializedException

from ..core.params import parameter_index, Params
from ..loop.params import field_bounds


class Throttle:
    """Log each kind of warning at most once per `period` [s] (wall time), counting the rest."""

    def __init__(self, logger, period=2.0):
        """Warnings go to `logger`, at most one per key and period [s]."""
        self.logger, self.period = logger, period
        self._last, self._suppressed = {}, {}
        self.counts = {}

    def warn(self, key, text):
        """Warn about `key`: now if the last one is older than the period, else count it."""
        text = self._due(key, text)
        if text is None:
            return False
        self.logger.warning(text)     # rclpy: one severity per call site, so one line each
        return True

    def info(self, key, text):
        """Log `text` at info level, rate-limited per `key` like warn (goal changes)."""
        text = self._due(key, text)
        if text is None:
            return False
        self.logger.info(text)
        return True

    def _due(self, key, text):
        """Return the text to log now (with the count of suppressed ones), or None."""
        now = time.monotonic()
        self.counts[key] = self.counts.get(key, 0) + 1
        last = self._last.get(key)
        if last is not None and now - last < self.period:
            self._suppressed[key] = self._suppressed.get(key, 0) + 1
            return None
        n = self._suppressed.pop(key, 0)
        self._last[key] = now
        return text + (f' ({n} more like this since the last one)' if n else '')


def publisher_nodes(node, topic):
    """
    Names ('<namespace>/<node>', sorted) of the publishers of `topic` that `node` sees.

    From the graph (get_publishers_info_by_topic): counts every endpoint, so a node with two
    publishers on the topic is listed twice. Used to flag a second source on a pose topic.
    """
    out = []
    for info in node.get_publishers_info_by_topic(topic):
        ns = info.node_namespace.rstrip('/')
        out.append(f'{ns}/{info.node_name}')
    return sorted(out)


def string_list(node, name):
    """Return a declared STRING_ARRAY parameter's value, [] when it was never set."""
    try:
        value = node.get_parameter(name).value
    except ParameterUninitializedException:
        return []
    return list(value or [])


def make_executor(kind, node=None, context=None):
    """
    Return an executor: 'single' (rclpy's SingleThreadedExecutor) or 'events'.

    'events' is rclpy's experimental EventsExecutor (C++), several times cheaper per message;
    when it is missing, the single-threaded one is used and `node`'s logger says so.
    """
    from rclpy.executors import SingleThreadedExecutor
    if kind == 'events':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor(context=context)
        except ImportError:
            if node is not None:
                node.get_logger().warning('rclpy has no EventsExecutor: using the '
                                          'single-threaded executor')
    return SingleThreadedExecutor(context=context)


STOP_SIGNALS = tuple(getattr(signal, name) for name in (
    'SIGINT', 'SIGTERM', 'SIGHUP', 'SIGQUIT', 'SIGUSR1', 'SIGUSR2', 'SIGPIPE')
    if hasattr(signal, name))
"""Every catchable signal whose default would end the process: each one is a clean stop
(the planner's zero command first). SIGKILL and SIGSTOP cannot be caught (doc/safety.md)."""

ORDINARY_STOPS = (signal.SIGINT, signal.SIGTERM)
"""Stops asked for on purpose: exit status 0; any other stop signal N exits with 128 + N."""


def run(make_node, args=None, on_stop=None, flush=0.3):
    """
    Init rclpy, build the node, spin until a stop signal or node.done, then clean up.

    Stop signals: STOP_SIGNALS (SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1/2, SIGPIPE). rclpy's
    own signal handlers are off so that the node can still publish after the signal (the
    planner's last zero command); the exit status is 0 after SIGINT/SIGTERM, 128 + N after
    another signal N. Arguments rclpy.init refuses (`--ros-args --bogus`, an unreadable
    parameter file) and make_node() raising ValueError (a configuration error) print one
    `error:` line and give code 2. An exception out of any callback calls
    node.emergency_stop() (a zero command) before anything else, then the node shuts down as
    on a signal and the exit code is 1. Returns the process exit code.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:    # rclpy's errors for bad ROS arguments are RuntimeErrors
        first = (str(exc).splitlines() or [''])[0]
        what = ('unknown ROS argument(s)' if type(exc).__name__ == 'UnknownROSArgsError'
                else 'invalid ROS arguments')
        print(f'error: {what}: {first}', file=sys.stderr)
        return 2
    stop = threading.Event()
    received = []

    def handler(signum, _frame):
        if not received:
            received.append(signum)
        stop.set()
    old = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    node, code = None, 0
    try:
        try:
            node = make_node()
        except ValueError as exc:
            print(f'error: {exc}', file=sys.stderr)
            return 2
        executor = make_executor(getattr(node, 'executor_kind', 'single'), node)
        executor.add_node(node)
        try:
            while not stop.is_set() and not getattr(node, 'done', False) and rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
        except Exception:  # noqa: B902 - any fault in a callback: stop the walker first
            if hasattr(node, 'emergency_stop'):
                node.emergency_stop()
            print(f'{node.get_name()}: fatal error in a callback; published a zero '
                  f'command, exiting with status 1\n{traceback.format_exc()}',
                  file=sys.stderr, flush=True)
            node.exit_code = 1
        code = getattr(node, 'exit_code', 0)
        if received:
            name = signal.Signals(received[0]).name
            node.get_logger().info(f'{name} received: stopping')
            if received[0] not in ORDINARY_STOPS:
                code = code or 128 + received[0]
        if on_stop is not None:
            on_stop(node)
        elif hasattr(node, 'shutdown'):
            node.shutdown()
        end = time.monotonic() + flush
        while time.monotonic() < end and rclpy.ok():
            try:
                executor.spin_once(timeout_sec=0.02)
            except Exception:  # noqa: B902 - the zero command is out; only flushing now
                code = code or 1
                break
        if hasattr(node, 'finalize'):
            node.finalize()
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        for s, h in old.items():
            signal.signal(s, h)
    return code


def user_arguments(argv):
    """
    Return the arguments of `argv` (argv[0] left out) that are not ROS's.

    ROS's are those from each `--ros-args` up to a `--` or the end (rcl's own grammar); they
    are for rclpy.init, which checks them. Nothing is parsed here, no file is read.
    """
    out, ros = [], False
    for a in argv[1:]:
        if a == '--ros-args':
            ros = True
        elif a == '--' and ros:
            ros = False
        elif not ros:
            out.append(a)
    return out


def check_command_line(argv, prog, help_text):
    """
    Handle the arguments that are not ROS's, before rclpy starts.

    -h/--help prints `help_text` and exits 0; any other one (`--params-file F` without
    `--ros-args`, a typo) prints one `error:` line and exits 2, so a parameter file is never
    silently ignored.
    """
    args = user_arguments(argv)
    if '-h' in args or '--help' in args:
        print(help_text)
        sys.exit(0)
    if args:
        hint = ''
        if any(a in ('--params-file', '-p', '--param', '-r', '--remap') for a in args):
            hint = f' (ROS arguments go after --ros-args: {prog} --ros-args --params-file FILE)'
        print(f"error: {prog}: unrecognized argument(s) {' '.join(args)}{hint}; see "
              f'{prog} --help', file=sys.stderr)
        sys.exit(2)


def _field_line(f, default):
    m = f.metadata
    unit = f" [{m['unit']}]" if m.get('unit') and m['unit'] != '-' else ''
    bounds = field_bounds(f)
    if m.get('choices'):
        allowed = ' {' + '|'.join(m['choices']) + '}'
    elif bounds is not None:
        low, high, lo, hi = bounds
        allowed = f' in {lo}{low:g}, {high:g}{hi}'
    else:
        allowed = ''
    shown = list(default) if isinstance(default, tuple) else default
    return f'  {f.name} = {shown!r}{allowed}{unit}: {m["description"]}'


def parameter_help(dataclass_type, with_core=False):
    """Lines listing a parameter dataclass's fields (and the core's), for --help."""
    lines = [_field_line(f, f.default) for f in fields(dataclass_type)]
    if with_core:
        defaults = Params().flat()
        lines.append('core parameters of the method (config/planner.yaml):')
        lines += [_field_line(f, defaults[name]) for name, (_g, f) in parameter_index().items()]
    return '\n'.join(lines)
