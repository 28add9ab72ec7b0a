"""
`benchmark`: how fast the controller and the closed-loop simulation run on this machine.

    benchmark [--quick] [--json FILE] [--jobs N] [--compare-scenarios N]

1. Controller time per step [us] (median of time.perf_counter_ns over many steps) for 1, 10,
   100 and 1000 humans, for every method. Humans are placed uniformly in a 20 m x 20 m square
   centred on the robot (none closer than 0.5 m), walking in random directions at 0.3-1.2 m/s,
   so some are inside their oval around the robot and most are not, as in a crowd. Several
   such configurations are cycled through; the controller keeps its state across steps.
2. Closed-loop simulation speed: robot steps per second of core.simulation.simulate on the
   Table I scenarios (one human each), per method.
3. `evaluate compare` throughput: scenarios per second (all three methods each) measured on a
   small set (default 50 scenarios), serial and on --jobs processes, and the time for 1000
   scenarios extrapolated from it (stated as such: 1000 scenarios are not run).

4. Beside navground (when installed): our controller's time per step next to navground's ORCA
   and HL on the same states, 1, 10 and 100 neighbours, in the same run, with the ratios
   (friwalk_socnav.navground_plugin.timing; JSON key `peers_step_us`, null without navground).

5. Replay of a recorded bag: a synthetic 60 s bag of 3 mocap bodies at 120 Hz through
   `replay` open loop (friwalk_socnav.bagio.benchmark; JSON key `replay`): reading and
   replaying, plus writing metrics.json and the recomputed bag, and the plot separately.

6. Start-up: a new Python process importing the controller with its compiled kernels loaded
   from the cache, and (not with --quick) the same into an empty cache, which compiles them
   as a first start on a machine does (core/jit.py; JSON key `startup`).

`--json FILE` writes the same numbers: `controller_step_us` {"1", "10", "100", "1000"} for the
proposed method, `controller_step_us_by_method`, `sim_robot_steps_per_s` (proposed),
`sim_robot_steps_per_s_by_method`, `compare`. Timings vary from run to run; nothing else here
is random (fixed seeds).
"""
import argparse
import math
import multiprocessing
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

from friwalk_socnav import jsonio
from friwalk_socnav.bagio.benchmark import benchmark_replay
from friwalk_socnav.cli.arguments import positive_int
from friwalk_socnav.cli.evaluate import run_batch
from friwalk_socnav.core.controller import make_controller
from friwalk_socnav.core.params import Params
from friwalk_socnav.core.scenarios import random_scenarios
from friwalk_socnav.core.simulation import simulate, with_method
from friwalk_socnav.core.types import BodyState, walked
import numpy as np

HUMAN_COUNTS = (1, 10, 100, 1000)
METHODS = ('opinion', 'ovals', 'proposed')
SQUARE = 20.0          # m, side of the square the humans are placed in
MIN_CLEARANCE = 0.5    # m, no human placed closer than this to the robot
FULL_STEPS = {1: 4000, 10: 2000, 100: 600, 1000: 120}
QUICK_STEPS = {1: 200, 10: 100, 100: 40, 1000: 8}
SCENE_STEPS = 50       # steps each random crowd walks for (1 s at 50 Hz), then a new crowd


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f'{self.prog}: error: {message}\n')


def random_humans(rng, count, square=SQUARE, clearance=MIN_CLEARANCE):
    """`count` BodyStates uniform in a square [m] around the origin, random walking velocity."""
    humans = []
    while len(humans) < count:
        x, y = rng.uniform(-square / 2, square / 2, size=2)
        if math.hypot(x, y) < clearance:
            continue
        heading = rng.uniform(-math.pi, math.pi)
        speed = rng.uniform(0.3, 1.2)
        humans.append(BodyState(float(x), float(y), float(heading),
                                float(speed * math.cos(heading)),
                                float(speed * math.sin(heading))))
    return humans


