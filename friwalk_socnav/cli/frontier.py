"""
`evaluate frontier`: every method swept over its own comfort knob, on the same scenarios.

    evaluate frontier [--scenarios N] [--seed S] [--humans H] [--protocol P]
        [--crowd FILE --runs M] [--methods proposed,orca,hl,hrvo] [--jobs J]
        [--params FILE] [--dt DT] [--tracking-noise SWAY[,SIGMA[,FREQ]]] --out DIR

A planner that keeps more distance from people pays with a longer path; one setting says
little, the curve of (mean minimum distance, path increase) through a method's knob values
says which method is better at any clearance. `KNOBS` lists each method's knob: the proposed
method over the oval size b1 (x_t scaled with it, so the shape is kept), navground's ORCA, HL
and HRVO over their `safety_margin`. Every (scenario, method, knob value) run uses the same
closed loop as `evaluate peers` (core.simulation.simulate with the front-steered
FRIWALK_LIMITS), on the scenarios of `evaluate compare` (--protocol, --humans) or, with
--crowd FILE --runs M, on the windows of `evaluate crowd FILE --runs M --seed S`.

Writes DIR/frontier.json ({"methods": {method: [entry per knob value]}, "knobs": {method:
knob name}, "seed", "n", "humans", "protocol", ...}; an entry holds `knob` (the value),
`default` (the setting the package runs with) and the summary over its runs), DIR/frontier.md
(a table per method) and DIR/frontier.png. Same arguments, same bytes, whatever --jobs.
"""
from dataclasses import asdict, dataclass
import os
import sys
from typing import Callable

from friwalk_socnav import datasets, installed_version
from friwalk_socnav.cli.arguments import non_negative_int, positive_int
from friwalk_socnav.cli.common import (
    add_protocol_arguments, clean, file_sha256, load_params, METHOD_NAMES, noise_document,
    prepare_out, protocol_set, protocol_title, UsageError, walker_note, with_tracking_noise,
    write_json)
from friwalk_socnav.cli.peers import (
    _require_navground, PEER_NAMES, PEER_SAFETY_MARGIN, PEERS, simulate_method)
from friwalk_socnav.cli.progress import map_in_order
from friwalk_socnav.core.kinematics import FRIWALK_LIMITS
from friwalk_socnav.core.metrics import summarize


@dataclass(frozen=True)
class Knob:
    """
    A method's comfort knob.

    name, unit: what is swept; values: the values swept; description: one line for the tables;
    apply(params, value) -> (params, driver options for cli.peers.make_driver); shipped(params)
    -> the value the method runs with when nobody turns the knob (always swept too).
    """

    name: str
    unit: str
    values: tuple
    description: str
    apply: Callable
    shipped: Callable


def parameter_knob(name, unit, values, scaled=()):
    """
    Knob over the core parameter `name`; each parameter in `scaled` keeps its ratio to it.

    E.g. parameter_knob('b1', 'm', values, scaled=('x_t',)): x_t = x_t_base * value / b1_base.
    """
    def apply(params, value):
        flat = params.flat()
        changes = {name: float(value)}
        for other in scaled:
            changes[other] = flat[other] * float(value) / flat[name]
        return params.with_values(changes), {}

    kept = f" ({', '.join(scaled)} scaled with it)" if scaled else ''
    return Knob(name, unit, tuple(float(v) for v in values), f'core parameter {name}{kept}',
                apply, lambda params: float(params.flat()[name]))


def margin_knob(values=(0.0, 0.2, 0.4, 0.6, 0.8)):
    """Knob over navground's Behavior.safety_margin [m] of a peer (cli.peers.make_driver)."""
    return Knob('safety_margin', 'm', tuple(float(v) for v in values),
                "navground's Behavior.safety_margin (clearance beyond the 0.6 m of the radii)",
                lambda params, value: (params, {'safety_margin': float(value)}),
                lambda params: float(PEER_SAFETY_MARGIN))


# method -> its knob; the order is the order of the tables and the plot.
KNOBS = {
    'proposed': parameter_knob('b1', 'm', (2.5, 3.0, 3.5, 4.0, 4.5), scaled=('x_t',)),
    'orca': margin_knob(),
    'hl': margin_knob(),
    'hrvo': margin_knob(),
}


def knob_values(method, params):
    """Sorted values swept for `method`: its knob's values and the value it ships with."""
    knob = KNOBS[method]
    return sorted(set(knob.values) | {knob.shipped(params)})


def _run_task(task):
    """Worker: metrics of one (scenario, params, method, knob value, dt). Top level (spawn)."""
    scenario, params, method, value, dt = task
    params, options = KNOBS[method].apply(params, value)
    return simulate_method(scenario, params, method, dt, **options).metrics


