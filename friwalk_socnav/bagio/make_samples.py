"""
Make the sample bags of bags/ from the core simulation (and real ETH/UCY pedestrians).

    python -m friwalk_socnav.bagio.make_samples --out bags/ \
        [--pedestrians ../shared/data/pedestrians/crowds_zara01.txt]

Each bag holds what the live system would have recorded: the mocap poses of the robot and of
each human (vrpn_mocap topics, PoseStamped, best-effort QoS), the goal (goal_pose, latched),
the planner's commands (cmd_vel TwistStamped, steering_angle) and internals (opinion,
attention, rotation sense, attended). The mocap is written at the control rate of the
simulation (50 Hz, not the 120 Hz of the lab's Motive, to keep each bag well under 1 MB);
MCAP chunks are zstd-compressed. Stamps start at a fixed epoch, so the files are reproducible.
"""
import argparse
import math
from pathlib import Path
import shutil
import sys
import warnings

import numpy as np

from . import messages as m
from .recorder import BagRecorder
from .. import datasets
from ..core.controller import make_controller
from ..core.oval import OvalShape
from ..core.params import Params
from ..core.scenarios import paper_scenarios
from ..core.simulation import simulate, with_method
from ..core.types import BodyState
from ..core.velocity import Perception
from ..pose_filter import quaternion_of_yaw, z_up_to_y_up

EPOCH_NS = 1_767_225_600 * 1_000_000_000   # 2026-01-01T00:00:00Z: bag time of t = 0
PAPER_SAMPLES = ('head_on', 'head_on_drift_right', 'crossing', 'several_humans')


def write_run_bag(run, path, mocap_every=1, epoch_ns=EPOCH_NS, compress=True,
                  human_names=None, params=None):
    """
    Write a core simulation.Run as the live system would have recorded it.

    mocap_every: write the mocap poses every n-th control step (1: at the control rate);
    human_names: mocap body name per human (default human_1..N). Command and internals at
    every step, logged 1 us after the poses of the same step (the planner answers a pose).
    params: the Params the run was simulated with; when given, the oval levels
    (/planner/rho) and k_rep, which a Run does not keep, come from a controller stepped
    alongside on the same states (the Run's own z, u, gamma, attended and commands are
    written as they are).
    """
    names = human_names or [f'human_{i + 1}' for i in range(run.humans.shape[1])]
    shadow = None
    if params is not None and run.scenario.second_agent is None:
        shadow = make_controller(with_method(params, run.method))
        perception = Perception()      # the velocities simulate() handed its controller
    goal = run.scenario.goal
    shape = OvalShape.from_params((params if params is not None else Params()).oval)
    every = m.marker_every(run.t)
    with BagRecorder(path, custom_data={'scenario': run.scenario.name,
                                        'method': run.method,
                                        'source': 'friwalk_socnav core simulation'},
                     compress=compress) as rec:
        t0 = epoch_ns
        rec.write(m.GOAL_TOPIC, m.POSE_STAMPED,
                  m.pose_stamped(t0, m.MOCAP_FRAME, (goal[0], goal[1], 0.0),
                                 (0.0, 0.0, 0.0, 1.0)), t0, m.LATCHED_QOS)
        for k in range(len(run.t)):
            ns = t0 + int(round(run.t[k] * 1e9)) + 1000
            if k % mocap_every == 0:
                x, y, yaw, _v = run.robot[k]
                rec.write(m.ROBOT_TOPIC, m.POSE_STAMPED,
                          m.pose_stamped(ns, m.MOCAP_FRAME, (x, y, 0.0), quaternion_of_yaw(yaw)),
                          ns, m.SENSOR_QOS)
                for i, name in enumerate(names):
                    hx, hy, hyaw = run.humans[k, i]
                    if np.isfinite(hx):
                        rec.write(m.mocap_topic(name), m.POSE_STAMPED,
                                  m.pose_stamped(ns, m.MOCAP_FRAME, (hx, hy, 0.0),
                                                 quaternion_of_yaw(hyaw)), ns, m.SENSOR_QOS)
            c = ns + 1000
            v, w, steer = run.command[k]
            rec.write(m.CMD_TOPIC, m.TWIST_STAMPED, m.twist_stamped(c, 'base_link', v, w), c)
            rec.write(m.STEERING_TOPIC, m.FLOAT64, m.scalar(steer), c)
            it = m.INTERNAL_TOPICS
            rec.write(it['z'][0], m.FLOAT64, m.scalar(run.z[k]), c)
            rec.write(it['u'][0], m.FLOAT64, m.scalar(run.u[k]), c)
            rec.write(it['gamma'][0], m.INT8, m.scalar(int(run.gamma[k]), m.INT8), c)
            a = int(run.attended[k])
            rec.write(it['attended'][0], m.STRING,
                      m.scalar(names[a] if 0 <= a < len(names) else '', m.STRING), c)
            if run.reasons is not None:
                rec.write(it['reason'][0], m.STRING, m.scalar(run.reasons[k], m.STRING), c)
            if run.ovals is not None and k % every == 0:
                rec.write(m.OVALS_TOPIC, m.MARKER_ARRAY, m.oval_scene(
                    c, m.MOCAP_FRAME, run.humans[k], run.ovals[k], a, names, shape), c)
            if shadow is not None:
                present = [i for i in range(len(names)) if np.isfinite(run.humans[k, i, 0])]
                x, y, yaw, _v = run.robot[k]
                t = float(run.t[k])
                _cmd, internals = shadow.step(
                    perception.see('robot', BodyState(x, y, yaw), t),
                    [perception.see(i, BodyState(*run.humans[k, i]), t) for i in present],
                    goal, float(run.t[1] - run.t[0]) if len(run.t) > 1 else 0.02, ids=present)
                rec.write(it['rho'][0], m.FLOAT64_ARRAY,
                          m.float_array(list(internals.rho),
                                        ','.join(names[i] for i in present)), c)
                rec.write(it['k_rep'][0], m.FLOAT64, m.scalar(internals.k_rep), c)
    return Path(path)


