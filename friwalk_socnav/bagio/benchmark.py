"""
Replay benchmark: a synthetic mocap bag of 3 bodies at 120 Hz replayed open loop.

`benchmark_replay()` returns a dict of wall-clock times [s] (best of `repeat`): reading and
replaying the bag through the controller, writing metrics.json and the recomputed bag, and the
plot. The bag: the robot driving from (-3, 0) to (3, 0) at 0.5 m/s and two humans walking
across, poses at `rate_hz`, plus a goal_pose.
"""
import math
from pathlib import Path
import tempfile
import time

from . import messages as m
from .recorder import BagRecorder
from .replay import replay, ReplayOptions, write_outputs
from ..pose_filter import quaternion_of_yaw


def write_benchmark_bag(path, duration=60.0, rate_hz=120.0, humans=2):
    """Write the synthetic bag (robot + `humans` bodies at rate_hz for duration [s])."""
    t0 = 1_767_225_600 * 1_000_000_000
    period = 1.0 / rate_hz
    n = int(round(duration * rate_hz))
    with BagRecorder(path) as rec:
        rec.write(m.GOAL_TOPIC, m.POSE_STAMPED,
                  m.pose_stamped(t0, m.MOCAP_FRAME, (3.0, 0.0, 0.0), (0, 0, 0, 1)), t0,
                  m.LATCHED_QOS)
        for k in range(n):
            t = k * period
            ns = t0 + int(round(t * 1e9)) + 1000
            x = -3.0 + 0.5 * (t % 12.0)
            rec.write(m.ROBOT_TOPIC, m.POSE_STAMPED,
                      m.pose_stamped(ns, m.MOCAP_FRAME, (x, 0.0, 0.0), quaternion_of_yaw(0.0)),
                      ns, m.SENSOR_QOS)
            for i in range(humans):
                yaw = math.pi / 2 if i % 2 == 0 else -math.pi / 2
                hy = -3.0 + 0.6 * (t % 10.0)
                rec.write(m.human_topic(i + 1), m.POSE_STAMPED,
                          m.pose_stamped(ns, m.MOCAP_FRAME, (0.5 + i, hy if i % 2 == 0 else -hy,
                                                             0.0), quaternion_of_yaw(yaw)),
                          ns, m.SENSOR_QOS)
    return Path(path)


def benchmark_replay(duration=60.0, rate_hz=120.0, humans=2, repeat=3, plot=True):
    """Time replay of the synthetic bag; returns {name: value} (times in seconds)."""
    with tempfile.TemporaryDirectory() as tmp:
        bag = write_benchmark_bag(Path(tmp) / 'bench', duration, rate_hz, humans)
        size = sum(f.stat().st_size for f in bag.iterdir())
        best = {'replay_s': math.inf, 'outputs_s': math.inf, 'plot_s': math.inf}
        for k in range(repeat):
            a = time.perf_counter()
            result = replay(bag, ReplayOptions())
            b = time.perf_counter()
            write_outputs(result, Path(tmp) / f'out{k}', png=False)
            c = time.perf_counter()
            if plot:
                write_outputs(result, Path(tmp) / f'plot{k}', bag=False, png=True)
            d = time.perf_counter()
            best['replay_s'] = min(best['replay_s'], b - a)
            best['outputs_s'] = min(best['outputs_s'], c - b)
            best['plot_s'] = min(best['plot_s'], d - c) if plot else None
    return {
        'bag_duration_s': duration, 'bodies': humans + 1, 'rate_hz': rate_hz,
        'pose_messages': int(round(duration * rate_hz)) * (humans + 1),
        'bag_bytes': size, 'ticks': result.metrics['ticks'],
        'replay_s': best['replay_s'],
        'replay_and_outputs_s': best['replay_s'] + best['outputs_s'],
        'plot_s': best['plot_s'],
    }
