"""
Latency and CPU use of the `planner` process under a mocap load (for `benchmark --ros`).

A feeder node in this process publishes the robot's and `humans` humans' PoseStamped at
`mocap_hz` (wall time, vrpn_mocap QoS) and records `cmd_vel`; the planner runs in its own
process (the installed executable, else `python -m`) in a ROS domain of its own. Two runs:

- trigger 'timer' at `rate_hz`: the planner's step time (timer callback start to command
  published, its own clock) and the age of the newest robot pose when the command leaves
  (includes the wait for the next timer tick, up to one period);
- trigger 'pose' with the robot pose at `rate_hz`: the time from a robot pose arriving in the
  planner to its command being published (the planner's own measurement), and the round trip
  feeder -> planner -> feeder over DDS.

CPU use is the planner process's user + system time over the measured window (/proc), as a
share of one core. Times are reported in ms.
"""
import math
import os
from pathlib import Path
import subprocess
import sys
import time

MODULE = 'friwalk_socnav.ros.planner_node'


def _planner_command():
    exe = Path(sys.executable).parent / 'friwalk-planner'      # pip's name (setup.py)
    if exe.is_file() and os.access(exe, os.X_OK):
        return [str(exe)]
    return [sys.executable, '-m', MODULE]


def _cpu_seconds(pid):
    """User + system CPU time [s] of a process, from /proc/<pid>/stat."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as fh:
        fields = fh.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _quantiles(values):
    v = sorted(values)
    if not v:
        return {'median': math.nan, 'p99': math.nan, 'n': 0}
    k99 = min(len(v) - 1, int(math.ceil(0.99 * len(v))) - 1)
    return {'median': v[len(v) // 2], 'p99': v[k99], 'n': len(v)}


def _one_run(trigger, rate_hz, humans, mocap_hz, duration, warmup, domain, executor='events',
             human_intake='tick', near=None):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from . import topics
    from ..pose_cdr import encode_pose_stamped
    bodies = [f'h{k}' for k in range(humans)]
    near = humans if near is None else near     # humans near the robot; the rest far away
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    args = ['--ros-args', '-p', f'rate_hz:={float(rate_hz)}', '-p', f'trigger:={trigger}',
            '-p', 'goal_x:=5.0', '-p', 'goal_y:=0.0', '-p', 'warn_period:=60.0',
            '-p', f"human_bodies:=[{','.join(bodies)}]", '-p', f'executor:={executor}',
            '-p', f'human_intake:={human_intake}']
    proc = subprocess.Popen(_planner_command() + args, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    node = Node('latency_feeder', context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    qos = topics.sensor_qos()
    robot_pub = node.create_publisher(PoseStamped, topics.mocap_topic(topics.ROBOT_BODY), qos)
    human_pubs = [node.create_publisher(PoseStamped, topics.mocap_topic(b), qos) for b in bodies]
    sent = {}          # robot pose stamp [ns] -> perf_counter() when sent
    round_trip, diag, arrivals = [], {}, []
    state = {'measuring': False, 'commands': 0, 'human_poses': 0}
    frame = topics.MOCAP_FRAME
    facing_back = (0.0, 0.0, 1.0, 0.0)       # yaw pi
    facing_on = (0.0, 0.0, 0.0, 1.0)         # yaw 0

    def now_ns():
        return node.get_clock().now().nanoseconds

    def on_cmd(msg):
        if state['measuring']:
            state['commands'] += 1
            arrivals.append(time.perf_counter())
        if state['measuring'] and trigger == 'pose':
            # the command answers the newest pose: match by send order
            if sent:
                last = max(sent)
                round_trip.append(time.perf_counter() - sent.pop(last))
                sent.clear()

    windows = []      # the planner's own (rate [Hz], longest gap [ms]) per 1 s window

    def on_diag(msg):
        for st in msg.status:
            if st.name == 'planner':
                diag.update({kv.key: kv.value for kv in st.values})
                if state['measuring'] and 'command_rate_hz' in diag:
                    tracked = diag.get('humans_tracked', '')
                    windows.append((float(diag['command_rate_hz']),
                                    float(diag['command_gap_max_ms']),
                                    len(tracked.split(',')) if tracked else 0))

    node.create_subscription(TwistStamped, topics.CMD_VEL, on_cmd, topics.reliable_qos())
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diag, 10)
    t_start = time.monotonic()

    def publish_humans():
        # raw CDR bytes: building a message object per pose would make the feeder, not the
        # planner, the bottleneck at 200 humans x 120 Hz
        t = now_ns()
        s = time.monotonic() - t_start
        for k, pub in enumerate(human_pubs):
            if k < near:
                # spread ahead of the robot, walking slowly: most are inside an oval
                x = -1.0 + 0.5 * (k % 5) + 0.2 * math.sin(0.5 * s + k)
                y = (-1.0 if k % 2 else 1.0) * (0.5 + 0.3 * (k // 5))
            else:
                # the rest of the room: swaying on a ring 12-20 m from the robot, out of reach
                a = 2.399963 * k             # golden angle [rad]: an even spread
                r = 12.0 + 8.0 * ((k * 0.618034) % 1.0)
                x = -2.0 + r * math.cos(a) + 0.2 * math.sin(0.5 * s + k)
                y = r * math.sin(a)
            pub.publish(encode_pose_stamped(t, frame, (x, y, 0.0), facing_back))
        if state['measuring']:
            state['human_poses'] += len(human_pubs)

    def publish_robot():
        t = now_ns()
        if state['measuring']:
            sent[t] = time.perf_counter()
        robot_pub.publish(encode_pose_stamped(t, frame, (-2.0, 0.0, 0.0), facing_on))

    node.create_timer(1.0 / mocap_hz, publish_humans)
    node.create_timer(1.0 / (rate_hz if trigger == 'pose' else mocap_hz), publish_robot)
    try:
        deadline = time.monotonic() + 20.0
        while robot_pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        if robot_pub.get_subscription_count() == 0:
            raise RuntimeError('the planner did not subscribe to the robot pose within 20 s')
        end = time.monotonic() + warmup
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.01)
        state['measuring'] = True
        cpu0, wall0 = _cpu_seconds(proc.pid), time.monotonic()
        end = wall0 + duration
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.01)
        cpu1, wall1 = _cpu_seconds(proc.pid), time.monotonic()
        state['measuring'] = False
        diag.clear()
        end = time.monotonic() + 1.5          # the next 1 Hz diagnostics: latest statistics
        while time.monotonic() < end and 'steps' not in diag:
            ex.spin_once(timeout_sec=0.05)
    finally:
        proc.send_signal(2)
        try:
            _, err = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
        ex.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    if 'steps' not in diag:
        raise RuntimeError(f'no diagnostics from the planner:\n{err[-2000:]}')

    def ms(key):
        return float(diag.get(key, 'nan'))
    gaps = sorted(b - a for a, b in zip(arrivals, arrivals[1:]))
    out = {
        'trigger': trigger, 'executor': executor, 'human_intake': human_intake,
        'rate_hz': rate_hz, 'humans': humans, 'near': near,
        'mocap_hz': mocap_hz,
        'cpu_share_of_one_core': (cpu1 - cpu0) / (wall1 - wall0),
        'commands_received': state['commands'],
        'measured_s': wall1 - wall0,
        'human_poses_per_s': state['human_poses'] / (wall1 - wall0),
        # as received by the feeder (DDS and the feeder's own load included)
        'command_rate_hz': ((len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
                            if len(arrivals) > 1 else math.nan),
        'command_gap_max_ms': 1e3 * gaps[-1] if gaps else math.nan,
        'command_gap_p99_ms': 1e3 * _quantiles(gaps)['p99'] if gaps else math.nan,
        # as published by the planner (its steady clock, the last diagnostics window)
        'planner_command_rate_hz': float(diag.get('command_rate_hz', 'nan')),
        'planner_command_gap_max_ms': ms('command_gap_max_ms'),
        # over every diagnostics window of the measurement: the planner's side, whatever
        # delays the feeder's own reception of cmd_vel
        'planner_windows': len(windows),
        'planner_command_rate_hz_min': min((w[0] for w in windows), default=math.nan),
        'planner_command_gap_max_ms_all': max((w[1] for w in windows), default=math.nan),
        # the crowd really reached the planner: fewest humans it tracked in a window
        'planner_humans_tracked_min': min((w[2] for w in windows), default=0),
        'step_ms_median': ms('step_median_ms'), 'step_ms_p99': ms('step_p99_ms'),
        'pose_to_cmd_ms_median': ms('latency_median_ms'),
        'pose_to_cmd_ms_p99': ms('latency_p99_ms'),
    }
    if trigger == 'pose':
        q = _quantiles(round_trip)
        out['dds_round_trip_ms_median'] = 1e3 * q['median']
        out['dds_round_trip_ms_p99'] = 1e3 * q['p99']
    return out


def measure(duration=10.0, rate_hz=100.0, humans=10, mocap_hz=120.0, warmup=2.0, domain=None,
            executor='events', human_intake='tick'):
    """
    Measure both triggers; returns {'timer': {...}, 'pose': {...}} (times in ms).

    executor: the planner's `executor` parameter ('events', its default, or 'single');
    human_intake: its `human_intake` ('tick', the default, or 'callback').
    """
    domain = domain if domain is not None else 100 + os.getpid() % 2
    return {trigger: _one_run(trigger, rate_hz, humans, mocap_hz, duration, warmup, domain,
                              executor, human_intake)
            for trigger in ('timer', 'pose')}


def measure_scale(humans=200, mocap_hz=120.0, rate_hz=50.0, duration=10.0, warmup=2.0,
                  domain=None, human_intake='tick', near=10):
    """
    Measure the planner's command rate under a crowd; return one run's numbers.

    Timer trigger at `rate_hz` [Hz], `humans` at `mocap_hz` [Hz], `near` of them around the
    robot as in `measure`, the others 12-20 m away (the intake's load, not the
    controller's). Numbers: command rate [Hz], longest gap [ms], CPU share.
    """
    domain = domain if domain is not None else 100 + os.getpid() % 2
    return _one_run('timer', rate_hz, humans, mocap_hz, duration, warmup, domain, 'events',
                    human_intake, near)


def format_scale(r):
    """Text summary of `measure_scale()`."""
    period = 1e3 / r['rate_hz']
    return (
        f"planner at {r['rate_hz']:g} Hz, {r['humans']} humans at {r['mocap_hz']:g} Hz "
        f"({r['human_poses_per_s']:,.0f} poses/s offered), human_intake {r['human_intake']}:\n"
        f"  commands as published (planner's diagnostics, {r['planner_windows']} windows of 1 s):"
        f" slowest window {r['planner_command_rate_hz_min']:.2f} Hz, longest gap "
        f"{r['planner_command_gap_max_ms_all']:.1f} ms, at least {r['planner_humans_tracked_min']}"
        f" of {r['humans']} humans tracked\n"
        f"  commands as received:  {r['command_rate_hz']:.2f} Hz over {r['measured_s']:.1f} s, "
        f"longest gap {r['command_gap_max_ms']:.1f} ms ({r['command_gap_max_ms'] / period:.2f} "
        f"periods), p99 {r['command_gap_p99_ms']:.1f} ms; step {r['step_ms_median']:.3f} ms "
        f"median, {r['step_ms_p99']:.3f} ms p99; CPU {100 * r['cpu_share_of_one_core']:.1f} % "
        'of one core\n')


def format_result(result):
    """Text summary of `measure()` for the benchmark's output."""
    t, p = result['timer'], result['pose']
    return (
        f"planner at {t['rate_hz']:g} Hz, {t['humans']} humans at {t['mocap_hz']:g} Hz, "
        f"{t['executor']} executor, human_intake {t['human_intake']}:\n"
        f"  timer: step {t['step_ms_median']:.3f} ms median, {t['step_ms_p99']:.3f} ms p99; "
        f"newest pose age at publish {t['pose_to_cmd_ms_median']:.2f} ms median, "
        f"{t['pose_to_cmd_ms_p99']:.2f} ms p99; CPU {100 * t['cpu_share_of_one_core']:.1f} % "
        'of one core\n'
        f"  pose-triggered: pose arrival -> command published {p['pose_to_cmd_ms_median']:.3f}"
        f" ms median, {p['pose_to_cmd_ms_p99']:.3f} ms p99; DDS round trip "
        f"{p['dds_round_trip_ms_median']:.2f} ms median, {p['dds_round_trip_ms_p99']:.2f} ms "
        f"p99; CPU {100 * p['cpu_share_of_one_core']:.1f} % of one core\n")
