"""
`make demo`: the simulator and the planner as two processes talking over DDS.

Starts `simulator` (a paper scenario, stand-in for OptiTrack and the FriWalk, on simulated
time) and `planner` (the installed executables next to this interpreter, else `python -m`)
in a ROS domain of their own, waits for the simulator to finish, prints the metrics and writes
a plot of what happened (friwalk_socnav.plots) with the two nodes' logs and a rosbag2 bag
of the run (recorded by the simulator, friwalk_socnav.bagio).

    python -m friwalk_socnav.cli.demo [--scenario head_on] [--method proposed] [--out DIR]

Exit code 0 when the robot reached its goal without collision, 1 when it did not, 2 on a
usage or setup error.
"""
import argparse
import json
import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

import numpy as np

from .. import scenario_files

MODULES = {'planner': 'friwalk_socnav.ros.planner_node',
           'simulator': 'friwalk_socnav.ros.simulator_node'}


def node_command(name):
    """Return the command of node `name`: the console script beside this Python, else -m."""
    exe = Path(sys.executable).parent / f'friwalk-{name}'    # pip's name on PATH (setup.py)
    if exe.is_file() and os.access(exe, os.X_OK):
        return [str(exe)]
    return [sys.executable, '-m', MODULES[name]]


def _stop(proc, timeout=10.0):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def build_parser():
    """Command-line interface of the demo."""
    p = argparse.ArgumentParser(prog='demo', description=__doc__.split('\n\n')[0])
    p.add_argument('--scenario', default='head_on',
                   help='scenario file name in config/scenarios or a path (default head_on)')
    p.add_argument('--method', default='proposed', choices=('proposed', 'opinion', 'ovals'))
    p.add_argument('--out', default='out/demo', help='output folder (default out/demo)')
    p.add_argument('--real-time-factor', type=float, default=1.0,
                   help='simulated seconds per wall second (default 1: real time)')
    p.add_argument('--no-bag', dest='bag', action='store_false',
                   help='do not record the run as a rosbag2 bag (default: OUT/bag)')
    p.add_argument('--domain', type=int, default=None,
                   help='ROS_DOMAIN_ID (default: from the process id, 20-39)')
    return p


def run(args):
    """Run the demo; returns the exit code."""
    try:
        sf = scenario_files.load(args.scenario)
    except ValueError as exc:
        print(f'demo: {exc}', file=sys.stderr)
        return 2
    if not 0.01 <= args.real_time_factor <= 100.0:
        print('demo: --real-time-factor must be in [0.01, 100]', file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    metrics_file = out / 'metrics.json'
    if metrics_file.exists():
        metrics_file.unlink()
    bag = out / 'bag'
    if args.bag and bag.exists():
        shutil.rmtree(bag)      # the previous demo's
    domain = args.domain if args.domain is not None else 20 + os.getpid() % 20
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED='1')
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    params_file = Path(scenario_files.scenario_dir()).parent / 'planner.yaml'
    planner_args = ['--ros-args', '-p', 'use_sim_time:=true', '-p', f'method:={args.method}']
    if params_file.is_file():
        planner_args[1:1] = ['--params-file', str(params_file)]
    for name, value in sf.planner_overrides().items():
        text = f"[{','.join(value)}]" if isinstance(value, list) else str(value).lower()
        planner_args += ['-p', f'{name}:={text}']
    sim_args = ['--ros-args', '-p', f'scenario:={sf.path}', '-p',
                f'real_time_factor:={args.real_time_factor:g}', '-p', 'exit_on_done:=true',
                '-p', f'metrics_file:={metrics_file.resolve()}']
    if args.bag:
        sim_args += ['-p', f'bag_path:={bag.resolve()}']
    print(f"demo: scenario '{sf.scenario.name}' ({sf.path}), method '{args.method}', "
          f'ROS_DOMAIN_ID={domain}, simulated time x{args.real_time_factor:g}')
    logs = {n: open(out / f'{n}.log', 'w') for n in ('planner', 'simulator')}
    procs = {}
    try:
        procs['planner'] = subprocess.Popen(node_command('planner') + planner_args, env=env,
                                            stdout=logs['planner'], stderr=subprocess.STDOUT)
        time.sleep(0.5)
        procs['simulator'] = subprocess.Popen(node_command('simulator') + sim_args, env=env,
                                              stdout=logs['simulator'],
                                              stderr=subprocess.STDOUT)
        limit = sf.scenario.duration / args.real_time_factor + 30.0
        try:
            sim_rc = procs['simulator'].wait(timeout=limit)
        except subprocess.TimeoutExpired:
            print(f'demo: the simulator did not finish within {limit:.0f} s', file=sys.stderr)
            return 1
    except KeyboardInterrupt:
        print('demo: interrupted', file=sys.stderr)
        return 1
    finally:
        for p in procs.values():
            _stop(p)
        for f in logs.values():
            f.close()
    if sim_rc != 0 or not metrics_file.is_file():
        print(f'demo: the simulator failed (exit {sim_rc}); see {out / "simulator.log"}',
              file=sys.stderr)
        return 1
    result = json.loads(metrics_file.read_text())
    m = result['metrics']
    print(f"demo: {result['done']} at t = {result['sim_time']:.2f} s (simulated)")
    for key in ('reached_goal', 'collision', 'success', 'min_distance', 'path_increase_pct',
                'time_to_goal', 'path_length', 'intimate_time_share', 'personal_time_share'):
        v = m.get(key)
        text = f'{v:.3f}' if isinstance(v, float) and not isinstance(v, bool) else str(v)
        print(f'  {key:22s} {text}')
    plot = _plot(result, sf, args.method, out / 'demo.png', bag if args.bag else None)
    print(f'demo: plot {plot}, metrics {metrics_file}, logs {out}/planner.log, '
          f'{out}/simulator.log' + (f', bag {bag}' if args.bag and bag.is_dir() else ''))
    return 0 if m['success'] else 1