def moving_scenes(rng, count, steps, dt, block=SCENE_STEPS):
    """
    Return `steps` scenes (new, robot, humans) of walking crowds, a new one every `block`.

    Within a block every body moves at its constant velocity and is stamped with the time, the
    walker at 0.5 m/s along +x, so trackers and the prediction-error layer see real motion,
    never a teleport under one id; each block starts with `True` (reset the controller).
    """
    scenes = []
    for k in range(steps):
        j = k % block
        if j == 0:
            start, robot = random_humans(rng, count), BodyState(0.0, 0.0, 0.0, 0.5, 0.0)
        t = j * dt
        scenes.append((j == 0, walked(robot, t), [walked(h, t) for h in start]))
    return scenes


def time_controller(params, method, count, steps, seed=0, dt=0.02):
    """Time per controller step [us] with `count` humans: dict median, p90, inside_mean."""
    rng = np.random.default_rng(seed + count)
    ids = list(range(count))
    goal = (10.0, 0.0)
    ctrl = make_controller(with_method(params, method))
    for new, robot, humans in moving_scenes(rng, count, min(steps, 20), dt):   # warm-up
        ctrl.step(robot, humans, goal, dt, ids=ids)
    samples, inside = [], []
    clock = time.perf_counter_ns
    for new, robot, humans in moving_scenes(rng, count, steps, dt):
        if new:
            ctrl.reset()
        t0 = clock()
        _, internals = ctrl.step(robot, humans, goal, dt, ids=ids)
        samples.append(clock() - t0)
        inside.append(sum(1 for level in internals.rho if level > 0.0))
    samples.sort()
    return {'median': statistics.median(samples) / 1000.0,
            'p90': samples[min(len(samples) - 1, int(0.9 * len(samples)))] / 1000.0,
            'inside_mean': statistics.fmean(inside), 'steps': steps}


def time_simulation(params, method, scenarios, dt=0.02):
    """Closed-loop robot steps per second of simulate() over `scenarios`."""
    p = with_method(params, method)
    steps = 0
    t0 = time.perf_counter()
    for sc in scenarios:
        steps += len(simulate(sc, p, dt).t)
    return steps / (time.perf_counter() - t0)


def time_compare(params, count, jobs, dt=0.02):
    """Scenarios per second of `evaluate compare` (all three methods) on `count` scenarios."""
    scenarios = random_scenarios(count, 0)
    t0 = time.perf_counter()
    run_batch(scenarios, params, METHODS, dt, jobs, label=f'benchmark compare (jobs={jobs})')
    return count / (time.perf_counter() - t0)


def _import_core(_):
    import friwalk_socnav.core.simulation  # noqa: F401
    return os.getpid()


def time_pool_startup(jobs):
    """Seconds to start `jobs` spawn workers that have imported the core (a fixed cost)."""
    t0 = time.perf_counter()
    with multiprocessing.get_context('spawn').Pool(jobs) as pool:
        pool.map(_import_core, range(jobs))
    return time.perf_counter() - t0


