"""
`evaluate`: the paper's experiments from the command line.

    evaluate compare --scenarios N --seed S --out DIR     Table I protocol, all three methods
    evaluate scenario NAME --method M --out DIR           one of the paper's scenarios (Fig. 3)
    evaluate scenario --list                              the scenario names
    evaluate crowd FILE --runs N --seed S --out DIR       crossing a real ETH/UCY crowd
    evaluate peers ...                                    navground peers (cli/peers.py)
    evaluate frontier ...                                 comfort-knob sweeps (cli/frontier.py)

compare, peers and frontier take --humans unaware|reactive|erratic|mix and --protocol
single|several (core.scenarios). Common options: --params FILE (planner YAML,
`planner: ros__parameters:`), --dt [s], --jobs (worker processes, default: the number of
CPUs), --tracking-noise SWAY[,SIGMA[,FREQ]] (every method sees the humans through mocap
noise, core.tracking_noise). Every method drives the same front-steered FriWalk
(core.kinematics.FRIWALK_LIMITS).
Outputs are deterministic: the same arguments give byte-identical JSON (sorted keys, floats
rounded to ROUND_DIGITS decimals, no timestamps). Errors print one line naming the problem
and exit with status 2.
"""
import argparse
import os
import shutil
import sys

from friwalk_socnav import datasets, installed_version
from friwalk_socnav.bagio.make_samples import write_run_bag
from friwalk_socnav.cli import frontier, peers
from friwalk_socnav.cli.arguments import float_in, non_negative_int, positive_int
from friwalk_socnav.cli.common import (
    add_protocol_arguments, clean, file_sha256, load_params, METHOD_NAMES, METHODS,
    noise_document, PAPER_TABLE, prepare_out, protocol_set, protocol_title, results_document,
    tracking_noise_argument, UsageError, walker_note, with_tracking_noise, write_json)
from friwalk_socnav.cli.progress import map_in_order
from friwalk_socnav.core.kinematics import FRIWALK_LIMITS
from friwalk_socnav.core.metrics import reason_shares
from friwalk_socnav.core.scenarios import paper_scenarios
from friwalk_socnav.core.simulation import simulate, with_method
from friwalk_socnav.datasets import DatasetError

