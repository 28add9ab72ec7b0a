"""
`evaluate peers`: our three methods beside navground's ORCA, HL, HRVO and SocialForce.

    evaluate peers --scenarios N --seed S [--humans H] [--protocol P] --out DIR
        [--crowd FILE --runs M]

The scenarios are those of `evaluate compare` (core.scenarios.protocol_scenarios) and,
with --crowd, the windows of `evaluate crowd FILE --runs M --seed S` (datasets.crowd_scenarios).
Every method drives the robot in the same closed loop (core.simulation.simulate): the humans
move exactly as in `compare` / `crowd`, the FriWalk's kinematic limits, the goal test and the
metrics are the same, and so is the walker (front-steered, core.kinematics.FRIWALK_LIMITS); a
navground behaviour only replaces the controller (navground_plugin.driver.NavgroundController:
Ahead kinematics at the FriWalk's v_max and omega_max, the robot and each human a disc of
0.3 m, safety margin PEER_SAFETY_MARGIN).

Writes DIR/results.json (the `compare` shape: a key per method, `orca`, `hl`, `hrvo`,
`social_force` beside `opinion`, `ovals`, `proposed`), DIR/table.md and DIR/comparison.png (the
first scenario, one panel per method); with --crowd the same three files in DIR/crowd/.
navground is an optional extra (`pip install friwalk_socnav[navground]`): without it this
subcommand exits with status 2 and says so.
"""
import os
import sys

from friwalk_socnav import datasets, installed_version
from friwalk_socnav.cli.arguments import non_negative_int, positive_int
from friwalk_socnav.cli.common import (
    add_protocol_arguments, file_sha256, load_params, METHOD_NAMES, METHODS, PAPER_TABLE,
    prepare_out, protocol_set, protocol_title, results_document, UsageError, walker_note,
    with_tracking_noise, write_json)
from friwalk_socnav.cli.progress import map_in_order
from friwalk_socnav.core.kinematics import FRIWALK_LIMITS
from friwalk_socnav.core.simulation import simulate, with_method

# result key -> navground behaviour type (the same table as navground_plugin.driver, kept here
# so that --help and the error message work without navground)
PEERS = ('orca', 'hl', 'hrvo', 'social_force')
PEER_NAMES = {'orca': 'ORCA (navground)', 'hl': 'HL, human-like (navground)',
              'hrvo': 'HRVO (navground)', 'social_force': 'SocialForce (navground)'}
ALL_METHODS = tuple(METHODS) + PEERS
# navground's Behavior.safety_margin [m] of the peers here (navground's own default)
PEER_SAFETY_MARGIN = 0.0


def add_arguments(parser):
    """Add the options of `evaluate peers` (evaluate adds the common --params, --dt, --jobs)."""
    parser.add_argument('--scenarios', type=positive_int, default=10, metavar='N',
                        help='number of random scenarios of the Table I protocol (10)')
    parser.add_argument('--seed', type=non_negative_int, default=0, metavar='S',
                        help='random seed, for the scenarios and the crowd windows (0)')
    add_protocol_arguments(parser)
    parser.add_argument('--crowd', metavar='FILE',
                        help='also the crowd windows of `evaluate crowd FILE` (ETH/UCY file)')
    parser.add_argument('--runs', type=positive_int, default=10, metavar='M',
                        help='number of crowd windows with --crowd (10)')
    parser.add_argument('--out', default=os.path.join('out', 'peers'), metavar='DIR')


def _require_navground():
    try:
        import navground.core  # noqa: F401
    except ImportError as exc:
        raise UsageError(f'navground is not installed ({exc}); install the optional extra: '
                         "pip install 'friwalk_socnav[navground]'") from None


def make_driver(method, params, safety_margin=PEER_SAFETY_MARGIN):
    """
    Return the controller object for `method` (a navground peer), or None for ours.

    None means: let simulate() build the core controller from params (with_method).
    safety_margin [m]: navground's Behavior.safety_margin of a peer.
    """
    if method in PEERS:
        # navground is an optional extra: imported only when a peer runs
        from friwalk_socnav.navground_plugin.driver import NavgroundController
        return NavgroundController(method, params, safety_margin=safety_margin)
    if method not in METHODS:
        raise UsageError(f"unknown method '{method}'; known: {', '.join(ALL_METHODS)}")
    return None


def simulate_method(scenario, params, method, dt, **driver_options):
    """
    One run (core.simulation.Run) of `scenario` with `method` in the shared closed loop.

    driver_options: keyword arguments of make_driver for a peer (safety_margin).
    """
    driver = make_driver(method, params, **driver_options)
    if driver is None:
        return simulate(scenario, with_method(params, method), dt, limits=FRIWALK_LIMITS)
    return simulate(scenario, params, dt, limits=FRIWALK_LIMITS, controller=driver)


def _metrics_task(task):
    """Worker: metrics of one (scenario, params, method, dt). Top level, so spawn can pickle it."""
    scenario, params, method, dt = task
    return simulate_method(scenario, params, method, dt).metrics