def run(quick=False, jobs=None, compare_scenarios=None, out=None):
    """Measure everything; return the JSON-ready dict (and print a summary to `out`)."""
    out = sys.stdout if out is None else out     # the stream at call time, not at import
    params = Params()
    steps = QUICK_STEPS if quick else FULL_STEPS
    jobs = jobs or os.cpu_count() or 1
    compare_scenarios = compare_scenarios or (4 if quick else 50)
    by_method, p90, inside = {}, {}, {}
    out.write('controller step [us], median (p90), humans uniform in a '
              f'{SQUARE:.0f} m x {SQUARE:.0f} m square\n')
    out.write(f"{'humans':>7} " + ' '.join(f'{m:>20}' for m in METHODS) + '  inside ovals\n')
    for count in HUMAN_COUNTS:
        cells = []
        for m in METHODS:
            r = time_controller(params, m, count, steps[count])
            by_method.setdefault(m, {})[str(count)] = r['median']
            p90.setdefault(m, {})[str(count)] = r['p90']
            if m == 'proposed':
                inside[str(count)] = r['inside_mean']
            cells.append(f"{r['median']:9.1f} ({r['p90']:8.1f})")
        out.write(f'{count:>7} ' + ' '.join(f'{c:>20}' for c in cells) +
                  f'  {inside[str(count)]:10.1f}\n')
    sims = random_scenarios(2 if quick else 10, 0)
    sim_rate = {m: time_simulation(params, m, sims) for m in METHODS}
    out.write('closed-loop simulation [robot steps/s]: ' +
              ', '.join(f'{m} {v:,.0f}' for m, v in sim_rate.items()) + '\n')
    serial = time_compare(params, compare_scenarios, 1)
    startup, parallel, steady = 0.0, serial, serial
    if jobs > 1:
        startup = time_pool_startup(jobs)
        parallel = time_compare(params, compare_scenarios, jobs)
        busy = compare_scenarios / parallel - startup
        steady = compare_scenarios / busy if busy > 0 else parallel
    extrapolated = min(1000.0 / serial, startup + 1000.0 / steady)
    out.write(f'evaluate compare on {compare_scenarios} scenarios: {serial:.1f} scenarios/s '
              f'serial, {parallel:.1f} scenarios/s with --jobs {jobs} ({steady:.1f} without '
              f'the {startup:.1f} s worker start); extrapolated, not run: 1000 scenarios in '
              f'{extrapolated:.0f} s\n')
    prop = by_method['proposed']
    slope = (prop['1000'] - prop['1']) / 999.0
    out.write(f'proposed: {slope:.2f} us per extra human (from 1 to 1000 humans)\n')
    return {
        'controller_step_us': dict(prop),
        'controller_step_us_by_method': by_method,
        'controller_step_p90_us_by_method': p90,
        'controller_us_per_human': slope,
        'humans_inside_ovals_mean': inside,
        'sim_robot_steps_per_s': sim_rate['proposed'],
        'sim_robot_steps_per_s_by_method': sim_rate,
        'compare': {'scenarios_measured': compare_scenarios, 'jobs': jobs,
                    'scenarios_per_s_serial': serial, 'scenarios_per_s': parallel,
                    'scenarios_per_s_steady': steady, 'worker_startup_s': startup,
                    'extrapolated_1000_scenarios_s': extrapolated,
                    'note': 'the 1000-scenario time is extrapolated from the measured rate'},
        'steps_per_count': {str(k): v for k, v in steps.items()},
        'peers_step_us': _peers_step_us(quick, out),
        'replay': _replay_benchmark(quick, out),
        'startup': _startup(quick, out),
        'quick': quick,
        'machine': {'cpu_count': os.cpu_count(), 'python': platform.python_version(),
                    'platform': platform.platform()},
    }


# Beside navground (optional) -----------------------------------------------------------------

def _peers_step_us(quick, out):
    """
    Time our controller beside navground's ORCA and HL on the same states; None without it.

    Prints a table with the ratios ours / peer to `out`.
    """
    try:
        # navground is an optional extra
        from friwalk_socnav.navground_plugin.timing import format_peer_times, peer_step_times
    except ImportError as exc:
        out.write(f'beside navground: skipped, navground is not installed ({exc})\n')
        return None
    doc = peer_step_times(states=4 if quick else 20, repeats=3 if quick else 20)
    out.write('controller step beside navground [us], same states, same run:\n')
    out.write(format_peer_times(doc))
    return doc


# Replay of a recorded bag ---------------------------------------------------------------------

def _replay_benchmark(quick, out):
    """Time `replay` on a synthetic 3-body 120 Hz bag (60 s; 5 s with --quick)."""
    doc = benchmark_replay(duration=5.0 if quick else 60.0, repeat=1 if quick else 3)
    out.write(f"replay of a {doc['bag_duration_s']:.0f} s bag, {doc['bodies']} bodies at "
              f"{doc['rate_hz']:.0f} Hz ({doc['pose_messages']} poses, {doc['ticks']} ticks): "
              f"{doc['replay_s']:.2f} s, {doc['replay_and_outputs_s']:.2f} s with metrics.json "
              f"and the recomputed bag, plot {doc['plot_s']:.2f} s\n")
    return doc