# Table I runs take a few tens of ms: below this many per worker, fewer workers are faster.
COMPARE_TASKS_PER_JOB = 40


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line (no usage dump) and exit with status 2."""

    def error(self, message):
        self.exit(2, f'{self.prog}: error: {message}\n')


# Batch simulation, optionally on worker processes -------------------------------------------

def _simulate_metrics(task):
    """Worker: metrics of one (scenario, params, dt) run. Top level, so spawn can pickle it."""
    scenario, params, dt = task
    return simulate(scenario, params, dt, limits=FRIWALK_LIMITS).metrics


def run_batch(scenarios, params, methods=METHODS, dt=0.02, jobs=1, label='evaluate',
              min_tasks_per_job=0):
    """
    Simulate every method on every scenario: {method: [metrics per scenario]}.

    Scenario order is kept whatever `jobs` is.

    jobs > 1 uses a 'spawn' multiprocessing pool (safe on every platform); results come back
    in task order (imap), so the output does not depend on scheduling. Fewer processes are
    used when there are fewer than min_tasks_per_job runs (scenario x method) per process:
    starting a worker costs about a second, more than a few short runs.
    """
    tasks = [(sc, with_method(params, m), dt) for sc in scenarios for m in methods]
    jobs = max(1, min(int(jobs), len(tasks)))
    if min_tasks_per_job > 0:
        jobs = max(1, min(jobs, len(tasks) // min_tasks_per_job))
    results, progress = map_in_order(_simulate_metrics, tasks, jobs, label)
    rate = len(scenarios) / progress.elapsed() if progress.elapsed() > 0 else float('inf')
    progress.finish(f' ({rate:.1f} scenarios/s, {len(methods)} methods each)')
    out = {m: [] for m in methods}
    for k, metrics in enumerate(results):
        out[methods[k % len(methods)]].append(metrics)
    return out


def _fmt(value, digits=4):
    return '-' if value is None else f'{value:.{digits}f}'


def table_markdown(doc, title, paper=None):
    """Markdown table of the methods' summaries (with the paper's numbers if given)."""
    lines = [f'# {title}', '', walker_note(doc), '']
    head = '| method | runs | successes | collisions | path increase % | mean min distance m |'
    rule = '|---|---|---|---|---|---|'
    if paper:
        head += ' paper: path increase % | paper: mean min distance m |'
        rule += '---|---|'
    lines += [head, rule]
    for m, s in doc['methods'].items():
        row = (f"| {METHOD_NAMES.get(m, m)} | {s['runs']} | {s['successes']} | "
               f"{s['collisions']} | {_fmt(s['path_increase_pct_mean'])} | "
               f"{_fmt(s['min_distance_mean'])} |")
        if paper:
            p = paper.get(m, {})
            row += (f" {_fmt(p.get('path_increase_pct_mean'))} | "
                    f"{_fmt(p.get('min_distance_mean'))} |")
        lines.append(row)
    return '\n'.join(lines) + '\n'


def _comparison_plot(scenario, params, dt, path):
    from friwalk_socnav import plots    # matplotlib: imported only by the commands that draw
    runs = {m: simulate(scenario, with_method(params, m), dt, limits=FRIWALK_LIMITS)
            for m in METHODS}
    plots.plot_comparison(runs, path, title=f'{scenario.name}: {scenario.description}')


# Subcommands --------------------------------------------------------------------------------

def cmd_compare(args):
    """Table I protocol (or --protocol several): every method on the same random scenarios."""
    params = load_params(args.params)
    out = prepare_out(args.out)
    scenarios, protocol = protocol_set(args.protocol, args.scenarios, args.seed, args.humans)
    scenarios = with_tracking_noise(scenarios, args.tracking_noise, args.seed)
    per_method = run_batch(scenarios, params, METHODS, args.dt, args.jobs,
                           label='evaluate compare', min_tasks_per_job=COMPARE_TASKS_PER_JOB)
    doc = results_document(scenarios, per_method, params, {
        'command': 'compare', 'seed': args.seed, 'n': args.scenarios, 'dt': args.dt,
        'protocol': args.protocol, 'protocol_parameters': protocol, 'humans': args.humans,
        'paper': PAPER_TABLE})
    write_json(os.path.join(out, 'results.json'), doc)
    title = (f'{protocol_title(args.protocol, args.humans, args.scenarios, args.seed)} '
             f'(paper: 10 scenarios)')
    with open(os.path.join(out, 'table.md'), 'w', encoding='utf-8') as fh:
        fh.write(table_markdown(doc, title, PAPER_TABLE))
    _comparison_plot(scenarios[0], params, args.dt, os.path.join(out, 'comparison.png'))
    sys.stdout.write(table_markdown(doc, title, PAPER_TABLE))
    return 0


def _scenario_listing(scenarios):
    return ''.join(f'{name}: {sc.description}\n' for name, sc in scenarios.items())


def cmd_scenario(args):
    """One paper scenario with one method: metrics.json and a Fig. 3 style plot."""
    from friwalk_socnav import plots    # matplotlib: imported only by the commands that draw
    scenarios = paper_scenarios()
    if args.list:
        sys.stdout.write(_scenario_listing(scenarios))
        return 0
    if args.name is None or args.name not in scenarios:
        what = 'a scenario NAME is required' if args.name is None else \
            f"unknown scenario '{args.name}'"
        raise UsageError(f"{what}; available: {', '.join(scenarios)}")
    params = with_method(load_params(args.params), args.method)
    out = prepare_out(args.out)
    scenario = with_tracking_noise([scenarios[args.name]], args.tracking_noise)[0]
    run = simulate(scenario, params, args.dt, limits=FRIWALK_LIMITS)
    doc = clean({
        'command': 'scenario', 'scenario': scenario.name, 'description': scenario.description,
        'tracking_noise': noise_document(scenario.tracking_noise),
        'method': args.method, 'dt': args.dt, 'package_version': installed_version(),
        'parameters': params.flat(), 'metrics': run.metrics, 'steps': int(len(run.t)),
        'simulated_time': float(run.t[-1]) if len(run.t) else 0.0,
        'inside_time_share': float(run.inside.mean()) if len(run.inside) else 0.0,
        'reason_share': reason_shares(run.reason),
    })
    write_json(os.path.join(out, 'metrics.json'), doc)
    plots.plot_run(run, os.path.join(out, 'scenario.png'), params)
    _write_run_bag(run, os.path.join(out, 'scenario_bag'))
    m = run.metrics
    sys.stdout.write(f"{scenario.name} ({args.method}): success {m['success']}, "
                     f"path increase {_fmt(m['path_increase_pct'], 2)} %, min distance "
                     f"{_fmt(m['min_distance'], 3)} m -> {out}\n")
    return 0


def _write_run_bag(run, path):
    """Write the run as a rosbag2 bag next to its plot (bagio.make_samples)."""
    if os.path.isdir(path):
        shutil.rmtree(path)     # the bag of a previous run in the same folder
    write_run_bag(run, path)


def cmd_crowd(args):
    """Cross a replayed real crowd: every method on the same windows."""
    params = load_params(args.params)
    if os.path.isdir(args.file):
        raise UsageError(f'pedestrian file {args.file} is a directory')
    if not os.path.isfile(args.file):
        raise UsageError(f'pedestrian file {args.file} does not exist')
    peds = datasets.load_pedestrians(args.file)
    source = os.path.basename(args.file)
    excluded = {'few_pedestrians': 0, 'blocked_start': 0}
    scenarios = datasets.crowd_scenarios(peds, args.runs, args.seed, source=source,
                                         stats=excluded)
    scenarios = with_tracking_noise(scenarios, args.tracking_noise, args.seed)
    out = prepare_out(args.out)
    per_method = run_batch(scenarios, params, METHODS, args.dt, args.jobs,
                           label='evaluate crowd')
    doc = results_document(scenarios, per_method, params, {
        'command': 'crowd', 'seed': args.seed, 'n': args.runs, 'dt': args.dt,
        'protocol': 'crowd', 'protocol_parameters': datasets.CROWD_PROTOCOL,
        'humans': 'recorded', 'excluded_windows': excluded,
        'file': {'name': source, 'sha256': file_sha256(args.file), 'pedestrians': len(peds)}})
    write_json(os.path.join(out, 'results.json'), doc)
    title = (f'Crowd crossing: {source}, {args.runs} windows, seed {args.seed} (excluded and '
             f"redrawn: {excluded['few_pedestrians']} with < "
             f"{datasets.CROWD_PROTOCOL['min_present_at_middle']} pedestrians at the middle, "
             f"{excluded['blocked_start']} with a pedestrian at the start)")
    with open(os.path.join(out, 'table.md'), 'w', encoding='utf-8') as fh:
        fh.write(table_markdown(doc, title))
    _comparison_plot(scenarios[0], params, args.dt, os.path.join(out, 'comparison.png'))
    sys.stdout.write(table_markdown(doc, title))
    return 0


# Argument parsing ---------------------------------------------------------------------------

def build_parser():
    """Build the argparse parser of `evaluate` (compare, scenario, crowd, peers, frontier)."""
    common = _Parser(add_help=False)
    common.add_argument('--params', metavar='FILE',
                        help='planner parameter YAML (planner: ros__parameters:)')
    common.add_argument('--dt', type=float_in(0.0, 0.5, 's', 'step'), default=0.02,
                        help='simulation step [s] (0.02)')
    common.add_argument('--jobs', type=positive_int, default=os.cpu_count() or 1,
                        help='at most this many worker processes (default: number of CPUs; '
                        'compare uses fewer for small sets)')
    common.add_argument('--tracking-noise', type=tracking_noise_argument, default=None,
                        metavar='SWAY[,SIGMA[,FREQ]]',
                        help='every method sees the humans with mocap tracking noise: a gait '
                        'sway of SWAY m across the walking direction at FREQ Hz (0.9) and white '
                        'noise of SIGMA m per axis (0), e.g. 0.02,0.002 (default: exact poses)')
    parser = _Parser(prog='evaluate', description=__doc__.strip().split('\n\n')[0])
    sub = parser.add_subparsers(dest='command',
                                metavar='{compare,scenario,crowd,peers,frontier}',
                                parser_class=_Parser)
    sub.required = True

    p = sub.add_parser('compare', parents=[common], help="the paper's Table I protocol")
    p.add_argument('--scenarios', type=positive_int, default=10, metavar='N',
                   help='number of random scenarios (10)')
    p.add_argument('--seed', type=non_negative_int, default=0, metavar='S', help='random seed (0)')
    add_protocol_arguments(p)
    p.add_argument('--out', default=os.path.join('out', 'compare'), metavar='DIR')
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser('scenario', parents=[common], help="one of the paper's scenarios")
    p.add_argument('name', nargs='?', metavar='NAME')
    p.add_argument('--method', choices=METHODS, default='proposed',
                   help='controller (proposed); overrides the params file')
    p.add_argument('--list', action='store_true', help='print the scenario names')
    p.add_argument('--out', default=os.path.join('out', 'scenario'), metavar='DIR')
    p.set_defaults(func=cmd_scenario)

    p = sub.add_parser('crowd', parents=[common], help='cross a recorded ETH/UCY crowd')
    p.add_argument('file', metavar='FILE', help='pedestrian file (frame_id ped_id x y)')
    p.add_argument('--runs', type=positive_int, default=10, metavar='N',
                   help='number of windows (10)')
    p.add_argument('--seed', type=non_negative_int, default=0, metavar='S', help='random seed (0)')
    p.add_argument('--out', default=os.path.join('out', 'crowd'), metavar='DIR')
    p.set_defaults(func=cmd_crowd)

    p = sub.add_parser('peers', parents=[common], help='comparison with navground peers')
    peers.add_arguments(p)
    p.set_defaults(func=peers.run)

    p = sub.add_parser('frontier', parents=[common],
                       help='every method swept over its comfort knob (path vs clearance)')
    frontier.add_arguments(p)
    p.set_defaults(func=frontier.run)
    return parser


def _one_line(text):
    """Collapse a (possibly multi-line, e.g. YAML parser) message onto one line."""
    return ' '.join(str(text).split())


def main(argv=None):
    """Entry point; returns the exit status (0 ok, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (UsageError, DatasetError) as exc:
        message = exc
    except OSError as exc:
        name = f'{exc.filename}: ' if exc.filename else ''
        message = f'{name}{exc.strerror or exc}'
    except ValueError as exc:   # e.g. a human model the core rejects
        message = exc
    except KeyboardInterrupt:
        sys.stderr.write(f'evaluate {args.command}: interrupted\n')
        return 130
    sys.stderr.write(f'evaluate {args.command}: error: {_one_line(message)}\n')
    return 2


if __name__ == '__main__':
    sys.exit(main())