def run_all(scenarios, params, methods=ALL_METHODS, dt=0.02, jobs=1, label='evaluate peers'):
    """
    Run every method on every scenario: {method: [metrics per scenario]}, scenario order.

    Every method gets the very same list of scenarios (the same Scenario objects).
    """
    tasks = [(sc, params, m, dt) for sc in scenarios for m in methods]
    results, progress = map_in_order(_metrics_task, tasks, jobs, label)
    progress.finish(f' ({len(scenarios)} scenarios, {len(methods)} methods each)')
    out = {m: [] for m in methods}
    for k, metrics in enumerate(results):
        out[methods[k % len(methods)]].append(metrics)
    return out


def _fmt(value, digits=3):
    return '-' if value is None else f'{value:.{digits}f}'


def peers_table(doc, title):
    """Markdown table of every method's summary, ours first, then the navground peers."""
    lines = [f'### {title}', '', walker_note(doc), '',
             '| method | runs | successes | collisions | path increase % | '
             'mean min distance m | min distance m | mean time to goal s | '
             'personal-zone time % |',
             '|---|---|---|---|---|---|---|---|---|']
    for m, s in doc['methods'].items():
        share = s.get('personal_time_share_mean')
        lines.append(
            f"| {PEER_NAMES.get(m, METHOD_NAMES.get(m, m))} | {s['runs']} | {s['successes']} | "
            f"{s['collisions']} | {_fmt(s['path_increase_pct_mean'], 2)} | "
            f"{_fmt(s['min_distance_mean'])} | {_fmt(s['min_distance_min'])} | "
            f"{_fmt(s['time_to_goal_mean'], 1)} | "
            f'{_fmt(None if share is None else 100.0 * share, 1)} |')
    return '\n'.join(lines) + '\n'


def comparison_plot(scenario, params, dt, path, methods=ALL_METHODS):
    """One panel per method on `scenario` (plots.plot_comparison)."""
    from friwalk_socnav import plots    # matplotlib: imported only by the commands that draw
    runs = {m: simulate_method(scenario, params, m, dt) for m in methods}
    plots.plot_comparison(runs, path, title=f'{scenario.name}: {scenario.description}')
    return path


def _evaluate_set(scenarios, params, args, out, extra, title, label):
    per_method = run_all(scenarios, params, ALL_METHODS, args.dt, args.jobs, label=label)
    doc = results_document(scenarios, per_method, params, dict(
        extra, command='peers', seed=args.seed, dt=args.dt, methods_order=list(ALL_METHODS),
        peer_safety_margin=PEER_SAFETY_MARGIN,
        peers={m: PEER_NAMES[m] for m in PEERS}, navground_version=installed_version('navground')))
    write_json(os.path.join(out, 'results.json'), doc)
    table = peers_table(doc, title)
    with open(os.path.join(out, 'table.md'), 'w', encoding='utf-8') as fh:
        fh.write(table)
    comparison_plot(scenarios[0], params, args.dt, os.path.join(out, 'comparison.png'))
    return table


def run(args):
    """`evaluate peers`: returns the exit status; UsageError for bad input (exit 2)."""
    _require_navground()
    params = load_params(args.params)
    if args.crowd is not None and not os.path.isfile(args.crowd):
        raise UsageError(f'pedestrian file {args.crowd} does not exist')
    out = prepare_out(args.out)
    scenarios, protocol = protocol_set(args.protocol, args.scenarios, args.seed, args.humans)
    scenarios = with_tracking_noise(scenarios, args.tracking_noise, args.seed)
    table = _evaluate_set(
        scenarios, params, args, out,
        {'n': args.scenarios, 'protocol': args.protocol, 'protocol_parameters': protocol,
         'humans': args.humans, 'paper': PAPER_TABLE},
        f'Peers, {protocol_title(args.protocol, args.humans, args.scenarios, args.seed)}',
        'evaluate peers (compare set)')
    tables = [table]
    if args.crowd is not None:
        peds = datasets.load_pedestrians(args.crowd)
        source = os.path.basename(args.crowd)
        windows = datasets.crowd_scenarios(peds, args.runs, args.seed, source=source)
        windows = with_tracking_noise(windows, args.tracking_noise, args.seed)
        tables.append(_evaluate_set(
            windows, params, args, prepare_out(os.path.join(out, 'crowd')),
            {'n': args.runs, 'protocol': 'crowd', 'protocol_parameters': datasets.CROWD_PROTOCOL,
             'humans': 'recorded', 'file': {'name': source, 'sha256': file_sha256(args.crowd),
                      'pedestrians': len(peds)}},
            f'Peers, crowd crossing: {source}, {args.runs} windows, seed {args.seed}',
            'evaluate peers (crowd windows)'))
        with open(os.path.join(out, 'table.md'), 'w', encoding='utf-8') as fh:
            fh.write('\n'.join(tables))
    sys.stdout.write('\n'.join(tables))
    return 0


def run_peers(args):
    """Alias of run(args) (the name used in the design notes)."""
    return run(args)