def _import_seconds(env):
    """Wall time [s] of a new Python process that imports the controller, and nothing else."""
    code = 'import friwalk_socnav.core.controller'
    t0 = time.perf_counter()
    subprocess.run([sys.executable, '-c', code], env=env, check=True, timeout=600,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _startup(quick, out):
    """Import time of the controller with the kernels cached, and (not quick) compiling them."""
    env = dict(os.environ)
    _import_seconds(env)                        # fills the cache if this content is new
    cached = min(_import_seconds(env) for _ in range(1 if quick else 3))
    compiled = None
    if not quick:
        with tempfile.TemporaryDirectory() as empty:
            compiled = _import_seconds(dict(env, NUMBA_CACHE_DIR=empty))
    out.write(f'start-up: importing the controller takes {cached:.2f} s with the compiled '
              'kernels cached' + ('' if compiled is None else
                                  f', {compiled:.2f} s compiling them (a first start)') + '\n')
    return {'import_cached_s': cached, 'import_compiling_s': compiled}


# The ROS 2 planner process -------------------------------------------------------------------

def _ros_planner(quick, out):
    """Measure the planner node's latency and CPU (friwalk_socnav.ros.latency_benchmark)."""
    from friwalk_socnav.ros import latency_benchmark    # rclpy: only for this measurement
    doc = latency_benchmark.measure(duration=3.0 if quick else 10.0,
                                    warmup=1.0 if quick else 2.0)
    out.write(latency_benchmark.format_result(doc))
    return doc


def _ros_scale(quick, out):
    """Measure the planner node's command rate under 200 humans at 120 Hz."""
    from friwalk_socnav.ros import latency_benchmark    # rclpy: only for this measurement
    doc = latency_benchmark.measure_scale(duration=3.0 if quick else 10.0,
                                          warmup=1.0 if quick else 2.0)
    out.write(latency_benchmark.format_scale(doc))
    return doc


def main(argv=None):
    """Entry point; returns the exit status (0 ok, 2 bad input)."""
    parser = _Parser(prog='benchmark', description=__doc__.strip().split('\n\n')[0])
    parser.add_argument('--quick', action='store_true', help='few iterations (for tests)')
    parser.add_argument('--json', metavar='FILE', help='also write the numbers as JSON')
    parser.add_argument('--jobs', type=positive_int, default=None,
                        help='processes for the compare throughput (default: number of CPUs)')
    parser.add_argument('--compare-scenarios', type=positive_int, default=None, metavar='N',
                        help='scenarios for the compare throughput (50; 4 with --quick)')
    parser.add_argument('--ros', action='store_true',
                        help='also measure the planner node: pose -> command latency and CPU at '
                             '100 Hz with 10 humans at 120 Hz (starts ROS 2 processes)')
    parser.add_argument('--ros-scale', action='store_true',
                        help="also measure the planner node's command rate and longest gap at "
                             '50 Hz with 200 humans at 120 Hz, 10 of them near (starts ROS 2 '
                             'processes)')
    args = parser.parse_args(argv)
    if args.json:
        folder = os.path.dirname(os.path.abspath(args.json))
        if not os.path.isdir(folder):
            sys.stderr.write(f'benchmark: error: --json {args.json}: folder {folder} does not '
                             'exist\n')
            return 2
    try:
        result = run(args.quick, args.jobs, args.compare_scenarios)
        if args.ros:
            result['ros_planner'] = _ros_planner(args.quick, sys.stdout)
        if args.ros_scale:
            result['ros_scale'] = _ros_scale(args.quick, sys.stdout)
    except KeyboardInterrupt:
        sys.stderr.write('benchmark: interrupted\n')
        return 130
    if args.json:
        try:
            with open(args.json, 'w', encoding='utf-8') as fh:
                fh.write(jsonio.dumps(result, sort_keys=True, indent=2) + '\n')
        except OSError as exc:
            sys.stderr.write(f'benchmark: error: cannot write {args.json}: {exc.strerror}\n')
            return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