def sweep(scenarios, params, methods, dt=0.02, jobs=1, label='evaluate frontier'):
    """
    Run every method at every knob value on every scenario.

    Returns {method: [(value, [metrics per scenario]), ...]} in knob order; scenario order is
    kept whatever `jobs` is (map_in_order).
    """
    plan = [(m, v) for m in methods for v in knob_values(m, params)]
    tasks = [(sc, params, m, v, dt) for m, v in plan for sc in scenarios]
    results, progress = map_in_order(_run_task, tasks, jobs, label)
    progress.finish(f' ({len(scenarios)} scenarios x {len(plan)} method settings)')
    out = {m: [] for m in methods}
    n = len(scenarios)
    for k, (m, v) in enumerate(plan):
        out[m].append((v, results[k * n:(k + 1) * n]))
    return out


def frontier_entry(value, default, runs):
    """One point of a method's frontier: the summary (core metrics.summarize) of its runs."""
    s = summarize(runs)
    return {
        'knob': value, 'default': bool(default), 'runs': s['runs'],
        'successes': s['successes'], 'collisions': s['collisions'],
        'min_distance_mean': s['min_distance_mean'], 'min_distance_min': s['min_distance_min'],
        'path_increase_pct_mean': s['path_increase_pct_mean'],
        'time_to_goal_mean': s['time_to_goal_mean'],
        'personal_time_share': s['personal_time_share_mean'],
        'intimate_time_share': s['intimate_time_share_mean'],
        'backing_time_mean': s['backing_time_mean'],
        'backing_longest_max': s['backing_longest_max'],
        'mean_abs_curvature_mean': s['mean_abs_curvature_mean'],
    }


def frontier_document(per_method, params, extra):
    """Build the frontier.json content (clean: rounded, sorted when written)."""
    methods = list(per_method)
    doc = {
        'command': 'frontier', 'package_version': installed_version(),
        'parameters': params.flat(), 'walker': asdict(FRIWALK_LIMITS),
        'methods_order': methods,
        'knobs': {m: KNOBS[m].name for m in methods},
        'knob_units': {m: KNOBS[m].unit for m in methods},
        'knob_descriptions': {m: KNOBS[m].description for m in methods},
        'methods': {m: [frontier_entry(v, v == KNOBS[m].shipped(params), runs)
                        for v, runs in per_method[m]] for m in methods},
    }
    if any(m in PEERS for m in methods):
        doc['navground_version'] = installed_version('navground')
    doc.update(extra)
    return clean(doc)


def _fmt(value, digits):
    return '-' if value is None else f'{value:.{digits}f}'


def _pct(value):
    return '-' if value is None else f'{100.0 * value:.1f}'


def frontier_markdown(doc, title):
    """Write frontier.md's text: a table per method, a row per knob value, the shipped bold."""
    lines = [f'# {title}', '', walker_note(doc), '',
             'Each method is swept over its own comfort knob on the same scenarios; '
             '**bold**: the setting the package runs with. Path increase, distances, time to '
             'goal and backing off (time the distance to the goal grows, > 0.02 m/s) are means '
             'over the runs; worst: the smallest minimum distance of any run; personal / '
             'intimate: mean share of the time with a human within 1.2 m / 0.45 m.']
    for m in doc['methods_order']:
        name, unit = doc['knobs'][m], doc['knob_units'][m]
        label = PEER_NAMES.get(m, METHOD_NAMES.get(m, m))
        lines += ['', f"### {label}: {name} [{unit}], {doc['knob_descriptions'][m]}", '',
                  f'| {name} {unit} | runs | successes | collisions | path increase % | '
                  'mean min distance m | worst min distance m | time to goal s | '
                  'personal % | intimate % | backing s |',
                  '|---|---|---|---|---|---|---|---|---|---|---|']
        for e in doc['methods'][m]:
            knob = f"{e['knob']:g}"
            if e['default']:
                knob = f'**{knob}**'
            lines.append(
                f"| {knob} | {e['runs']} | {e['successes']} | {e['collisions']} | "
                f"{_fmt(e['path_increase_pct_mean'], 2)} | {_fmt(e['min_distance_mean'], 3)} | "
                f"{_fmt(e['min_distance_min'], 3)} | {_fmt(e['time_to_goal_mean'], 1)} | "
                f"{_pct(e['personal_time_share'])} | {_pct(e['intimate_time_share'])} | "
                f"{_fmt(e['backing_time_mean'], 2)} |")
    return '\n'.join(lines) + '\n'