def held_oval_in_bag(bag, t, name):
    """
    Points (xs, ys) [m] of the oval the planner drew around `name` nearest to time t [s].

    Read from the run's bag (/planner/ovals: the planner's markers, bag time = simulated time),
    so the demo draws the oval the planner held, as replay and evaluate do; None without it.
    """
    from ..bagio import messages as m
    from ..bagio.reader import Bag, BagError
    try:
        with Bag(bag) as b:
            topic = b.find(m.OVALS_TOPIC)
            if topic is None:
                return None
            best = None
            for _topic, ns, data in b.messages([topic]):
                if best is None or abs(ns * 1e-9 - t) < abs(best[0] * 1e-9 - t):
                    best = (ns, data)
    except (BagError, OSError):
        return None
    if best is None:
        return None
    for marker in m.decode(best[1], m.MARKER_ARRAY).markers:
        if marker.ns == 'ovals' and marker.text == name and len(marker.points) > 2:
            return [p.x for p in marker.points], [p.y for p in marker.points]
    return None


def _plot(result, sf, method, path, bag=None):
    """Plot the run's trajectories, opinion and attention (plots.plot_trajectories)."""
    from .. import plots    # matplotlib: imported only when the picture is drawn
    tr = result['trajectory']
    t = np.asarray(tr['t'], dtype=float)
    robot = np.asarray(tr['robot'], dtype=float)
    humans = np.asarray(tr['humans'], dtype=float).reshape(len(t), -1, 2)
    zui = np.asarray(tr['planner_z_u_inside'], dtype=float).reshape(len(t), 3)
    md = result['metrics']['min_distance']     # null (None) when no human was ever seen
    title = f'{sf.scenario.name}: {method} over ROS 2' + (
        f' (min distance {md:.2f} m)' if md is not None and math.isfinite(md) else '')
    z = np.where(np.isfinite(zui[:, 0]), zui[:, 0], 0.0)
    u = np.where(np.isfinite(zui[:, 1]), zui[:, 1], 0.0)
    goal = sf.scenario.goal
    names = ([sf.agent_body] if sf.agent_body else []) + list(sf.human_bodies)
    inside = zui[:, 2] > 0.5
    oval, moment = None, None
    if bag is not None and humans.size:
        moment, i = plots.representative_moment(robot[:, :2], humans, inside)
        if moment is not None and i < len(names):
            oval = held_oval_in_bag(bag, float(t[moment]), names[i])
            moment = moment if oval is not None else None
    return plots.plot_trajectories(t, robot[:, :2], humans, inside, z, u, goal,
                                   str(path), title=title, human_names=names,
                                   human_goals=plots.human_goals(sf.scenario), oval=oval,
                                   moment=moment)


def main(argv=None):
    """Entry point: python -m friwalk_socnav.cli.demo."""
    args = build_parser().parse_args(argv)
    sys.exit(run(args))


if __name__ == '__main__':
    main()