def write_untidy_bag(run, path, epoch_ns=EPOCH_NS):
    """
    Write a messy mocap-only bag of a run: what Motive and a careless recorder make.

    Y-up stream (Motive's default: ground (x, y) is (x, -z) here, height on y), topic names
    without the leading slash, frame 'optitrack', every 7th pose sent twice with the same
    stamp, one NaN pose, one pose stamped out of order, one non-unit quaternion; no goal and
    no commands (replay it with --up-axis y --goal X,Y).
    """
    bodies = [('vrpn_mocap/friwalk/pose', None)] + [
        (f'vrpn_mocap/human_{i + 1}/pose', i) for i in range(run.humans.shape[1])]
    with BagRecorder(path, custom_data={'scenario': run.scenario.name,
                                        'source': 'friwalk_socnav untidy sample'},
                     compress=True) as rec:
        for k in range(len(run.t)):
            ns = epoch_ns + int(round(run.t[k] * 1e9))
            for topic, i in bodies:
                if i is None:
                    x, y, yaw = run.robot[k, :3]
                    height = 0.9
                else:
                    x, y, yaw = run.humans[k, i]
                    height = 1.7
                if not np.isfinite(x):
                    continue
                pos, q = z_up_to_y_up((x, y, height), quaternion_of_yaw(yaw))
                stamp = ns
                if i is None and k == 40:
                    pos = (math.nan, pos[1], pos[2])
                if i is None and k == 60:
                    stamp = ns - 50_000_000       # out of order: 50 ms in the past
                if i is None and k == 80:
                    q = tuple(2.0 * v for v in q)  # not a unit quaternion
                data = m.pose_stamped(stamp, 'optitrack', pos, q)
                rec.write(topic, m.POSE_STAMPED, data, ns, m.SENSOR_QOS)
                if k % 7 == 3:
                    rec.write(topic, m.POSE_STAMPED, data, ns + 100_000, m.SENSOR_QOS)
    return Path(path)


def crowd_run(pedestrian_file, params=None, t0=92.0, phi=math.pi, duration=20.0):
    """Simulate the robot crossing a real crowd (ETH/UCY file): (Run, body names, t0)."""
    peds = datasets.load_pedestrians(pedestrian_file)
    protocol = dict(datasets.CROWD_PROTOCOL, duration=duration, path_length=6.0)
    first, last = datasets.time_span(peds)
    starts = [t0] if t0 is not None else list(np.arange(first, last - duration, 2.0))
    for start in starts:
        sc = datasets.window_at(peds, float(start), phi, 0, Path(pedestrian_file).name,
                                protocol)
        if sc is not None and 3 <= len(sc.humans) <= 8:
            sc.name = f'crowd_{Path(pedestrian_file).stem}'
            with warnings.catch_warnings():   # steps with nobody in view: NaN distances
                warnings.simplefilter('ignore', RuntimeWarning)
                run = simulate(sc, params if params is not None else Params())
            return run, [h['name'] for h in sc.humans], float(start)
    raise ValueError(f'{pedestrian_file}: no window of {duration:g} s with 3-8 pedestrians')


def main(argv=None):
    """Write the sample bags into --out (existing sample bags there are replaced)."""
    p = argparse.ArgumentParser(prog='make_samples', description=__doc__.splitlines()[0])
    p.add_argument('--out', default='bags')
    p.add_argument('--pedestrians', help='ETH/UCY file for the real-pedestrian sample')
    p.add_argument('--crowd-t0', type=float, default=92.0,
                   help='start of the crowd window in the recording [s] (default 92: five '
                   'pedestrians of crowds_zara01 walking toward the robot)')
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = Params()
    scenarios = paper_scenarios()
    done = []

    def fresh(name):
        target = out / name
        if target.exists():
            shutil.rmtree(target)
        return target
    for name in PAPER_SAMPLES:
        run = simulate(scenarios[name], params)
        done.append(write_run_bag(run, fresh(f'sim_{name}'), params=params))
    run = simulate(scenarios['head_on_drift_right'], params)
    done.append(write_untidy_bag(run, fresh('untidy_yup_head_on')))
    if args.pedestrians:
        run, names, start = crowd_run(args.pedestrians, params, args.crowd_t0)
        done.append(write_run_bag(run, fresh(f'real_{Path(args.pedestrians).stem}'),
                                  human_names=names, params=params))
        print(f'crowd window from t0 = {start:.1f} s, {len(names)} pedestrians')
    for path in done:
        size = sum(f.stat().st_size for f in path.iterdir())
        print(f'{path}: {size / 1024:.0f} KiB')
    return 0


if __name__ == '__main__':
    sys.exit(main())