def _methods(text):
    """Parse --methods: a comma-separated subset of KNOBS, returned in KNOBS order."""
    names = [n.strip() for n in text.split(',') if n.strip()]
    unknown = [n for n in names if n not in KNOBS]
    if unknown or not names:
        raise UsageError(f"--methods: unknown method(s) {', '.join(unknown) or '(none given)'}"
                         f"; known: {', '.join(KNOBS)}")
    if len(set(names)) != len(names):
        raise UsageError(f'--methods: a method is given twice in {text!r}')
    return [m for m in KNOBS if m in names]


def add_arguments(parser):
    """Add the options of `evaluate frontier` (evaluate adds --params, --dt, --jobs)."""
    parser.add_argument('--scenarios', type=positive_int, default=None, metavar='N',
                        help='number of random scenarios of the protocol (10)')
    parser.add_argument('--seed', type=non_negative_int, default=0, metavar='S',
                        help='random seed of the scenarios or crowd windows (0)')
    add_protocol_arguments(parser, default=False)
    parser.add_argument('--crowd', metavar='FILE',
                        help='run on the crowd windows of `evaluate crowd FILE` instead')
    parser.add_argument('--runs', type=positive_int, default=None, metavar='M',
                        help='number of crowd windows with --crowd (10)')
    parser.add_argument('--methods', default=','.join(KNOBS), metavar='LIST',
                        help=f"comma-separated methods ({','.join(KNOBS)})")
    parser.add_argument('--out', default=os.path.join('out', 'frontier'), metavar='DIR')


def _scenario_set(args):
    """(scenarios, document fields, title) of the protocol or of the crowd windows."""
    if args.crowd is None:
        if args.runs is not None:
            raise UsageError('--runs applies only with --crowd FILE (use --scenarios N)')
        n = args.scenarios if args.scenarios is not None else 10
        humans = args.humans or 'unaware'
        protocol = args.protocol or 'single'
        scenarios, parameters = protocol_set(protocol, n, args.seed, humans)
        extra = {'n': n, 'humans': humans, 'protocol': protocol,
                 'protocol_parameters': parameters}
        return scenarios, extra, protocol_title(protocol, humans, n, args.seed)
    given = [f'--{k}' for k in ('scenarios', 'humans', 'protocol')
             if getattr(args, k) is not None]
    if given:
        raise UsageError(f"{', '.join(given)} cannot be used with --crowd (the humans are "
                         'the recording; --runs M sets the number of windows)')
    if os.path.isdir(args.crowd) or not os.path.isfile(args.crowd):
        raise UsageError(f'pedestrian file {args.crowd} does not exist or is not a file')
    peds = datasets.load_pedestrians(args.crowd)
    source = os.path.basename(args.crowd)
    runs = args.runs if args.runs is not None else 10
    excluded = {'few_pedestrians': 0, 'blocked_start': 0}
    windows = datasets.crowd_scenarios(peds, runs, args.seed, source=source, stats=excluded)
    extra = {'n': runs, 'humans': 'recorded', 'protocol': 'crowd',
             'protocol_parameters': datasets.CROWD_PROTOCOL, 'excluded_windows': excluded,
             'file': {'name': source, 'sha256': file_sha256(args.crowd), 'pedestrians': len(peds)}}
    return windows, extra, f'crowd crossing: {source}, {runs} windows, seed {args.seed}'


def run(args):
    """`evaluate frontier`: returns the exit status; UsageError for bad input (exit 2)."""
    from friwalk_socnav import plots    # matplotlib: imported only by the commands that draw
    methods = _methods(args.methods)
    if any(m in PEERS for m in methods):
        _require_navground()
    params = load_params(args.params)
    scenarios, extra, what = _scenario_set(args)
    scenarios = with_tracking_noise(scenarios, args.tracking_noise, args.seed)
    noise = scenarios[0].tracking_noise
    extra['tracking_noise'] = noise_document(noise)
    out = prepare_out(args.out)
    per_method = sweep(scenarios, params, methods, args.dt, args.jobs)
    doc = frontier_document(per_method, params, dict(extra, seed=args.seed, dt=args.dt))
    write_json(os.path.join(out, 'frontier.json'), doc)
    title = f'Frontier, {what}'
    if noise is not None:
        title += ', tracking noise'
    table = frontier_markdown(doc, title)
    with open(os.path.join(out, 'frontier.md'), 'w', encoding='utf-8') as fh:
        fh.write(table)
    labels = {m: PEER_NAMES.get(m, METHOD_NAMES.get(m, m)) for m in methods}
    plots.plot_frontier(doc, os.path.join(out, 'frontier.png'), title=title, labels=labels)
    sys.stdout.write(table)
    return 0
